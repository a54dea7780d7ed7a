"""Streaming reader and validator of esahm/1 files.

Two passes over the file, neither holding more than one chunk:

1. :func:`read_installation` walks the top-level records by their lengths
   (seeking over chunks), checks the MCAP structure, the header and every
   metadata record, and returns the :class:`~ingest.model.Installation`.
   Metadata records live outside chunks, so this costs no decompression and
   lets the second pass validate blocks against the installation even when a
   writer puts the metadata at the end.
2. :func:`iter_blocks` reads the data records (parsed with the official
   ``mcap`` record classes; index records are skipped by their length),
   decompresses each chunk into a buffer bounded by a limit checked *before*
   allocation, and yields decoded blocks in file order after checking every
   per-block rule.

Every failure is a :class:`~ingest.exceptions.RecordingError` naming the file
and the rule (see :mod:`ingest.rules`).
"""

from __future__ import annotations

import io
import math
import os
import re
import struct
import threading
import zlib
from dataclasses import dataclass
from typing import Iterator

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Metadata, Schema

from . import rules
from . import schema as sch
from .allocator import keep_freed_chunk_buffers
from .chunkwalk import walk_records
from .exceptions import RecordingError
from .model import Installation

try:  # ISA-L's CRC-32 is the same function as zlib's, ~7 times faster here
    from isal.isal_zlib import crc32 as _crc32
except ImportError:  # pragma: no cover
    _crc32 = zlib.crc32

MAGIC = b"\x89MCAP0\r\n"
#: Largest record the reader loads (bytes); the writer's chunks are ~1 MiB.
MAX_RECORD_BYTES = 64 << 20
#: Largest uncompressed chunk the reader accepts (bytes), checked before allocation.
MAX_CHUNK_UNCOMPRESSED_BYTES = 64 << 20
#: Largest MCAP header record (bytes): it holds two short strings (profile, library).
MAX_HEADER_BYTES = 64 << 10
#: Most bytes a whole file may decompress to: 8x the default upload limit (the
#: sample and external recordings decompress to 1.06-3.8x their size).
MAX_DECOMPRESSED_BYTES = 16 << 30
#: Most a file may decompress to per byte of file, beyond one chunk's worth
#: (float32 sensor data does not compress 50-fold; zeros compress ~10000-fold).
MAX_DECOMPRESSION_RATIO = 50

REQUIRED_KEYS = (
    "format", "crossing_id", "sample_rate_hz", "accelerometer_x_m", "accelerometer_range_g",
    "inductive_a_x_m", "inductive_b_x_m", "crossing_angle", "rail_profile",
)
_ANGLE = re.compile(r"^1:(\d+(\.\d+)?)$")
_MSG_HEAD = struct.Struct("<HIQQ")
_F4 = np.dtype("<f4")
_REC_HEAD = struct.Struct("<BQ")
_TIME_COLS = np.arange(6, 22, dtype=np.int64)  # log_time, publish_time in a message record body
_ID_TIME_COLS = np.concatenate([[0, 1], _TIME_COLS])  # with the channel id (u16) before them
_MESSAGE = int(Opcode.MESSAGE)  # a plain int: comparing an array with the enum member costs ~2 us


def _source_name(source) -> str:
    if isinstance(source, (str, os.PathLike)):
        return os.fspath(source)
    return str(getattr(source, "name", "<stream>"))


def _open(source):
    if isinstance(source, (str, os.PathLike)):
        try:
            return open(source, "rb"), True
        except OSError as exc:
            raise RecordingError(os.fspath(source), rules.UNREADABLE, exc.strerror or type(exc).__name__) from None
    return source, False


