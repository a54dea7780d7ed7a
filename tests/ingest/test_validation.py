"""One test per rule of docs/spec/recording-format.md, plus broken files (issue 2, "Tests").

Every invalid file must raise RecordingError naming the file and the rule, from
both validate_file and process_file (which then returns nothing).
"""

import os

import numpy as np
import pytest
from mcap.records import Channel, DataEnd, Header, Message, Metadata, Schema

from ingest import rules
from ingest import schema as sch
from ingest.exceptions import RecordingError
from ingest.pipeline import process_file, validate_file
from ingest.synthetic import PassageSpec, default_installation, make_recording
from ingest.writer import EsahmWriter, chunk_of, raw_mcap
from tests.ingest.conftest import T0_NS

RATE = 10000.0
N = 100


def _blocks(k=3, n=N, start=T0_NS):
    """k contiguous blocks of n samples per channel."""
    rng = np.random.default_rng(0)
    out = []
    for i in range(k):
        first = start + i * n * 100_000
        out.append((first, [rng.normal(0, 1, n).astype(np.float32) for _ in range(3)],
                    [rng.normal(0, 0.02, n).astype(np.float32) for _ in range(2)]))
    return out


def write(path, *, metadata=None, extra_metadata=(), acc=None, ind=None, writer_kwargs=None, skip_topics=()):
    """A small esahm/1 file; every argument changes one thing."""
    inst = default_installation()
    with open(path, "wb") as f:
        w = EsahmWriter(f, **(writer_kwargs or {}))
        if metadata is not False:
            w.add_metadata(metadata if metadata is not None else inst.to_metadata())
        for name, values in extra_metadata:
            w.add_metadata(values, name=name)
        for first, acc_arrays, ind_arrays in _blocks():
            if sch.ACCELERATION_TOPIC not in skip_topics:
                (acc or (lambda w, first, arrays: w.add_block(sch.ACCELERATION_TOPIC, first, RATE, arrays)))(w, first, acc_arrays)
            if sch.INDUCTIVE_TOPIC not in skip_topics:
                (ind or (lambda w, first, arrays: w.add_block(sch.INDUCTIVE_TOPIC, first, RATE, arrays)))(w, first, ind_arrays)
        w.finish()
    return path


def assert_invalid(path, rule, detail=None):
    for fn in (validate_file, process_file):
        with pytest.raises(RecordingError) as info:
            fn(path)
        err = info.value
        assert err.rule == rule, err
        assert err.file == os.fspath(path)
        assert os.fspath(path) in str(err)
        if detail:
            assert detail in err.detail


def test_valid_small_file(tmp_path):
    inst = validate_file(write(tmp_path / "ok.mcap"))
    assert inst == default_installation()
    assert process_file(tmp_path / "ok.mcap").passages == ()


# -- file level -----------------------------------------------------------------
@pytest.mark.parametrize("what", ["missing", "directory"])
def test_unreadable_file(tmp_path, what):
    path = tmp_path / "x.mcap"
    if what == "directory":
        path.mkdir()
    assert_invalid(path, rules.UNREADABLE)


def test_empty_file(tmp_path):
    (tmp_path / "e.mcap").write_bytes(b"")
    assert_invalid(tmp_path / "e.mcap", rules.EMPTY)


@pytest.mark.parametrize("size", [1, 7, 100, 5000])
def test_random_bytes(tmp_path, size):
    (tmp_path / "r.mcap").write_bytes(np.random.default_rng(size).bytes(size))
    assert_invalid(tmp_path / "r.mcap", rules.NOT_MCAP)


