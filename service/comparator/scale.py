"""The condition-stage scale: every threshold of the comparator, in one place.

A crossing's stage comes from comparing what it does today (measured impact
accelerations and impact locations) with what the designed crossing would do
under the same traffic (the simulator's Monte Carlo of the designed geometry).
The procedure is seed 000 (Wei et al., Sensors 2020, 20, 2880) section 4.1;
the numbers are sourced below and repeated in ``docs/comparator.md``.

Stages, from best to worst (``STAGES``):

``as_designed``
    The designed simulation agrees with the measurement by the criterion the
    seed itself used to call its MBS model valid on a crossing in service
    (seed 000 section 3.2.1: the simulated impact lies within the measured
    interval [mu - sigma, mu + sigma]; section 3.2.2: the simulated impact
    location lies inside the measured fatigue area [mu_x - sigma_x,
    mu_x + sigma_x]). Only an excess counts against the crossing: the rigid
    MBS overestimates a healthy crossing's impact (seed 000 section 3.2.1).
``moderate_degradation``
    The measured impact exceeds the designed band (the designed impact lies
    below mu - sigma) but by less than the "degraded" increase, or the
    fatigue area has moved off the designed impact location or narrowed to
    less than ``FATIGUE_AREA_NARROWING_RATIO`` of the designed one (the
    fatigue-area development of seed 000 ref. [13], section 4.2.2).
``degraded``
    Measured mean impact at least ``DEGRADED_INCREASE`` (68 %) above the
    designed one: seed 000 section 4.1.2 citing its ref. [13] (Liu, Markine
    et al., 1:15 crossing), where a 68 % increase of the measured
    acceleration went with visible damage of the crossing rail.
``highly_degraded``
    Measured mean impact at least ``HIGHLY_DEGRADED_INCREASE`` (100 %,
    i.e. double) above the designed one. The seed calls its trailing 1:9
    case highly degraded at 216 g measured against 95 g designed (+127 %,
    section 4.1.2). No source publishes the boundary itself: doubling is our
    choice between the two published points (+68 % visible damage, +127 %
    highly degraded), close to their geometric mean (+95 %), rounded to a
    number an engineer remembers.

The fatigue-area criteria only ever raise ``as_designed`` to
``moderate_degradation``: the seed's highly degraded crossing kept its
designed impact location inside the measured fatigue area (0.213 m in
0.207-0.243 m, section 4.1.2), so location alone does not grade severity.
"""

from __future__ import annotations

from dataclasses import dataclass

STAGES: tuple[str, ...] = ("as_designed", "moderate_degradation", "degraded", "highly_degraded")

# Relative increase of the measured mean impact acceleration over the designed
# simulated impact, (mu_measured - g_designed) / g_designed.
DEGRADED_INCREASE = 0.68  # seed 000 section 4.1.2, its ref. [13]: +68 % with visible damage, 1:15 crossing
HIGHLY_DEGRADED_INCREASE = 1.00  # judgement between +68 % (ref. [13]) and +127 % (seed 000: 216 g vs 95 g)

# The model-agreement band, in measured standard deviations (seed 000 section
# 3.2.1: "both simulation results were located within the interval
# [mu - sigma, mu + sigma]", the criterion the seed used to accept its model).
AGREEMENT_BAND_SIGMAS = 1.0

# Fatigue area = [mu_x - k sigma_x, mu_x + k sigma_x] of the impact locations
# (seed 000 section 2.1, k = 1: "theoretically 68 % of the wheel impacts").
FATIGUE_AREA_SIGMAS = 1.0

# A measured fatigue area narrower than this fraction of the designed
# simulated one counts as the narrowing of seed 000 ref. [13] (section 4.2.2
# describes the pattern, not a number: factor 2 is our judgement).
FATIGUE_AREA_NARROWING_RATIO = 0.5

# A worn simulation "reproduces" the measured impact level when it lies in the
# same agreement band as above (seed 000 section 4.2.2: 214 g simulated worn
# against 216 +/- 68 g measured made rail wear the main cause).
REPRODUCED_BAND_SIGMAS = AGREEMENT_BAND_SIGMAS

# Trend qualifier over per-day indicators (service.comparator.trend).
TREND_MIN_DAYS = 3  # fewer days cannot separate a slope from day-to-day scatter
TREND_P_VALUE = 0.05  # one-sided significance of a rising daily mean impact
TREND_MIN_RISE_FRACTION = 0.05  # and a rise of at least 5 % of the mean over the period (judgement)


@dataclass(frozen=True)
class StageDecision:
    """The stage and the numbers that decided it (shown in the report)."""

    stage: str
    relative_increase: float
    deciding: list[dict]
    mode: str = "design"  # "design" (against the designed simulation) or "history" (against a reference period)


def stage_index(stage: str) -> int:
    return STAGES.index(stage)


def worse(a: str, b: str) -> str:
    return a if stage_index(a) >= stage_index(b) else b


def stage_from_increase(relative_increase: float) -> str:
    """Stage implied by the relative impact increase alone (no band test)."""
    if relative_increase >= HIGHLY_DEGRADED_INCREASE:
        return "highly_degraded"
    if relative_increase >= DEGRADED_INCREASE:
        return "degraded"
    return "as_designed"


def thresholds() -> dict:
    """The scale as data, for the report and the docs."""
    return {
        "stages": list(STAGES),
        "degraded_increase": DEGRADED_INCREASE,
        "highly_degraded_increase": HIGHLY_DEGRADED_INCREASE,
        "agreement_band_sigmas": AGREEMENT_BAND_SIGMAS,
        "fatigue_area_sigmas": FATIGUE_AREA_SIGMAS,
        "fatigue_area_narrowing_ratio": FATIGUE_AREA_NARROWING_RATIO,
        "reproduced_band_sigmas": REPRODUCED_BAND_SIGMAS,
        "trend_min_days": TREND_MIN_DAYS,
        "trend_p_value": TREND_P_VALUE,
        "trend_min_rise_fraction": TREND_MIN_RISE_FRACTION,
        "sources": {
            "degraded_increase": "seed 000 (Wei et al. 2020) section 4.1.2, citing its ref. [13]: +68 % measured acceleration with visible damage on a 1:15 crossing",
            "highly_degraded_increase": "judgement between ref. [13] (+68 %) and seed 000's highly degraded 1:9 trailing crossing (216 g vs 95 g designed, +127 %)",
            "agreement_band_sigmas": "seed 000 section 3.2.1: simulated impact within measured [mu - sigma, mu + sigma] accepted the model",
            "fatigue_area_sigmas": "seed 000 section 2.1: fatigue area = [mu - sigma, mu + sigma] of the impact locations",
            "fatigue_area_narrowing_ratio": "judgement; pattern (narrowing, shift away from the TP) from seed 000 section 4.2.2 and its ref. [13]",
            "reproduced_band_sigmas": "seed 000 section 4.2.2: worn simulation 214 g vs measured 216 +/- 68 g made rail wear the main cause",
        },
    }
