"""The esahm.v1 protobuf schema, built in code, and a fast block decoder.

The schema is a ``google.protobuf.FileDescriptorSet`` (docs/spec/recording-format.md,
"Channels"). Blocks are decoded straight from the message bytes with numpy
once the file's own schema has been checked to declare the expected fields;
anything the fast path does not recognise (unpacked repeated floats, a field
split over several records) goes through the generic protobuf decoder built
from the file's schema, so every valid encoding is read.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
from google.protobuf import descriptor_pb2

PACKAGE = "esahm.v1"
ACCELERATION_TOPIC = "/esahm/acceleration"
INDUCTIVE_TOPIC = "/esahm/inductive"
ACCELERATION_SCHEMA = "esahm.v1.AccelerationBlock"
INDUCTIVE_SCHEMA = "esahm.v1.InductiveBlock"

_F = descriptor_pb2.FieldDescriptorProto
# message name -> [(field name, number, type, label)]
EXPECTED_FIELDS: dict[str, list[tuple[str, int, int, int]]] = {
    ACCELERATION_SCHEMA: [
        ("first_sample_time_ns", 1, _F.TYPE_UINT64, _F.LABEL_OPTIONAL),
        ("sample_rate_hz", 2, _F.TYPE_DOUBLE, _F.LABEL_OPTIONAL),
        ("x", 3, _F.TYPE_FLOAT, _F.LABEL_REPEATED),
        ("y", 4, _F.TYPE_FLOAT, _F.LABEL_REPEATED),
        ("z", 5, _F.TYPE_FLOAT, _F.LABEL_REPEATED),
    ],
    INDUCTIVE_SCHEMA: [
        ("first_sample_time_ns", 1, _F.TYPE_UINT64, _F.LABEL_OPTIONAL),
        ("sample_rate_hz", 2, _F.TYPE_DOUBLE, _F.LABEL_OPTIONAL),
        ("a", 3, _F.TYPE_FLOAT, _F.LABEL_REPEATED),
        ("b", 4, _F.TYPE_FLOAT, _F.LABEL_REPEATED),
    ],
}
ARRAY_FIELDS = {name: [f[0] for f in fields[2:]] for name, fields in EXPECTED_FIELDS.items()}
TOPIC_SCHEMA = {ACCELERATION_TOPIC: ACCELERATION_SCHEMA, INDUCTIVE_TOPIC: INDUCTIVE_SCHEMA}


def file_descriptor_set(message_name: str | None = None) -> bytes:
    """Serialized FileDescriptorSet of ``esahm/v1/blocks.proto`` (both messages)."""
    fd = descriptor_pb2.FileDescriptorProto(name="esahm/v1/blocks.proto", package=PACKAGE, syntax="proto3")
    for full_name, fields in EXPECTED_FIELDS.items():
        msg = fd.message_type.add(name=full_name.rsplit(".", 1)[1])
        for name, number, ftype, label in fields:
            field = msg.field.add(name=name, number=number, type=ftype, label=label, json_name=_json_name(name))
            if label == _F.LABEL_REPEATED:
                field.options.packed = True
    return descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()


def _json_name(name: str) -> str:
    head, *rest = name.split("_")
    return head + "".join(part.capitalize() for part in rest)


def check_schema(schema_name: str, data: bytes) -> str | None:
    """Why the schema data does not declare ``schema_name`` as expected, or None."""
    try:
        fds = descriptor_pb2.FileDescriptorSet.FromString(bytes(data))
    except Exception as exc:  # protobuf raises DecodeError, but be safe with bad bytes
        return f"schema data is not a serialized FileDescriptorSet ({type(exc).__name__})"
    package, _, short = schema_name.rpartition(".")
    for fd in fds.file:
        if fd.package != package:
            continue
        for msg in fd.message_type:
            if msg.name != short:
                continue
            declared = {f.name: f for f in msg.field}
            for name, number, ftype, label in EXPECTED_FIELDS[schema_name]:
                f = declared.get(name)
                if f is None:
                    return f"message {schema_name} lacks field {name}"
                if f.number != number or f.type != ftype or f.label != label:
                    return f"field {schema_name}.{name} is not declared as in the spec (number {number})"
            return None
    return f"schema data holds no message {schema_name}"


_generic_classes: dict[bytes, type] = {}


def generic_message_class(schema_name: str, data: bytes):
    """Protobuf message class for ``schema_name`` built from the file's own schema."""
    key = schema_name.encode() + b"\0" + bytes(data)
    cls = _generic_classes.get(key)
    if cls is None:
        from google.protobuf import descriptor_pool, message_factory

        pool = descriptor_pool.DescriptorPool()
        fds = descriptor_pb2.FileDescriptorSet.FromString(bytes(data))
        for fd in fds.file:
            pool.Add(fd)
        cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
        _generic_classes[key] = cls
    return cls


