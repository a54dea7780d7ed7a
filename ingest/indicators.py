"""Indicators over any set of wheels and any period (seed 000 sections 2.1, 3.2).

The impact statistics and the fatigue area use regular-contact, unclipped
wheels (docs/spec/interfaces.md); ``n_wheels_all`` counts every wheel that passes the
filters and has an impact, ``irregular_contact_ratio`` is flange contacts over
that count. The fatigue area is ``[mean - sd, mean + sd]`` of the impact
locations (seed 000 section 2.1). Standard deviations are sample ones (ddof=1).
"""

from __future__ import annotations

import datetime as _dt
from typing import Iterable
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np

from .model import Wheel


def _filter(wheels: Iterable[Wheel], speed_kmh=None, direction=None, start_ns=None, end_ns=None) -> list[Wheel]:
    out = []
    for w in wheels:
        if w.impact_g is None:
            continue
        if direction is not None and w.direction != direction:
            continue
        if speed_kmh is not None and not (speed_kmh[0] <= w.speed_kmh <= speed_kmh[1]):
            continue
        if start_ns is not None and w.time_ns < start_ns:
            continue
        if end_ns is not None and w.time_ns >= end_ns:
            continue
        out.append(w)
    return out


def _stats(values: np.ndarray) -> tuple[float | None, float | None]:
    if len(values) == 0:
        return None, None
    mean = float(values.mean())
    std = float(values.std(ddof=1)) if len(values) > 1 else 0.0
    return mean, std


def compute_indicators(wheels: Iterable[Wheel], *, speed_kmh: tuple[float, float] | None = None,
                       direction: str | None = None, start_ns: int | None = None, end_ns: int | None = None) -> dict:
    """Indicators of the wheels passing the filters (speed band inclusive, period [start, end))."""
    selected = _filter(wheels, speed_kmh, direction, start_ns, end_ns)
    regular = [w for w in selected if w.contact == "regular" and not w.clipped]
    impact = np.array([w.impact_g for w in regular], dtype=float)
    location = np.array([w.x_m for w in regular], dtype=float)
    impact_mean, impact_std = _stats(impact)
    x_mean, x_std = _stats(location)
    n_all = len(selected)
    n_nose = sum(w.contact == "flange_nose" for w in selected)
    n_wing = sum(w.contact == "flange_wing" for w in selected)
    speeds = np.array([w.speed_kmh for w in selected], dtype=float)
    return {
        "n_wheels": len(regular),
        "impact_g_mean": _r(impact_mean),
        "impact_g_std": _r(impact_std),
        "fatigue_area_m": None if x_mean is None else [round(x_mean - x_std, 4), round(x_mean + x_std, 4)],
        "fatigue_area_size_m": None if x_std is None else round(2 * x_std, 4),
        "impact_x_m_mean": None if x_mean is None else round(x_mean, 4),
        "impact_x_m_std": None if x_std is None else round(x_std, 4),
        "n_wheels_all": n_all,
        "irregular_contact_ratio": None if n_all == 0 else round((n_nose + n_wing) / n_all, 4),
        "n_flange_nose": n_nose,
        "n_flange_wing": n_wing,
        "n_clipped": sum(w.clipped for w in selected),
        "speed_kmh_mean": None if n_all == 0 else round(float(speeds.mean()), 3),
    }


def _r(value: float | None) -> float | None:
    return None if value is None else round(value, 3)


def time_zone(name: str) -> ZoneInfo:
    """The IANA time zone ``name`` (``"UTC"``, ``"Europe/Amsterdam"``); ValueError naming it when unknown."""
    try:
        return ZoneInfo(name)
    except (ZoneInfoNotFoundError, ValueError, TypeError) as exc:
        raise ValueError(f"time zone {name!r} is not an IANA time zone name (such as 'UTC' or "
                         f"'Europe/Amsterdam')") from exc


def indicators_per_day(wheels: Iterable[Wheel], *, timezone: str = "UTC", **filters) -> list[dict]:
    """:func:`compute_indicators` per day of the impact time in ``timezone`` (an IANA name: maintenance crews
    count local days), days in order."""
    zone = time_zone(timezone)
    days: dict[str, list[Wheel]] = {}
    for w in _filter(wheels, filters.get("speed_kmh"), filters.get("direction"), filters.get("start_ns"), filters.get("end_ns")):
        day = _dt.datetime.fromtimestamp(w.time_ns // 1_000_000_000, tz=zone).strftime("%Y-%m-%d")
        days.setdefault(day, []).append(w)
    return [{"day": day, **compute_indicators(ws)} for day, ws in sorted(days.items())]
