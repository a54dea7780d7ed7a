"""Channel state: the schemas and channels a recording declares, and the
one-message-at-a-time decoder that checks every per-block rule.

A :class:`ChannelTable` is built up as the block reader meets schema and
channel records (each channel's topic, encodings and schema checked as it is
declared) and holds, per channel, what a later block is checked against: where
the previous block ended (rule 3, no overlap) and how many blocks were seen
(rule 6, both channels present). :meth:`ChannelTable.decode_message` is the
reference for every rule; :mod:`ingest.batched` checks runs of messages with
numpy to the same rules and falls back to it for anything unusual.
"""

from __future__ import annotations

import io
import math

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Schema

from . import rules
from . import schema as sch
from .blocks import DecodedBlock
from .exceptions import RecordingError
from .framing import MESSAGE_HEAD


class ChannelState:
    """One declared channel: its topic, schema and the rule-3 state of its blocks."""

    __slots__ = ("id", "topic", "schema_name", "fields", "generic_cls", "schema_data", "next_free_ns", "count", "layouts")

    def __init__(self, channel_id: int, topic: str, schema_name: str, schema_data: bytes):
        self.id = channel_id
        self.topic = topic
        self.schema_name = schema_name
        self.schema_data = schema_data
        self.fields = sch.ARRAY_FIELDS[schema_name]
        self.generic_cls = None  # the protobuf class of the file's schema, built when first needed
        self.next_free_ns = None  # no later block may start before this (ns)
        self.count = 0  # blocks seen
        self.layouts: dict = {}  # message size -> ingest.layout.Layout last seen with that size


class ChannelTable:
    """The schemas and channels of one file (``name``, for errors) read so far,
    checked against the installation's sample rate (Hz)."""

    def __init__(self, name: str, sample_rate_hz: float):
        self.name = name
        self.rate = sample_rate_hz
        self.period_ns = 1e9 / sample_rate_hz
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, ChannelState] = {}
        self.by_topic: dict[str, ChannelState] = {}

    def add_schema(self, body) -> None:
        """A Schema record's body."""
        record = Schema.read(ReadDataStream(io.BytesIO(body)))
        self.schemas[record.id] = record

    def add_channel(self, body) -> None:
        """A Channel record's body: its topic, encodings and schema checked."""
        name = self.name
        record = Channel.read(ReadDataStream(io.BytesIO(body)))
        if record.id in self.channels:
            return  # repeated in the summary section
        if record.topic not in sch.TOPIC_SCHEMA:
            raise RecordingError(name, rules.CHANNEL_TOPIC, f"channel {record.topic!r}")
        if record.message_encoding != "protobuf":
            raise RecordingError(name, rules.MESSAGE_ENCODING, f"{record.topic}: {record.message_encoding!r}")
        schema_record = self.schemas.get(record.schema_id)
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
        if record.topic in self.by_topic:
            raise RecordingError(name, rules.CHANNEL_TOPIC, f"{record.topic} declared twice")
        channel = ChannelState(record.id, record.topic, expected, schema_record.data)
        self.channels[record.id] = channel
        self.by_topic[record.topic] = channel

    def lone_message(self, body) -> DecodedBlock:
        """A Message record's body (a message outside chunks), decoded and checked."""
        channel_id, _sequence, log_time, publish_time = MESSAGE_HEAD.unpack_from(body, 0)
        return self.decode_message(channel_id, log_time, publish_time, memoryview(body)[MESSAGE_HEAD.size :])

    def decode_message(self, channel_id: int, log_time: int, publish_time: int, payload) -> DecodedBlock:
        """One message's protobuf ``payload`` decoded, every per-block rule checked
        (times in ns); the channel's state moves past it."""
        name = self.name
        rate = self.rate
        channel = self.channels.get(channel_id)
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
        channel.next_free_ns = first + (n - 0.5) * self.period_ns
        channel.count += 1
        # A sum is finite when every sample is; a float32 sum may also overflow on
        # huge finite samples, so a non-finite sum is confirmed field by field.
        if not math.isfinite(np.add.reduce(np.concatenate(list(arrays.values())), axis=None)):
            for f, arr in arrays.items():
                if not np.isfinite(arr).all():
                    raise RecordingError(name, rules.NON_FINITE, f"{where}: field {f}")
        return DecodedBlock(channel.topic, first, n, arrays)

    def check_present(self) -> None:
        """Rule 6, once the file has been read: both channels have blocks."""
        for topic in (sch.ACCELERATION_TOPIC, sch.INDUCTIVE_TOPIC):
            channel = self.by_topic.get(topic)
            if channel is None or channel.count == 0:
                raise RecordingError(self.name, rules.CHANNEL_MISSING, f"no {topic} messages")