def test_truncated_everywhere(tmp_path):
    data = write(tmp_path / "ok.mcap").read_bytes()
    for cut in sorted({9, 17, 40, len(data) // 3, len(data) // 2, len(data) - 30, len(data) - 8, len(data) - 1}):
        path = tmp_path / f"cut{cut}.mcap"
        path.write_bytes(data[:cut])
        assert_invalid(path, rules.TRUNCATED)


def test_header_profile_must_be_empty(tmp_path):
    assert_invalid(write(tmp_path / "p.mcap", writer_kwargs={"profile": "ros2"}), rules.PROFILE)


def _raw_file(tmp_path, chunk, name="raw.mcap"):
    inst = default_installation()
    schema = Schema(id=1, name=sch.ACCELERATION_SCHEMA, encoding="protobuf", data=sch.file_descriptor_set())
    records = [Header(profile="", library="test"), Metadata(name="esahm.installation", metadata=inst.to_metadata()),
               schema, chunk, DataEnd(data_section_crc=0)]
    path = tmp_path / name
    path.write_bytes(raw_mcap(records))
    return path


def _acc_records():
    schema = Schema(id=1, name=sch.ACCELERATION_SCHEMA, encoding="protobuf", data=sch.file_descriptor_set())
    channel = Channel(id=1, topic=sch.ACCELERATION_TOPIC, message_encoding="protobuf", schema_id=1, metadata={})
    arrays = [np.zeros(N, np.float32)] * 3
    msg = Message(channel_id=1, sequence=0, log_time=T0_NS, publish_time=T0_NS, data=sch.encode_block(T0_NS, RATE, arrays))
    return [schema, channel, msg]


def test_unknown_compression(tmp_path):
    chunk = chunk_of(_acc_records())
    chunk.compression = "bz2"
    assert_invalid(_raw_file(tmp_path, chunk), rules.COMPRESSION)


@pytest.mark.parametrize("compression", ["", "zstd", "lz4"])
def test_chunk_claiming_huge_uncompressed_size_is_refused(tmp_path, compression):
    # 1 TiB declared: refused from the header alone, before any allocation
    import tracemalloc

    chunk = chunk_of(_acc_records(), compression=compression, uncompressed_size=1 << 40)
    path = _raw_file(tmp_path, chunk)
    tracemalloc.start()
    assert_invalid(path, rules.CHUNK_TOO_LARGE)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 5_000_000  # bytes: nothing near the claimed size was allocated


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_chunk_decompressing_beyond_its_declared_size(tmp_path, compression):
    chunk = chunk_of(_acc_records(), compression=compression)
    chunk.uncompressed_size = 100  # smaller than the real content: never decompressed past 101 bytes
    assert_invalid(_raw_file(tmp_path, chunk), rules.CHUNK_CORRUPT)


def _lz4_chunk(records, uncompressed_size, **frame_options):
    """A chunk of ``records`` compressed as one LZ4 frame made with ``frame_options``."""
    import lz4.frame

    chunk = chunk_of(records)
    chunk.data = lz4.frame.compress(bytes(chunk.data), **frame_options)
    chunk.compression = "lz4"
    if uncompressed_size is not None:
        chunk.uncompressed_size = uncompressed_size
    return chunk


def _big_acc_records(n_samples=30_000):
    schema, channel, _ = _acc_records()
    arrays = [np.zeros(n_samples, np.float32)] * 3  # 360 kB: several 64 kB frame blocks
    msg = Message(channel_id=1, sequence=0, log_time=T0_NS, publish_time=T0_NS,
                  data=sch.encode_block(T0_NS, RATE, arrays))
    return [schema, channel, msg]


@pytest.mark.parametrize("records", ["one block", "several blocks"])
@pytest.mark.parametrize("store_size", [True, False])
def test_lz4_chunk_beyond_its_declared_size_whichever_decoder(tmp_path, records, store_size):
    # one block without a content size goes through the one-call decoder (its blocks
    # bound the output), the others through the bounded stream decoder: the same error
    recs = _acc_records() if records == "one block" else _big_acc_records()
    chunk = _lz4_chunk(recs, 100, store_size=store_size)
    assert_invalid(_raw_file(tmp_path, chunk), rules.CHUNK_CORRUPT, "101 bytes, 100 declared")


@pytest.mark.parametrize("options", [{}, {"store_size": False}, {"content_checksum": True, "block_checksum": True},
                                     {"block_size": 4}])  # lz4.frame.BLOCKSIZE_MAX4MB
def test_lz4_chunks_of_any_frame_options_are_read(tmp_path, options):
    chunk = _lz4_chunk(_big_acc_records(), None, **options)
    # a file with the acceleration channel only still lacks the inductive one: every chunk rule passed
    assert_invalid(_raw_file(tmp_path, chunk), rules.CHANNEL_MISSING)


def test_lz4_frame_shape_is_read_from_its_blocks():
    import lz4.frame

    from ingest.reader import _lz4_frame_shape

    raw = bytes(range(256)) * 1000  # 256 kB: four 64 kB blocks
    for options in ({}, {"store_size": False}, {"content_checksum": True, "block_checksum": True}):
        frame = lz4.frame.compress(raw, **options)
        bound, block, content = _lz4_frame_shape(frame)
        assert (bound, block) == (4 * 65536, 65536)
        assert content == (None if options.get("store_size") is False else len(raw))
        assert _lz4_frame_shape(frame + b"\0") is None  # not exactly one frame
        assert _lz4_frame_shape(frame[:-5]) is None
    assert _lz4_frame_shape(b"\x28\xb5\x2f\xfd" + bytes(20)) is None  # a zstd frame


def test_corrupt_chunk_crc(tmp_path):
    chunk = chunk_of(_acc_records())
    data = bytearray(chunk.data)
    data[-5] ^= 0xFF  # a sample byte: still decodes, CRC catches it
    chunk.data = bytes(data)
    assert_invalid(_raw_file(tmp_path, chunk), rules.CHUNK_CORRUPT)


def test_message_on_undeclared_channel(tmp_path):
    schema, channel, msg = _acc_records()
    msg.channel_id = 7
    assert_invalid(_raw_file(tmp_path, chunk_of([schema, channel, msg])), rules.UNKNOWN_CHANNEL)


# -- metadata ---------------------------------------------------------------------
def test_missing_installation_record(tmp_path):
    assert_invalid(write(tmp_path / "m.mcap", metadata=False), rules.METADATA_MISSING)


def test_second_installation_record(tmp_path):
    second = default_installation().to_metadata()
    assert_invalid(write(tmp_path / "m.mcap", extra_metadata=[("esahm.installation", second)]), rules.METADATA_SECOND)


def test_other_metadata_records_are_kept_apart(tmp_path):
    validate_file(write(tmp_path / "m.mcap", extra_metadata=[("maintenance", {"ground": "2026-10-01"})]))


def test_format_must_be_exactly_esahm_1(tmp_path):
    meta = default_installation().to_metadata() | {"format": "esahm/2"}
    assert_invalid(write(tmp_path / "m.mcap", metadata=meta), rules.FORMAT)


@pytest.mark.parametrize("key,value", [("sample_rate_hz", None), ("sample_rate_hz", "fast"), ("sample_rate_hz", "-1"),
                                       ("accelerometer_range_g", "0"), ("inductive_a_x_m", "nan"),
                                       ("crossing_angle", "9"), ("crossing_angle", "1:0"), ("crossing_id", " ")])
def test_installation_keys(tmp_path, key, value):
    meta = default_installation().to_metadata()
    if value is None:
        del meta[key]
    else:
        meta[key] = value
    assert_invalid(write(tmp_path / "m.mcap", metadata=meta), rules.METADATA_KEY, key)


def test_unknown_installation_keys_are_kept(tmp_path):
    meta = default_installation().to_metadata() | {"firmware": "4.2"}
    assert validate_file(write(tmp_path / "m.mcap", metadata=meta)).extra == {"firmware": "4.2"}


def test_sensors_must_differ(tmp_path):
    meta = default_installation().to_metadata() | {"inductive_b_x_m": "-7.2"}
    assert_invalid(write(tmp_path / "m.mcap", metadata=meta), rules.SENSORS_EQUAL)


# -- channels and schemas ---------------------------------------------------------
def test_missing_channel(tmp_path):
    path = write(tmp_path / "c.mcap", writer_kwargs={"topics": (sch.ACCELERATION_TOPIC,)}, skip_topics=(sch.INDUCTIVE_TOPIC,))
    assert_invalid(path, rules.CHANNEL_MISSING, sch.INDUCTIVE_TOPIC)


def test_declared_channel_without_messages(tmp_path):
    assert_invalid(write(tmp_path / "c.mcap", skip_topics=(sch.ACCELERATION_TOPIC,)), rules.CHANNEL_MISSING)


def test_unknown_topic(tmp_path):
    topics = (sch.ACCELERATION_TOPIC, sch.INDUCTIVE_TOPIC, "/esahm/temperature")
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"topics": topics}), rules.CHANNEL_TOPIC)


