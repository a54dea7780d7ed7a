"""The measured side of an assessment: traffic selection and indicators (via :mod:`ingest`).

Traffic selection follows seed 000 section 4.1.1: the simulation must run
under the traffic it is compared with, so the assessment takes one direction
(the one with most wheels; a crossing of a double crossover is run through
in one direction, seed 000 section 2.1) and the speed band that holds the
central 90 % of that direction's wheels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from service.comparator.exceptions import AssessmentInputError

# Central share of the measured speeds kept for the comparison (the rest are
# trains far from the simulated speed: seed 000 kept "around 140 km/h").
SPEED_BAND_QUANTILES = (0.05, 0.95)
MIN_WHEELS = 20  # fewer regular wheels give no usable mean +/- sigma or fatigue area


@dataclass(frozen=True)
class Traffic:
    """The traffic both sides are taken under."""

    direction: str
    speed_kmh: tuple[float, float]
    speed_kmh_median: float
    speeds_kmh: tuple[float, ...] = ()  # of the selected regular wheels, for the Monte Carlo


@dataclass
class MeasuredSide:
    crossing_id: str
    installation: object
    traffic: Traffic
    indicators: dict
    per_day: list[dict]
    impact_g: list[float]
    impact_x_m: list[float]
    lateral_g: list[float]
    aligned: dict | None
    period: dict
    counts: dict
    other_directions: dict = field(default_factory=dict)
    speeds_kmh: list[float] = field(default_factory=list)  # of the wheels used


def select_traffic(wheels) -> Traffic:
    with_impact = [w for w in wheels if w.impact_g is not None]
    if not with_impact:
        raise AssessmentInputError("recordings: no wheel with an impact in the crossing zone")
    counts: dict[str, int] = {}
    for w in with_impact:
        counts[w.direction] = counts.get(w.direction, 0) + 1
    direction = max(counts, key=counts.get)
    speeds = np.array([w.speed_kmh for w in with_impact if w.direction == direction])
    lo, hi = np.quantile(speeds, SPEED_BAND_QUANTILES)
    band = (float(np.floor(lo)), float(np.ceil(hi)))
    kept = [float(s) for s in speeds if band[0] <= s <= band[1]]
    return Traffic(direction=direction, speed_kmh=band, speed_kmh_median=float(np.median(kept)), speeds_kmh=tuple(kept))


def _iso(ns: int) -> str:
    from ingest.model import iso_utc

    return iso_utc(ns)


def measured_side(results: list, traffic: Traffic | None = None, *, label: str | None = None,
                  timezone: str = "UTC") -> MeasuredSide:
    """Indicators of the recordings ``results`` (``ingest`` RecordingResults) under ``traffic``.

    ``label`` names the recordings in messages (default: their folder, or the file when there is one).
    ``timezone``: the IANA time zone whose days ``per_day`` counts (the crossing's setting).
    """
    from ingest.aligned import AlignedHistories
    from ingest.indicators import compute_indicators, indicators_per_day

    if not results:
        raise AssessmentInputError("recordings: no recording given")
    ids = {r.installation.crossing_id for r in results}
    if len(ids) != 1:
        where = label or str(Path(results[0].file).parent)
        raise AssessmentInputError(f"{where}: one crossing per assessment, found crossing_id {sorted(ids)}")
    positions = {float(r.installation.accelerometer_x_m) for r in results}
    if len(positions) != 1:
        # the simulated side puts its sensor where the recordings' accelerometer is (simulated._options)
        where = label or str(Path(results[0].file).parent)
        raise AssessmentInputError(f"{where}: one accelerometer position per assessment, found accelerometer_x_m "
                             f"{sorted(positions)} m")
    wheels = [w for r in results for w in r.wheels]
    traffic = traffic or select_traffic(wheels)
    filters = {"speed_kmh": traffic.speed_kmh, "direction": traffic.direction}
    indicators = compute_indicators(wheels, **filters)
    if indicators["n_wheels"] < MIN_WHEELS:
        where = label or (str(Path(results[0].file).parent) if len(results) > 1 else str(results[0].file))
        raise AssessmentInputError(f"{where}: {indicators['n_wheels']} regular unclipped wheels in the {traffic.direction} "
                             f"direction at {traffic.speed_kmh[0]:.0f}-{traffic.speed_kmh[1]:.0f} km/h; at least {MIN_WHEELS} are needed")
    def used(w) -> bool:
        return (w.regular_unclipped and w.direction == traffic.direction
                and traffic.speed_kmh[0] <= w.speed_kmh <= traffic.speed_kmh[1])

    selected = [w for w in wheels if used(w)]
    times = [w.time_ns for w in wheels if w.time_ns is not None]
    others = {}
    for d in {w.direction for w in wheels} - {traffic.direction}:
        others[d] = compute_indicators(wheels, direction=d)["n_wheels_all"]

    # Impact-aligned histories of the selected wheels, recording by recording.
    aligned_rows = []
    keep_ids = {(ri, p.index, w.index) for ri, r in enumerate(results) for p in r.passages for w in p.wheels if used(w)}
    for ri, r in enumerate(results):
        for p in r.passages:
            a = getattr(p, "aligned", None)
            if a is None or a.n_wheels == 0:
                continue
            mask = [(ri, p.index, _wheel_index(wid)) in keep_ids for wid in a.wheel_ids]
            if any(mask):
                aligned_rows.append(a.select(mask))
    aligned = None
    if aligned_rows:
        try:
            stacked = AlignedHistories.concatenate(aligned_rows)
        except ValueError:  # recordings at different sample rates: keep the first rate only
            t0 = aligned_rows[0].t_s
            stacked = AlignedHistories.concatenate([a for a in aligned_rows if a.t_s.shape == t0.shape and np.allclose(a.t_s, t0)])
        aligned = {"time_s": stacked.t_s.tolist(), "measured_mean_g": stacked.mean_z_g.tolist(),
                   "measured_std_g": stacked.std_z_g.tolist(), "n_measured": stacked.n_wheels}

    n_passages = sum(len(r.passages) for r in results)
    return MeasuredSide(
        crossing_id=ids.pop(),
        installation=results[0].installation,
        traffic=traffic,
        indicators=indicators,
        per_day=indicators_per_day(wheels, timezone=timezone, **filters),
        impact_g=[float(w.impact_g) for w in selected],
        impact_x_m=[float(w.x_m) for w in selected],
        lateral_g=[float(w.lateral_g) for w in selected if w.lateral_g is not None],
        aligned=aligned,
        period={"from": _iso(min(times)), "to": _iso(max(times))} if times else {},
        counts={"n_recordings": len(results), "n_passages": n_passages, "n_wheels_recorded": len(wheels),
                "n_wheels_in_traffic": indicators["n_wheels_all"], "n_wheels_used": indicators["n_wheels"],
                "other_directions_n_wheels": others},
        other_directions=others,
        speeds_kmh=[float(w.speed_kmh) for w in selected],
    )


def _wheel_index(wheel_id) -> int:
    """Aligned rows are identified by (passage index, wheel index) or by the wheel index."""
    if isinstance(wheel_id, (tuple, list)):
        return int(wheel_id[-1])
    return int(wheel_id)
