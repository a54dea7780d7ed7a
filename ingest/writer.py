"""Writing esahm/1 recordings with the official ``mcap`` writer.

:func:`write_recording` writes a valid file. :class:`EsahmWriter` is the lower
level under it; its knobs (profile, schema names and data, topics, message
times, raw payloads, extra metadata records) exist so that tests can write
files that break one rule of the spec at a time.
"""

from __future__ import annotations

import heapq
from typing import BinaryIO, Iterable

from mcap.writer import CompressionType, Writer

from . import schema as sch
from .blocks import as_acceleration_block, as_inductive_block
from .model import Installation

DEFAULT_LIBRARY = "crossing-shm ingest 0.1"
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, None: CompressionType.NONE, "": CompressionType.NONE, "none": CompressionType.NONE}


class EsahmWriter:
    """An MCAP writer laid out as esahm/1 unless told otherwise."""

    def __init__(
        self,
        output: BinaryIO,
        *,
        compression: str | None = "zstd",
        chunk_size: int = 1 << 20,
        library: str = DEFAULT_LIBRARY,
        profile: str = "",
        schema_names: dict[str, str] | None = None,
        schema_data: dict[str, bytes] | None = None,
        schema_encoding: str = "protobuf",
        message_encoding: str = "protobuf",
        topics: tuple[str, ...] = (sch.ACCELERATION_TOPIC, sch.INDUCTIVE_TOPIC),
    ):
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be zstd, lz4 or None, not {compression!r}")
        self._writer = Writer(output, chunk_size=chunk_size, compression=_COMPRESSION[compression])
        self._writer.start(profile=profile, library=library)
        self._channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        for topic in topics:
            default_name = sch.TOPIC_SCHEMA.get(topic, sch.ACCELERATION_SCHEMA)
            name = (schema_names or {}).get(topic, default_name)
            data = (schema_data or {}).get(topic, sch.file_descriptor_set())
            schema_id = self._writer.register_schema(name=name, encoding=schema_encoding, data=data)
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding=message_encoding, schema_id=schema_id
            )

    def add_metadata(self, values: dict[str, str], name: str = "esahm.installation") -> None:
        self._writer.add_metadata(name=name, data={str(k): str(v) for k, v in values.items()})

    def add_block(self, topic: str, first_sample_time_ns: int, sample_rate_hz: float, arrays, *, log_time=None, publish_time=None) -> None:
        data = sch.encode_block(first_sample_time_ns, sample_rate_hz, arrays)
        self.add_raw(topic, data, first_sample_time_ns if log_time is None else log_time,
                     first_sample_time_ns if publish_time is None else publish_time)

    def add_raw(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        channel_id = self._channels[topic]
        seq = self._sequence.get(channel_id, 0)
        self._sequence[channel_id] = seq + 1
        self._writer.add_message(
            channel_id=channel_id, log_time=int(log_time), data=data,
            publish_time=int(log_time if publish_time is None else publish_time), sequence=seq,
        )

    def finish(self) -> None:
        self._writer.finish()


def write_recording(
    path_or_fileobj,
    installation: Installation,
    acceleration_blocks: Iterable,
    inductive_blocks: Iterable,
    *,
    compression: str | None = "zstd",
    chunk_size: int = 1 << 20,
    library: str = DEFAULT_LIBRARY,
) -> None:
    """Write a valid esahm/1 recording.

    ``acceleration_blocks`` yields :class:`~ingest.blocks.AccelerationBlock` or
    ``(first_sample_time_ns, x, y, z)`` (m/s^2); ``inductive_blocks`` yields
    :class:`~ingest.blocks.InductiveBlock` or ``(first_sample_time_ns, a, b)``
    (volts). The sample rate is the installation's. Messages of both channels
    are merged in time order so that a streaming reader needs only a short
    buffer. Iterables are consumed lazily (bounded memory for long files).
    """
    own = isinstance(path_or_fileobj, (str, bytes)) or hasattr(path_or_fileobj, "__fspath__")
    stream = open(path_or_fileobj, "wb") if own else path_or_fileobj
    try:
        writer = EsahmWriter(stream, compression=compression, chunk_size=chunk_size, library=library)
        writer.add_metadata(installation.to_metadata())
        rate = installation.sample_rate_hz
        acc = ((b.first_sample_time_ns, 0, sch.ACCELERATION_TOPIC, b.arrays()) for b in map(as_acceleration_block, acceleration_blocks))
        ind = ((b.first_sample_time_ns, 1, sch.INDUCTIVE_TOPIC, b.arrays()) for b in map(as_inductive_block, inductive_blocks))
        for first, _, topic, arrays in heapq.merge(acc, ind, key=lambda item: (item[0], item[1])):
            writer.add_block(topic, first, rate, arrays)
        writer.finish()
    finally:
        if own:
            stream.close()


def raw_mcap(records: list, *, magic_start: bool = True, magic_end: bool = True) -> bytes:
    """MCAP bytes from ``mcap.records`` objects exactly as given (no checks).

    For tests that need what the official writer refuses to produce: a chunk
    with an unknown compression or a false uncompressed size, a message on an
    undeclared channel. A ``Footer`` is appended when the list has none.
    """
    from mcap.data_stream import RecordBuilder
    from mcap.records import Footer

    from .framing import MAGIC

    builder = RecordBuilder()
    if not any(isinstance(r, Footer) for r in records):
        records = list(records) + [Footer(summary_start=0, summary_offset_start=0, summary_crc=0)]
    for record in records:
        record.write(builder)
    return (MAGIC if magic_start else b"") + builder.end() + (MAGIC if magic_end else b"")


def chunk_of(records: list, *, compression: str = "", uncompressed_size: int | None = None) -> "object":
    """A ``Chunk`` record holding ``records`` (uncompressed or zstd/lz4), with an
    optionally false ``uncompressed_size``."""
    import zlib

    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk

    builder = RecordBuilder()
    for record in records:
        record.write(builder)
    data = builder.end()
    payload = data
    if compression == "zstd":
        import zstandard

        payload = zstandard.ZstdCompressor().compress(data)
    elif compression == "lz4":
        import lz4.frame

        payload = lz4.frame.compress(data)
    return Chunk(compression=compression, data=payload, message_start_time=0, message_end_time=0,
                 uncompressed_crc=zlib.crc32(data),
                 uncompressed_size=len(data) if uncompressed_size is None else uncompressed_size)