def test_message_encoding(tmp_path):
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"message_encoding": "json"}), rules.MESSAGE_ENCODING)


def test_schema_encoding(tmp_path):
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"schema_encoding": "jsonschema"}), rules.SCHEMA_ENCODING)


def test_schema_name(tmp_path):
    names = {sch.INDUCTIVE_TOPIC: "esahm.v1.AccelerationBlock"}
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"schema_names": names}), rules.SCHEMA_NAME)


@pytest.mark.parametrize("data", [b"\xff\xff\xff", b""])
def test_schema_data_not_the_spec(tmp_path, data):
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"schema_data": {sch.INDUCTIVE_TOPIC: data}}), rules.SCHEMA_CONTENT)


def test_schema_with_a_wrongly_typed_field(tmp_path):
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet.FromString(sch.file_descriptor_set())
    fds.file[0].message_type[0].field[2].type = descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE
    bad = {sch.ACCELERATION_TOPIC: fds.SerializeToString()}
    assert_invalid(write(tmp_path / "c.mcap", writer_kwargs={"schema_data": bad}), rules.SCHEMA_CONTENT, "x")


# -- blocks -----------------------------------------------------------------------
def _acc(fn):
    return lambda w, first, arrays: fn(w, first, arrays)


def test_undecodable_message(tmp_path):
    path = write(tmp_path / "b.mcap", acc=_acc(lambda w, first, a: w.add_raw(sch.ACCELERATION_TOPIC, b"\x1a\xff\xff\xff", first)))
    assert_invalid(path, rules.MESSAGE_DECODE)


