"""What the measured change alone says of each mechanism's signature, before any model run
(diagnosis.md ``screening``; docs/diagnosis.md, "Screening").

A mechanism whose signature is absent may not be named. The signatures (seed 002 sections 3-4, seed 000
section 3.2):

* ``hanging_sleeper``: the low band changes (15-80 Hz: the track's first characteristic frequency, the
  sleepers on the ballast, seed 002 Fig. 9);
* ``rail_pad_degradation``: the rail-on-pad band changes (150-700 Hz: the third characteristic frequency,
  seed 002 Fig. 10);
* ``wheelset_flexibility``: the band around the wheelset's bending modes changes (60-250 Hz: seed 002 puts
  them at 100-120 Hz; the band reaches both sides of them, since a mode of another wheelset lies elsewhere)
  and the change does not move with speed;
* ``contact_plasticity``: high-frequency content is lost (700-1500 Hz, seed 002 Fig. 11b);
* ``surface_irregularity``: the period under test holds a component whose frequency scales with its speed,
  f = v / lambda (a speed scan, ``speed_scan``), which needs speeds that spread;
* ``rail_geometry_wear``: the impacts move (median location) or grow;
* ``lateral_wheel_spread``: the impact locations spread more or less.

A band "changes" when at least two neighbouring frequencies of the pooled spectral change lie SIGNIFICANT_Z
standard errors off zero and by at least MIN_CHANGE_DB (an engineering floor: a change smaller than the
wavelet spectrum's repeatability between recordings of one crossing is no signature, however many wheels
make it significant).
"""

from __future__ import annotations

import numpy as np

from .change import FREQUENCIES_HZ, Change
from .responses import ResponseSet, bin_index
from .spectra import wavelet_power

SIGNIFICANT_Z = 3.0
MIN_CHANGE_DB = 1.0
MIN_LOCATION_MM = 3.0        # the inductive sensors' location accuracy is ~1-2 mm (docs/ingest.md)
MIN_IMPACT_DB = 0.5          # ~6 % of the impact

BANDS_HZ = {
    "hanging_sleeper": (15.0, 80.0),
    "rail_pad_degradation": (150.0, 700.0),
    "wheelset_flexibility": (60.0, 250.0),
    "contact_plasticity": (700.0, 1500.0),
}

# the speed scan (surface irregularity)
SCAN_FREQUENCIES_HZ = np.geomspace(100.0, 1200.0, 60)
SCAN_WAVELENGTHS_M = np.geomspace(0.03, 0.5, 80)
SCAN_WINDOW_S = (0.003, 0.035)      # after the impact: the wheel rolls over the nose beyond it
MIN_SPEED_RATIO = 1.15              # p90 / p10 of the speeds: below it, f = v / lambda cannot be told from f fixed
PERMUTATIONS = 200
MAX_P_VALUE = 0.01


def _band_runs(d: np.ndarray, s: np.ndarray, band, sign: int = 0):
    """Frequencies of the band whose change is significant (both tests of the module docstring)."""
    in_band = (FREQUENCIES_HZ >= band[0]) & (FREQUENCIES_HZ <= band[1])
    z = d / np.maximum(s, 1e-9)
    hit = in_band & (np.abs(z) >= SIGNIFICANT_Z) & (np.abs(d) >= MIN_CHANGE_DB)
    if sign:
        hit &= np.sign(d) == sign
    pairs = hit[1:] & hit[:-1]
    return hit, bool(pairs.any())


def band_signature(change: Change, band, sign: int = 0, what: str = "changes") -> dict:
    d, s = change.pooled("gws")
    hit, present = _band_runs(d, s, band, sign)
    if present:
        k = int(np.argmax(np.where(hit, np.abs(d), -1)))
        why = (f"the {band[0]:.0f}-{band[1]:.0f} Hz band {what}: {d[k]:+.1f} dB at {FREQUENCIES_HZ[k]:.0f} Hz "
               f"({abs(d[k]) / max(s[k], 1e-9):.0f} standard errors)")
    else:
        why = f"no significant change in {band[0]:.0f}-{band[1]:.0f} Hz"
    return {"present": present, "why": why,
            "band_hz": list(band), "largest_change_db": float(np.max(np.abs(d[(FREQUENCIES_HZ >= band[0]) & (FREQUENCIES_HZ <= band[1])])))}


def _late_spectra(responses: ResponseSet) -> np.ndarray:
    t = responses.time_s()
    late = (t >= SCAN_WINDOW_S[0]) & (t <= SCAN_WINDOW_S[1])
    power = wavelet_power(responses.histories_g, responses.sample_rate_hz, SCAN_FREQUENCIES_HZ)[:, :, late].mean(-1)
    # shape only (a faster wheel is louder everywhere), and linear: in dB a component adds least where a fixed
    # mode is strong, which would push its apparent frequency away from the mode
    return power / (power.mean(axis=1, keepdims=True) + 1e-300)