class _MappedFile:
    """Read-only memory map with the file calls the reader uses; ``read`` returns
    views, so uncompressed chunks are never copied. The map is closed by the
    garbage collector once no sample array refers to it any more."""

    RECENT_BYTES = 16 << 20

    def __init__(self, path):
        import mmap

        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            self._map = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) if size else b""
        self._view = memoryview(self._map)
        self._pos = 0
        self._calls = 0
        self._size = size
        self.name = os.fspath(path)

    def read(self, n: int):
        start = self._pos
        self._pos = min(self._size, start + n)
        return self._view[start : self._pos]

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self._pos, io.SEEK_END: self._size}[whence]
        self._pos = base + offset
        return self._pos

    def tell(self) -> int:
        return self._pos

    def release_before(self, offset: int) -> None:
        """Let the kernel drop the mapped pages before ``offset`` from our resident
        set (they are re-read from the page cache if a sample is touched again),
        so resident memory stays bounded whatever the file size."""
        import mmap

        if not hasattr(self._map, "madvise"):
            return
        page = mmap.PAGESIZE
        # The last RECENT_BYTES stay mapped: the processor still reads the current
        # passage's samples. Older pages it touches again fault back in, so the
        # stretch before that is released again each time and, now and then,
        # everything before it.
        end = (max(0, offset - self.RECENT_BYTES) // page) * page
        self._calls += 1
        start = 0 if self._calls % 64 == 0 else max(0, end - (32 << 20))
        if end > start:
            self._map.madvise(mmap.MADV_DONTNEED, start, end - start)

    def close(self) -> None:
        self._view = memoryview(b"")


def _open_mapped(source):
    if isinstance(source, (str, os.PathLike)):
        try:
            return _MappedFile(source), False
        except OSError as exc:
            raise RecordingError(os.fspath(source), rules.UNREADABLE, exc.strerror or type(exc).__name__) from None
    return source, False


def _size(stream) -> int:
    pos = stream.tell()
    end = stream.seek(0, io.SEEK_END)
    stream.seek(pos)
    return end


def read_installation(source) -> Installation:
    """Check the file's top-level structure and metadata; return the installation."""
    name = _source_name(source)
    stream, own = _open(source)
    try:
        stream.seek(0)
        size = _size(stream)
        if size == 0:
            raise RecordingError(name, rules.EMPTY)
        if stream.read(8) != MAGIC:
            raise RecordingError(name, rules.NOT_MCAP, "no MCAP magic at the start")
        metadata: list[Metadata] = []
        header_seen = False
        pos = 8
        while True:
            head = stream.read(9)
            if len(head) < 9:
                raise RecordingError(name, rules.TRUNCATED, f"file ends at byte {pos} before the footer")
            opcode, length = _REC_HEAD.unpack(head)
            pos += 9
            if length > size - pos:
                raise RecordingError(name, rules.TRUNCATED, f"record at byte {pos - 9} claims {length} bytes, {size - pos} remain")
            if not header_seen:
                if opcode != Opcode.HEADER:
                    raise RecordingError(name, rules.NOT_MCAP, "first record is not an MCAP header")
                if length > MAX_HEADER_BYTES:
                    raise RecordingError(name, rules.HEADER_TOO_LARGE, f"{length} bytes, limit {MAX_HEADER_BYTES}")
                header = Header.read(ReadDataStream(io.BytesIO(stream.read(length))))
                if header.profile != "":
                    raise RecordingError(name, rules.PROFILE, f"profile is {header.profile!r}")
                header_seen = True
            elif opcode == Opcode.METADATA:
                if length > MAX_RECORD_BYTES:
                    raise RecordingError(name, rules.TRUNCATED, f"metadata record of {length} bytes")
                try:
                    metadata.append(Metadata.read(ReadDataStream(io.BytesIO(stream.read(length)))))
                except (McapError, struct.error, UnicodeDecodeError) as exc:
                    raise RecordingError(name, rules.TRUNCATED, f"malformed metadata record ({exc})") from None
            elif opcode == Opcode.FOOTER:
                stream.seek(length, io.SEEK_CUR)
                if stream.read(8) != MAGIC:
                    raise RecordingError(name, rules.TRUNCATED, "no MCAP magic after the footer")
                break
            else:
                stream.seek(length, io.SEEK_CUR)
            pos += length
    finally:
        if own:
            stream.close()
    installations = [m for m in metadata if m.name == "esahm.installation"]
    if not installations:
        raise RecordingError(name, rules.METADATA_MISSING)
    if len(installations) > 1:
        raise RecordingError(name, rules.METADATA_SECOND, f"{len(installations)} records")
    return parse_installation(name, installations[0].metadata)


def parse_installation(name: str, values: dict[str, str]) -> Installation:
    missing = [k for k in REQUIRED_KEYS if k not in values]
    if missing:
        raise RecordingError(name, rules.METADATA_KEY, f"missing {', '.join(missing)}")
    if values["format"] != "esahm/1":
        raise RecordingError(name, rules.FORMAT, f"format is {values['format']!r}")

    def number(key: str, positive: bool = False) -> float:
        try:
            value = float(values[key])
        except ValueError:
            raise RecordingError(name, rules.METADATA_KEY, f"{key} = {values[key]!r} is not a number") from None
        if not math.isfinite(value) or (positive and value <= 0):
            raise RecordingError(name, rules.METADATA_KEY, f"{key} = {values[key]!r}")
        return value

    rate = number("sample_rate_hz", positive=True)
    accel_range = number("accelerometer_range_g", positive=True)
    accel_x = number("accelerometer_x_m")
    a_x = number("inductive_a_x_m")
    b_x = number("inductive_b_x_m")
    if a_x == b_x:
        raise RecordingError(name, rules.SENSORS_EQUAL, f"both at {a_x} m")
    angle = values["crossing_angle"].strip()
    match = _ANGLE.match(angle)
    if not match or float(match.group(1)) <= 0:
        raise RecordingError(name, rules.METADATA_KEY, f"crossing_angle = {values['crossing_angle']!r} is not 1:N")
    for key in ("crossing_id", "rail_profile"):
        if not values[key].strip():
            raise RecordingError(name, rules.METADATA_KEY, f"{key} is empty")
    extra = {k: v for k, v in values.items() if k not in REQUIRED_KEYS}
    return Installation(
        crossing_id=values["crossing_id"], sample_rate_hz=rate, accelerometer_x_m=accel_x,
        accelerometer_range_g=accel_range, inductive_a_x_m=a_x, inductive_b_x_m=b_x,
        crossing_angle=angle, rail_profile=values["rail_profile"], extra=extra,
    )


@dataclass
class DecodedBlock:
    """Validated consecutive samples of one channel from ``first_sample_time_ns``.

    ``topic`` is one of the two esahm topics; arrays are float32, either 1-D or
    2-D (blocks, samples) views into the file's buffer, to be read in C order;
    ``n`` is the number of samples. Several contiguous messages may be merged
    into one DecodedBlock.
    """

    topic: str
    first_sample_time_ns: int
    n: int
    arrays: dict[str, np.ndarray]
    #: for 2-D inductive arrays, each row's largest sample by field (the pulse
    #: search's first pass, made by the NaN/inf check's pass over the samples); or None
    row_max: dict[str, np.ndarray] | None = None


class _Channel:
    __slots__ = ("id", "topic", "schema_name", "fields", "generic_cls", "schema_data", "next_free_ns", "count", "layouts")

    def __init__(self, channel_id, topic, schema_name, schema_data):
        self.id = channel_id
        self.topic = topic
        self.schema_name = schema_name
        self.schema_data = schema_data
        self.fields = sch.ARRAY_FIELDS[schema_name]
        self.generic_cls = None
        self.next_free_ns = None  # no later block may start before this (ns)
        self.count = 0
        self.layouts: dict[int, _Layout] = {}  # message size -> layout last seen with that size


_CHUNK_HEAD = struct.Struct("<QQQII")


def _read_chunk(name: str, body: bytes) -> Chunk:
    """The Chunk record (MCAP spec field order) with its data as a view, not a copy."""
    try:
        start, end_time, uncompressed_size, crc, comp_len = _CHUNK_HEAD.unpack_from(body, 0)
        pos = _CHUNK_HEAD.size
        compression = bytes(body[pos : pos + comp_len]).decode()
        pos += comp_len
        (data_len,) = struct.unpack_from("<Q", body, pos)
        pos += 8
    except (struct.error, UnicodeDecodeError):
        raise RecordingError(name, rules.TRUNCATED, "malformed chunk record") from None
    if pos + data_len > len(body):
        raise RecordingError(name, rules.TRUNCATED, "chunk data overruns its record")
    return Chunk(compression=compression, data=memoryview(body)[pos : pos + data_len], message_start_time=start,
                 message_end_time=end_time, uncompressed_crc=crc, uncompressed_size=uncompressed_size)


_PER_THREAD = threading.local()


def _zstd_decompressor():
    """One zstd decompression context per thread for every chunk (its
    ``decompress`` keeps no state between calls, but a context may not be used
    by two threads at once); creating one per chunk costs fresh memory each time."""
    context = getattr(_PER_THREAD, "zstd", None)
    if context is None:
        import zstandard

        context = _PER_THREAD.zstd = zstandard.ZstdDecompressor()
    return context


class _DecompressionBudget:
    """What one file may still decompress to, charged with each chunk's declared
    size before it is decompressed (``_decompress`` holds a chunk to that size), so
    a crafted file is refused before the work, not after."""

    def __init__(self, name: str, file_bytes: int):
        self._name = name
        self._limit = min(MAX_DECOMPRESSED_BYTES,
                          MAX_CHUNK_UNCOMPRESSED_BYTES + MAX_DECOMPRESSION_RATIO * file_bytes)
        self._file_bytes = file_bytes
        self._total = 0

    def charge(self, declared: int) -> None:
        self._total += declared
        if self._total > self._limit:
            raise RecordingError(
                self._name, rules.DECOMPRESSED_TOO_LARGE,
                f"chunks declare {self._total} bytes or more from a file of {self._file_bytes}; limit "
                f"min({MAX_DECOMPRESSED_BYTES}, {MAX_CHUNK_UNCOMPRESSED_BYTES} + {MAX_DECOMPRESSION_RATIO} x file size)")


def _decompress(name: str, chunk: Chunk, budget: _DecompressionBudget | None = None) -> bytes:
    declared = chunk.uncompressed_size
    if declared > MAX_CHUNK_UNCOMPRESSED_BYTES:
        raise RecordingError(name, rules.CHUNK_TOO_LARGE, f"{declared} bytes declared, limit {MAX_CHUNK_UNCOMPRESSED_BYTES}")
    compression = chunk.compression
    if compression:
        if budget is not None:
            budget.charge(declared)
        keep_freed_chunk_buffers()  # the next chunk's buffer reuses this one's pages
    try:
        if compression == "":
            data = chunk.data
        elif compression == "zstd":
            import zstandard

            content = zstandard.frame_content_size(chunk.data)
            if content == declared:
                data = _zstd_decompressor().decompress(chunk.data)
            else:  # no or different size in the frame: read at most declared + 1 bytes
                reader = zstandard.ZstdDecompressor().stream_reader(chunk.data, read_across_frames=True)
                parts, got = [], 0
                while got <= declared:
                    part = reader.read(declared + 1 - got)
                    if not part:
                        break
                    parts.append(part)
                    got += len(part)
                data = b"".join(parts)
        elif compression == "lz4":
            import lz4.frame

            frame = _lz4_frame_shape(chunk.data)
            if frame is not None and frame[0] <= declared + frame[1] and frame[2] in (None, declared):
                # one frame whose blocks cannot make more than the declared size and one
                # block more: decoded in one call, without the bounded decompressor's
                # second buffer and copy (~10 ms for the 150 MB benchmark file)
                data = lz4.frame.decompress(chunk.data)
            else:
                data = lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=declared + 1)
        else:
            raise RecordingError(name, rules.COMPRESSION, f"compression {compression!r}")
    except RecordingError:
        raise
    except Exception as exc:
        raise RecordingError(name, rules.CHUNK_CORRUPT, f"{compression} decompression failed ({type(exc).__name__})") from None
    if len(data) != declared:  # (more than declared + 1 reads as declared + 1 whichever way it was decoded)
        raise RecordingError(name, rules.CHUNK_CORRUPT, f"{min(len(data), declared + 1)} bytes, {declared} declared")
    if chunk.uncompressed_crc and _crc32(data) != chunk.uncompressed_crc:
        raise RecordingError(name, rules.CHUNK_CORRUPT, "uncompressed CRC mismatch")
    return data