def test_arrays_of_different_length(tmp_path):
    path = write(tmp_path / "b.mcap", acc=_acc(lambda w, first, a: w.add_block(sch.ACCELERATION_TOPIC, first, RATE, [a[0], a[1][:-1], a[2]])))
    assert_invalid(path, rules.LENGTHS)


def test_empty_block(tmp_path):
    empty = np.empty(0, np.float32)
    path = write(tmp_path / "b.mcap", acc=_acc(lambda w, first, a: w.add_block(sch.ACCELERATION_TOPIC, first, RATE, [empty] * 3)))
    assert_invalid(path, rules.LENGTHS)


@pytest.mark.parametrize("which", ["log_time", "publish_time"])
def test_message_times_equal_first_sample_time(tmp_path, which):
    path = write(tmp_path / "b.mcap", ind=lambda w, first, a: w.add_block(sch.INDUCTIVE_TOPIC, first, RATE, a, **{which: first + 1}))
    assert_invalid(path, rules.TIMES)


def test_overlapping_blocks(tmp_path):
    def shifted(w, first, arrays):
        w.add_block(sch.INDUCTIVE_TOPIC, first - (5 * 100_000 if first > T0_NS else 0), RATE, arrays)
    assert_invalid(write(tmp_path / "b.mcap", ind=shifted), rules.OVERLAP)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_samples(tmp_path, bad):
    def poisoned(w, first, arrays):
        z = arrays[2].copy()
        z[10] = bad
        w.add_block(sch.ACCELERATION_TOPIC, first, RATE, [arrays[0], arrays[1], z])
    assert_invalid(write(tmp_path / "b.mcap", acc=poisoned), rules.NON_FINITE)


