"""Condition stage from measured indicators, in design mode or history mode.

Pure functions on numbers; the thresholds live in :mod:`service.comparator.scale`,
the margins in :mod:`service.comparator.margins`.

Every criterion reports ``value``, ``threshold``, ``margin`` and ``clearance``:
a criterion "more is worse" is met when ``value - margin`` reaches the
threshold, one "less is worse" (the fatigue-area narrowing) when
``value + margin`` falls below it; ``clearance`` is how far past (positive,
met) or short of (negative) the threshold the value is once the margin is
taken off, in the value's unit. The margin is the model's validated error
(design mode) or the sampling uncertainty of both periods (history mode).
"""

from __future__ import annotations

import math

from service.comparator import scale
from service.comparator.indicators import MeasuredIndicators, SimulatedIndicators
from service.comparator.margins import (
    HISTORY_Z,
    DesignMargins,
    standard_error_of_mean,
    standard_error_of_std,
)
from service.comparator.scale import StageDecision


def relative_increase(measured_g: float, designed_g: float) -> float:
    """(measured - designed) / designed impact acceleration, dimensionless."""
    if designed_g <= 0:
        raise ValueError(f"designed impact must be positive, got {designed_g} g")
    return (measured_g - designed_g) / designed_g


def _distance_outside(x: float, area: tuple[float, float]) -> float:
    """How far x lies outside [lo, hi], m (0 inside)."""
    lo, hi = area
    return max(lo - x, x - hi, 0.0)


def _increase_criterion(mu: float, base_g: float, margin: float, against: str, extra: dict) -> dict:
    increase = relative_increase(mu, base_g)
    implied = scale.stage_from_increase(increase - margin)
    # the threshold of the implied stage (the degraded one when none is met)
    passed = scale.HIGHLY_DEGRADED_INCREASE if implied == "highly_degraded" else scale.DEGRADED_INCREASE
    return {
        "criterion": "impact_increase",
        "text": f"measured mean impact {mu:.1f} g is {increase * 100:+.0f} % against {against} {base_g:.1f} g, "
                f"{(increase - margin) * 100:+.0f} % after the margin of {margin * 100:.0f} % "
                f"(degraded from +{scale.DEGRADED_INCREASE * 100:.0f} %, highly degraded from "
                f"+{scale.HIGHLY_DEGRADED_INCREASE * 100:.0f} %)",
        "measured_impact_g_mean": mu,
        "relative_increase": increase,
        "value": increase,
        "threshold": {"degraded": scale.DEGRADED_INCREASE, "highly_degraded": scale.HIGHLY_DEGRADED_INCREASE},
        "thresholds": {"degraded": scale.DEGRADED_INCREASE, "highly_degraded": scale.HIGHLY_DEGRADED_INCREASE},
        "margin": margin,
        "clearance": increase - margin - passed,
        "met": implied != "as_designed",
        "implies": implied,
        **extra,
    }


def _more_is_worse(name: str, value: float, margin: float, threshold: float, text: str, extra: dict) -> dict:
    met = value - margin > threshold
    return {"criterion": name, "text": text, "value": value, "threshold": threshold, "margin": margin,
            "clearance": value - margin - threshold, "met": met,
            "implies": "moderate_degradation" if met else "as_designed", **extra}


def _narrowing(value: float, margin: float, text: str, extra: dict) -> dict:
    threshold = scale.FATIGUE_AREA_NARROWING_RATIO
    met = value + margin < threshold
    return {"criterion": "fatigue_area_size", "text": text, "value": value, "threshold": threshold,
            "margin": margin, "clearance": threshold - (value + margin), "met": met,
            "implies": "moderate_degradation" if met else "as_designed", "ratio": value, **extra}


def _decide(criteria: list[dict], mode: str, increase: float) -> StageDecision:
    stage = "as_designed"
    for c in criteria:
        stage = scale.worse(stage, c["implies"])
    for c in criteria:
        # as_designed is decided by every criterion failing; a worse stage by those implying it.
        c["decided"] = c["implies"] == stage
        c["mode"] = mode
    return StageDecision(stage=stage, relative_increase=increase, deciding=criteria, mode=mode)


