"""Domain objects of an ingested recording: installation, wheels, passages.

Times are integer nanoseconds since the Unix epoch (UTC), positions are metres
in the crossing frame of ``docs/spec/recording-format.md`` (x = 0 at the nose's
theoretical point, +x towards the heel), accelerations are in g.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from typing import Any

G0_M_PER_S2 = 9.80665  # standard gravity, docs/spec/recording-format.md rule 4

CONTACT_CLASSES = ("regular", "flange_nose", "flange_wing")
DIRECTIONS = ("facing", "trailing")


def iso_utc(time_ns: int) -> str:
    """ISO 8601 UTC text with microseconds and a ``Z`` suffix."""
    seconds, rest_ns = divmod(int(time_ns), 1_000_000_000)
    moment = _dt.datetime.fromtimestamp(seconds, tz=_dt.timezone.utc)
    return moment.strftime("%Y-%m-%dT%H:%M:%S") + f".{rest_ns // 1000:06d}Z"


@dataclass(frozen=True)
class Installation:
    """The ``esahm.installation`` metadata record of a recording."""

    crossing_id: str
    sample_rate_hz: float
    accelerometer_x_m: float
    accelerometer_range_g: float
    inductive_a_x_m: float
    inductive_b_x_m: float
    crossing_angle: str
    rail_profile: str
    extra: dict = field(default_factory=dict)

    @property
    def crossing_angle_n(self) -> float:
        """N of the nominal angle ``1:N`` (tan(angle) = 1/N)."""
        return float(self.crossing_angle.split(":", 1)[1])

    @property
    def sensor_spacing_m(self) -> float:
        return abs(self.inductive_b_x_m - self.inductive_a_x_m)

    def to_metadata(self) -> dict[str, str]:
        """The metadata record's string map (``format`` first)."""
        values = {
            "format": "esahm/1",
            "crossing_id": self.crossing_id,
            "sample_rate_hz": _number_text(self.sample_rate_hz),
            "accelerometer_x_m": _number_text(self.accelerometer_x_m),
            "accelerometer_range_g": _number_text(self.accelerometer_range_g),
            "inductive_a_x_m": _number_text(self.inductive_a_x_m),
            "inductive_b_x_m": _number_text(self.inductive_b_x_m),
            "crossing_angle": self.crossing_angle,
            "rail_profile": self.rail_profile,
        }
        values.update({str(k): str(v) for k, v in self.extra.items()})
        return values

    def to_dict(self) -> dict[str, Any]:
        return {
            "crossing_id": self.crossing_id,
            "sample_rate_hz": self.sample_rate_hz,
            "accelerometer_x_m": self.accelerometer_x_m,
            "accelerometer_range_g": self.accelerometer_range_g,
            "inductive_a_x_m": self.inductive_a_x_m,
            "inductive_b_x_m": self.inductive_b_x_m,
            "crossing_angle": self.crossing_angle,
            "rail_profile": self.rail_profile,
            "extra": dict(self.extra),
        }


def _number_text(value: float) -> str:
    value = float(value)
    return str(int(value)) if value.is_integer() else repr(value)


