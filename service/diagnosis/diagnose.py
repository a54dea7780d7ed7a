"""The diagnosis end to end: calibrate, locate, explain, model-and-fit, rank, decide, report (diagnosis.md)."""

from __future__ import annotations

import json
import time
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from .calibrate import calibrate_on_the_closer_crossing
from .discrepancy import BaselineDiscrepancy, matched_noise_floor, matched_summary, shrinkage_weight
from .candidates import CANDIDATES, MECHANISMS
from .evaluation import Evaluator
from .fitting import CandidateFit, decide, fit_one, rank
from .locate import FATIGUE_QUANTILES, locate
from .metric import METRIC_NAME, misfit_parts, split_half_noise_floor
from .model import EffectSettings
from .residuals import prior_rank, residual_indicators
from .responses import ResponseSet
from .signatures import screen

WINDOW_S = (-0.005, 0.050)   # seed 002 Fig. 3 shows 70 ms; 50 ms stays clear of the next axle of a bogie (2.5 m at 140 km/h: 64 ms)


FORWARD_MODEL_NAMES = {
    "mbs": "sim (rail-beam track, sensor at the recordings' accelerometer_x_m, HHT-alpha; service.diagnosis.mbs_model)",
    "reduced": "service.diagnosis.model (reduced moving-track model)",
}


def _profiles_text(profiles) -> str:
    if isinstance(profiles, (str, Path)):
        profiles = json.loads(Path(profiles).read_text())
    return json.dumps(profiles, sort_keys=True)


def _impact_x_slope_m_per_mm(evaluator: Evaluator, calibrated, simulated) -> float:
    """How far the simulated impact moves per mm of lateral offset: a regression over the simulated wheels."""
    lateral_mm = calibrated.lateral_std_mm * np.asarray(evaluator.cases.lateral_draw, float)
    if np.ptp(lateral_mm) <= 0:
        return 0.0
    return float(np.polyfit(lateral_mm, simulated.impact_x_m, 1)[0])


def _round(x, n=5):
    return float(round(float(x), n))


