"""With measured profiles the baseline is calibrated on the crossing that reproduces it better (slow).

docs/diagnosis.md, "Decisions and gaps": a crossing of another design than ours is calibrated on its own
measured profiles, one built as designed keeps the designed crossing with its calibrated shape.
"""

from concurrent.futures import ProcessPoolExecutor

import pytest

from service.diagnosis.calibrate import calibrate_on_the_closer_crossing
from service.diagnosis.diagnose import WINDOW_S
from service.diagnosis.evaluation import Evaluator
from service.diagnosis.proof import BASELINE_CASE, hidden_crossing, simulate_period

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(2) as executor:
        yield executor


def _calibrate(geometry, pool):
    # 60 evaluations a block instead of the diagnosis' 150: the two crossings differ by far more than the
    # search's convergence
    baseline = simulate_period(n_wheels=48, crossing=hidden_crossing(geometry), **BASELINE_CASE).window(WINDOW_S)
    return calibrate_on_the_closer_crossing(baseline, Evaluator.for_measured(baseline),
                                            hidden_crossing("uk").profiles_json, max_evaluations=60, executor=pool)


def test_a_crossing_of_another_design_is_calibrated_on_its_measured_profiles(pool):
    # the UK 56E1 1:9.25 benchmark crossing against our designed 54E1 1:9 one (0.09-0.12 with the shape's scales)
    calibration, parameters, crossing = _calibrate("uk", pool)
    assert crossing == "measured profiles"
    assert parameters.profiles_json == hidden_crossing("uk").profiles_json
    assert calibration.misfit < 0.07


def test_a_crossing_built_as_designed_keeps_the_designed_calibration(pool):
    calibration, parameters, crossing = _calibrate("designed", pool)
    assert crossing == "designed"
    assert calibration.parameters.profiles_json is None
    # the period under test still runs on the profiles, without the designed shape's scales
    assert parameters.profiles_json == hidden_crossing("uk").profiles_json
    assert (parameters.geometry_x_scale, parameters.geometry_rise_scale) == (1.0, 1.0)
