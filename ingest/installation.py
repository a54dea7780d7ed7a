"""The installation metadata: the first pass over a recording.

:func:`read_installation` walks the top-level records by their lengths,
seeking over chunks: the MCAP magic, a header first with an empty profile,
every record length within the file (a truncated file is found here, before
anything is allocated), the footer and its trailing magic, and every metadata
record. Metadata records live outside chunks, so this costs no decompression,
and the block reader can check blocks against the installation even when a
writer puts the metadata at the end.
"""

from __future__ import annotations

import io
import math
import re
import struct

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Header, Metadata

from . import rules
from .exceptions import RecordingError
from .framing import MAGIC, MAX_RECORD_BYTES, RECORD_HEAD, open_stream, source_name, stream_size
from .model import Installation

#: Largest MCAP header record (bytes): it holds two short strings (profile, library).
MAX_HEADER_BYTES = 64 << 10
#: the keys of docs/spec/recording-format.md's installation table
REQUIRED_KEYS = (
    "format", "crossing_id", "sample_rate_hz", "accelerometer_x_m", "accelerometer_range_g",
    "inductive_a_x_m", "inductive_b_x_m", "crossing_angle", "rail_profile",
)
_ANGLE = re.compile(r"^1:(\d+(\.\d+)?)$")


def read_installation(source) -> Installation:
    """Check the file's top-level structure and metadata; return the installation."""
    name = source_name(source)
    stream, own = open_stream(source)
    try:
        metadata = _metadata_records(name, stream)
    finally:
        if own:
            stream.close()
    installations = [m for m in metadata if m.name == "esahm.installation"]
    if not installations:
        raise RecordingError(name, rules.METADATA_MISSING)
    if len(installations) > 1:
        raise RecordingError(name, rules.METADATA_SECOND, f"{len(installations)} records")
    return parse_installation(name, installations[0].metadata)


def _metadata_records(name: str, stream) -> list[Metadata]:
    """Every metadata record of the file, its framing checked from magic to magic."""
    stream.seek(0)
    size = stream_size(stream)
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
        opcode, length = RECORD_HEAD.unpack(head)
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
            return metadata
        else:
            stream.seek(length, io.SEEK_CUR)
        pos += length


def parse_installation(name: str, values: dict[str, str]) -> Installation:
    """The installation of an ``esahm.installation`` record's key/value pairs, every
    key of the table present and valid; ``name`` is the file errors name."""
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
