"""Model-and-fit: fit each candidate effect, rank with a parameter penalty, decide significance.

Fitting: the candidate's signature-derived starting points are scored
(one simulation each), and a bounded local search (scipy.optimize:
``minimize_scalar`` bounded for one parameter, Powell with bounds for
more, in unit coordinates) runs from the best two.

Ranking: ``score = fit_after * (1 + PENALTY_PER_PARAMETER * k)`` with ``k``
fitted parameters, so an effect must lower the misfit by more than
PENALTY_PER_PARAMETER per parameter it adds to earn its place (a relative
penalty, so it means the same on a 0.05 or a 0.5 misfit).

Significance (answer ``none`` otherwise): the best-scored candidate is
accepted only if all hold —

1. ``fit_before > NOISE_FACTOR * noise_floor``: the mismatch stands out of
   the noise floor (the misfit wheel-to-wheel scatter alone gives, from
   two random halves of the recordings under test,
   metric.split_half_noise_floor);
2. ``fit_before > baseline_residual + noise_floor``: the recordings differ
   from the model by more than the calibration left on the baseline itself
   (a model-form difference present in both periods is not a mechanism);
3. ``fit_before - score >= MIN_EXPLAINED_SHARE * (fit_before - baseline_residual)``
   and ``score <= MAX_SCORE_RATIO * fit_before``: the penalised misfit
   removes at least half of the excess over what the calibration left on
   the baseline (the model-form residual no effect can remove), and at least
   a tenth of the misfit;
4. ``fit_before - fit_after > NOISE_FACTOR * noise_floor``: the drop itself
   is larger than what fitting the scatter could buy;
5. the best candidate's fitted effect, added to the calibrated model, does
   not fit the baseline better: its misfit there stays above
   ``baseline_residual - NOISE_FACTOR * baseline_noise_floor``. An effect
   that also improves the baseline compensates a model-form difference
   present in both periods; it is not what changed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from .candidates import CANDIDATES, Candidate
from .evaluation import Evaluator

PENALTY_PER_PARAMETER = 0.04
NOISE_FACTOR = 3.0
MAX_SCORE_RATIO = 0.9
MIN_EXPLAINED_SHARE = 0.5


@dataclass
class CandidateFit:
    mechanism: str
    values: dict
    parameters: dict                # reported: fitted plus fixed
    fit_after: float
    score: float
    n_evaluations: int
    misfit_parts: dict = field(default_factory=dict)

    def ranking_entry(self) -> dict:
        return {"mechanism": self.mechanism, "fit_after": round(self.fit_after, 5), "score": round(self.score, 5),
                "parameters": self.parameters}


def penalised(fit_after: float, n_parameters: int) -> float:
    return float(fit_after * (1.0 + PENALTY_PER_PARAMETER * n_parameters))


def fit_candidate(candidate: Candidate, evaluator: Evaluator, calibrated, context: dict,
                  max_evaluations: int = 45) -> CandidateFit:
    params = candidate.parameters
    context = dict(context, calibrated=calibrated)
    start_evals = evaluator.n_evaluations

    def values_of(u):
        return {p.name: p.from_unit(x) for p, x in zip(params, np.atleast_1d(u))}

    def objective(u):
        return evaluator.misfit(calibrated, candidate.settings(values_of(u), context))

    starts = []
    for start in candidate.starts(context):
        u = np.array([p.to_unit(np.clip(start[p.name], *p.bounds)) for p in params])
        label = candidate.basin(start, context) if candidate.basin else ""
        starts.append((objective(u), u, label))
    starts.sort(key=lambda item: item[0])
    if candidate.second_scan:
        # around the best two starts of distinct first parameters (an irregularity's wavelength): the best two
        # starts are often one wavelength at two phases, and one basin of a multimodal misfit
        seeds = []
        for _, u0, _ in starts:
            if all(abs(u0[0] - s[0]) > 1e-9 for s in seeds):
                seeds.append(u0)
            if len(seeds) == 2:
                break
        for u0 in seeds:
            for start in candidate.second_scan(values_of(u0), context):
                u = np.array([p.to_unit(np.clip(start[p.name], *p.bounds)) for p in params])
                starts.append((objective(u), u, ""))
        starts.sort(key=lambda item: item[0])
    best_f, best_u = starts[0][0], starts[0][1]
    remaining = max(40, max_evaluations - len(starts))
    if candidate.basin:
        # the best start of each basin, sharing the budget
        heads = {}
        for f0, u0, label in starts:
            heads.setdefault(label, (f0, u0))
        plan = [(head, remaining // len(heads)) for head in heads.values()]
    elif len(starts) > 1 and starts[1][0] <= 1.5 * starts[0][0]:
        # the best start with most of the budget, the runner-up too when it is close
        plan = [(starts[0][:2], (2 * remaining) // 3), (starts[1][:2], remaining // 3)]
    else:
        plan = [(starts[0][:2], remaining)]
    for (f0, u0), budget in plan:
        if len(params) == 1:
            width = 0.25
            lo, hi = max(0.0, u0[0] - width), min(1.0, u0[0] + width)
            result = minimize_scalar(lambda x: objective(np.array([x])), bounds=(lo, hi), method="bounded",
                                     options={"maxiter": budget, "xatol": 2e-3})
            f, u = float(result.fun), np.array([result.x])
        else:
            # small initial directions: a local refinement, not a search across the bounds
            result = minimize(objective, u0, method="Powell", bounds=[(0, 1)] * len(params),
                              options={"maxfev": budget, "xtol": 2e-3, "ftol": 1e-4,
                                       "direc": np.eye(len(params)) * 0.05})
            f, u = float(result.fun), np.asarray(result.x)
        if f < best_f:
            best_f, best_u = f, u
    values = values_of(best_u)
    parts = evaluator.misfit_parts(calibrated, candidate.settings(values, context))
    return CandidateFit(candidate.mechanism, values, candidate.report_parameters(values, context), float(parts.total),
                        penalised(parts.total, len(params)), evaluator.n_evaluations - start_evals, parts.as_dict())


@dataclass
class Decision:
    mechanism: str
    accepted: CandidateFit | None
    reasons: dict


SCORE_TIE_DIGITS = 5   # scores equal to the reported precision are a tie


def rank(fits: list[CandidateFit], prior: dict[str, int] | None = None) -> list[CandidateFit]:
    """Sorted by the penalised score; ``prior`` (mechanism -> rank, from the comparator's residuals) breaks ties only."""
    prior = prior or {}
    return sorted(fits, key=lambda f: (round(f.score, SCORE_TIE_DIGITS), prior.get(f.mechanism, len(prior)), f.score))


def decide(fits: list[CandidateFit], fit_before: float, noise_floor: float, baseline_residual: float,
           prior: dict[str, int] | None = None, baseline_with_effect: float | None = None,
           baseline_noise_floor: float = 0.0) -> Decision:
    """``baseline_with_effect``: the baseline's misfit with the best-ranked candidate's fitted effect added
    to the calibrated model (rule 5); None leaves that rule out."""
    ranked = rank(fits, prior)
    best = ranked[0] if ranked else None
    checks = {
        "stands_out_of_noise": bool(fit_before > NOISE_FACTOR * noise_floor),
        "exceeds_baseline_residual": bool(fit_before > baseline_residual + noise_floor),
        "explains_the_excess": bool(best is not None and best.score <= MAX_SCORE_RATIO * fit_before
                                    and fit_before - best.score >= MIN_EXPLAINED_SHARE * (fit_before - baseline_residual)),
        "improvement_exceeds_noise": bool(best is not None and (fit_before - best.fit_after) > NOISE_FACTOR * noise_floor),
    }
    if baseline_with_effect is not None:
        # a mechanism is what changed since the baseline: an effect that fits the baseline better too stands
        # for a model-form difference present in both periods
        checks["absent_from_baseline"] = bool(
            baseline_with_effect > baseline_residual - NOISE_FACTOR * baseline_noise_floor)
    reasons = {"checks": checks, "fit_before": fit_before, "noise_floor": noise_floor,
               "baseline_residual": baseline_residual,
               "best_score_ratio": (best.score / fit_before) if best and fit_before > 0 else None}
    if baseline_with_effect is not None:
        reasons.update(baseline_with_effect=baseline_with_effect, baseline_noise_floor=baseline_noise_floor)
    if best is not None and all(checks.values()):
        return Decision(best.mechanism, best, reasons)
    return Decision("none", None, reasons)


def fit_one(args) -> CandidateFit:
    """Picklable entry point for a process pool: (mechanism, evaluator, calibrated, context, max_evaluations)."""
    mechanism, evaluator, calibrated, context, max_evaluations = args
    return fit_candidate(CANDIDATES[mechanism], evaluator, calibrated, context, max_evaluations)
