"""The misfit between measured and simulated impact-aligned responses (docs/diagnosis.md, "The metric").

``aligned_response_misfit`` (name reported in ``fit.metric``)::

    misfit = sum_b w_b * (0.4 * E_time_b + 0.4 * E_gws_b) + 0.2 * E_x

per speed group ``b`` (weights w_b = share of measured wheels):

* ``E_time_b = sum_t (m_b(t) - s_b(t))^2 / sum_t m_b(t)^2``: the mean
  impact-aligned history, measured ``m`` against simulated ``s`` (g),
  normalised by the measured energy;
* ``E_gws_b = (D(G_m, G_s) + D(L_m, L_s)) / 2`` with
  ``D(a, b) = sum_f (sqrt(a(f)) - sqrt(b(f)))^2 / sum_f a(f)``: the mean
  global wavelet spectrum G (Morlet, log-spaced frequencies, averaged over
  the whole window) and the mean late spectrum L (wavelet power averaged
  from LATE_START_S after the impact on), each as an amplitude spectrum
  normalised by the measured power, so a wrong gain, a missing peak or
  missing high-frequency content all count, and what rings on after the
  impact (a bending mode, an irregularity, a second impact) is not
  drowned by the impact's own broadband power;
* ``E_x = ln(1 + (W1 / 0.025 m)^2)``: the Wasserstein distance between the
  measured and simulated impact-location distributions (their core wheels), so the location
  and spread of the impacts (fatigue area, seed 000 Fig. 17) count too;
  quadratic for small distances, growing slowly (but still growing, so a
  fit far off still knows its way) for large ones.

The means of the histories and spectra are taken over the *core* wheels
(``core_wheels``): those whose impact lies within CORE_SPREAD robust
standard deviations (IQR / 1.349, over the impacts on one side of the crossing, ``impact_side``: nose or wing
knuckle, ``robust_centre_sigma``) of the median impact location. A wheel
far off the lateral mean meets the wing rail's knuckle or the nose tip
first and takes a hit of several times the typical one at another place
(a few per cent of the wheels on the MBS crossing: 90-170 g at x < 0.13 m
against 15-40 g at 0.15-0.27 m); a handful of them would otherwise decide
the mean of a few dozen wheels, so its sampling scatter swamps the
mechanism's signature (seed 000 section 3.2 likewise reads the fatigue
area from "the majority of the wheel impacts").

0 is a perfect match; a simulation that is zero everywhere scores 0.8 plus
the location term. Lower is better.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import wasserstein_distance

from .responses import ResponseSet, bin_index
from .spectra import wavelet_power

METRIC_NAME = "aligned_response_misfit"
WEIGHT_TIME = 0.4
WEIGHT_GWS = 0.4
WEIGHT_LOCATION = 0.2
LOCATION_SCALE_M = 0.025
LATE_START_S = 0.008
FREQUENCIES_HZ = np.geomspace(10.0, 1000.0, 36)
CORE_SPREAD = 3.0


# There is no nose before the theoretical point: an impact this far before it (m) is a hit on the wing rail
# at its knuckle (trailing wheels far off the lateral mean: -0.43 to -0.31 m; facing ones: -0.29 to -0.26 m),
# not the nose's. Between the two places no wheel takes its largest hit (none at -0.31 to +0.03 m on the
# trailing baseline), so a fixed boundary splits them where a gap between sorted impacts does not: the
# facing irregularity's halves open gaps of 0.32 m along the nose, the trailing knuckle lies 0.34 m off.
NOSE_SIDE_START_X_M = -0.1


# The nose is where a crossing takes its impacts and fatigues (seed 000 section 3.2): its side counts whenever
# it holds at least this share of the wheels, however many far-off wheels hit the wing's knuckle harder.
NOSE_SIDE_MIN_SHARE = 0.25


def impact_side(x) -> np.ndarray:
    """Mask of the impacts on the side of the crossing the comparison is made on: the nose's
    (x >= NOSE_SIDE_START_X_M) when it holds at least NOSE_SIDE_MIN_SHARE of the wheels, else the wing
    knuckle's."""
    x = np.asarray(x, float)
    nose = x >= NOSE_SIDE_START_X_M
    return nose if nose.mean() >= NOSE_SIDE_MIN_SHARE or not (~nose).any() else ~nose