_LZ4_FRAME_MAGIC = 0x184D2204
_LZ4_BLOCK_BYTES = {4: 64 << 10, 5: 256 << 10, 6: 1 << 20, 7: 4 << 20}  # by the frame's BD byte
_U32 = struct.Struct("<I")


def _lz4_frame_shape(data) -> "tuple[int, int, int | None] | None":
    """For ``data`` that is exactly one LZ4 frame (lz4 frame format 1.6): the most
    bytes it can decompress to (its number of blocks times its block size: the
    format caps each block's output), that block size, and the content size its
    header states (or None). None for anything else. Read from the block headers,
    so the bound holds whatever the header claims."""
    view = memoryview(data)
    end = len(view)
    if end < 7 or _U32.unpack_from(view, 0)[0] != _LZ4_FRAME_MAGIC:
        return None
    flags, block_id = view[4], view[5]
    block_bytes = _LZ4_BLOCK_BYTES.get((block_id >> 4) & 7)
    if flags >> 6 != 1 or block_bytes is None:
        return None
    pos = 6
    content = None
    if flags & 0x08:
        if end < 14:
            return None
        content = int.from_bytes(view[6:14], "little")
        pos = 14
    pos += (4 if flags & 0x01 else 0) + 1  # dictionary id, header checksum
    checksum = 4 if flags & 0x10 else 0
    blocks = 0
    while True:
        if pos + 4 > end:
            return None
        size = _U32.unpack_from(view, pos)[0]
        pos += 4
        if size == 0:  # end mark
            break
        pos += (size & 0x7FFFFFFF) + checksum
        blocks += 1
    if flags & 0x04:  # content checksum
        pos += 4
    return (blocks * block_bytes, block_bytes, content) if pos == end else None


