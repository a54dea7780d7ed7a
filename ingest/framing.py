"""MCAP record framing: opening a recording and walking its top-level records.

An MCAP file is ``magic | record* | magic``, each record ``opcode (1 byte) |
length (u64) | body``. This module knows the framing and nothing of esahm/1:
:func:`data_records` yields the records the block reader needs, checking each
length against the file and the reader's limit before anything is read, and
:func:`chunk_record` parses a Chunk record without copying its data.
Decompression is :mod:`ingest.decompress`; the records inside a decompressed
chunk are walked by :mod:`ingest.chunkwalk`.
"""

from __future__ import annotations

import io
import mmap
import os
import struct
from typing import Iterator

from mcap.opcode import Opcode
from mcap.records import Chunk

from . import rules
from .exceptions import RecordingError

MAGIC = b"\x89MCAP0\r\n"
#: Largest record the reader loads (bytes); the writer's chunks are ~1 MiB.
MAX_RECORD_BYTES = 64 << 20

#: opcode (u8) and body length (u64) before every record
RECORD_HEAD = struct.Struct("<BQ")
#: channel id (u16), sequence (u32), log_time and publish_time (u64, ns) at the start of a message body
MESSAGE_HEAD = struct.Struct("<HIQQ")
_CHUNK_HEAD = struct.Struct("<QQQII")  # start and end time, uncompressed size, CRC, compression's length
_U64 = struct.Struct("<Q")

_CHUNK = int(Opcode.CHUNK)
_MESSAGE = int(Opcode.MESSAGE)
_SCHEMA = int(Opcode.SCHEMA)
_CHANNEL = int(Opcode.CHANNEL)
_MESSAGE_INDEX = int(Opcode.MESSAGE_INDEX)
#: the records :func:`data_records` yields; everything else (header, metadata, indexes,
#: attachments) is skipped by its length
DATA_OPCODES = frozenset({_CHUNK, _MESSAGE, _SCHEMA, _CHANNEL})
#: after these the summary only repeats schemas and channels
_END_OF_DATA = frozenset({int(Opcode.DATA_END), int(Opcode.FOOTER)})


def source_name(source) -> str:
    """The file name errors carry: the path, or a file object's ``name``."""
    if isinstance(source, (str, os.PathLike)):
        return os.fspath(source)
    return str(getattr(source, "name", "<stream>"))


def _unreadable(source, exc: OSError) -> RecordingError:
    return RecordingError(os.fspath(source), rules.UNREADABLE, exc.strerror or type(exc).__name__)


def open_stream(source):
    """``(binary stream, whether the caller must close it)`` for a path or a seekable file object."""
    if isinstance(source, (str, os.PathLike)):
        try:
            return open(source, "rb"), True
        except OSError as exc:
            raise _unreadable(source, exc) from None
    return source, False


def open_mapped(source):
    """A :class:`MappedFile` for a path; a file object as it is. Nothing to close:
    the map goes with the last sample array that refers to it."""
    if isinstance(source, (str, os.PathLike)):
        try:
            return MappedFile(source)
        except OSError as exc:
            raise _unreadable(source, exc) from None
    return source


def stream_size(stream) -> int:
    """Bytes in ``stream``; its position is kept."""
    pos = stream.tell()
    end = stream.seek(0, io.SEEK_END)
    stream.seek(pos)
    return end


class MappedFile:
    """Read-only memory map with the file calls the reader uses; ``read`` returns
    views, so uncompressed chunks are never copied. The map is closed by the
    garbage collector once no sample array refers to it any more."""

    #: mapped bytes kept resident behind the record being read
    RECENT_BYTES = 16 << 20

    def __init__(self, path):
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
        """Let the kernel drop the mapped pages before byte ``offset`` from our resident
        set (they are re-read from the page cache if a sample is touched again),
        so resident memory stays bounded whatever the file size."""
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


def data_records(name: str, stream) -> Iterator[tuple[int, memoryview | bytes, list]]:
    """``(opcode, body, message indexes)`` of every chunk, message, schema and channel
    record of the data section, in file order, up to the data end (or footer). For
    a chunk, the message indexes are the bodies of the MessageIndex records right
    after it (what :func:`ingest.chunkwalk.indexed_records` takes); otherwise empty.

    Each length is checked against the bytes left and :data:`MAX_RECORD_BYTES`
    before the body is read. On a :class:`MappedFile` a body is a view of the
    map, and the pages behind a record are released once the caller asks for the
    next one (it has finished with the blocks of this one by then).
    """
    stream.seek(0)
    size = stream_size(stream)
    stream.seek(8)  # read_installation checked the magic and the record lengths
    release = stream.release_before if isinstance(stream, MappedFile) else None
    unpack = RECORD_HEAD.unpack
    while True:
        head = stream.read(9)
        if len(head) < 9:
            raise RecordingError(name, rules.TRUNCATED, "file ends before the footer")
        opcode, length = unpack(head)
        if length > min(MAX_RECORD_BYTES, size - stream.tell()):
            raise RecordingError(name, rules.TRUNCATED, f"record of {length} bytes")
        if opcode == _CHUNK:
            record_start = stream.tell() - 9
            body = stream.read(length)
            yield opcode, body, _message_indexes(stream, size)
            if release is not None:
                release(record_start)
        elif opcode in DATA_OPCODES:
            yield opcode, stream.read(length), []
        elif opcode in _END_OF_DATA:
            return
        else:
            stream.seek(length, io.SEEK_CUR)


def _message_indexes(stream, size: int) -> list:
    """The bodies of the MessageIndex records that follow, the stream left after
    them. One that breaks a limit is left for :func:`data_records` to refuse,
    after the chunk's blocks, where it refused it before indexes were read."""
    bodies = []
    while True:
        head = stream.read(9)
        if len(head) < 9:
            stream.seek(-len(head), io.SEEK_CUR)
            return bodies
        opcode, length = RECORD_HEAD.unpack(head)
        if opcode != _MESSAGE_INDEX or length > min(MAX_RECORD_BYTES, size - stream.tell()):
            stream.seek(-9, io.SEEK_CUR)
            return bodies
        bodies.append(stream.read(length))


def chunk_record(name: str, body) -> Chunk:
    """The Chunk record (MCAP spec field order) with its data as a view, not a copy."""
    try:
        start, end_time, uncompressed_size, crc, comp_len = _CHUNK_HEAD.unpack_from(body, 0)
        pos = _CHUNK_HEAD.size
        compression = bytes(body[pos : pos + comp_len]).decode()
        pos += comp_len
        (data_len,) = _U64.unpack_from(body, pos)
        pos += 8
    except (struct.error, UnicodeDecodeError):
        raise RecordingError(name, rules.TRUNCATED, "malformed chunk record") from None
    if pos + data_len > len(body):
        raise RecordingError(name, rules.TRUNCATED, "chunk data overruns its record")
    return Chunk(compression=compression, data=memoryview(body)[pos : pos + data_len], message_start_time=start,
                 message_end_time=end_time, uncompressed_crc=crc, uncompressed_size=uncompressed_size)
