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
from pathlib import Path

import numpy as np

from service.comparator.assessment import assess
from service.comparator.indicators import MeasuredIndicators
from service.comparator.measured import measured_side, select_traffic
from service.comparator.simulated import simulate_condition
from service.exceptions import InvalidRequest

COMPARATOR_VERSION = "1"  # bump when the scale or the procedure changes


def recording_files(recordings) -> list[Path]:
    """The ``*.mcap`` files of a directory (sorted), or the given list of files."""
    if isinstance(recordings, (str, Path)):
        path = Path(recordings)
        if path.is_dir():
            files = sorted(path.glob("*.mcap"))
            if not files:
                raise InvalidRequest(f"{path}: no *.mcap recording in this directory")
            return files
        if path.is_file():
            return [path]
        raise InvalidRequest(f"{path}: no such file or directory")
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


def assess_recordings(results: list, profiles=None, *, mc_wheels: int = 200, seed: int = 0,
                      data_version: str | None = None, profiles_name: str | None = None, progress=None,
                      crossing_id: str | None = None) -> dict:
    """The report document from ingested recordings (``ingest`` RecordingResults).

    ``progress(text)``, when given, is told what starts (the CLI shows it on a terminal).
    """
    started = time.perf_counter()
    say = progress or (lambda _text: None)
    wheels = [w for r in results for w in r.wheels]
    traffic = select_traffic(wheels) if wheels else None
    side = measured_side(results, traffic)
    if crossing_id is not None and side.crossing_id != crossing_id:
        raise InvalidRequest(f"recordings are of crossing {side.crossing_id!r}, not {crossing_id!r}")
    ind = side.indicators
    measured = MeasuredIndicators(
        n_wheels=ind["n_wheels"], impact_g_mean=ind["impact_g_mean"], impact_g_std=ind["impact_g_std"],
        fatigue_area_m=None if ind["fatigue_area_m"] is None else tuple(ind["fatigue_area_m"]),
        n_wheels_all=ind["n_wheels_all"], irregular_contact_ratio=ind["irregular_contact_ratio"],
        speed_kmh=side.traffic.speed_kmh, direction=side.traffic.direction)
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
        raise InvalidRequest(f"{Path(results[0].file).parent}: {exc}") from exc
    doc = assess(measured, designed.indicators, None if worn is None else worn.indicators, side.per_day)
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


def assess_crossing(recordings, profiles=None, *, mc_wheels: int = 200, seed: int = 0, progress=None,
                    crossing_id: str | None = None) -> dict:
    """The report document of the recordings in a directory (or a list of files) and optional profiles (path)."""
    files = recording_files(recordings)
    from ingest.pipeline import process_file

    results = []
    for i, f in enumerate(files, start=1):
        if progress:
            progress(f"ingesting {f.name} ({i}/{len(files)})")
        results.append(process_file(f, keep_aligned=True))
    name = None
    if isinstance(profiles, (str, Path)):
        name = Path(profiles).name
    return assess_recordings(results, profiles, mc_wheels=mc_wheels, seed=seed, data_version=_digest(files),
                             profiles_name=name, progress=progress, crossing_id=crossing_id)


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