def condition_stage(measured: MeasuredIndicators, designed: SimulatedIndicators,
                    margins: DesignMargins | None = None) -> StageDecision:
    """Design mode: the stage of ``scale.STAGES`` against the designed simulation, every criterion with its numbers.

    ``margins``: the model's validated error (:func:`service.comparator.margins.design_margins`);
    None takes the simulated numbers as exact (e.g. the seed's own MBS figures).
    """
    m = margins or DesignMargins.none()
    mu, sigma = measured.impact_g_mean, measured.impact_g_std
    g_designed = designed.impact_g
    increase = relative_increase(mu, g_designed)
    criteria: list[dict] = []

    # Sampling uncertainty of the increase (informational): standard errors of the measured mean and of the
    # Monte Carlo mean, first-order propagation, 95 % normal interval.
    se_measured = standard_error_of_mean(sigma, measured.n_wheels) if measured.n_wheels > 0 else math.nan
    se_designed = designed.impact_g_std / math.sqrt(designed.n_wheels) if designed.n_wheels > 1 else 0.0
    se_ratio = (mu / g_designed) * math.hypot(se_measured / mu if mu else math.nan, se_designed / g_designed)
    interval = [increase - 1.96 * se_ratio, increase + 1.96 * se_ratio]
    # The designed impact may be m.impact_relative too low: the increase over g (1 + e) is what the model's
    # error cannot explain; as a margin on the increase that is (1 + r) e / (1 + e).
    increase_margin = (1.0 + increase) * m.impact_relative / (1.0 + m.impact_relative)
    criteria.append(_increase_criterion(mu, g_designed, increase_margin, "the designed", {
        "designed_impact_g": g_designed, "relative_increase_95ci": interval}))

    band_low = mu - scale.AGREEMENT_BAND_SIGMAS * sigma
    band_margin = m.impact_relative * g_designed
    criteria.append(_more_is_worse(
        "impact_band", band_low - g_designed, band_margin, 0.0,
        f"measured mu - sigma = {band_low:.1f} g minus the designed impact {g_designed:.1f} g is "
        f"{band_low - g_designed:+.1f} g (margin {band_margin:.1f} g, the model's amplitude error)",
        {"designed_impact_g": g_designed,
         "measured_band_g": [band_low, mu + scale.AGREEMENT_BAND_SIGMAS * sigma], "unit": "g"}))

    if measured.fatigue_area_m is not None:
        lo, hi = measured.fatigue_area_m
        outside = _distance_outside(designed.impact_x_m, (lo, hi))
        criteria.append(_more_is_worse(
            "fatigue_area_shift", outside, m.location_m, 0.0,
            f"designed impact location {designed.impact_x_m:.3f} m is {outside * 1000:.0f} mm outside the measured "
            f"fatigue area {lo:.3f}-{hi:.3f} m (margin {m.location_m * 1000:.0f} mm, the model's location error)",
            {"designed_impact_x_m": designed.impact_x_m, "measured_fatigue_area_m": [lo, hi], "unit": "m"}))
        if designed.fatigue_area_size_m:
            ratio = measured.fatigue_area_size_m / designed.fatigue_area_size_m
            # the designed size may be too large by its relative error: the ratio could be ratio / (1 - e)
            size_margin = ratio / (1.0 - m.fatigue_area_size_relative) - ratio
            criteria.append(_narrowing(
                ratio, size_margin,
                f"measured fatigue area {measured.fatigue_area_size_m * 1000:.0f} mm is {ratio:.2f} of the designed "
                f"{designed.fatigue_area_size_m * 1000:.0f} mm (narrowing below "
                f"{scale.FATIGUE_AREA_NARROWING_RATIO} counts; margin {size_margin:.2f})",
                {"measured_size_m": measured.fatigue_area_size_m, "designed_size_m": designed.fatigue_area_size_m,
                 "unit": "ratio"}))
    return _decide(criteria, "design", increase)


def _x_std_m(indicators: MeasuredIndicators) -> float | None:
    """Standard deviation of the impact locations, m, from the fatigue area [mu - k sigma, mu + k sigma]."""
    size = indicators.fatigue_area_size_m
    return None if size is None else size / (2.0 * scale.FATIGUE_AREA_SIGMAS)


