"""The model-form discrepancy the calibration leaves on the baseline, carried to the period under test.

No calibration makes one model form reproduce another's recordings
exactly: an independent simulator, or the crossing itself, differs from
the MBS in the response's shape (docs/diagnosis.md, "Another model form":
a misfit of 0.46 stays after calibrating the MBS on reduced-model
recordings). A mechanism is what changed since the healthy baseline, so the
diagnosis compares changes: what the calibrated model still misses on the
baseline (measured minus simulated, at the speeds of the period under
test), weighted by the share ``w`` of it that is model form rather than the
baseline's scatter (``shrinkage_weight``), is added to every simulated summary
of that period,

    history'(t) = s_theta(t) + w (m_baseline(t) - s_0(t))
    sqrt G'(f)  = sqrt G_theta(f) + w (sqrt G_m,baseline(f) - sqrt G_0(f))   (global and late spectra)
    x'(p)       = x_theta(p) + w (Q_m,baseline(p) - Q_0(p))      (impact locations, by quantile p)

(``s_0``, ``G_0``, ``Q_0``: the calibrated model without an effect; an
additive model discrepancy, on the amplitude spectra for the wavelet
spectra, which the metric compares as amplitudes: a ratio of powers would
blow up wherever the model has next to no power, past the sensor's cut-off,
and multiply any small change there). With w = 1 and no effect the corrected
simulation is the measured baseline, so ``fit.before`` measures how far the
period under test moved from the baseline, and an effect earns its place by
making the model move the same way. The baseline's own sampling scatter now
enters the comparison: the noise floor adds w^2 times the baseline's
(``matched_noise_floor``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .metric import Summary, group_means, split_half_noise_floor, wheel_spectra
from .responses import ResponseSet

QUANTILE_LEVELS = np.linspace(0.02, 0.98, 49)
MIN_MATCHED_WHEELS = 8


def matched_selections(speed_kmh: np.ndarray, group_speeds_kmh: list) -> list:
    """Per speed group of the period under test, the baseline wheels nearest its median speed (km/h):
    an equal share of the baseline each (at least MIN_MATCHED_WHEELS), so a group outside the
    baseline's speed range takes its fastest or slowest wheels rather than none."""
    speed = np.asarray(speed_kmh, float)
    n_groups = max(1, sum(np.isfinite(v) for v in group_speeds_kmh))
    k = min(speed.size, max(MIN_MATCHED_WHEELS, speed.size // n_groups))
    selections = []
    for v in group_speeds_kmh:
        sel = np.zeros(speed.size, bool)
        if np.isfinite(v):
            sel[np.argsort(np.abs(speed - v), kind="stable")[:k]] = True
        selections.append(sel)
    return selections


def matched_summary(baseline: ResponseSet, like: Summary) -> Summary:
    """The baseline summarised on the speed groups of ``like`` (a summary of the period under test)."""
    wheels = wheel_spectra(baseline, like.frequencies_hz)
    selections = matched_selections(baseline.speed_kmh, like.speed_kmh)
    means, spectra, late = group_means(wheels, selections)
    speeds = [float(np.median(baseline.speed_kmh[s])) if s.any() else float("nan") for s in selections]
    return Summary(like.edges, like.weights, means, spectra, late, baseline.impact_x_m.copy(), speeds,
                   like.frequencies_hz)


def _quantiles(x: np.ndarray) -> np.ndarray:
    return np.quantile(np.asarray(x, float), QUANTILE_LEVELS)


def _amplitude_difference(measured: np.ndarray, simulated: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(measured, 0.0)) - np.sqrt(np.maximum(simulated, 0.0))


def _shifted_power(simulated: np.ndarray, amplitude_shift: np.ndarray) -> np.ndarray:
    return np.maximum(np.sqrt(np.maximum(simulated, 0.0)) + amplitude_shift, 0.0) ** 2


@dataclass
class BaselineDiscrepancy:
    """Measured baseline minus calibrated simulation, per speed group of the period under test."""

    history_g: list          # per group, (n_window,), g
    gws_amplitude: list      # per group, (n_freq,): sqrt of the wavelet power, g
    late_amplitude: list     # per group, (n_freq,)
    x_shift_m: np.ndarray    # at QUANTILE_LEVELS, m
    weight: float = 1.0      # the share of the measured difference carried (shrinkage_weight)

    @classmethod
    def between(cls, measured_baseline: Summary, simulated: Summary, weight: float = 1.0) -> "BaselineDiscrepancy":
        """``weight`` x (``measured_baseline`` (matched_summary) - the calibrated model's ``simulated``
        summary on the same groups)."""
        return cls([weight * (m - s) for m, s in zip(measured_baseline.mean_history_g, simulated.mean_history_g)],
                   [weight * _amplitude_difference(m, s) for m, s in zip(measured_baseline.mean_gws, simulated.mean_gws)],
                   [weight * _amplitude_difference(m, s)
                    for m, s in zip(measured_baseline.mean_gws_late, simulated.mean_gws_late)],
                   weight * (_quantiles(measured_baseline.impact_x_m) - _quantiles(simulated.impact_x_m)), float(weight))

    def apply(self, simulated: Summary) -> Summary:
        x = np.asarray(simulated.impact_x_m, float)
        # each simulated wheel moves by the shift at its own quantile
        levels = (np.argsort(np.argsort(x, kind="stable"), kind="stable") + 0.5) / max(x.size, 1)
        shifted_x = x + np.interp(levels, QUANTILE_LEVELS, self.x_shift_m)
        return replace(simulated,
                       mean_history_g=[s + d for s, d in zip(simulated.mean_history_g, self.history_g)],
                       mean_gws=[_shifted_power(s, d) for s, d in zip(simulated.mean_gws, self.gws_amplitude)],
                       mean_gws_late=[_shifted_power(s, d) for s, d in zip(simulated.mean_gws_late, self.late_amplitude)],
                       impact_x_m=shifted_x)

    def to_dict(self) -> dict:
        return {"weight": self.weight, "history_rms_g": [float(np.sqrt(np.mean(h ** 2))) for h in self.history_g],
                "impact_x_shift_median_m": float(np.interp(0.5, QUANTILE_LEVELS, self.x_shift_m))}


def shrinkage_weight(calibration_residual: float, baseline_noise_floor: float) -> float:
    """The share of the baseline's measured-minus-simulated difference that is model form, not scatter.

    The calibration's residual on the baseline is the model-form difference plus the baseline's own
    sampling scatter (about one noise floor: the misfit a set's mean has about an exact model). Carrying
    the whole difference would add that scatter to every comparison; carrying
    ``1 - noise_floor / residual`` of it (a James-Stein-like shrinkage) carries the model form where it
    dominates (residual >> noise: weight near 1) and little of the scatter where the model already
    reproduces the baseline (residual near the noise: weight near 0)."""
    if calibration_residual <= 0:
        return 0.0
    return float(np.clip(1.0 - baseline_noise_floor / calibration_residual, 0.0, 1.0))


def matched_noise_floor(baseline: ResponseSet, like: Summary, n_splits: int = 16, seed: int = 1) -> float:
    """The misfit the baseline's own wheel-to-wheel scatter adds through the discrepancy: the split-half
    noise floor of the baseline, each half summarised on ``like``'s groups (matched_summary)."""
    return split_half_noise_floor(baseline, like.edges, n_splits, seed,
                                  summarise_half=lambda half: matched_summary(half, like))