@pytest.mark.parametrize("topic,field", [(sch.ACCELERATION_TOPIC, 0), (sch.ACCELERATION_TOPIC, 1),
                                         (sch.ACCELERATION_TOPIC, 2), (sch.INDUCTIVE_TOPIC, 0), (sch.INDUCTIVE_TOPIC, 1)])
@pytest.mark.parametrize("bad", [-np.inf, np.inf, np.nan])  # the inductive runs' check is a maximum and a minimum
def test_non_finite_sample_in_any_field_of_a_later_block(tmp_path, topic, field, bad):
    # blocks after the first are checked together as a run: the error must still name
    # the field and the block
    names = sch.ARRAY_FIELDS[sch.TOPIC_SCHEMA[topic]]
    poisoned_first = []

    def poison(w, first, arrays):
        if first > T0_NS and not poisoned_first:
            arrays = [a.copy() for a in arrays]
            arrays[field][-1] = bad
            poisoned_first.append(first)
        w.add_block(topic, first, RATE, arrays)
    path = write(tmp_path / "b.mcap", **{"acc" if topic == sch.ACCELERATION_TOPIC else "ind": poison})
    assert_invalid(path, rules.NON_FINITE, f"{topic} block at {poisoned_first[0]} ns: field {names[field]}")


def test_huge_finite_samples_are_valid(tmp_path):
    # their float32 sum overflows, which alone must not make the file invalid
    def huge(w, first, arrays):
        arrays = [np.full_like(a, 3.0e38) for a in arrays]
        w.add_block(sch.ACCELERATION_TOPIC, first, RATE, arrays)
    validate_file(write(tmp_path / "b.mcap", acc=huge))

    def huge_inductive(w, first, arrays):
        w.add_block(sch.INDUCTIVE_TOPIC, first, RATE, [np.full_like(a, -3.0e38) for a in arrays])
    validate_file(write(tmp_path / "c.mcap", ind=huge_inductive))


def test_sample_rate_disagrees(tmp_path):
    path = write(tmp_path / "b.mcap", ind=lambda w, first, a: w.add_block(sch.INDUCTIVE_TOPIC, first, 9999.0, a))
    assert_invalid(path, rules.SAMPLE_RATE)


def test_gaps_are_allowed(tmp_path):
    def gappy(w, first, arrays):
        w.add_block(sch.INDUCTIVE_TOPIC, first + (first - T0_NS) * 3, RATE, arrays)
    validate_file(write(tmp_path / "b.mcap", ind=gappy))


def test_unpacked_repeated_floats_are_read(tmp_path):
    # proto3 parsers accept unpacked repeated scalars: the generic decoder handles them
    import struct
    a = np.arange(N, dtype=np.float32)
    payload = b"\x08" + sch._encode_varint(T0_NS) + b"\x11" + struct.pack("<d", RATE)
    payload += b"".join(b"\x1d" + struct.pack("<f", v) for v in a)  # field 3, wire type 5
    payload += sch.encode_block(0, 0, [a])[11:].replace(b"\x1a", b"\x22", 1)  # field 4 packed
    def unpacked(w, first, arrays):
        if first == T0_NS:
            w.add_raw(sch.INDUCTIVE_TOPIC, payload, first)
        else:
            w.add_block(sch.INDUCTIVE_TOPIC, first, RATE, arrays)
    validate_file(write(tmp_path / "u.mcap", ind=unpacked))


def test_invalid_file_gives_no_partial_results(tmp_path, installation):
    # a valid passage first, then a NaN: process_file raises, returns nothing
    rec = make_recording(installation, [PassageSpec(T0_NS)])
    acc, ind = rec.blocks(1000)
    first, x, y, z = acc[-1]
    z = z.copy()
    z[-1] = np.nan
    acc[-1] = (first, x, y, z)
    from ingest.writer import write_recording
    write_recording(tmp_path / "late.mcap", installation, acc, ind)
    assert_invalid(tmp_path / "late.mcap", rules.NON_FINITE)