def _scan(residual_db: np.ndarray, speed_m_s: np.ndarray) -> np.ndarray:
    """E(lambda): the mean over wheels of each wheel's spectral residual at f = v / lambda (a share of the
    wheel's mean wavelet power)."""
    log_f = np.log(SCAN_FREQUENCIES_HZ)
    target = np.log(speed_m_s[:, None] / SCAN_WAVELENGTHS_M[None, :])          # (n, n_lambda)
    values = np.full(target.shape, np.nan)
    for i in range(speed_m_s.size):
        values[i] = np.interp(target[i], log_f, residual_db[i], left=np.nan, right=np.nan)
    # only wavelengths every wheel reads inside the scanned band: a partial average is biased to some speeds
    complete = ~np.isnan(values).any(axis=0)
    mean = np.full(SCAN_WAVELENGTHS_M.size, np.nan)
    mean[complete] = values[:, complete].mean(axis=0)
    return mean


def _fixed_and_scaled(shape_db: np.ndarray, speed_m_s: np.ndarray, iterations: int = 4):
    """Split the wheels' spectral shapes into a part fixed in frequency A(f) and a part fixed in wavelength
    B(lambda) by backfitting (alternating means): the mean shape alone would hold part of a scaled component
    and bias its wavelength. Returns (residual of each wheel after A, B on SCAN_WAVELENGTHS_M)."""
    fixed = shape_db.mean(axis=0)
    log_f, log_l = np.log(SCAN_FREQUENCIES_HZ), np.log(SCAN_WAVELENGTHS_M)
    for _ in range(iterations):
        scaled = _scan(shape_db - fixed, speed_m_s)
        known = np.isfinite(scaled)
        if not known.any():
            break
        at_wheel = np.array([np.interp(np.log(v) - log_f, log_l[known], scaled[known], left=0.0, right=0.0)
                             for v in speed_m_s])
        fixed = (shape_db - at_wheel).mean(axis=0)
    return shape_db - fixed, _scan(shape_db - fixed, speed_m_s)


def speed_scan(under_test: ResponseSet, baseline: ResponseSet | None = None) -> dict:
    """Is there a component whose frequency scales with speed in the period under test?

    Each wheel's late spectrum (SCAN_WINDOW_S after the impact, shape only) minus the period's mean shape is
    read at f = v / lambda for every trial wavelength and averaged over the wheels: a fixed wavelength lines up
    across speeds there, a structural mode (fixed f) does not. Its significance: the same scan with the speeds
    shuffled among the wheels (PERMUTATIONS times, fixed seed); ``p_value`` is the share of shuffles whose
    largest E reaches the observed one. Needs speeds spreading at least MIN_SPEED_RATIO (p90 / p10).
    """
    speed = np.asarray(under_test.speed_kmh, float)
    ratio = float(np.percentile(speed, 90) / max(np.percentile(speed, 10), 1e-9))
    if ratio < MIN_SPEED_RATIO or under_test.n_wheels < 16:
        return {"present": False, "testable": False,
                "why": f"not testable: the speeds under test spread {100 * (ratio - 1):.0f} % (p90/p10), "
                       f"a fixed wavelength needs {100 * (MIN_SPEED_RATIO - 1):.0f} % to be told from a fixed frequency"}
    shape = _late_spectra(under_test)
    v = speed / 3.6
    residual, scan = _fixed_and_scaled(shape, v)
    k = int(np.nanargmax(scan))
    observed = float(scan[k])
    rng = np.random.default_rng(20261220)
    null = np.array([np.nanmax(_scan(residual, rng.permutation(v))) for _ in range(PERMUTATIONS)])
    p_value = float((1 + np.sum(null >= observed)) / (1 + PERMUTATIONS))
    wavelength = _refined_peak(scan, k)
    edges = np.quantile(speed, [0, 1 / 3, 2 / 3, 1])
    groups = bin_index(speed, edges)
    speeds_kmh = [float(np.median(speed[groups == b])) for b in range(3) if np.any(groups == b)]
    peaks, exponent = _peaks_per_group(residual, speed, groups, wavelength)
    new = True
    if baseline is not None and baseline.n_wheels >= 16:
        # the same wavelength must not already stand out in the baseline (read at the baseline's own speeds)
        base_shape = _late_spectra(baseline)
        base_scan = _scan(base_shape - base_shape.mean(axis=0), np.asarray(baseline.speed_kmh, float) / 3.6)
        new = not (np.isfinite(base_scan[k]) and base_scan[k] >= 0.5 * observed)
    present = p_value <= MAX_P_VALUE and new
    why = (f"peak moving with speed: lambda = {wavelength:.3f} m, E = {observed:.2f}, p = {p_value:.3f} "
           f"over {PERMUTATIONS} speed shuffles" if present else
           f"no component moving with speed (best lambda {wavelength:.3f} m, E = {observed:.2f}, p = {p_value:.3f}"
           f"{'' if new else ', already in the baseline'})")
    return {"present": present, "testable": True, "why": why, "p_value": p_value, "scan_excess": observed,
            "peaks": [{"frequency_hz": [round(f, 1) for f in peaks], "speed_kmh": [round(s, 1) for s in speeds_kmh],
                       "wavelength_m": round(wavelength, 4), "speed_exponent": None if exponent is None else round(exponent, 2)}]}


