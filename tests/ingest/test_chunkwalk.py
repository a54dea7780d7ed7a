"""The chunk record walk: starts, opcodes, lengths and errors as a byte-by-byte reference walk finds them."""

import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from ingest.chunkwalk import indexed_records, walk_records


def _reference(data: bytes):
    starts, opcodes, lengths = [], [], []
    pos = 0
    while pos < len(data):
        if pos + 9 > len(data):
            return starts, opcodes, lengths, "cut"
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > len(data):
            return starts, opcodes, lengths, "overrun"
        starts.append(pos + 9)
        opcodes.append(opcode)
        lengths.append(length)
        pos += 9 + length
    return starts, opcodes, lengths, None


def _records(kinds) -> bytes:
    out = bytearray()
    for opcode, length, fill in kinds:
        out += struct.pack("<BQ", opcode, length) + bytes([fill]) * length
    return bytes(out)


# few distinct records, so that patterns repeat and then break
_record = st.sampled_from([(5, 30, 0), (5, 22, 5), (5, 30, 9), (4, 12, 1), (3, 0, 0), (5, 40, 0x05)])


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.lists(_record, min_size=1, max_size=4), st.integers(1, 12)), max_size=8),
       st.integers(0, 40), st.booleans())
def test_walk_matches_record_by_record_walk(runs, cut, corrupt):
    kinds = [rec for pattern, times in runs for _ in range(times) for rec in pattern]
    data = _records(kinds)
    if corrupt and data:
        # a length field made to lie somewhere in the middle
        i = len(data) // 2
        data = data[:i] + bytes([data[i] ^ 0x10]) + data[i + 1 :]
    data = data[: max(0, len(data) - cut)]
    starts, opcodes, lengths, error = walk_records(data)
    ref_starts, ref_opcodes, ref_lengths, ref_error = _reference(data)
    assert starts.tolist() == ref_starts
    assert opcodes.tolist() == ref_opcodes
    assert lengths.tolist() == ref_lengths
    assert (error is None) == (ref_error is None)


def test_long_repetition_then_a_break():
    data = _records([(5, 30, 0), (5, 22, 1)] * 500 + [(5, 7, 2)] + [(5, 30, 0)] * 10)
    starts, opcodes, lengths, error = walk_records(data)
    assert error is None
    assert len(starts) == 1011 and lengths[-1] == 30 and lengths[1000] == 7


def _index_bodies(data: bytes, channel_of) -> list[bytes]:
    """MessageIndex bodies (channel id, entries' byte length, (log_time, offset) pairs) of
    the records of ``data``, each record's channel chosen by ``channel_of(i)``."""
    entries: dict[int, list[tuple[int, int]]] = {}
    pos, i = 0, 0
    while pos < len(data):
        _opcode, length = struct.unpack_from("<BQ", data, pos)
        entries.setdefault(channel_of(i), []).append((1000 + i, pos))
        pos += 9 + length
        i += 1
    return [struct.pack("<HI", cid, 16 * len(e)) + b"".join(struct.pack("<QQ", t, o) for t, o in e)
            for cid, e in entries.items()]


def test_indexed_records_equal_the_walk():
    data = _records([(5, 30, 0), (5, 22, 1)] * 50 + [(5, 7, 2)] + [(5, 30, 0)] * 10)
    starts, opcodes, lengths = indexed_records(data, _index_bodies(data, lambda i: 1 + i % 2))
    ref_starts, ref_opcodes, ref_lengths, error = walk_records(data)
    assert error is None
    assert starts.tolist() == ref_starts.tolist()
    assert opcodes.tolist() == ref_opcodes.tolist()
    assert lengths.tolist() == ref_lengths.tolist()


def test_indexed_records_refuse_what_the_walk_would_not_find():
    data = _records([(5, 30, 0), (5, 22, 1)] * 5)
    good = _index_bodies(data, lambda i: 1)
    assert indexed_records(data, []) is None
    assert indexed_records(data[:-1], good) is None  # the last record overruns
    assert indexed_records(data + b"\0", good) is None  # bytes after the last record
    schema_first = _records([(3, 12, 0)]) + data
    assert indexed_records(schema_first, _index_bodies(schema_first, lambda i: 1)) is None
    entries = good[0][6:]
    assert indexed_records(data, [good[0][:6] + entries[16:]]) is None  # the first entry missing
    assert indexed_records(data, [struct.pack("<HI", 1, len(entries) - 16) + entries[:-16]]) is None  # the last missing
    assert indexed_records(data, [struct.pack("<HI", 1, len(entries) + 16) + entries + entries[-16:]]) is None  # repeated
    assert indexed_records(data, [good[0][:-1]]) is None  # entries cut
    assert indexed_records(data, [struct.pack("<HI", 1, 16) + struct.pack("<QQ", 0, 2**64 - 1)]) is None


@settings(max_examples=300, deadline=None)
@given(st.lists(_record, min_size=1, max_size=40), st.integers(0, 10**6), st.integers(0, 2), st.booleans())
def test_indexed_records_are_the_walk_or_none(kinds, seed, n_channels, corrupt):
    # whatever the index says, the answer is the walk's or None
    data = bytearray(_records(kinds))
    bodies = [bytearray(b) for b in _index_bodies(bytes(data), lambda i: i % (n_channels + 1))]
    if corrupt:
        # one byte of the chunk or of an index changed
        target = bodies[seed % len(bodies)] if seed % 3 == 0 else data
        target[seed % len(target)] ^= 1 << (seed % 8)
    found = indexed_records(bytes(data), [bytes(b) for b in bodies])
    starts, opcodes, lengths, error = walk_records(bytes(data))
    if found is not None:
        assert error is None
        assert [a.tolist() for a in found] == [starts.tolist(), opcodes.tolist(), lengths.tolist()]
    elif not corrupt and all(k[0] == 5 for k in kinds):
        raise AssertionError("a true index of message records is taken")
