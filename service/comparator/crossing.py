"""Assessment of one crossing end to end: recordings (+ profiles) -> report document.

The report document is the JSON of ``shm assess --json`` and
``GET /api/v1/crossings/{id}/report``: the assessment core of
:func:`service.comparator.assessment.assess` plus the crossing id, the
period and wheel counts used, the traffic, per-day indicators, model and
data versions, and the data of the report's plots (``plot_data``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ingest.indicators import time_zone
from service.comparator.assessment import assess
from service.comparator.exceptions import AssessmentInputError, ReferenceMismatch
from service.comparator.indicators import MeasuredIndicators, excess_kurtosis
from service.comparator.margins import design_margins
from service.comparator.measured import MIN_WHEELS, Traffic, measured_side, select_traffic
from service.comparator.simulated import designed_speed_trend, simulate_condition

COMPARATOR_VERSION = "2"  # bump when the scale or the procedure changes (2: design margins, history mode)


def _mean(values) -> float | None:
    return float(np.mean(values)) if len(values) else None


def recording_files(recordings) -> list[Path]:
    """The ``*.mcap`` files of a directory (sorted), or the given list of files."""
    if isinstance(recordings, (str, Path)):
        path = Path(recordings)
        if path.is_dir():
            files = sorted(path.glob("*.mcap"))
            if not files:
                raise AssessmentInputError(f"{path}: no *.mcap recording in this directory")
            return files
        if path.is_file():
            return [path]
        raise AssessmentInputError(f"{path}: no such file or directory")
    return [Path(p) for p in recordings]


def _digest(files: list[Path]) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()[:16]


def load_profiles(profiles):
    """A crossing-profiles/1 document from a path or a dict, validated by :mod:`sim.geometry`."""
    if profiles is None:
        return None
    from sim.geometry import load_profiles as sim_load_profiles

    return sim_load_profiles(profiles)


def _workers() -> int:
    import multiprocessing

    if multiprocessing.current_process().daemon:  # a daemonic worker (e.g. Dask's) may not start processes
        return 1
    return max(1, int(os.environ.get("SHM_COMPARATOR_WORKERS", "2")))


def simulate_conditions(installation, traffic, profiles, mc_wheels: int, seed: int):
    """(designed, worn or None). With profiles, the two Monte Carlos run side by side on two processes
    (``SHM_COMPARATOR_WORKERS``, default 2; contact tables come from ``SHM_CONTACT_CACHE_DIR`` when set)."""
    if profiles is None or _workers() < 2:
        designed = simulate_condition(installation, traffic, None, mc_wheels, seed)
        worn = None if profiles is None else simulate_condition(installation, traffic, profiles, mc_wheels, seed)
        return designed, worn
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
        designed = pool.submit(simulate_condition, installation, traffic, None, mc_wheels, seed)
        worn = pool.submit(simulate_condition, installation, traffic, profiles, mc_wheels, seed)
        return designed.result(), worn.result()


def _indicators(side) -> MeasuredIndicators:
    ind = side.indicators
    return MeasuredIndicators(
        n_wheels=ind["n_wheels"], impact_g_mean=ind["impact_g_mean"], impact_g_std=ind["impact_g_std"],
        fatigue_area_m=None if ind["fatigue_area_m"] is None else tuple(ind["fatigue_area_m"]),
        n_wheels_all=ind["n_wheels_all"], irregular_contact_ratio=ind["irregular_contact_ratio"],
        speed_kmh=side.traffic.speed_kmh, direction=side.traffic.direction,
        impact_g_kurtosis=excess_kurtosis(side.impact_g), impact_x_m_kurtosis=excess_kurtosis(side.impact_x_m))


def _label(results: list, label: str | None) -> str:
    return label if label is not None else str(Path(results[0].file).parent)


def _usable(wheels, direction: str, band: tuple[float, float]) -> int:
    """Regular unclipped wheels of ``direction`` in the speed band (km/h): those the indicators use."""
    return sum(1 for w in wheels if w.regular_unclipped and w.direction == direction and band[0] <= w.speed_kmh <= band[1])


def comparable_traffic(results: list, reference_results: list, *, label: str,
                       reference_label: str) -> tuple[Traffic, Traffic]:
    """The traffic of the recordings and of the reference period in history mode, compared like with like.

    Both take the recordings' direction. When the speed range the two periods share (each period's central
    90 %, intersected) holds at least ``MIN_WHEELS`` usable wheels of each, both are restricted to it (the
    same traffic); otherwise each keeps its own band and the reference is carried to the recordings' speed
    by the model's speed trend (:func:`speed_corrected`). Refuses (``ReferenceMismatch``, naming both
    inputs) a reference of another crossing, another traffic direction or another accelerometer position.
    """
    wheels = [w for r in results for w in r.wheels]
    ref_wheels = [w for r in reference_results for w in r.wheels]
    current, ref = select_traffic(wheels), select_traffic(ref_wheels)
    pair = f"recordings {label} and reference {reference_label}"
    ids = {r.installation.crossing_id for r in results}, {r.installation.crossing_id for r in reference_results}
    if ids[0] != ids[1]:
        raise ReferenceMismatch(f"{pair}: the reference must be of the same crossing, found crossing_id "
                                f"{sorted(ids[0])} and {sorted(ids[1])}")
    if current.direction != ref.direction:
        raise ReferenceMismatch(f"{pair}: the reference must be run through in the same direction, found "
                                f"{current.direction} and {ref.direction}")
    positions = ({float(r.installation.accelerometer_x_m) for r in results},
                 {float(r.installation.accelerometer_x_m) for r in reference_results})
    if positions[0] != positions[1]:
        raise ReferenceMismatch(f"{pair}: the reference must have the accelerometer at the same position, found "
                                f"accelerometer_x_m {sorted(positions[0])} and {sorted(positions[1])} m")
    band = (max(current.speed_kmh[0], ref.speed_kmh[0]), min(current.speed_kmh[1], ref.speed_kmh[1]))
    if (band[0] <= band[1] and _usable(wheels, current.direction, band) >= MIN_WHEELS
            and _usable(ref_wheels, current.direction, band) >= MIN_WHEELS):
        common = []
        for ws in (wheels, ref_wheels):
            kept = [float(w.speed_kmh) for w in ws
                    if w.impact_g is not None and w.direction == current.direction and band[0] <= w.speed_kmh <= band[1]]
            common.append(Traffic(direction=current.direction, speed_kmh=band, speed_kmh_median=float(np.median(kept)),
                                  speeds_kmh=tuple(kept)))
        return common[0], common[1]
    return current, ref


def speed_corrected(reference: MeasuredIndicators, trend: dict) -> MeasuredIndicators:
    """The reference period's impacts carried from its median speed to the recordings' by the model's trend
    (scaled by the designed mean impact's ratio between the two speeds). The fatigue area is kept as measured:
    the model's location trend is not reliable (:func:`service.comparator.simulated.designed_speed_trend`)."""
    ratio = trend["to"]["impact_g"] / trend["from"]["impact_g"]
    return replace(reference, impact_g_mean=reference.impact_g_mean * ratio, impact_g_std=reference.impact_g_std * ratio)


def assess_recordings(results: list, profiles=None, *, mc_wheels: int = 200, seed: int = 0,
                      data_version: str | None = None, profiles_name: str | None = None, progress=None,
                      crossing_id: str | None = None, reference_results: list | None = None,
                      label: str | None = None, reference_label: str | None = None,
                      reference_version: str | None = None, timezone: str = "UTC") -> dict:
    """The report document from ingested recordings (``ingest`` RecordingResults).

    ``reference_results``: recordings of a reference period of the same crossing (history mode); both periods
    are then taken under the same traffic (:func:`comparable_traffic`). ``label`` / ``reference_label`` name
    the two inputs in messages (default: the recordings' folder). ``progress(text)``, when given, is told
    what starts (the CLI shows it on a terminal). ``timezone``: the IANA time zone of the per-day indicators
    (the crossing's setting).
    """
    started = time.perf_counter()
    say = progress or (lambda _text: None)
    if not results:
        raise AssessmentInputError("recordings: no recording given")
    try:
        time_zone(timezone)
    except ValueError as exc:
        raise AssessmentInputError(f"timezone: {exc}") from exc
    where = _label(results, label)
    wheels = [w for r in results for w in r.wheels]
    reference_side = None
    if reference_results:
        ref_where = _label(reference_results, reference_label)
        traffic, reference_traffic = comparable_traffic(results, reference_results, label=where,
                                                        reference_label=ref_where)
        reference_side = measured_side(reference_results, reference_traffic, label=f"reference {ref_where}",
                                       timezone=timezone)
    else:
        traffic = select_traffic(wheels) if wheels else None
    side = measured_side(results, traffic, label=label, timezone=timezone)
    if crossing_id is not None and side.crossing_id != crossing_id:
        raise AssessmentInputError(f"recordings are of crossing {side.crossing_id!r}, not {crossing_id!r}")
    ind = side.indicators
    measured = _indicators(side)
    say(f"measured: {side.indicators['n_wheels']} wheels, {side.traffic.direction}, "
        f"{side.traffic.speed_kmh[0]:.0f}-{side.traffic.speed_kmh[1]:.0f} km/h")
    surface = load_profiles(profiles)  # validates (ProfileError names the section and point) before any simulation
    say(f"simulating the designed{' and the worn' if surface is not None else ''} crossing, {mc_wheels} wheels each")
    from sim.exceptions import ParameterError   # lazily, as the simulator itself (load_profiles)

    try:
        designed, worn = simulate_conditions(side.installation, side.traffic, profiles if surface is not None else None,
                                             mc_wheels, seed)
    except ParameterError as exc:
        # what the simulator refuses here comes from the recordings' installation (e.g. an accelerometer
        # outside the modelled track): name the recordings
        raise AssessmentInputError(f"{where}: {exc}") from exc
    reference = None if reference_side is None else _indicators(reference_side)
    speed_correction = None
    if reference_side is not None and reference_side.traffic.speed_kmh != side.traffic.speed_kmh:
        # no usable common speed range: carry the reference to the recordings' speed by the model's trend
        speed_correction = designed_speed_trend(side.installation, side.traffic.direction,
                                                (reference_side.traffic.speed_kmh_median, side.traffic.speed_kmh_median))
        reference = speed_corrected(reference, speed_correction)
    margins = None if reference is not None else design_margins(side.traffic.direction)
    doc = assess(measured, designed.indicators, None if worn is None else worn.indicators, side.per_day,
                 margins=margins, reference=reference)
    if reference_side is not None:
        doc["reference"].update({"period": reference_side.period, "counts": reference_side.counts,
                                 "data": reference_version,
                                 "impact_x_m_mean": reference_side.indicators.get("impact_x_m_mean"),
                                 "impact_x_m_std": reference_side.indicators.get("impact_x_m_std"),
                                 "speed_kmh_mean": _mean(reference_side.speeds_kmh),
                                 "speed_comparison": "common_range" if speed_correction is None else "model_speed_trend",
                                 "speed_correction": speed_correction})
        doc["measured"]["speed_kmh_mean"] = _mean(side.speeds_kmh)
    doc["measured"]["impact_x_m_mean"] = ind.get("impact_x_m_mean")
    doc["measured"]["impact_x_m_std"] = ind.get("impact_x_m_std")
    aligned = dict(side.aligned or {})
    for name, s in (("designed", designed), ("worn", worn)):
        if s is not None and s.aligned_g is not None:
            if aligned.get("time_s"):  # on the measured time axis
                aligned[f"{name}_g"] = np.interp(aligned["time_s"], s.aligned_time_s, s.aligned_g, left=np.nan,
                                                 right=np.nan).tolist()
            else:
                aligned.update({"time_s": s.aligned_time_s, f"{name}_g": s.aligned_g})
    doc = {
        "crossing_id": side.crossing_id,
        **doc,
        "period": side.period,
        "counts": side.counts,
        "traffic": {"direction": side.traffic.direction, "speed_kmh": list(side.traffic.speed_kmh),
                    "simulated_speed_kmh": side.traffic.speed_kmh_median,
                    "other_directions_n_wheels": side.other_directions},
        "per_day": side.per_day,
        "timezone": timezone,
        "installation": side.installation.to_dict() if hasattr(side.installation, "to_dict") else None,
        "versions": {
            "comparator": COMPARATOR_VERSION,
            "model": designed.summary.get("model"),
            "data": data_version,
            "profiles": profiles_name if surface is not None else None,
            "monte_carlo_wheels": mc_wheels,
            "seed": seed,
        },
        "plot_data": {
            "measured_impact_g": side.impact_g,
            "measured_impact_x_m": side.impact_x_m,
            "simulated_impact_x_m": {"designed": designed.impact_x_m_samples,
                                     "worn": None if worn is None else worn.impact_x_m_samples},
            "simulated_impact_g": {"designed": designed.impact_g_samples,
                                   "worn": None if worn is None else worn.impact_g_samples},
            "aligned": aligned or None,
            "contact_force": {"designed": designed.contact_force, "worn": None if worn is None else worn.contact_force},
        },
    }
    doc["elapsed_s"] = time.perf_counter() - started
    doc["timing_s"] = {"designed_simulation": designed.wall_s, "worn_simulation": None if worn is None else worn.wall_s}
    return _jsonable(doc)


def _ingest(files: list[Path], progress, what: str = "") -> list:
    from ingest.pipeline import process_file

    results = []
    for i, f in enumerate(files, start=1):
        if progress:
            progress(f"ingesting {what}{f.name} ({i}/{len(files)})")
        results.append(process_file(f, keep_aligned=True))
    return results


def assess_crossing(recordings, profiles=None, *, mc_wheels: int = 200, seed: int = 0, progress=None,
                    crossing_id: str | None = None, reference=None, label: str | None = None,
                    reference_label: str | None = None, timezone: str = "UTC") -> dict:
    """The report document of the recordings in a directory (or a list of files) and optional profiles (path).

    ``reference``: a directory or list of recordings of a reference period of the same crossing (history
    mode); ``label`` / ``reference_label`` name the two in messages (default: the directory given);
    ``timezone``: the IANA time zone whose days the per-day indicators count.
    """
    files = recording_files(recordings)
    if label is None and isinstance(recordings, (str, Path)):
        label = str(recordings)
    reference_files = None if reference is None else recording_files(reference)
    if reference_label is None and isinstance(reference, (str, Path)):
        reference_label = str(reference)
    results = _ingest(files, progress)
    reference_results = None if reference_files is None else _ingest(reference_files, progress, "reference ")
    name = None
    if isinstance(profiles, (str, Path)):
        name = Path(profiles).name
    return assess_recordings(results, profiles, mc_wheels=mc_wheels, seed=seed, data_version=_digest(files),
                             profiles_name=name, progress=progress, crossing_id=crossing_id,
                             reference_results=reference_results, label=label, reference_label=reference_label,
                             reference_version=None if reference_files is None else _digest(reference_files),
                             timezone=timezone)


def _jsonable(value):
    """Plain JSON types (tuples -> lists, numpy scalars -> floats, NaN -> None)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def dumps(doc: dict) -> str:
    return json.dumps(_jsonable(doc))
