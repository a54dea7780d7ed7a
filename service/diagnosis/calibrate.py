"""Calibration on a baseline (healthy) period: seed 002 section 4, "parametric analysis".

The uncertain parameters — ballast and pad stiffness (first and third
characteristic frequencies, seed 002 Figs. 9-10), Hertz contact stiffness
(high-frequency content, Fig. 11b), the sensor's gain and mounting
low-pass cut-off, the crossing's shape as built (where the nose takes the
wheel, the length and depth of the dip before it) and the wheels' lateral
spread (the impact-location distribution, seed 000 Fig. 17) — are fitted so
the forward model reproduces the baseline's mean aligned response, its global wavelet
spectrum and its impact locations (the misfit of ``metric.py``).
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.optimize import minimize

from .evaluation import FORWARD_MODELS, Evaluator
from .metric import robust_centre_sigma
from .responses import ResponseSet

# The calibrated parameters are the forward model's (mbs_model.CALIBRATED: ballast and pad stiffness, contact
# stiffness, crossing and sleeper masses — seed 002 Figs. 9-10: the masses shift the first and third
# characteristic frequencies —, the sensor's cut-off, where the running surface takes the load (another model
# form, or the crossing as built, puts the impact elsewhere than the designed one) and the lateral spread).


@dataclass
class Calibration:
    parameters: object          # the forward model's parameter dataclass
    misfit: float
    misfit_parts: dict
    n_evaluations: int
    forward: str = "mbs"

    def to_dict(self) -> dict:
        values = asdict(self.parameters)
        names = [p.name for p in FORWARD_MODELS[self.forward].CALIBRATED] + ["sensor_gain"]
        return {"parameters": {name: float(values[name]) for name in names}, "fit": {"misfit": float(self.misfit), **{k: float(v) for k, v in self.misfit_parts.items()}},
                "n_evaluations": self.n_evaluations}


def _apply(base, calibrated, u: np.ndarray):
    return replace(base, **{p.name: p.from_unit(x) for p, x in zip(calibrated, u)})


def _robust_centre_spread(x):
    centre, sigma = robust_centre_sigma(x)
    return centre, max(sigma, 1e-6)


def initial_guess(baseline: ResponseSet, evaluator: Evaluator, base, iterations: int = 2):
    """Impact location and lateral spread from the impact locations (median, IQR on the nose's side of the
    crossing: a late second impact or a knuckle hit is an outlier, not spread),
    gain from the impact magnitude; closed form, iterated on the simulated response."""
    lo_hi = {p.name: p.bounds for p in FORWARD_MODELS[evaluator.forward].CALIBRATED}
    measured_centre, measured_spread = _robust_centre_spread(baseline.impact_x_m)
    guess = base
    for _ in range(iterations):
        probe = evaluator.simulate(guess)
        centre, spread = _robust_centre_spread(probe.impact_x_m)
        shift = guess.geometry_shift_m + (measured_centre - centre)
        std_mm = guess.lateral_std_mm * measured_spread / spread
        gain = guess.sensor_gain * np.median(baseline.impact_g) / max(np.median(probe.impact_g), 1e-9)
        guess = replace(guess, geometry_shift_m=float(np.clip(shift, *lo_hi["geometry_shift_m"])),
                        lateral_std_mm=float(np.clip(std_mm, *lo_hi["lateral_std_mm"])),
                        sensor_gain=float(np.clip(gain, 0.02, 5.0)))
    return guess


def _scored_start(job) -> tuple[float, object, dict, int]:
    baseline, evaluator, base, overrides = job
    before = evaluator.n_evaluations
    guess = initial_guess(baseline, evaluator, replace(base, **overrides))
    return evaluator.best_gain(guess)[0], guess, overrides, evaluator.n_evaluations - before


def best_start(baseline: ResponseSet, evaluator: Evaluator, base, starts,
               executor: Executor | None = None) -> tuple[object, list]:
    """The closed-form initial guess from each of ``starts`` (overrides of ``base``), scored with the gain
    profiled out; the best one and every (start, misfit). ``executor`` scores the starts in parallel.

    The crossing's shape values (mbs_model.CALIBRATION_STARTS) need it: the misfit is rugged in them (a dip
    of another length puts the wheel's landing elsewhere, so the impact-aligned history and the place move
    together) and a local search from the designed shape stays next to it."""
    jobs = [(baseline, evaluator, base, overrides) for overrides in starts]
    scored = list(executor.map(_scored_start, jobs)) if executor else [_scored_start(j) for j in jobs]
    if executor:
        evaluator.n_evaluations += sum(n for *_, n in scored)
    best = min(range(len(scored)), key=lambda i: scored[i][0])
    return scored[best][1], [(o, round(m, 4)) for m, _, o, _ in scored]


def _powell(evaluator: Evaluator, start, fitted, max_evaluations: int):
    values = asdict(start)
    u0 = np.array([p.to_unit(np.clip(values[p.name], *p.bounds)) for p in fitted])

    def objective(u):
        return evaluator.best_gain(_apply(start, fitted, u))[0]

    result = minimize(objective, u0, method="Powell", bounds=[(0, 1)] * len(fitted),
                      options={"maxfev": max_evaluations, "xtol": 1e-3, "ftol": 1e-4})
    return _apply(start, fitted, result.x)


def calibrate(baseline: ResponseSet, base=None, max_evaluations: int = 200,
              evaluator: Evaluator | None = None, forward: str = "mbs",
              executor: Executor | None = None) -> Calibration:
    """Bounded fit (Powell in unit coordinates) of the forward model's CALIBRATED parameters to the baseline.

    From the best of the model's CALIBRATION_STARTS (crossing shapes), in two blocks: every value but the
    shape's scales (``max_evaluations``), then the shape with the impact's shift (SHAPE_EVALUATIONS). Ten
    values in one Powell search of the same budget converged less (designed baseline 0.0253 against 0.0218
    for the eight values alone, the scales wandering to 1.08 and 1.15 for a crossing built as designed)."""
    evaluator = evaluator or Evaluator.for_measured(baseline, forward=forward)
    model = FORWARD_MODELS[evaluator.forward]
    shape = getattr(model, "SHAPE_PARAMETERS", ())
    start, _ = best_start(baseline, evaluator, base if base is not None else model.DEFAULT,
                          getattr(model, "CALIBRATION_STARTS", ({},)), executor)
    best = _powell(evaluator, start, [p for p in model.CALIBRATED if p.name not in shape], max_evaluations)
    if shape:
        best = _powell(evaluator, best, [p for p in model.CALIBRATED if p.name in model.SHAPE_BLOCK],
                       model.SHAPE_EVALUATIONS)
    best = replace(best, sensor_gain=best.sensor_gain * evaluator.best_gain(best)[1])
    parts = evaluator.misfit_parts(best)
    return Calibration(best, parts.total, {"time": parts.time, "gws": parts.gws, "location": parts.location},
                       evaluator.n_evaluations, evaluator.forward)


def calibrate_on_the_closer_crossing(baseline: ResponseSet, evaluator: Evaluator, profiles_json: str | None,
                                     max_evaluations: int = 150, executor: Executor | None = None):
    """(calibration, parameters for the period under test, "designed" or "measured profiles").

    Without measured profiles: the designed crossing with its shape calibrated. With them (a crossing-profiles/1
    document as JSON text), the baseline is calibrated on the measured profiles too, and the crossing that
    reproduces it better is the baseline's: a crossing of another design than ours (another rail, angle or
    nose) is far closer to its own measured profiles than to our designed one with calibrated scales (the
    UK 56E1 1:9.25 baseline: 0.04 against 0.09-0.12, docs/diagnosis.md), and one built as we designed it
    and worn since is closer to the designed one. Either way the period under test runs on the measured
    profiles (diagnosis.md: the wear is then background). On the profiles the calibration is the same one,
    the shape's scales included: they then stretch the measured tables, and the period under test keeps them."""
    calibration = calibrate(baseline, max_evaluations=max_evaluations, evaluator=evaluator, executor=executor)
    if profiles_json is None:
        return calibration, calibration.parameters, "designed"
    model = FORWARD_MODELS[evaluator.forward]
    on_profiles = calibrate(baseline, base=replace(model.DEFAULT, profiles_json=profiles_json),
                            max_evaluations=max_evaluations, evaluator=evaluator, executor=executor)
    if on_profiles.misfit < calibration.misfit:
        return on_profiles, on_profiles.parameters, "measured profiles"
    # the measured profiles are the crossing's shape as built: the designed shape's calibrated scales do not
    # apply to them (the shift stays: it also carries where the sensor sees the impact)
    return calibration, replace(calibration.parameters, profiles_json=profiles_json,
                                **{name: 1.0 for name in getattr(model, "SHAPE_PARAMETERS", ())}), "designed"
