"""Seed 000 (Wei et al., Sensors 2020, 20, 2880) section 4, from its numbers.

Measured (section 4.1.1, Fig. 21): 78 wheels, 216 +/- 68 g, fatigue area 0.207-0.243 m.
Designed simulation (section 4.1.2, Figs. 22-23): 95 g at 0.213 m, transition region 0.182-0.225 m,
270 kN (Fig. 27). Worn simulation with the measured profiles (section 4.2.2, Figs. 25-27): 214 g at
0.256 m, transition region 0.244-0.264 m, 438 kN, contact loss 0.27-0.46 m.
"""

import pytest

from service.comparator import MeasuredIndicators, SimulatedIndicators, assess

MEASURED = MeasuredIndicators(n_wheels=78, impact_g_mean=216.0, impact_g_std=68.0,
                              fatigue_area_m=(0.207, 0.243), direction="trailing")
DESIGNED = SimulatedIndicators(impact_g=95.0, impact_x_m=0.213, transition_region_m=(0.182, 0.225),
                               peak_contact_force_kN=270.0)
WORN = SimulatedIndicators(impact_g=214.0, impact_x_m=0.256, transition_region_m=(0.244, 0.264),
                           peak_contact_force_kN=438.0, contact_loss_m=[[0.27, 0.46]])


@pytest.fixture(scope="module")
def report():
    return assess(MEASURED, DESIGNED, WORN)


def test_stage_is_highly_degraded(report):
    assert report["stage"] == "highly_degraded"
    assert report["relative_increase"] == pytest.approx(216 / 95 - 1)
    assert any("216.0 g" in text and "+127 %" in text for text in report["decided_by"])


def test_primary_source_is_rail_geometry_wear(report):
    first = report["damage_sources"][0]
    assert first["id"] == "rail_geometry_wear" and first["rank"] == 1 and first["status"] == "verified"
    evidence = first["evidence"]
    assert evidence["reproduces_measured_impact"] is True
    assert evidence["explained_fraction_of_increase"] == pytest.approx((214 - 95) / (216 - 95))
    # Seed 000 section 4.2.2: the transition region narrows (0.043 -> 0.020 m) and moves away from the TP.
    assert evidence["transition_region_size_ratio"] == pytest.approx(0.020 / 0.043)
    assert evidence["transition_region_shift_m"] > 0.04


def test_impact_location_residual_flagged_for_diagnosis(report):
    (residual,) = report["residuals"]
    assert residual["indicator"] == "impact_x_m"
    assert residual["measured"] == [0.207, 0.243] and residual["simulated"] == 0.256
    assert residual["handed_to"] == "diagnosis"
    # Seed 000 section 4.2.2 suspects uneven ballast settlement: a voided (hanging) sleeper.
    suspected = [s for s in report["damage_sources"] if s["status"] == "suspected"]
    assert [s["id"] for s in suspected] == ["hanging_sleeper"]
    assert suspected[0]["rank"] == 2


def test_designed_location_inside_fatigue_area_does_not_decide(report):
    # Seed 000 section 4.1.2: 0.213 m lies inside 0.207-0.243 m; the impact level alone decides.
    shift = next(c for c in report["criteria"] if c["criterion"] == "fatigue_area_shift")
    assert shift["met"] is False and shift["decided"] is False


def test_without_profiles_wear_is_only_suspected():
    report = assess(MEASURED, DESIGNED)
    assert report["stage"] == "highly_degraded"
    first = report["damage_sources"][0]
    assert first["id"] == "rail_geometry_wear" and first["status"] == "suspected"
    assert report["residuals"][0]["indicator"] == "impact_g_mean"


def test_seed000_section3_facing_crossing_is_as_designed():
    # Seed 000 section 3.2: 500 regular wheels, 47.15 +/- 17.65 g, fatigue area 0.221-0.249 m; the MBS impact
    # lay above the mean and inside mu +/- sigma at 0.231 m (the seed prints no value: 52 g is the
    # illustrative figure of docs/spec/interfaces.md).
    measured = MeasuredIndicators(n_wheels=500, impact_g_mean=47.15, impact_g_std=17.65, fatigue_area_m=(0.221, 0.249))
    report = assess(measured, SimulatedIndicators(impact_g=52.0, impact_x_m=0.231), None)
    assert report["stage"] == "as_designed"
    assert report["damage_sources"] == [] and report["residuals"] == []


def test_seed_stage_holds_within_sampling_uncertainty(report):
    # 78 wheels, sigma 68 g: the mean is known to +/- 7.7 g (1 SE), so the +127 % is +111 to +143 % (95 %).
    increase = next(c for c in report["criteria"] if c["criterion"] == "impact_increase")
    low, high = increase["relative_increase_95ci"]
    assert low == pytest.approx(1.27 - 1.96 * (216 / 95) * 68 / 216 / 78**0.5, abs=0.01)
    assert low > 1.0 and high < 1.5
