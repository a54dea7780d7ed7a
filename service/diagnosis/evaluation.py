"""Simulating a measured response set's wheels and scoring the result.

The simulated wheels mirror the measured ones: per speed group, ten wheels
at that group's median speed (one batch of the MBS solver), with stratified
standard-normal lateral draws (fixed, common to every evaluation, so the misfit is a
smooth, deterministic function of the parameters: common random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import norm

from .metric import FREQUENCIES_HZ, Summary, misfit_parts, summarise
from . import mbs_model, model
from .model import EffectSettings, WheelCases
from .responses import ResponseSet, bin_index, speed_bin_edges


# forward models by name (an Evaluator crosses process boundaries, a module does not pickle):
# "mbs" is the diagnosis' model; "reduced" is the second model form of the robustness checks
FORWARD_MODELS = {"mbs": mbs_model, "reduced": model}


def design_cases(measured: ResponseSet, edges: np.ndarray, wheels_per_group: int) -> WheelCases:
    """Per speed group, ``wheels_per_group`` wheels at the group's median speed (one solver batch) with
    stratified lateral draws."""
    groups = bin_index(measured.speed_kmh, edges)
    quantiles = (np.arange(wheels_per_group) + 0.5) / wheels_per_group
    lateral = norm.ppf(quantiles)
    # pair speeds and lateral draws without correlation: a fixed derangement
    order = np.roll(np.argsort(np.sin(np.arange(wheels_per_group) * 2.399963)), 1)
    speeds, draws = [], []
    for b in range(len(edges) - 1):
        sel = groups == b
        if not sel.any():
            continue
        speeds.append(np.full(wheels_per_group, float(np.median(measured.speed_kmh[sel]))))
        draws.append(lateral[order])
    return WheelCases(np.concatenate(speeds), np.concatenate(draws), measured.direction, measured.sensor_x_m)


@dataclass
class Evaluator:
    """Scores a (parameters, effect) pair against one measured response set."""

    measured: ResponseSet
    edges: np.ndarray
    cases: WheelCases
    measured_summary: Summary
    window_s: tuple
    n_evaluations: int = 0
    forward: str = "mbs"    # FORWARD_MODELS key: ``simulate(cases, parameters, effect, sample_rate_hz, window_s)``
    # discrepancy.BaselineDiscrepancy: what the calibrated model misses on the baseline, added to every
    # simulated summary (None: the simulation is compared as it is, as in the calibration itself)
    discrepancy: object | None = None

    @classmethod
    def for_measured(cls, measured: ResponseSet, wheels_per_group: int = 10, max_groups: int = 3,
                     forward: str = "mbs") -> "Evaluator":
        edges = speed_bin_edges(measured.speed_kmh, max_bins=max_groups)
        window_s = (float(measured.time_s()[0]), float(measured.time_s()[-1]) + 1.0 / measured.sample_rate_hz)
        if len(edges) == 2:
            wheels_per_group = 2 * wheels_per_group
        return cls(measured, edges, design_cases(measured, edges, wheels_per_group), summarise(measured, edges), window_s,
                   forward=forward)

    def simulate(self, parameters, effect: EffectSettings = EffectSettings()) -> ResponseSet:
        self.n_evaluations += 1
        out = FORWARD_MODELS[self.forward].simulate(self.cases, parameters, effect,
                                                    sample_rate_hz=self.measured.sample_rate_hz, window_s=self.window_s)
        histories = out.histories_g[:, : self.measured.histories_g.shape[1]]
        return ResponseSet(histories, out.impact_x_m, out.impact_g, out.speed_kmh, self.measured.sample_rate_hz,
                           self.measured.pre_impact_samples, self.measured.direction, self.measured.crossing_id,
                           self.measured.sensor_x_m)

    def summary(self, simulated: ResponseSet) -> Summary:
        summary = summarise(simulated, self.edges, FREQUENCIES_HZ)
        return self.discrepancy.apply(summary) if self.discrepancy is not None else summary

    def misfit_parts(self, parameters, effect=EffectSettings()):
        return misfit_parts(self.measured_summary, self.summary(self.simulate(parameters, effect)))

    def misfit(self, parameters, effect=EffectSettings()) -> float:
        return self.misfit_parts(parameters, effect).total

    def best_gain(self, parameters, effect=EffectSettings(), bounds=(0.02, 5.0)) -> tuple[float, float]:
        """(misfit, gain factor) with the sensor gain profiled out.

        The gain scales the simulated history linearly and its wavelet
        power quadratically, so the best factor is found on the summary of
        one simulation without simulating again.
        """
        simulated = self.summary(self.simulate(parameters, effect))

        def scaled(factor):
            return Summary(simulated.edges, simulated.weights, [h * factor for h in simulated.mean_history_g],
                           [g * factor ** 2 for g in simulated.mean_gws], [g * factor ** 2 for g in simulated.mean_gws_late],
                           simulated.impact_x_m, simulated.speed_kmh,
                           simulated.frequencies_hz)

        result = minimize_scalar(lambda lf: misfit_parts(self.measured_summary, scaled(np.exp(lf))).total,
                                 bounds=(np.log(bounds[0] / parameters.sensor_gain), np.log(bounds[1] / parameters.sensor_gain)),
                                 method="bounded", options={"xatol": 1e-3})
        return float(result.fun), float(np.exp(result.x))