class _Layout:
    """Byte layout of a canonically encoded block: tag 1 + varint time, tag 2 +
    double, then each packed float field with the same sample count ``n``.

    Messages with this layout differ only in the time varint's value, the rate
    and the samples, so a run of them is checked and decoded with numpy.
    """

    __slots__ = ("n", "fixed_cols", "fixed_values", "time_cols", "rate_cols", "field_offsets", "field_gap", "header_cols",
                 "time_shifts", "check_mask", "check_value")

    @staticmethod
    def of(data, start: int, length: int, n_fields: int) -> "_Layout | None":
        buf = memoryview(data)[start : start + length]
        if length < 12 or buf[0] != 0x08:
            return None
        pos = 1
        while pos < min(length, 11) and buf[pos] & 0x80:
            pos += 1
        time_len = pos  # bytes 1 .. time_len are the varint
        if pos >= length or buf[pos] & 0x80:
            return None
        pos += 1
        if pos + 9 > length or buf[pos] != 0x11:
            return None
        rate_at = pos + 1
        pos += 9
        fixed = [0, rate_at - 1]
        field_offsets = []
        n = None
        for k in range(n_fields):
            if pos >= length or buf[pos] != ((3 + k) << 3 | 2):
                return None
            fixed.append(pos)
            pos += 1
            size, shift, size_start = 0, 0, pos
            while pos < length:
                byte = buf[pos]
                size |= (byte & 0x7F) << shift
                pos += 1
                if byte < 0x80:
                    break
                shift += 7
            fixed.extend(range(size_start, pos))
            if size % 4 or size == 0 or pos + size > length or (n is not None and size // 4 != n):
                return None
            n = size // 4
            field_offsets.append(pos)
            pos += size
        if pos != length:
            return None
        layout = _Layout()
        layout.n = n
        layout.fixed_cols = np.array(fixed, dtype=np.int64)
        layout.fixed_values = np.frombuffer(bytes(buf), dtype=np.uint8)[layout.fixed_cols]
        layout.time_cols = np.arange(1, time_len + 1, dtype=np.int64)
        layout.rate_cols = np.arange(rate_at, rate_at + 8, dtype=np.int64)
        layout.field_offsets = field_offsets
        gaps = {b - a for a, b in zip(field_offsets[:-1], field_offsets[1:])}
        layout.field_gap = gaps.pop() if len(gaps) == 1 else None  # fields evenly spaced: one 3-D view
        layout.header_cols = None
        return layout

    def header(self, u8: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """The bytes that carry structure, time and rate of each message (rows), in
        one gather: the fixed bytes, then the time varint, then the rate double."""
        if self.header_cols is None:
            self.header_cols = np.concatenate([self.fixed_cols, self.time_cols, self.rate_cols])
            self.time_shifts = np.arange(len(self.time_cols), dtype=np.uint64) * np.uint64(7)
            # structure check as one masked comparison: the fixed bytes whole, and of
            # the time varint only the continuation bits (set, except on its last byte)
            t = len(self.time_cols)
            self.check_mask = np.concatenate([np.full(len(self.fixed_cols), 0xFF, np.uint8), np.full(t, 0x80, np.uint8)])
            self.check_value = np.concatenate([self.fixed_values.astype(np.uint8),
                                               np.array([0x80] * (t - 1) + [0], dtype=np.uint8)])
        return u8[offsets[:, None] + self.header_cols]

    def matches(self, head: np.ndarray) -> np.ndarray:
        """Rows of :meth:`header` laid out like this layout."""
        width = len(self.check_mask)
        return np.logical_and.reduce((head[:, :width] & self.check_mask) == self.check_value, axis=1)

    def times(self, head: np.ndarray) -> np.ndarray:
        f, t = len(self.fixed_cols), len(self.time_cols)
        time_bytes = head[:, f : f + t].astype(np.uint64) & np.uint64(0x7F)
        return np.bitwise_or.reduce(time_bytes << self.time_shifts, axis=1)

    def rates(self, head: np.ndarray) -> np.ndarray:
        f, t = len(self.fixed_cols), len(self.time_cols)
        return np.ascontiguousarray(head[:, f + t :]).view("<f8").ravel()


class _Pieces:
    """A run checked in pieces: ``pieces`` holds (first run index, blocks) per piece,
    ``first_i`` and ``ends`` the first-sample and free-after times of every message (ns)."""

    __slots__ = ("first_i", "ends", "pieces")


def _in_order_of_appearance(ids: np.ndarray) -> list[int]:
    """The distinct values of ``ids`` in the order they first appear. A chunk
    holds messages of one or two channels: those cases take a few array calls
    (np.unique costs a dozen Python-level calls)."""
    if not len(ids):
        return []
    first = int(ids[0])
    others = (ids != first).nonzero()[0]
    if not len(others):
        return [first]
    second = int(ids[others[0]])
    if np.logical_and.reduce(ids[others] == second):
        return [first, second]
    values, first_seen = np.unique(ids, return_index=True)
    return values[first_seen.argsort()].tolist()


def iter_blocks(source, installation: Installation) -> Iterator[DecodedBlock]:
    """Yield every block of the file, validated, in file order.

    Raises :class:`RecordingError` at the first rule broken; after the last
    block it checks that both channels were present.
    """
    name = _source_name(source)
    stream, own = _open_mapped(source)
    rate = installation.sample_rate_hz
    period_ns = 1e9 / rate
    schemas: dict[int, Schema] = {}
    channels: dict[int, _Channel | None] = {}
    seen_topics: dict[str, _Channel] = {}

    def add_schema(record: Schema) -> None:
        schemas[record.id] = record

    def add_channel(record: Channel) -> None:
        if record.id in channels:
            return  # repeated in the summary section
        if record.topic not in sch.TOPIC_SCHEMA:
            raise RecordingError(name, rules.CHANNEL_TOPIC, f"channel {record.topic!r}")
        if record.message_encoding != "protobuf":
            raise RecordingError(name, rules.MESSAGE_ENCODING, f"{record.topic}: {record.message_encoding!r}")
        schema_record = schemas.get(record.schema_id)
        if schema_record is None:
            raise RecordingError(name, rules.SCHEMA_ENCODING, f"{record.topic}: no schema")
        if schema_record.encoding != "protobuf":
            raise RecordingError(name, rules.SCHEMA_ENCODING, f"{record.topic}: schema encoding {schema_record.encoding!r}")
        expected = sch.TOPIC_SCHEMA[record.topic]
        if schema_record.name != expected:
            raise RecordingError(name, rules.SCHEMA_NAME, f"{record.topic}: schema {schema_record.name!r}")
        problem = sch.check_schema(expected, schema_record.data)
        if problem:
            raise RecordingError(name, rules.SCHEMA_CONTENT, f"{record.topic}: {problem}")
        if record.topic in seen_topics:
            raise RecordingError(name, rules.CHANNEL_TOPIC, f"{record.topic} declared twice")
        channel = _Channel(record.id, record.topic, expected, schema_record.data)
        channels[record.id] = channel
        seen_topics[record.topic] = channel

    def message(channel_id: int, log_time: int, publish_time: int, payload) -> DecodedBlock:
        channel = channels.get(channel_id)
        if channel is None:
            raise RecordingError(name, rules.UNKNOWN_CHANNEL, f"channel id {channel_id}")
        try:
            block = sch.decode_block_fast(payload, channel.fields)
            if block is None:
                if channel.generic_cls is None:
                    channel.generic_cls = sch.generic_message_class(channel.schema_name, channel.schema_data)
                block = sch.decode_block_generic(channel.generic_cls, payload, channel.fields)
        except sch.DecodeError as exc:
            raise RecordingError(name, rules.MESSAGE_DECODE, f"{channel.topic} message at log_time {log_time}: {exc}") from None
        first = block.first_sample_time_ns
        where = f"{channel.topic} block at {first} ns"
        if block.sample_rate_hz != rate and not math.isclose(block.sample_rate_hz, rate, rel_tol=1e-12):
            raise RecordingError(name, rules.SAMPLE_RATE, f"{where}: {block.sample_rate_hz} Hz, installation {rate} Hz")
        arrays = block.arrays
        n = len(arrays[channel.fields[0]])
        if n < 1 or any(len(arrays[f]) != n for f in channel.fields):
            lengths = ", ".join(f"{f}={len(arrays[f])}" for f in channel.fields)
            raise RecordingError(name, rules.LENGTHS, f"{where}: {lengths}")
        if log_time != first or publish_time != first:
            raise RecordingError(name, rules.TIMES, f"{where}: log_time {log_time}, publish_time {publish_time}")
        if channel.next_free_ns is not None and first < channel.next_free_ns:
            raise RecordingError(name, rules.OVERLAP, f"{where} starts before the previous block of the channel ends")
        # the next block may start no earlier than half a sample after this one's last sample
        channel.next_free_ns = first + (n - 0.5) * period_ns
        channel.count += 1
        return DecodedBlock(channel.topic, first, n, arrays)

    def check_finite(blocks: list[DecodedBlock]) -> None:
        """NaN/inf check of many blocks at once; names the first offending block."""
        arrays = [arr for blk in blocks for arr in blk.arrays.values()]
        if not arrays:
            return
        # A sum is finite when every sample is; a float32 sum may also overflow on
        # huge finite samples, so a non-finite sum is confirmed block by block.
        if math.isfinite(np.add.reduce(np.concatenate(arrays), axis=None)):
            return
        for blk in blocks:
            for f, arr in blk.arrays.items():
                if not np.isfinite(arr).all():
                    raise RecordingError(name, rules.NON_FINITE, f"{blk.topic} block at {blk.first_sample_time_ns} ns: field {f}")

    def chunk_records(data) -> list[DecodedBlock]:
        """The blocks of one decompressed chunk, validated.

        The records are found by :func:`ingest.chunkwalk.walk_records`; messages
        are grouped per channel (file order kept within a channel) and runs of
        messages laid out like the first of the run are decoded and checked
        together with numpy (see :class:`_Layout`); any other message goes
        through :func:`message` one by one. Errors of the walk (truncation,
        short messages, unknown channels, schema and channel records) are
        raised in file order before any block rule is checked.
        """
        view = memoryview(data)
        starts, opcodes, lengths, walk_error = walk_records(view)
        u8 = np.frombuffer(data, dtype=np.uint8)
        if len(opcodes) and not np.logical_and.reduce(opcodes == _MESSAGE):
            return chunk_records_in_order(data, view, u8, starts, opcodes, lengths, walk_error)
        # every record is a message: check them all at once
        short = (lengths < 22).nonzero()[0]
        count = int(short[0]) if len(short) else len(starts)
        if count == len(starts):
            # channel id, log time and publish time of every message in one gather
            head = u8[starts[:, None] + _ID_TIME_COLS]
            ids = head[:, :2].copy().view("<u2").ravel().astype(np.int64)
            times = head[:, 2:].copy().view("<u8")
        else:
            ids = u8[starts[:count]].astype(np.int64) | (u8[starts[:count] + 1].astype(np.int64) << 8)
        appearance = _in_order_of_appearance(ids)
        unknown = [cid for cid in appearance if cid not in channels]
        if unknown:
            raise RecordingError(name, rules.UNKNOWN_CHANNEL, f"channel id {unknown[0]}")
        if count < len(starts):
            raise RecordingError(name, rules.TRUNCATED, "message record too short")
        if walk_error is not None:
            raise RecordingError(name, rules.TRUNCATED, walk_error.reason)
        out: list[DecodedBlock] = []
        for channel_id in appearance:
            mine = ids == channel_id
            out.extend(channel_runs(channels[channel_id], data, u8, starts[mine] + 22, lengths[mine] - 22,
                                    times[mine, 0], times[mine, 1]))
        return out

    def chunk_records_in_order(data, view, u8, starts, opcodes, lengths, walk_error) -> list[DecodedBlock]:
        """Chunks holding schema or channel records: records handled one by one, in order."""
        per_channel: dict[int, list[list[int]]] = {}
        for pos, opcode, length in zip(starts.tolist(), opcodes.tolist(), lengths.tolist()):
            stop = pos + length
            if opcode == Opcode.MESSAGE:
                if length < 22:
                    raise RecordingError(name, rules.TRUNCATED, "message record too short")
                channel_id, _seq, log_time, publish_time = _MSG_HEAD.unpack_from(view, pos)
                if channel_id not in channels:
                    raise RecordingError(name, rules.UNKNOWN_CHANNEL, f"channel id {channel_id}")
                lists = per_channel.get(channel_id)
                if lists is None:
                    lists = per_channel[channel_id] = [[], [], [], []]
                lists[0].append(pos + 22)
                lists[1].append(length - 22)
                lists[2].append(log_time)
                lists[3].append(publish_time)
            elif opcode == Opcode.SCHEMA:
                add_schema(Schema.read(ReadDataStream(io.BytesIO(view[pos:stop]))))
            elif opcode == Opcode.CHANNEL:
                add_channel(Channel.read(ReadDataStream(io.BytesIO(view[pos:stop]))))
        if walk_error is not None:
            raise RecordingError(name, rules.TRUNCATED, walk_error.reason)
        out: list[DecodedBlock] = []
        for channel_id, (offsets, sizes, logs, pubs) in per_channel.items():
            out.extend(channel_runs(channels[channel_id], data, u8,
                                    np.array(offsets, dtype=np.int64), np.array(sizes, dtype=np.int64),
                                    np.array(logs, dtype=np.uint64), np.array(pubs, dtype=np.uint64)))
        return out

    def slow(channel: _Channel, data, start: int, length: int, log_time: int, publish_time: int) -> DecodedBlock:
        blk = message(channel.id, log_time, publish_time, memoryview(data)[start : start + length])
        check_finite([blk])
        return blk

    def channel_runs(channel: _Channel, data, u8, starts: np.ndarray, lengths: np.ndarray, logs: np.ndarray,
                     pubs: np.ndarray) -> list[DecodedBlock]:
        """Messages of one channel (payload offsets and sizes, log and publish times)."""
        count = len(starts)
        if count > 2:
            blocks = main_run_and_odd(channel, data, u8, starts, lengths, logs, pubs)
            if blocks is not None:
                return blocks
        out: list[DecodedBlock] = []
        run_ends = (lengths[1:] != lengths[:-1]).nonzero()[0].tolist() + [count - 1]
        i = 0
        for last in run_ends:
            j = last + 1
            while i < j:
                start, length = int(starts[i]), int(lengths[i])
                if j - i < 2:
                    out.append(slow(channel, data, start, length, int(logs[i]), int(pubs[i])))
                    i += 1
                    continue
                layout = channel.layouts.get(length)
                offsets = starts[i:j]
                head = layout.header(u8, offsets) if layout is not None else None
                good = layout.matches(head) if layout is not None else None
                if good is None or not good[0]:
                    layout = _Layout.of(data, start, length, len(channel.fields))
                    if layout is None:
                        out.append(slow(channel, data, start, length, int(logs[i]), int(pubs[i])))
                        i += 1
                        continue
                    channel.layouts[length] = layout
                    head = layout.header(u8, offsets)
                    good = layout.matches(head)
                    if not good[0]:  # pragma: no cover - a layout matches the message it came from
                        out.append(slow(channel, data, start, length, int(logs[i]), int(pubs[i])))
                        i += 1
                        continue
                stop = j if np.logical_and.reduce(good) else i + int(good.argmin())
                out.extend(decode_run(channel, data, layout, head[: stop - i], starts[i:stop], logs[i:stop], pubs[i:stop]))
                i = stop
        return out

    def main_run_and_odd(channel: _Channel, data, u8, starts, lengths, logs, pubs) -> "list[DecodedBlock] | None":
        """The usual chunk of a channel: messages of its main (longest) length with a
        few shorter ones between them (each passage ends with a shorter block).
        The main-length messages are checked as one run, each shorter one against
        its neighbours; these are the checks of the message-by-message order, so
        a chunk that passes here passes there, with the same blocks. On anything
        unusual or any error this returns None with the channel's state as it
        was, and the caller checks the messages in file order, so that the error
        reported is the one that order finds first."""
        main_length = int(np.maximum.reduce(lengths))
        odd = (lengths != main_length).nonzero()[0]
        count = len(starts)
        if len(odd) == 0 or 2 * len(odd) > count:
            return None
        keep = (lengths == main_length).nonzero()[0]
        offsets = starts[keep]
        layout = channel.layouts.get(main_length)
        good = None
        if layout is not None:
            head = layout.header(u8, offsets)
            good = layout.matches(head)
        if good is None or not np.logical_and.reduce(good):
            layout = _Layout.of(data, int(offsets[0]), main_length, len(channel.fields))
            if layout is None:
                return None
            head = layout.header(u8, offsets)
            if not np.logical_and.reduce(layout.matches(head)):
                return None
        odd_list = odd.tolist()
        if any(q == p + 1 for p, q in zip(odd_list, odd_list[1:])):
            return None  # neighbouring odd messages may form a run of their own
        # the odd message at file position p lies just before main-run message p - (odd ones before it)
        before = [p - i for i, p in enumerate(odd_list)]
        m = len(keep)
        cuts = sorted({k for k in before if 0 < k < m})
        saved = (channel.next_free_ns, channel.count)
        try:
            run = decode_run(channel, data, layout, head, offsets, logs[keep], pubs[keep], cuts=cuts)
            first_i = run.first_i
            ends = run.ends
            out: list[DecodedBlock] = []
            at = 0
            n_odd = len(odd_list)
            for a, blocks in run.pieces + [(m, [])]:
                while at < n_odd and before[at] == a:
                    p = odd_list[at]
                    # checked against the main-run messages either side of it
                    channel.next_free_ns = saved[0] if a == 0 else float(ends[a - 1])
                    out.append(slow(channel, data, int(starts[p]), int(lengths[p]), int(logs[p]), int(pubs[p])))
                    at += 1
                    if a < m and first_i[a] < channel.next_free_ns:
                        return restore(channel, saved)
                out.extend(blocks)
            if odd_list[-1] != count - 1:
                channel.next_free_ns = float(ends[-1])
            return out
        except Exception:
            return restore(channel, saved)

    def restore(channel: _Channel, saved) -> None:
        channel.next_free_ns, channel.count = saved
        return None

    def decode_run(channel: _Channel, data, layout: "_Layout", head, offsets, logs, pubs, cuts=None):
        """A run of messages of one layout, checked: its blocks, or with ``cuts``
        (run indices before which other messages lie) a :class:`_Pieces`."""
        m = len(offsets)
        n = layout.n
        first = layout.times(head)
        rates = layout.rates(head)
        if not np.logical_and.reduce(rates == rate):
            k = int(np.argmin(rates == rate))
            if not math.isclose(float(rates[k]), rate, rel_tol=1e-12):
                raise RecordingError(name, rules.SAMPLE_RATE, f"{channel.topic} block at {int(first[k])} ns: {rates[k]} Hz, installation {rate} Hz")
        bad = (logs != first) | (pubs != first)
        if np.logical_or.reduce(bad):
            k = int(np.argmax(bad))
            raise RecordingError(name, rules.TIMES, f"{channel.topic} block at {int(first[k])} ns: log_time {int(logs[k])}, publish_time {int(pubs[k])}")
        first_i = first.astype(np.int64)
        ends = first_i + (n - 0.5) * period_ns
        if channel.next_free_ns is not None and first_i[0] < channel.next_free_ns:
            raise RecordingError(name, rules.OVERLAP, f"{channel.topic} block at {int(first_i[0])} ns starts before the previous block of the channel ends")
        steps = first_i[1:] - first_i[:-1]
        overlap = first_i[1:] < ends[:-1]
        if np.logical_or.reduce(overlap):
            k = int(np.argmax(overlap)) + 1
            raise RecordingError(name, rules.OVERLAP, f"{channel.topic} block at {int(first_i[k])} ns starts before the previous block of the channel ends")
        bounds_all = [0, *(cuts or ()), m]
        pieces = []
        for a, b in zip(bounds_all[:-1], bounds_all[1:]):
            pieces.append((a, b, *piece_arrays(channel, data, layout, offsets[a:b], n, first_i[a:b])))
        channel.next_free_ns = float(ends[-1])
        channel.count += m
        # contiguous stretches become one block each
        step = steps - n * period_ns
        breaks = ((np.abs(step) > 0.5 * period_ns).nonzero()[0] + 1).tolist()
        if cuts is None:
            arrays, row_max = pieces[0][2:]
            bounds = [0, *breaks, m]
            return [DecodedBlock(channel.topic, int(first_i[a]), (b - a) * n, {f: arr[a:b] for f, arr in arrays.items()},
                                 row_max and {f: rm[a:b] for f, rm in row_max.items()})
                    for a, b in zip(bounds[:-1], bounds[1:])]
        result = _Pieces()
        result.first_i = first_i
        result.ends = ends
        result.pieces = []
        at = 0
        for a, b, arrays, row_max in pieces:
            while at < len(breaks) and breaks[at] <= a:
                at += 1
            inner = [a]
            while at < len(breaks) and breaks[at] < b:
                inner.append(breaks[at])
                at += 1
            inner.append(b)
            result.pieces.append((a, [DecodedBlock(channel.topic, int(first_i[x]), (y - x) * n,
                                                   {f: arr[x - a : y - a] for f, arr in arrays.items()},
                                                   row_max and {f: rm[x - a : y - a] for f, rm in row_max.items()})
                                      for x, y in zip(inner[:-1], inner[1:])]))
        return result

    def piece_arrays(channel: _Channel, data, layout: "_Layout", offsets, n: int, first_i) -> tuple[dict, dict | None]:
        """(blocks, samples) arrays of every field of the messages at ``offsets``, NaN/inf
        checked; and for the inductive channel each row's largest sample per field."""
        m = len(offsets)
        arrays = {}
        row_max = None
        stride = int(offsets[1] - offsets[0]) if m > 1 else 0
        evenly_spaced = m == 1 or (stride > 0 and bool(np.logical_and.reduce((offsets[1:] - offsets[:-1]) == stride)))
        gap = layout.field_gap
        if evenly_spaced and gap is not None:
            # every field of the run as one (fields, blocks, samples) view: one check;
            # each field's (blocks, samples) view is a row of it, no copy
            every = np.ndarray((len(channel.fields), m, n), dtype=_F4, buffer=data,
                               offset=int(offsets[0]) + layout.field_offsets[0], strides=(gap, stride, 4))
            arrays = dict(zip(channel.fields, every))
            if channel.topic == sch.INDUCTIVE_TOPIC:
                # The pulse search needs each row's maximum: taken here, with the minimum
                # it replaces the sum (NaN or +inf shows in a maximum, -inf in the minimum).
                maxima = np.maximum.reduce(every, axis=2)
                finite = math.isfinite(np.maximum.reduce(maxima, axis=None)) and math.isfinite(np.minimum.reduce(every, axis=None))
                row_max = dict(zip(arrays, maxima))
            else:
                finite = math.isfinite(np.add.reduce(every, axis=None))
            suspect = [] if finite else list(arrays)
        else:
            for f, field_offset in zip(channel.fields, layout.field_offsets):
                if evenly_spaced:  # a (blocks, samples) view into the chunk, no copy
                    arrays[f] = np.ndarray((m, n), dtype=_F4, buffer=data, offset=int(offsets[0]) + field_offset, strides=(stride, 4))
                else:
                    arrays[f] = np.stack([np.frombuffer(data, dtype=_F4, count=n, offset=o + field_offset) for o in offsets.tolist()])
            suspect = list(arrays)
        # A sum is finite when every sample is; a float32 sum may also overflow on huge
        # finite samples, so a non-finite sum is confirmed field by field, row by row.
        for f in suspect:
            arr = arrays[f]
            if not math.isfinite(np.add.reduce(arr, axis=None)):
                bad_rows = ~np.isfinite(arr).all(axis=1)
                if bad_rows.any():
                    k = int(np.argmax(bad_rows))
                    raise RecordingError(name, rules.NON_FINITE, f"{channel.topic} block at {int(first_i[k])} ns: field {f}")
        return arrays, row_max

    try:
        stream.seek(0)
        size = _size(stream)
        stream.seek(8)  # read_installation checked the magic and the record lengths
        budget = _DecompressionBudget(name, size)
        while True:
            head = stream.read(9)
            if len(head) < 9:
                raise RecordingError(name, rules.TRUNCATED, "file ends before the footer")
            opcode, length = _REC_HEAD.unpack(head)
            if length > min(MAX_RECORD_BYTES, size - stream.tell()):
                raise RecordingError(name, rules.TRUNCATED, f"record of {length} bytes")
            if opcode == Opcode.CHUNK:
                record_start = stream.tell() - 9
                yield from chunk_records(_decompress(name, _read_chunk(name, stream.read(length)), budget))
                if isinstance(stream, _MappedFile):
                    stream.release_before(record_start)
            elif opcode == Opcode.MESSAGE:
                body = stream.read(length)
                channel_id, _seq, log_time, publish_time = _MSG_HEAD.unpack_from(body, 0)
                blk = message(channel_id, log_time, publish_time, memoryview(body)[22:])
                check_finite([blk])
                yield blk
            elif opcode == Opcode.SCHEMA:
                add_schema(Schema.read(ReadDataStream(io.BytesIO(stream.read(length)))))
            elif opcode == Opcode.CHANNEL:
                add_channel(Channel.read(ReadDataStream(io.BytesIO(stream.read(length)))))
            elif opcode in (Opcode.DATA_END, Opcode.FOOTER):
                break  # the summary repeats schemas and channels; nothing new after this
            else:  # header, metadata (read by read_installation), indexes, attachments
                stream.seek(length, io.SEEK_CUR)
    except RecordingError:
        raise
    except (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError) as exc:
        raise RecordingError(name, rules.TRUNCATED, f"{type(exc).__name__}: {exc}") from None
    finally:
        if own:
            stream.close()
    for topic in (sch.ACCELERATION_TOPIC, sch.INDUCTIVE_TOPIC):
        channel = seen_topics.get(topic)
        if channel is None or channel.count == 0:
            raise RecordingError(name, rules.CHANNEL_MISSING, f"no {topic} messages")
