"""Streaming reader and validator of esahm/1 files.

Two passes over the file, neither holding more than one chunk:

1. :func:`read_installation` (:mod:`ingest.installation`) walks the top-level
   records by their lengths, seeking over chunks, checks the MCAP structure,
   the header and every metadata record, and returns the
   :class:`~ingest.model.Installation`.
2. :func:`iter_blocks` reads the data records and yields decoded blocks in file
   order after checking every per-block rule against that installation.

The parts, one module each:

* :mod:`ingest.framing`: opening the file (memory-mapped) and walking its records;
* :mod:`ingest.decompress`: chunk decompression, bounded before allocation;
* :mod:`ingest.channels`: the declared schemas and channels, each channel's
  state, and the one-message-at-a-time decoder that is the reference for every rule;
* :mod:`ingest.batched` (with :mod:`ingest.layout` and :mod:`ingest.chunkwalk`):
  a decompressed chunk's messages checked and decoded with numpy, run by run.

Every failure is a :class:`~ingest.exceptions.RecordingError` naming the file
and the rule (see :mod:`ingest.rules`).
"""

from __future__ import annotations

import struct
from typing import Iterator

from mcap.exceptions import McapError
from mcap.opcode import Opcode

from . import rules
from .batched import ChunkDecoder
from .blocks import DecodedBlock
from .channels import ChannelTable
from .decompress import (MAX_CHUNK_UNCOMPRESSED_BYTES, MAX_DECOMPRESSED_BYTES, MAX_DECOMPRESSION_RATIO,
                         DecompressionBudget, decompress_chunk)
from .decompress import lz4_frame_shape as _lz4_frame_shape  # noqa: F401 (the name tests/ingest/test_validation.py imports)
from .exceptions import RecordingError
from .framing import MAX_RECORD_BYTES, chunk_record, data_records, open_mapped, source_name, stream_size
from .installation import MAX_HEADER_BYTES, parse_installation, read_installation
from .model import Installation

__all__ = [
    "MAX_CHUNK_UNCOMPRESSED_BYTES", "MAX_DECOMPRESSED_BYTES", "MAX_DECOMPRESSION_RATIO", "MAX_HEADER_BYTES",
    "MAX_RECORD_BYTES", "DecodedBlock", "iter_blocks", "parse_installation", "read_installation",
]


def iter_blocks(source, installation: Installation) -> Iterator[DecodedBlock]:
    """Yield every block of the file, validated, in file order.

    Raises :class:`RecordingError` at the first rule broken; after the last
    block it checks that both channels were present.
    """
    name = source_name(source)
    stream = open_mapped(source)
    table = ChannelTable(name, installation.sample_rate_hz)
    chunks = ChunkDecoder(table)
    # the total limit as this module names it at the time of the call (a test lowers it)
    budget = DecompressionBudget(name, stream_size(stream), max_total_bytes=MAX_DECOMPRESSED_BYTES)
    try:
        for opcode, body, message_indexes in data_records(name, stream):
            if opcode == Opcode.CHUNK:
                yield from chunks.blocks(decompress_chunk(name, chunk_record(name, body), budget), message_indexes)
            elif opcode == Opcode.MESSAGE:
                yield table.lone_message(body)
            elif opcode == Opcode.SCHEMA:
                table.add_schema(body)
            elif opcode == Opcode.CHANNEL:
                table.add_channel(body)
    except RecordingError:
        raise
    except (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError) as exc:
        raise RecordingError(name, rules.TRUNCATED, f"{type(exc).__name__}: {exc}") from None
    table.check_present()