@dataclass
class Block:
    """One decoded block: first sample time, rate and float32 arrays by field."""

    first_sample_time_ns: int
    sample_rate_hz: float
    arrays: dict[str, np.ndarray]


class DecodeError(ValueError):
    pass


_F4 = np.dtype("<f4")
_unpack_double = struct.Struct("<d").unpack_from


def _varint(buf, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        if pos >= len(buf):
            raise DecodeError("truncated varint")
        byte = buf[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise DecodeError("varint too long")


_TAGS = {0x1A: 0, 0x22: 1, 0x2A: 2}  # packed fields 3, 4, 5 (wire type 2)


def decode_block_fast(data, array_fields: list[str]) -> Block | None:
    """Decode a block straight from its protobuf bytes; None when the fast path
    does not apply (the caller then uses the generic decoder)."""
    buf = memoryview(data)
    end = len(buf)
    pos = 0
    time_ns = 0
    rate = 0.0
    n_fields = len(array_fields)
    arrays: dict[str, np.ndarray] = {}
    while pos < end:
        key = buf[pos]
        if key & 0x80:
            key, pos = _varint(buf, pos)
        else:
            pos += 1
        if key == 0x08:
            # inline varint: timestamps take 9 bytes
            time_ns = 0
            shift = 0
            while True:
                if pos >= end:
                    raise DecodeError("truncated varint")
                byte = buf[pos]
                pos += 1
                time_ns |= (byte & 0x7F) << shift
                if byte < 0x80:
                    break
                shift += 7
                if shift > 63:
                    raise DecodeError("varint too long")
        elif key == 0x11:
            if pos + 8 > end:
                raise DecodeError("truncated double")
            rate = _unpack_double(buf, pos)[0]
            pos += 8
        elif key in _TAGS and _TAGS[key] < n_fields:
            if pos >= end:
                raise DecodeError("truncated length")
            length = buf[pos]
            if length < 0x80:
                pos += 1
            elif pos + 1 < end and buf[pos + 1] < 0x80:  # two-byte length: up to 4095 samples
                length = (length & 0x7F) | (buf[pos + 1] << 7)
                pos += 2
            else:
                length, pos = _varint(buf, pos)
            if pos + length > end:
                raise DecodeError("truncated packed field")
            name = array_fields[_TAGS[key]]
            if name in arrays or length & 3:
                return None
            arrays[name] = np.frombuffer(buf[pos : pos + length], dtype=_F4)
            pos += length
        else:
            number, wire = key >> 3, key & 7
            if 1 <= number <= 2 + n_fields:
                return None  # legal but unusual encoding of a known field: generic path
            # unknown field: skip it as protobuf does
            if wire == 0:
                _, pos = _varint(buf, pos)
            elif wire == 1:
                pos += 8
            elif wire == 2:
                length, pos = _varint(buf, pos)
                pos += length
            elif wire == 5:
                pos += 4
            else:
                raise DecodeError(f"unsupported wire type {wire}")
            if pos > end:
                raise DecodeError("truncated field")
    if len(arrays) < n_fields:
        for name in array_fields:
            if name not in arrays:
                arrays[name] = np.empty(0, dtype=_F4)
    return Block(time_ns, rate, arrays)


def decode_block_generic(cls, data, array_fields: list[str]) -> Block:
    try:
        msg = cls.FromString(bytes(data))
    except Exception as exc:
        raise DecodeError(f"not a valid protobuf message ({type(exc).__name__})") from None
    arrays = {name: np.asarray(getattr(msg, name), dtype=_F4) for name in array_fields}
    return Block(int(msg.first_sample_time_ns), float(msg.sample_rate_hz), arrays)


def encode_block(first_sample_time_ns: int, sample_rate_hz: float, arrays: list[np.ndarray]) -> bytes:
    """Protobuf encoding of a block (fields 1, 2, then packed floats 3...)."""
    parts = [b"\x08", _encode_varint(int(first_sample_time_ns)), b"\x11", struct.pack("<d", float(sample_rate_hz))]
    for i, values in enumerate(arrays):
        raw = np.ascontiguousarray(values, dtype=_F4).tobytes()
        if not raw:
            continue  # proto3 omits empty repeated fields
        parts.append(_encode_varint(((3 + i) << 3) | 2))
        parts.append(_encode_varint(len(raw)))
        parts.append(raw)
    return b"".join(parts)


def _encode_varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)
