"""The calibration starts from the crossing shape that fits the baseline best (calibrate.best_start): a crossing
built with a shorter, shallower dip than the designed one is not calibrated from the designed shape."""

from dataclasses import replace

import pytest

from service.diagnosis import mbs_model
from service.diagnosis.calibrate import best_start
from service.diagnosis.diagnose import WINDOW_S
from service.diagnosis.evaluation import Evaluator
from service.diagnosis.proof import HIDDEN_CROSSING, simulate_period


def _start(crossing):
    baseline = simulate_period(n_wheels=20, seed=41, crossing=crossing).window(WINDOW_S)
    evaluator = Evaluator.for_measured(baseline)
    start, scored = best_start(baseline, evaluator, mbs_model.DEFAULT, mbs_model.CALIBRATION_STARTS)
    return start, dict((tuple(o.values()), m) for o, m in scored)


@pytest.mark.slow
def test_the_calibration_starts_at_the_shape_the_crossing_was_built_with():
    designed, _ = _start(HIDDEN_CROSSING)
    assert (designed.geometry_x_scale, designed.geometry_rise_scale) == (1.0, 1.0)
    short = replace(HIDDEN_CROSSING, geometry_x_scale=0.6, geometry_rise_scale=0.6)
    shortened, short_scores = _start(short)
    # the starts either side of the built 0.6 x 0.6, not the designed shape
    assert shortened.geometry_x_scale in (0.45, 0.7) and shortened.geometry_rise_scale in (0.4, 0.7)
    # measured 0.26 against 0.36 from the designed shape (20 wheels)
    assert short_scores[(shortened.geometry_x_scale, shortened.geometry_rise_scale)] < 0.9 * short_scores[(1.0, 1.0)]
    # the closed-form part of each start still places the impacts: the shift is re-estimated per shape
    assert abs(shortened.geometry_shift_m - HIDDEN_CROSSING.geometry_shift_m) < 0.08