def robust_centre_sigma(x) -> tuple[float, float]:
    """(median, IQR / 1.349) of the impact locations on the side of the crossing the comparison is made on
    (``impact_side``: the nose's unless it holds fewer than a quarter of the wheels), m.

    On a trailing crossing a quarter to a half of the wheels (those far off the lateral mean) take their
    largest hit at the wing rail's knuckle, 0.3-0.45 m before the theoretical point: an interquartile range
    over all of them spans both places. Taking the side of the median instead flips the whole comparison to
    the knuckle when a change (a softer contact, a weaker nose impact) moves a few more wheels' largest hit
    there, and the split halves of such a period then disagree on the side (a noise floor of 0.57 on the
    trailing plasticity period). Impacts spread along an irregularity or a worn length lie on the nose's
    side and still count with their spread.
    """
    x = np.asarray(x, float)
    side = impact_side(x)
    if side.any():
        x = x[side]
    q25, q50, q75 = np.percentile(x, [25, 50, 75])
    return float(q50), float((q75 - q25) / 1.349)


def core_wheels(impact_x_m: np.ndarray) -> np.ndarray:
    """Mask of the wheels whose impact lies within CORE_SPREAD robust standard deviations of the median
    (on the side of the crossing ``impact_side`` takes, ``robust_centre_sigma``)."""
    x = np.asarray(impact_x_m, float)
    centre, sigma = robust_centre_sigma(x)
    sigma = max(sigma, 0.002)   # 2 mm: the sensors' timing scatter (ingest accuracy)
    return np.abs(x - centre) <= CORE_SPREAD * sigma


@dataclass
class Summary:
    """Per-speed-group means a misfit is computed from (cached for the measured side)."""

    edges: np.ndarray
    weights: np.ndarray                  # share of wheels per group
    mean_history_g: list                 # per group (n_window,)
    mean_gws: list                       # per group (n_freq,), whole window
    mean_gws_late: list                  # per group (n_freq,), from LATE_START_S after the impact
    impact_x_m: np.ndarray
    speed_kmh: list                      # per group median speed
    frequencies_hz: np.ndarray


@dataclass
class WheelSpectra:
    """Per wheel: the history at the period's median RMS (g), its global and late wavelet spectra, and
    whether it is a core wheel (``core_wheels``): what the group means of a Summary average."""

    histories_g: np.ndarray
    gws: np.ndarray
    gws_late: np.ndarray
    core: np.ndarray


def wheel_spectra(responses: ResponseSet, frequencies_hz=FREQUENCIES_HZ) -> WheelSpectra:
    core = core_wheels(responses.impact_x_m)
    # each wheel's history at the period's median RMS: every wheel's shape counts alike, while the level
    # (the median) scales with the sensor gain as the raw histories do
    rms = np.sqrt(np.mean(responses.histories_g ** 2, axis=1))
    scale = np.median(rms[core]) / np.maximum(rms, 1e-12)
    histories = responses.histories_g * scale[:, None]
    power = wavelet_power(histories, responses.sample_rate_hz, frequencies_hz)
    late_start = responses.pre_impact_samples + int(round(LATE_START_S * responses.sample_rate_hz))
    return WheelSpectra(histories, power.mean(axis=-1), power[..., late_start:].mean(axis=-1), core)


def group_means(wheels: WheelSpectra, selections: list) -> tuple[list, list, list]:
    """(mean histories, mean spectra, mean late spectra) over each selection's core wheels (zeros if none)."""
    means, spectra, late = [], [], []
    for selection in selections:
        sel = selection & wheels.core
        if sel.any():
            means.append(wheels.histories_g[sel].mean(axis=0))
            spectra.append(wheels.gws[sel].mean(axis=0))
            late.append(wheels.gws_late[sel].mean(axis=0))
        else:
            means.append(np.zeros(wheels.histories_g.shape[1]))
            spectra.append(np.zeros(wheels.gws.shape[1]))
            late.append(np.zeros(wheels.gws.shape[1]))
    return means, spectra, late


