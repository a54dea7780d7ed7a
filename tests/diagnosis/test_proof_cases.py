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


# Cases known not to pass, with the measured figure (docs/diagnosis.md, proof table); none at present.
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