def _refined_peak(scan: np.ndarray, k: int) -> float:
    """The wavelength of the scan's peak, refined between grid points by a parabola in log wavelength (m)."""
    log_l = np.log(SCAN_WAVELENGTHS_M)
    if 0 < k < scan.size - 1 and np.all(np.isfinite(scan[k - 1:k + 2])):
        a, b, c = scan[k - 1:k + 2]
        denominator = a - 2 * b + c
        if denominator < 0:
            offset = 0.5 * (a - c) / denominator
            return float(np.exp(log_l[k] + np.clip(offset, -0.5, 0.5) * (log_l[k + 1] - log_l[k])))
    return float(SCAN_WAVELENGTHS_M[k])


def _peaks_per_group(residual, speed_kmh, groups, wavelength_m):
    """Per speed group, the largest residual within 25 % of v / lambda, and the exponent of f against v."""
    peaks, speeds = [], []
    for b in np.unique(groups):
        sel = groups == b
        v = float(np.median(speed_kmh[sel])) / 3.6
        mean = residual[sel].mean(axis=0)
        near = np.abs(np.log(SCAN_FREQUENCIES_HZ * wavelength_m / v)) <= np.log(1.25)
        if not near.any():
            continue
        k = int(np.argmax(np.where(near, mean, -np.inf)))
        peaks.append(float(SCAN_FREQUENCIES_HZ[k]))
        speeds.append(v)
    exponent = None
    if len(peaks) >= 2 and np.ptp(np.log(speeds)) > 0:
        exponent = float(np.polyfit(np.log(speeds), np.log(peaks), 1)[0])
    return peaks, exponent


def location_signatures(change: Change) -> dict:
    d, s = change.pooled("location")
    di, si = change.pooled("impact")
    shift, spread = float(d[0]), float(d[1])
    moved = abs(shift) >= MIN_LOCATION_MM and abs(shift) >= SIGNIFICANT_Z * s[0]
    grew = di[0] >= MIN_IMPACT_DB and di[0] >= SIGNIFICANT_Z * si[0]
    spread_changed = abs(spread) >= MIN_LOCATION_MM and abs(spread) >= SIGNIFICANT_Z * s[1]
    return {
        "rail_geometry_wear": {"present": bool(moved or grew),
                               "why": (f"impacts moved {shift:+.0f} mm ({abs(shift) / s[0]:.1f} se), "
                                       f"impact {di[0]:+.1f} dB ({di[0] / si[0]:.1f} se)"),
                               "location_shift_mm": shift, "impact_change_db": float(di[0])},
        "lateral_wheel_spread": {"present": bool(spread_changed),
                                 "why": f"impact-location spread changed {spread:+.0f} mm ({abs(spread) / s[1]:.1f} se)",
                                 "spread_change_mm": spread},
    }


def screen(change: Change, baseline: ResponseSet, under_test: ResponseSet) -> dict:
    """Every mechanism's signature in the measured change: {mechanism: {"present", "why", ...}}."""
    out = {
        "hanging_sleeper": band_signature(change, BANDS_HZ["hanging_sleeper"]),
        "rail_pad_degradation": band_signature(change, BANDS_HZ["rail_pad_degradation"]),
        "wheelset_flexibility": band_signature(change, BANDS_HZ["wheelset_flexibility"]),
        "contact_plasticity": band_signature(change, BANDS_HZ["contact_plasticity"], sign=-1, what="loses content"),
        "surface_irregularity": speed_scan(under_test, baseline),
    }
    irregularity = out["surface_irregularity"]
    if out["wheelset_flexibility"]["present"] and irregularity["present"]:
        # a component that moves with speed explains a change there; the bending mode's does not move
        f = irregularity["peaks"][0]["frequency_hz"]
        lo, hi = BANDS_HZ["wheelset_flexibility"]
        if f and all(lo <= x <= hi for x in f):
            out["wheelset_flexibility"] = {**out["wheelset_flexibility"], "present": False,
                                           "why": "the change in 60-250 Hz moves with speed (surface irregularity)"}
    out.update(location_signatures(change))
    return out