@dataclass(frozen=True)
class Wheel:
    """One wheel (axle) of a passage as seen by the instrumentation.

    ``time_ns`` is the time of the impact sample (largest |a_z| in the crossing
    zone); ``x_m`` the wheel's x at that time. ``impact_g``/``lateral_g``/``x_m``
    are ``None`` and ``contact`` is ``None`` when the acceleration record does
    not cover the wheel's crossing zone.
    """

    index: int
    time_ns: int | None
    speed_kmh: float
    impact_g: float | None
    lateral_g: float | None
    x_m: float | None
    contact: str | None
    clipped: bool
    direction: str
    passage_index: int
    time_at_tp_ns: int  # when the wheel is at x = 0
    sensor_a_time_ns: int
    sensor_b_time_ns: int

    @property
    def speed_m_per_s(self) -> float:
        return self.speed_kmh / 3.6

    @property
    def direction_sign(self) -> int:
        """+1 for a facing move (towards +x), -1 for a trailing move."""
        return 1 if self.direction == "facing" else -1

    def time_at_x_ns(self, x_m: float) -> int:
        """When the wheel is at ``x_m`` (constant speed through the zone)."""
        return self.time_at_tp_ns + round(self.direction_sign * x_m / self.speed_m_per_s * 1e9)

    def x_at_time_m(self, time_ns: int) -> float:
        return self.direction_sign * self.speed_m_per_s * (int(time_ns) - self.time_at_tp_ns) / 1e9

    @property
    def regular_unclipped(self) -> bool:
        return self.contact == "regular" and not self.clipped and self.impact_g is not None

    def to_dict(self) -> dict[str, Any]:
        """The wheel entry of ``shm ingest --json`` (docs/spec/interfaces.md)."""
        return {
            "index": self.index,
            "time": iso_utc(self.time_ns) if self.time_ns is not None else None,
            "speed_kmh": _round(self.speed_kmh, 3),
            "impact_g": _round(self.impact_g, 3),
            "lateral_g": _round(self.lateral_g, 3),
            "x_m": _round(self.x_m, 4),
            "contact": self.contact,
            "clipped": self.clipped,
            "direction": self.direction,
            "time_at_tp": iso_utc(self.time_at_tp_ns),
        }


_WHEEL_FIELDS = tuple(Wheel.__dataclass_fields__)


def wheels_from_rows(rows) -> list[Wheel]:
    """Wheels from tuples of values in field order, equal to ``Wheel(*row)``: the
    frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``,
    twice as slow, and a file holds thousands of wheels."""
    new, names, out = object.__new__, _WHEEL_FIELDS, []
    for row in rows:
        wheel = new(Wheel)
        wheel.__dict__.update(zip(names, row))
        out.append(wheel)
    return out


def _round(value: float | None, digits: int) -> float | None:
    return None if value is None else round(float(value), digits)


@dataclass(frozen=True)
class Passage:
    """One train passage: its wheels in the order they passed.

    ``start_time_ns``/``end_time_ns`` span the first wheel entering and the last
    wheel leaving the instrumented stretch (sensors and crossing zone).
    ``axle_spacings_m[i]`` is the distance between wheel i and wheel i + 1.
    ``aligned`` holds impact-aligned histories when asked for.
    """

    index: int
    start_time_ns: int
    end_time_ns: int
    direction: str
    speed_kmh: float
    wheels: tuple[Wheel, ...]
    axle_spacings_m: tuple[float, ...]
    aligned: Any = None

    @property
    def n_axles(self) -> int:
        return len(self.wheels)

    @property
    def n_wheels(self) -> int:
        return len(self.wheels)

    def to_dict(self) -> dict[str, Any]:
        return {
            "start_time": iso_utc(self.start_time_ns),
            "end_time": iso_utc(self.end_time_ns),
            "direction": self.direction,
            "speed_kmh": _round(self.speed_kmh, 3),
            "n_wheels": self.n_wheels,
            "n_axles": self.n_axles,
            "axle_spacings_m": [round(s, 4) for s in self.axle_spacings_m],
            "wheels": [w.to_dict() for w in self.wheels],
        }


@dataclass(frozen=True)
class RecordingResult:
    """Everything ingest extracts from one valid recording."""

    file: str
    installation: Installation
    passages: tuple[Passage, ...]

    @property
    def wheels(self) -> list[Wheel]:
        return [w for p in self.passages for w in p.wheels]

    def to_dict(self) -> dict[str, Any]:
        """The ``recordings[]`` entry of ``shm ingest --json``."""
        return {
            "file": self.file,
            "crossing_id": self.installation.crossing_id,
            "installation": self.installation.to_dict(),
            "passages": [p.to_dict() for p in self.passages],
        }