def diagnose(baseline: ResponseSet, under_test: ResponseSet, crossing_id: str = "", mechanisms=MECHANISMS,
             executor: Executor | None = None, max_evaluations: int = 45, calibration_evaluations: int = 150,
             plot_path=None, residuals: list[dict] | None = None, forward: str = "mbs", profiles=None,
             model_discrepancy: bool = True) -> dict:
    """Diagnose ``under_test`` against a model calibrated on ``baseline``; returns the diagnosis.md report.

    ``executor`` (a concurrent.futures pool) fits the candidates in parallel; without one they run in turn.
    ``residuals``: the comparator's unexplained residuals of the crossing's latest assessment
    (service.diagnosis.residuals): reported in ``mismatch.indicators["comparator_residuals"]``, and their
    ``suspected_sources`` order the screening and break ties of the score (never the ranking itself).
    ``forward``: the forward model (evaluation.FORWARD_MODELS): ``"mbs"``, the project's simulator ``sim``;
    ``"reduced"``, the one-wheel moving-track model of the robustness checks.
    ``profiles``: measured crossing-profiles/1 (a path or the document) of the crossing under test: the MBS
    then runs the period under test on their contact tables (the baseline is calibrated on the designed crossing
    or on them, whichever reproduces it better: calibrate.calibrate_on_the_closer_crossing), so
    the wear is background and the answer is what remains (diagnosis.md).
    ``model_discrepancy``: add the model-form part of what the calibration leaves on the baseline to every
    simulation of the period under test (discrepancy.py: shrunk by the baseline's own scatter), so the
    diagnosis compares what changed since the baseline; False compares the calibrated simulation as it is.
    """
    started = time.perf_counter()
    if baseline.n_wheels < 8 or under_test.n_wheels < 8:
        raise ValueError(f"the diagnosis needs at least 8 regular wheels on each side "
                         f"(baseline {baseline.n_wheels}, under test {under_test.n_wheels})")
    if baseline.direction != under_test.direction:
        # a facing and a trailing wheel hit the crossing at different places (loading.load_periods picks one)
        raise ValueError(f"the baseline is {baseline.direction} and the period under test {under_test.direction}: "
                         "a diagnosis compares one direction of travel")
    if baseline.sensor_x_m != under_test.sensor_x_m:
        # the baseline's model-form discrepancy is the one seen at its sensor (loading.load_periods refuses too)
        raise ValueError(f"the baseline's accelerometer is at {baseline.sensor_x_m} m and the period under test's at "
                         f"{under_test.sensor_x_m} m: a diagnosis compares one sensor position")
    baseline = baseline.window(WINDOW_S)
    under_test = under_test.window(WINDOW_S)
    baseline_evaluator = Evaluator.for_measured(baseline, forward=forward)
    if profiles is not None and forward != "mbs":
        raise ValueError("measured profiles need the MBS forward model")
    calibration, calibrated, baseline_crossing = calibrate_on_the_closer_crossing(
        baseline, baseline_evaluator, _profiles_text(profiles) if profiles is not None else None,
        calibration_evaluations, executor)

    evaluator = Evaluator.for_measured(under_test, forward=forward)
    noise_floor = split_half_noise_floor(under_test, evaluator.edges)
    baseline_noise_floor = split_half_noise_floor(baseline, baseline_evaluator.edges)
    # the baseline as recorded at the speeds under test, and the calibrated baseline model there:
    # their difference is the model form the calibration could not remove (discrepancy.py)
    matched = matched_summary(baseline, evaluator.measured_summary)
    matched_floor = matched_noise_floor(baseline, evaluator.measured_summary)
    simulated_calibrated = evaluator.simulate(calibration.parameters)
    summary_calibrated = evaluator.summary(simulated_calibrated)
    weight = shrinkage_weight(calibration.misfit, baseline_noise_floor) if model_discrepancy else 0.0
    discrepancy = BaselineDiscrepancy.between(matched, summary_calibrated, weight)
    evaluator.discrepancy = discrepancy
    noise_floor += weight ** 2 * matched_floor   # the baseline's scatter the discrepancy carries
    # what the (corrected) model still misses on the baseline, on the groups under test
    baseline_residual = misfit_parts(matched, discrepancy.apply(summary_calibrated)).total
    # with measured profiles the period under test runs on their tables; without, it is the same simulation
    simulated_before = simulated_calibrated if calibrated is calibration.parameters else evaluator.simulate(calibrated)
    impact_x_slope = _impact_x_slope_m_per_mm(evaluator, calibrated, simulated_before)
    summary_before = evaluator.summary(simulated_before)
    parts_before = misfit_parts(evaluator.measured_summary, summary_before)
    fit_before = parts_before.total
    mismatch = locate(under_test, simulated_before, evaluator.measured_summary, summary_before)
    evidence, hints = screen(mismatch["indicators"])
    residuals = residuals or []
    prior = prior_rank(residuals, mechanisms)
    mechanisms = sorted(mechanisms, key=prior.__getitem__)
    if residuals:
        mismatch["indicators"]["comparator_residuals"] = residual_indicators(residuals)
        for mechanism, entry in evidence.items():
            named_by = [r["indicator"] for r in residuals if mechanism in r.get("suspected_sources", [])]
            if named_by:
                entry["suspected_by_comparator"] = named_by
    fatigue = [float(q) for q in np.quantile(under_test.impact_x_m, FATIGUE_QUANTILES)]
    context = {"fatigue_area_m": fatigue, "impact_x_slope_m_per_mm": impact_x_slope, **hints}

    jobs = [(m, evaluator, calibrated, context, max_evaluations) for m in mechanisms]
    fits: list[CandidateFit] = list(executor.map(fit_one, jobs)) if executor else [fit_one(j) for j in jobs]
    # rule 5 (fitting.decide): the best-ranked effect added to the calibrated baseline model,
    # scored on the baseline as recorded at the speeds under test
    best = rank(fits, prior if residuals else None)[0] if fits else None
    baseline_with_effect = None
    if best is not None:
        best_effect = CANDIDATES[best.mechanism].settings(best.values, dict(context, calibrated=calibrated))
        baseline_with_effect = misfit_parts(matched, evaluator.summary(
            evaluator.simulate(calibration.parameters, best_effect))).total
    decision = decide(fits, fit_before, noise_floor, baseline_residual, prior if residuals else None,
                      baseline_with_effect=baseline_with_effect, baseline_noise_floor=matched_floor)

    if decision.accepted is not None:
        fit_after = decision.accepted.fit_after
        parts_after = decision.accepted.misfit_parts
        parameters = decision.accepted.parameters
        effect = CANDIDATES[decision.mechanism].settings(decision.accepted.values, dict(context, calibrated=calibrated))
    else:
        fit_after, parts_after, parameters, effect = fit_before, parts_before.as_dict(), {}, EffectSettings()

    report = {
        "crossing_id": crossing_id or under_test.crossing_id,
        "mismatch": mismatch,
        "mechanism": decision.mechanism,
        "parameters": parameters,
        "ranking": [f.ranking_entry() for f in rank(fits, prior if residuals else None)],
        "fit": {"metric": METRIC_NAME, "before": _round(fit_before), "after": _round(fit_after),
                "parts_before": {k: _round(v) for k, v in parts_before.as_dict().items()},
                "parts_after": {k: _round(v) for k, v in parts_after.items()}},
        "significance": {"rule": "fitting.decide (docs/diagnosis.md)",
                         **{k: (v if isinstance(v, dict) or v is None else _round(v)) for k, v in decision.reasons.items()}},
        "signatures": evidence,
        "screening_order": list(mechanisms),
        "calibration": dict(calibration.to_dict(), crossing=baseline_crossing,
                            discrepancy=discrepancy.to_dict(), baseline_noise_floor=_round(baseline_noise_floor)),
        "n_wheels": {"baseline": baseline.n_wheels, "under_test": under_test.n_wheels},
        "model": {"forward_model": FORWARD_MODEL_NAMES[forward], "window_s": list(WINDOW_S),
                  "direction": under_test.direction, "sensor_x_m": under_test.sensor_x_m},
        "elapsed_s": round(time.perf_counter() - started, 2),
    }
    if plot_path is not None:
        from .plots import plot_before_after

        simulated_after = evaluator.simulate(calibrated, effect)
        plot_before_after(under_test, simulated_before, simulated_after, evaluator, report, plot_path)
        report["plot"] = str(plot_path)
    return report