# Each passage ends with a shorter block on both channels; the reader checks a
# chunk's main-length messages of a channel as one run and each shorter block
# against its neighbours, falling back to the file-order checks on any error.
# The blocks and the error named must be those of the file-order checks.
_PERIOD_NS = 100_000


def _passage_end_file(path, *, short_at=2, short_n=37, short_shift_ns=0, nan_block=None, k=6, gap_after_short_ns=0):
    """k blocks per channel, block ``short_at`` shorter (a passage end), in one chunk."""
    rng = np.random.default_rng(1)
    inst = default_installation()
    firsts, t = [], T0_NS
    with open(path, "wb") as f:
        w = EsahmWriter(f)
        w.add_metadata(inst.to_metadata())
        for i in range(k):
            n = short_n if i == short_at else N
            first = t + (short_shift_ns if i == short_at else 0)
            acc = [rng.normal(0, 1, n).astype(np.float32) for _ in range(3)]
            ind = [rng.normal(0, 0.02, n).astype(np.float32) for _ in range(2)]
            if i == nan_block:
                ind[1][n // 2] = np.nan
            w.add_block(sch.ACCELERATION_TOPIC, first, RATE, acc)
            w.add_block(sch.INDUCTIVE_TOPIC, first, RATE, ind)
            firsts.append(first)
            t += n * _PERIOD_NS + (gap_after_short_ns if i == short_at else 0)
        w.finish()
    return path, firsts


@pytest.mark.parametrize("short_at", [0, 2, 5])
@pytest.mark.parametrize("gap_ns", [0, 10**9])
def test_passage_end_blocks_read_in_file_order(tmp_path, short_at, gap_ns):
    from ingest.reader import iter_blocks, read_installation

    path, firsts = _passage_end_file(tmp_path / "b.mcap", short_at=short_at, gap_after_short_ns=gap_ns)
    blocks = list(iter_blocks(path, read_installation(path)))
    for topic in (sch.ACCELERATION_TOPIC, sch.INDUCTIVE_TOPIC):
        mine = [b for b in blocks if b.topic == topic]
        # samples in file order, each block starting where the file says
        assert sum(b.n for b in mine) == 5 * N + 37
        starts = {b.first_sample_time_ns for b in mine}
        assert firsts[short_at] in starts and all(b.first_sample_time_ns in firsts for b in mine)
        assert [b.first_sample_time_ns for b in mine] == sorted(b.first_sample_time_ns for b in mine)


def test_passage_end_block_overlapping_the_next_names_the_next(tmp_path):
    # the short block starts 30 samples late, so it ends after the next block starts
    path, firsts = _passage_end_file(tmp_path / "b.mcap", short_shift_ns=30 * _PERIOD_NS)
    with pytest.raises(RecordingError) as info:
        validate_file(path)
    assert info.value.rule == rules.OVERLAP
    assert info.value.detail == f"{sch.ACCELERATION_TOPIC} block at {firsts[3]} ns starts before the previous block of the channel ends"


def test_passage_end_block_overlapping_the_previous_names_it(tmp_path):
    path, firsts = _passage_end_file(tmp_path / "b.mcap", short_shift_ns=-10 * _PERIOD_NS)
    with pytest.raises(RecordingError) as info:
        validate_file(path)
    assert info.value.rule == rules.OVERLAP
    assert info.value.detail == f"{sch.ACCELERATION_TOPIC} block at {firsts[2]} ns starts before the previous block of the channel ends"


@pytest.mark.parametrize("nan_block", [1, 2, 4])
def test_passage_end_chunk_non_finite_names_the_block(tmp_path, nan_block):
    path, firsts = _passage_end_file(tmp_path / "b.mcap", nan_block=nan_block)
    with pytest.raises(RecordingError) as info:
        validate_file(path)
    assert info.value.rule == rules.NON_FINITE
    names = sch.ARRAY_FIELDS[sch.TOPIC_SCHEMA[sch.INDUCTIVE_TOPIC]]
    assert info.value.detail == f"{sch.INDUCTIVE_TOPIC} block at {firsts[nan_block]} ns: field {names[1]}"
