"""Impact extraction per wheel from the acceleration of one passage (pure numpy).

docs/spec/recording-format.md, "What a reader must do": ``impact_g`` is the largest
|a_z| (g) while the wheel is in the crossing zone x in [-0.5, 1.0] m,
``lateral_g`` the signed a_y (g) at that sample, ``x_m`` the wheel's x at that
sample. The contact class follows seed 000 section 3.2 / Figure 13, rule in
:func:`contact_class` (decision in docs/ingest.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import CONTACT_CLASSES, G0_M_PER_S2

CROSSING_ZONE_M = (-0.5, 1.0)
#: Half-width of the window around the impact sample where the lateral peak is read (s).
LATERAL_WINDOW_S = 1.0e-3
_CONTACT_OR_NONE = np.array([*CONTACT_CLASSES, None], dtype=object)



def _unset_results(n: int):
    """(impact_g, lateral_g, lateral_peak_g, index, clipped) of ``n`` wheels before any is found: NaN, -1, False."""
    index = np.empty(n, dtype=np.int64)
    index.fill(-1)
    return _nans(n), _nans(n), _nans(n), index, np.zeros(n, dtype=bool)


def _nans(n: int) -> np.ndarray:
    """float64 NaNs of length ``n`` (np.full without its Python layers: a passage
    makes several such arrays and numpy's Python-level wrappers cost ~1 us each)."""
    out = np.empty(n)
    out.fill(np.nan)
    return out


@dataclass
class Impacts:
    """Per wheel. ``valid`` is False where the acceleration does not cover the zone."""

    valid: np.ndarray
    sample_index: np.ndarray  # index of the impact sample in the passage arrays
    impact_g: np.ndarray
    lateral_g: np.ndarray
    lateral_peak_g: np.ndarray  # signed a_y of largest |a_y| within LATERAL_WINDOW_S
    clipped: np.ndarray
    contact: list


def zone_windows(t_enter_s: np.ndarray, t_leave_s: np.ndarray, start_s: float, rate_hz: float, n_samples: int):
    """Sample index ranges [lo, hi] (inclusive) of each wheel's zone; coverage flags."""
    t_lo = np.minimum(t_enter_s, t_leave_s)
    t_hi = np.maximum(t_enter_s, t_leave_s)
    lo = np.ceil((t_lo - start_s) * rate_hz - 1e-9).astype(np.int64)
    hi = np.floor((t_hi - start_s) * rate_hz + 1e-9).astype(np.int64)
    covered = (lo >= 0) & (hi < n_samples) & (hi >= lo)
    return lo, hi, covered


def _gather(values: np.ndarray, lo: np.ndarray, length: int) -> np.ndarray:
    """Rows ``values[lo_k : lo_k + length]`` (k, length), the samples past the end
    repeating the last one; ``lo >= 0``. Rows are taken from a strided view of
    ``values`` (no index matrix)."""
    values = np.ascontiguousarray(values)
    short = int(np.maximum.reduce(lo)) + length - len(values) if len(lo) else 0
    if short > 0:
        values = np.concatenate([values, np.full(short, values[-1], dtype=values.dtype)])
    item = values.itemsize
    windows = np.ndarray((len(values) - length + 1, length), dtype=values.dtype, buffer=values, strides=(item, item))
    return windows[lo]


def extract_impacts(z_ms2: np.ndarray, y_ms2: np.ndarray, lo: np.ndarray, hi: np.ndarray, covered: np.ndarray,
                    rate_hz: float, range_g: float) -> Impacts:
    """Impact per wheel from the zone windows ``[lo, hi]`` (sample indices)."""
    n = len(lo)
    impact_g, lateral_g, lateral_peak_g, index, clipped = _unset_results(n)
    ok = covered.nonzero()[0]
    if len(ok):
        lo_ok, hi_ok = lo[ok], hi[ok]
        length = int(np.maximum.reduce(hi_ok - lo_ok)) + 1
        inside = np.arange(length)[None, :] <= (hi_ok - lo_ok)[:, None]
        abs_z = np.where(inside, np.abs(_gather(z_ms2, lo_ok, length)), -1.0)
        k = abs_z.argmax(axis=1)
        index[ok] = lo_ok + k
        impact_g[ok] = abs_z[np.arange(len(ok)), k] / G0_M_PER_S2
        lateral_g[ok] = y_ms2[index[ok]] / G0_M_PER_S2
        # Clipped: any vertical or lateral sample of the zone at or beyond the range
        # (float32 comparison so a sample written exactly at the range counts).
        limit = np.float32(range_g * G0_M_PER_S2) * np.float32(1 - 1e-6)
        clipped_z = np.logical_or.reduce(abs_z >= limit, axis=1)
        if max(float(np.maximum.reduce(y_ms2)), -float(np.minimum.reduce(y_ms2))) >= limit:  # rare: look at each zone's a_y
            abs_y = np.abs(_gather(y_ms2, lo_ok, length))
            clipped[ok] = clipped_z | np.logical_or.reduce((abs_y >= limit) & inside, axis=1)
        else:
            clipped[ok] = clipped_z
        half = max(1, int(round(LATERAL_WINDOW_S * rate_hz)))
        win_lo = np.maximum(index[ok] - half, 0)
        y_win = _gather(y_ms2, win_lo, 2 * half + 1)
        j = np.abs(y_win).argmax(axis=1)
        lateral_peak_g[ok] = y_win[np.arange(len(ok)), j] / G0_M_PER_S2
    # contact_class for every wheel at once (the same float64 comparisons); code 3 = not covered
    code = np.where(np.abs(lateral_peak_g) < np.abs(impact_g), 0, np.where(lateral_peak_g > 0, 1, 2))
    contact = _CONTACT_OR_NONE[np.where(covered, code, 3)].tolist()
    return Impacts(covered.copy(), index, impact_g, lateral_g, lateral_peak_g, clipped, contact)


def extract_impacts_many(jobs: list, rate_hz: float, range_g: float) -> list[Impacts]:
    """:func:`extract_impacts` of each job ``(z_ms2, y_ms2, lo, hi, covered)``, the
    same numbers, through :func:`extract_impacts_joined` on the jobs' samples end
    to end."""
    if not jobs:
        return []
    if any(len(z) != len(y) for z, y, *_ in jobs):
        return [extract_impacts(z, y, lo, hi, covered, rate_hz, range_g) for z, y, lo, hi, covered in jobs]
    sizes = [len(job[0]) for job in jobs]
    starts = np.cumsum([0] + sizes[:-1]).tolist()
    z_all = np.concatenate([job[0] for job in jobs] + [np.zeros(1, dtype=np.float32)])
    y_all = np.concatenate([job[1] for job in jobs] + [np.zeros(1, dtype=np.float32)])
    return extract_impacts_joined(z_all, y_all, starts, sizes, [job[2:] for job in jobs], rate_hz, range_g)


def extract_impacts_joined(z_all: np.ndarray, y_all: np.ndarray, starts: list[int], sizes: list[int], zones: list,
                           rate_hz: float, range_g: float) -> list[Impacts]:
    """:func:`impacts_joined` cut into one :class:`Impacts` per job (views)."""
    every = impacts_joined(z_all, y_all, starts, sizes, zones, rate_hz, range_g)
    out = []
    a = 0
    for zone in zones:
        b = a + len(zone[0])
        out.append(Impacts(every.valid[a:b], every.sample_index[a:b], every.impact_g[a:b], every.lateral_g[a:b],
                           every.lateral_peak_g[a:b], every.clipped[a:b], every.contact[a:b]))
        a = b
    return out


def impacts_joined(z_all: np.ndarray, y_all: np.ndarray, starts: list[int], sizes: list[int], zones: list,
                   rate_hz: float, range_g: float) -> Impacts:
    """:func:`extract_impacts` of several jobs in one set of array calls, the
    wheels of every job one after the other (``sample_index`` within its job): job ``j``
    is ``z_all[starts[j] : starts[j] + sizes[j]]`` (and ``y_all``) with zones
    ``zones[j] = (lo, hi, covered)``; samples after the last job may be anything
    finite. A passage has ~20 wheels, and per passage the ~40 array calls of
    :func:`extract_impacts` cost more than their work.

    Why the numbers are the same: a zone row is compared only where it lies
    inside its own zone (``inside``; every covered zone lies inside its job), so
    a longer common row length only adds masked columns (-1, below any |a_z|);
    the lateral window starts no earlier than its job's first sample and repeats
    the job's last sample past its end, as :func:`_gather` does for one job; and
    the a_y range check of a job whose samples all stay below the range finds
    nothing in its zones either.
    """
    counts = [len(zone[0]) for zone in zones]
    lo = np.concatenate([zone[0] for zone in zones])
    hi = np.concatenate([zone[1] for zone in zones])
    covered = np.concatenate([zone[2] for zone in zones])
    n = len(lo)
    impact_g, lateral_g, lateral_peak_g, index, clipped = _unset_results(n)
    ok = covered.nonzero()[0]
    if len(ok):
        base_ok = np.array(starts).repeat(counts)[ok]  # first sample of each covered wheel's job
        lo_ok, hi_ok = lo[ok] + base_ok, hi[ok] + base_ok
        width = hi_ok - lo_ok
        length = int(np.maximum.reduce(width)) + 1
        inside = np.arange(length)[None, :] <= width[:, None]
        abs_z = np.where(inside, np.abs(_gather(z_all, lo_ok, length)), -1.0)
        k = abs_z.argmax(axis=1)
        at = lo_ok + k
        index[ok] = at - base_ok
        rows = np.arange(len(ok))
        impact_g[ok] = abs_z[rows, k] / G0_M_PER_S2
        lateral_g[ok] = y_all[at] / G0_M_PER_S2
        limit = np.float32(range_g * G0_M_PER_S2) * np.float32(1 - 1e-6)
        clipped_z = np.logical_or.reduce(abs_z >= limit, axis=1)
        y_jobs = y_all[: starts[-1] + sizes[-1]]
        if max(float(np.maximum.reduce(y_jobs)), -float(np.minimum.reduce(y_jobs))) >= limit:
            abs_y = np.abs(_gather(y_all, lo_ok, length))
            clipped[ok] = clipped_z | np.logical_or.reduce((abs_y >= limit) & inside, axis=1)
        else:
            clipped[ok] = clipped_z
        half = max(1, int(round(LATERAL_WINDOW_S * rate_hz)))
        win_lo = np.maximum(at - half, base_ok)
        last = (base_ok + np.array(sizes).repeat(counts)[ok] - 1)[:, None]
        y_win = y_all[np.minimum(win_lo[:, None] + np.arange(2 * half + 1)[None, :], last)]
        j = np.abs(y_win).argmax(axis=1)
        lateral_peak_g[ok] = y_win[rows, j] / G0_M_PER_S2
    code = np.where(np.abs(lateral_peak_g) < np.abs(impact_g), 0, np.where(lateral_peak_g > 0, 1, 2))
    contact = _CONTACT_OR_NONE[np.where(covered, code, 3)].tolist()
    return Impacts(covered, index, impact_g, lateral_g, lateral_peak_g, clipped, contact)


def contact_class(impact_g: float, lateral_peak_g: float) -> str:
    """Seed 000 section 3.2, Figure 13: a regular contact is dominated by the
    vertical response; a flange contact by the lateral one, positive for the
    flange-nose and negative for the flange-wing contact. The seed writes its
    selection as |a_y| > |a_z|, which contradicts its own figure and text; we
    keep regular when |a_y| < |a_z| (docs/ingest.md)."""
    if abs(lateral_peak_g) < abs(impact_g):
        return "regular"
    return "flange_nose" if lateral_peak_g > 0 else "flange_wing"
