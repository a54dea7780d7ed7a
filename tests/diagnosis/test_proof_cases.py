"""Issue 7 proof: concealed-effect periods, one per mechanism, and a no-effect case (docs/diagnosis.md).

Each period under test is simulated with the project's MBS (sim) on a hidden crossing, with the full car,
a finer time step, seeds, noise, wheel spread and a speed mix other than anything the diagnosis was
developed on (service/diagnosis/proof.py); the diagnosis, which fits with sim itself, is told nothing of
the effect. Required: the right mechanism, the main parameter recovered (sleeper
position within one sleeper spacing and gap within 50 %; bending frequency within 15 %; wavelength
within 15 %; pad stiffness ratio within 0.2; irregularity amplitude within 50 %), and
fit.after <= fit.before / 2; on two halves of one healthy period, `none`.
"""

import json
from concurrent.futures import ProcessPoolExecutor

import pytest

from service.diagnosis.diagnose import diagnose
from service.diagnosis.proof import PROOF_CASES, evaluate_case, proof_periods

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(2) as executor:
        yield executor


# Cases known not to pass, with the measured figure (docs/diagnosis.md, proof table). Empty since the
# calibration fits the crossing's shape (2026-12-14: 8 of 8; the pads were declined at 2.7 noise floors before).
KNOWN_FAILURES: dict[str, str] = {}


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[c]))
                                  if c in KNOWN_FAILURES else c for c in PROOF_CASES])
def test_concealed_effect_is_named_fitted_and_improves_the_fit(case, pool):
    baseline, under_test = proof_periods(case)
    report = diagnose(baseline, under_test, "XO-PROOF", executor=pool)
    verdict = evaluate_case(case, report)
    assert report["fit"]["metric"] == "aligned_response_misfit"
    json.dumps(report)   # plain JSON, as the job result and `shm diagnose --json` need
    assert set(report) >= {"crossing_id", "mismatch", "mechanism", "parameters", "ranking", "fit"}
    assert verdict["mechanism_ok"], verdict
    for name, check in verdict["parameters"].items():
        assert check["ok"], (name, check)
    assert verdict["fit_ok"], verdict
    if case == "none":
        assert report["parameters"] == {} and report["fit"]["after"] == report["fit"]["before"]


# The other model form (docs/diagnosis.md, "Another model form"): periods made with the reduced moving-track
# model, diagnosed with the MBS. What must hold there is that the diagnosis never names a wrong mechanism
# (it may decline, `none`, when the MBS cannot follow the other form's response to the effect), and that two
# halves of one healthy period are `none`. (The nose wear was named there until the calibration fitted the
# crossing's shape; since, it is declined at 43 % of the excess removed, rule 3 asks for half: 2026-12-14,
# 1 of 8 named right, none wrong.) Four of the eight cases, to keep CI under 40 minutes (the whole table:
# benchmarks/diagnosis_proof_table.py --forward reduced): none, the pads and the wear, which named a wrong
# mechanism without the discrepancy, and the lateral spread, whose best-ranked candidate is a wrong one.
@pytest.mark.parametrize("case", ["none", "rail_pad_degradation", "lateral_wheel_spread", "rail_geometry_wear"])
def test_other_model_form_never_names_a_wrong_mechanism(case, pool):
    baseline, under_test = proof_periods(case, forward="reduced")
    report = diagnose(baseline, under_test, "XO-PROOF", executor=pool)
    assert report["mechanism"] in ("none", case), (report["mechanism"], report["significance"])
    if case == "none":
        assert evaluate_case(case, report)["passed"], report["significance"]


# Trailing trains (docs/diagnosis.md, "Trailing"): a quarter to a half of the wheels hit the wing rail's
# knuckle instead of the nose; the core wheels are the nose's (metric.impact_side), so a voided sleeper is
# named and fitted as on facing periods (before: lateral_wheel_spread, a wrong mechanism), and so is a softer
# contact, which moves the period's median impact to the knuckle (with the median's side: declined, noise
# floor 0.57).
@pytest.mark.parametrize("case", ["hanging_sleeper", "contact_plasticity"])
def test_trailing_period_names_and_fits_the_mechanism(case, pool):
    baseline, under_test = proof_periods(case, direction="trailing")
    report = diagnose(baseline, under_test, "XO-PROOF", executor=pool)
    verdict = evaluate_case(case, report)
    assert verdict["passed"], verdict