def history_stage(measured: MeasuredIndicators, reference: MeasuredIndicators, *,
                  z: float = HISTORY_Z) -> StageDecision:
    """History mode: the stage against a reference period of the same crossing (seed 000 section 4).

    Both periods under the same traffic (direction, common speed range). Each margin is ``z`` standard errors of the difference of the two
    periods, so that two periods of the same healthy crossing do not differ.
    """
    mu, sigma, n = measured.impact_g_mean, measured.impact_g_std, measured.n_wheels
    mu_r, sigma_r, n_r = reference.impact_g_mean, reference.impact_g_std, reference.n_wheels
    se, se_r = standard_error_of_mean(sigma, n), standard_error_of_mean(sigma_r, n_r)
    increase = relative_increase(mu, mu_r)
    measured_x_std_m, reference_x_std_m = _x_std_m(measured), _x_std_m(reference)
    criteria: list[dict] = []

    # standard error of mu / mu_r - 1, first order
    se_increase = (mu / mu_r) * math.hypot(se / mu, se_r / mu_r)
    criteria.append(_increase_criterion(mu, mu_r, z * se_increase, "the reference period's mean", {
        "reference_impact_g_mean": mu_r,
        "relative_increase_95ci": [increase - 1.96 * se_increase, increase + 1.96 * se_increase]}))

    band_low = mu - scale.AGREEMENT_BAND_SIGMAS * sigma
    band_margin = z * math.sqrt(se ** 2 + se_r ** 2 + (scale.AGREEMENT_BAND_SIGMAS * standard_error_of_std(sigma, n, measured.impact_g_kurtosis)) ** 2)
    criteria.append(_more_is_worse(
        "impact_band", band_low - mu_r, band_margin, 0.0,
        f"measured mu - sigma = {band_low:.1f} g minus the reference mean impact {mu_r:.1f} g is "
        f"{band_low - mu_r:+.1f} g (margin {band_margin:.1f} g, sampling uncertainty of both periods)",
        {"reference_impact_g_mean": mu_r, "measured_band_g": [band_low, mu + scale.AGREEMENT_BAND_SIGMAS * sigma],
         "unit": "g"}))

    if (measured.fatigue_area_m is not None and reference.fatigue_area_m is not None
            and measured_x_std_m is not None and reference_x_std_m is not None):
        centre = sum(measured.fatigue_area_m) / 2
        ref_area = reference.fatigue_area_m
        outside = _distance_outside(centre, ref_area)
        shift_margin = z * math.sqrt(standard_error_of_mean(measured_x_std_m, n) ** 2
                                     + standard_error_of_mean(reference_x_std_m, n_r) ** 2
                                     + (scale.FATIGUE_AREA_SIGMAS * standard_error_of_std(reference_x_std_m, n_r,
                                                                                          reference.impact_x_m_kurtosis)) ** 2)
        criteria.append(_more_is_worse(
            "fatigue_area_shift", outside, shift_margin, 0.0,
            f"measured fatigue-area centre {centre:.3f} m is {outside * 1000:.0f} mm outside the reference fatigue "
            f"area {ref_area[0]:.3f}-{ref_area[1]:.3f} m (margin {shift_margin * 1000:.1f} mm, sampling uncertainty)",
            {"measured_fatigue_area_m": list(measured.fatigue_area_m), "reference_fatigue_area_m": list(ref_area),
             "shift_m": centre - sum(ref_area) / 2, "unit": "m"}))
        if reference.fatigue_area_size_m:
            ratio = measured.fatigue_area_size_m / reference.fatigue_area_size_m
            # relative standard errors of the two spreads (kurtosis-corrected), combined on the log ratio
            se_log = math.hypot(standard_error_of_std(1.0, n, measured.impact_x_m_kurtosis),
                                standard_error_of_std(1.0, n_r, reference.impact_x_m_kurtosis))
            size_margin = ratio * (math.exp(z * se_log) - 1.0)
            criteria.append(_narrowing(
                ratio, size_margin,
                f"measured fatigue area {measured.fatigue_area_size_m * 1000:.0f} mm is {ratio:.2f} of the reference "
                f"{reference.fatigue_area_size_m * 1000:.0f} mm (narrowing below {scale.FATIGUE_AREA_NARROWING_RATIO} "
                f"counts; margin {size_margin:.2f})",
                {"measured_size_m": measured.fatigue_area_size_m, "reference_size_m": reference.fatigue_area_size_m,
                 "unit": "ratio"}))
    return _decide(criteria, "history", increase)