def summarise(responses: ResponseSet, edges: np.ndarray, frequencies_hz=FREQUENCIES_HZ) -> Summary:
    groups = bin_index(responses.speed_kmh, edges)
    wheels = wheel_spectra(responses, frequencies_hz)
    selections = [groups == b for b in range(len(edges) - 1)]
    means, spectra, late = group_means(wheels, selections)
    weights = [float(sel.mean()) for sel in selections]
    speeds = [float(np.median(responses.speed_kmh[sel & wheels.core])) if (sel & wheels.core).any() else float("nan")
              for sel in selections]
    return Summary(edges, np.asarray(weights), means, spectra, late, responses.impact_x_m.copy(), speeds,
                   np.asarray(frequencies_hz))


def _central(x: np.ndarray) -> np.ndarray:
    """The core impact locations (core_wheels): a few wheels whose largest peak is a second impact or a
    knuckle hit far from the nose are not the fatigue area (seed 000 section 3.2.2 takes "the majority of
    the impacts")."""
    return x[core_wheels(x)]


def _spectral_distance(measured: np.ndarray, simulated: np.ndarray) -> float:
    return float(np.sum((np.sqrt(measured) - np.sqrt(simulated)) ** 2) / max(np.sum(measured), 1e-300))


@dataclass
class MisfitParts:
    total: float
    time: float
    gws: float
    location: float

    def as_dict(self) -> dict:
        return {"total": self.total, "time": self.time, "gws": self.gws, "location": self.location}


def misfit_parts(measured: Summary, simulated: Summary) -> MisfitParts:
    e_time = e_gws = 0.0
    for b, w in enumerate(measured.weights):
        if w == 0:
            continue
        m, s = measured.mean_history_g[b], simulated.mean_history_g[b]
        e_time += w * float(np.sum((m - s) ** 2) / max(np.sum(m ** 2), 1e-300))
        e_gws += w * 0.5 * (_spectral_distance(measured.mean_gws[b], simulated.mean_gws[b])
                            + _spectral_distance(measured.mean_gws_late[b], simulated.mean_gws_late[b]))
    w1 = wasserstein_distance(_central(measured.impact_x_m), _central(simulated.impact_x_m))
    e_x = float(np.log1p((w1 / LOCATION_SCALE_M) ** 2))
    total = WEIGHT_TIME * e_time + WEIGHT_GWS * e_gws + WEIGHT_LOCATION * e_x
    return MisfitParts(total, e_time, e_gws, e_x)


def misfit(measured: Summary, simulated: Summary) -> float:
    return misfit_parts(measured, simulated).total


def split_half_noise_floor(responses: ResponseSet, edges: np.ndarray, n_splits: int = 16, seed: int = 0,
                           summarise_half=None) -> float:
    """The misfit that wheel-to-wheel scatter alone gives the full recordings against an exact model.

    Measured as the misfit between two random halves of the recordings
    (median over splits) divided by 4: each half's mean carries twice the
    scatter variance of the full set's, so the two halves differ by four
    times the variance the full set has about the exact model, and the
    misfit is quadratic in that difference. ``summarise_half`` (ResponseSet
    -> Summary) replaces ``summarise(half, edges)``, e.g. to summarise on
    another period's speed groups (discrepancy.matched_noise_floor).
    """
    summarise_half = summarise_half or (lambda half: summarise(half, edges))
    rng = np.random.default_rng(seed)
    values = []
    n = responses.n_wheels
    for _ in range(n_splits):
        order = rng.permutation(n)
        a, b = order[: n // 2], order[n // 2:]
        values.append(misfit(summarise_half(responses.subset(a)), summarise_half(responses.subset(b))))
    return float(np.median(values)) / 4.0
