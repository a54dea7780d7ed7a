"""The assessment of one crossing from numbers: stage, trend, sources, residuals.

``assess`` is pure (no files, no simulator): the measured indicators, the
designed and (optionally) worn simulated indicators, the per-day indicators
and, in history mode, the reference period's measured indicators in; the
report core of docs/spec/interfaces.md (``shm assess --json``) out.

Two modes (docs/comparator.md, "Modes"):

* **history** (``reference`` given): the stage and the damage sources are
  decided against a reference period of the same crossing, a healthy period
  after installation or maintenance (seed 000 section 4: "the condition
  assessment was made based on the changes in the dynamic performance
  indicators during the monitored period"); the margins are the sampling
  uncertainty of both periods. The worn simulation, when there is one, is
  calibrated on the reference (its change from the designed simulation is
  applied to the reference period's figures).
* **design** (no reference): against the designed simulation, for a crossing
  without monitored history (seed 000 section 4), with the model's validated
  error as margins (:mod:`service.comparator.margins`).
"""

from __future__ import annotations

from service.comparator import scale
from service.comparator.indicators import MeasuredIndicators, SimulatedIndicators
from service.comparator.margins import HISTORY_Z, DesignMargins
from service.comparator.sources import damage_sources
from service.comparator.stage import condition_stage, history_stage
from service.comparator.trend import trend_qualifier


def reference_as_model(reference: MeasuredIndicators) -> SimulatedIndicators:
    """The reference period in the place of the designed simulation: what the crossing did when healthy."""
    area = reference.fatigue_area_m
    return SimulatedIndicators(impact_g=reference.impact_g_mean, impact_g_std=reference.impact_g_std,
                               impact_x_m=(area[0] + area[1]) / 2 if area else float("nan"),
                               fatigue_area_m=area, n_wheels=reference.n_wheels)


def calibrated_on_reference(worn: SimulatedIndicators, designed: SimulatedIndicators,
                            reference: MeasuredIndicators) -> SimulatedIndicators:
    """The worn simulation calibrated on the reference period: the model's change (worn against designed)
    applied to what the healthy crossing did (impact ratio, location shift, m); the curves stay the model's."""
    ref = reference_as_model(reference)
    ratio = worn.impact_g / designed.impact_g
    shift = ref.impact_x_m - designed.impact_x_m
    area = None if worn.fatigue_area_m is None else (worn.fatigue_area_m[0] + shift, worn.fatigue_area_m[1] + shift)
    return SimulatedIndicators(impact_g=ref.impact_g * ratio, impact_g_std=worn.impact_g_std * ratio,
                               impact_x_m=worn.impact_x_m + shift, fatigue_area_m=area,
                               transition_region_m=worn.transition_region_m,
                               peak_contact_force_kN=worn.peak_contact_force_kN,
                               max_wheel_drop_mm=worn.max_wheel_drop_mm, contact_loss_m=worn.contact_loss_m,
                               n_wheels=worn.n_wheels)


def _criterion_margin(criteria: list[dict], name: str) -> float:
    return next((c["margin"] for c in criteria if c["criterion"] == name), 0.0)


def assess(measured: MeasuredIndicators, designed: SimulatedIndicators, worn: SimulatedIndicators | None = None,
           per_day: list[dict] | None = None, *, margins: DesignMargins | None = None,
           reference: MeasuredIndicators | None = None) -> dict:
    """Condition stage, trend, ranked damage sources with evidence and residuals.

    ``reference``: the reference period's indicators under the same traffic (history mode); without it,
    design mode with ``margins`` (the model's validated error; None takes the simulated figures as exact).
    Returns ``{"mode", "stage", "trend", "trend_evidence", "decided_by", "criteria", "decision",
    "damage_sources", "residuals", "measured", "simulated", "scale", "margins", "reference"}``.
    """
    if reference is not None:
        decision = history_stage(measured, reference)
        baseline = reference_as_model(reference)
        worn_model = None if worn is None else calibrated_on_reference(worn, designed, reference)
        names = ("reference", "worn_calibrated")
        margin_doc = {"z": HISTORY_Z, "text": f"{HISTORY_Z} standard errors of the difference of the two periods "
                                              f"(sampling uncertainty of both)"}
    else:
        decision = condition_stage(measured, designed, margins)
        baseline, worn_model, names = designed, worn, ("designed", "worn")
        margin_doc = (margins or DesignMargins.none()).to_dict()
    sources, found = damage_sources(
        decision.stage, measured, baseline, worn_model, names=names,
        impact_margin_g=_criterion_margin(decision.deciding, "impact_band"),
        location_margin_m=_criterion_margin(decision.deciding, "fatigue_area_shift"))
    trend = trend_qualifier(per_day)
    return {
        "mode": decision.mode,
        "stage": decision.stage,
        "trend": trend["trend"],
        "trend_evidence": trend["evidence"],
        "relative_increase": decision.relative_increase,
        "decided_by": [c["text"] for c in decision.deciding if c["decided"]],
        "criteria": decision.deciding,
        "decision": {
            "mode": decision.mode, "stage": decision.stage,
            "criteria": [{k: c.get(k) for k in ("criterion", "value", "threshold", "margin", "clearance", "met",
                                                "implies", "decided", "unit")} for c in decision.deciding],
        },
        "damage_sources": sources,
        "residuals": found,
        "measured": measured.to_dict(),
        "simulated": {"designed": designed.to_dict(), "worn": None if worn is None else worn.to_dict(),
                      **({"worn_calibrated": worn_model.to_dict()} if reference is not None and worn_model else {})},
        "reference": None if reference is None else reference.to_dict(),
        "margins": margin_doc,
        "scale": scale.thresholds(),
    }
