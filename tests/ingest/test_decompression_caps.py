"""Reader limits on decompression (issue 20, item 7): the MCAP header record's size,
and the total bytes and ratio a whole file may decompress to.

Each crafted file is refused with the rule named, from validate_file and process_file,
before its chunks are decompressed beyond the limit.
"""

import numpy as np
import pytest
from mcap.records import Channel, DataEnd, Header, Message, Metadata, Schema

from ingest import reader, rules
from ingest import schema as sch
from ingest.pipeline import validate_file
from ingest.synthetic import PassageSpec, default_installation, make_recording
from ingest.writer import chunk_of, raw_mcap
from tests.ingest.conftest import T0_NS
from tests.ingest.test_validation import assert_invalid

RATE = 10000.0


def _zero_chunks(n_chunks: int, samples_per_block: int, compression: str) -> list:
    """Chunks of one acceleration block of zeros each, back to back in time (valid records)."""
    schema = Schema(id=1, name=sch.ACCELERATION_SCHEMA, encoding="protobuf", data=sch.file_descriptor_set())
    channel = Channel(id=1, topic=sch.ACCELERATION_TOPIC, message_encoding="protobuf", schema_id=1, metadata={})
    zeros = [np.zeros(samples_per_block, np.float32)] * 3
    block_ns = int(samples_per_block * 1e9 / RATE)
    chunks = []
    for i in range(n_chunks):
        first = T0_NS + i * block_ns
        message = Message(channel_id=1, sequence=i, log_time=first, publish_time=first,
                          data=sch.encode_block(first, RATE, zeros))
        records = [schema, channel, message] if i == 0 else [message]
        chunks.append(chunk_of(records, compression=compression))
    return chunks


def _file(path, chunks, *, header=None):
    inst = default_installation()
    records = [header or Header(profile="", library="test"),
               Metadata(name="esahm.installation", metadata=inst.to_metadata()), *chunks, DataEnd(data_section_crc=0)]
    path.write_bytes(raw_mcap(records))
    return path


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_file_decompressing_far_beyond_its_size_is_refused(tmp_path, compression):
    # 8 chunks of 12 MB of zeros each compress to a few kB: 96 MB from a file of ~100 kB is
    # beyond one chunk's worth plus 50 times the file
    path = _file(tmp_path / "bomb.mcap", _zero_chunks(8, 1_000_000, compression))
    assert path.stat().st_size < 1_000_000
    assert_invalid(path, rules.DECOMPRESSED_TOO_LARGE)


def test_total_decompressed_bytes_are_capped(tmp_path, monkeypatch):
    # the same file is accepted up to the total limit and refused beyond it
    path = tmp_path / "ok.mcap"
    make_recording(default_installation(), [PassageSpec(start_time_ns=T0_NS)], seed=1).write(path, compression="zstd")
    validate_file(path)
    monkeypatch.setattr(reader, "MAX_DECOMPRESSED_BYTES", path.stat().st_size // 2)
    assert_invalid(path, rules.DECOMPRESSED_TOO_LARGE)


def test_uncompressed_chunks_are_not_charged(tmp_path, monkeypatch):
    # bytes stored uncompressed cost no decompression: no total applies to them
    path = tmp_path / "plain.mcap"
    make_recording(default_installation(), [PassageSpec(start_time_ns=T0_NS)], seed=1).write(path, compression=None)
    monkeypatch.setattr(reader, "MAX_DECOMPRESSED_BYTES", 1 << 10)
    validate_file(path)


def test_header_record_is_capped(tmp_path):
    path = _file(tmp_path / "header.mcap", _zero_chunks(1, 100, "zstd"),
                 header=Header(profile="", library="x" * (reader.MAX_HEADER_BYTES + 1)))
    assert_invalid(path, rules.HEADER_TOO_LARGE)
