"""The baseline's model-form discrepancy carried to the period under test (service/diagnosis/discrepancy.py)."""

import numpy as np
import pytest

from service.diagnosis.discrepancy import (BaselineDiscrepancy, matched_noise_floor, matched_selections, shrinkage_weight,
                                           matched_summary)
from service.diagnosis.metric import misfit, summarise
from service.diagnosis.responses import ResponseSet, speed_bin_edges

FS = 10000.0
PRE = 50


def _period(speed_kmh, rng, *, ringing_g=0.0, extra_g=0.0, noise_g=0.5, x_centre_m=0.24):
    """Impact-aligned histories (g): an impact, a 40 Hz track mode; ``ringing_g`` a lightly damped 330 Hz
    ringing (a model-form difference: the one the reduced model has and the MBS not), ``extra_g`` a 115 Hz
    late oscillation (a change since the baseline)."""
    t = (np.arange(550) - PRE) / FS
    rows = []
    for _ in speed_kmh:
        h = np.where(t >= 0, -60 * np.exp(-t / 0.003) + 8 * np.exp(-t / 0.03) * np.sin(2 * np.pi * 40 * t), 0.0)
        h += np.where(t >= 0, ringing_g * np.exp(-t / 0.02) * np.cos(2 * np.pi * 330 * t), 0.0)
        h += np.where(t >= 0.008, extra_g * np.sin(2 * np.pi * 115 * (t - 0.008)), 0.0)
        rows.append(h + noise_g * rng.standard_normal(t.size))
    rows = np.array(rows)
    n = len(speed_kmh)
    return ResponseSet(rows, rng.normal(x_centre_m, 0.008, n), np.abs(rows[:, PRE]), np.asarray(speed_kmh, float), FS, PRE)


def test_matched_selections_take_the_nearest_baseline_wheels_even_outside_its_speed_range():
    speed = np.array([110, 115, 120, 125, 130, 135, 140, 145, 150] * 4, float)
    selections = matched_selections(speed, [90.0, 130.0, 150.0])
    assert all(s.sum() == 12 for s in selections)        # an equal share: 36 wheels / 3 groups
    assert speed[selections[0]].max() <= 120.0           # below the baseline's range: its slowest wheels
    assert speed[selections[2]].min() >= 140.0
    assert np.all(np.abs(speed[selections[1]] - 130.0) <= 10.0)
    assert not matched_selections(speed, [float("nan"), 130.0])[0].any()


def test_without_an_effect_the_corrected_simulation_is_the_measured_baseline():
    rng = np.random.default_rng(1)
    baseline = _period(rng.uniform(110, 150, 60), rng, ringing_g=25.0)
    under_test = _period(rng.uniform(100, 140, 60), rng, ringing_g=25.0)
    simulated = _period(rng.uniform(100, 140, 30), rng, noise_g=0.0, x_centre_m=0.22)   # another model form
    edges = speed_bin_edges(under_test.speed_kmh)
    measured = summarise(under_test, edges)
    matched = matched_summary(baseline, measured)
    s0 = summarise(simulated, edges)
    corrected = BaselineDiscrepancy.between(matched, s0).apply(s0)
    for b in range(len(edges) - 1):
        np.testing.assert_allclose(corrected.mean_history_g[b], matched.mean_history_g[b], atol=1e-9)
        np.testing.assert_allclose(corrected.mean_gws[b], matched.mean_gws[b], rtol=1e-6)
    # the impact locations move onto the baseline's quantiles
    assert np.median(corrected.impact_x_m) == pytest.approx(np.median(baseline.impact_x_m), abs=1.5e-3)
    # the ringing the simulation lacks is a misfit as it is, scatter once corrected
    noise = matched_noise_floor(baseline, measured)
    assert misfit(measured, s0) > 20 * misfit(measured, corrected)
    assert misfit(measured, corrected) < 6 * noise


def test_a_change_since_the_baseline_is_matched_by_the_same_change_in_the_model():
    rng = np.random.default_rng(2)
    baseline = _period(rng.uniform(110, 150, 60), rng, ringing_g=25.0)
    under_test = _period(rng.uniform(110, 150, 60), rng, ringing_g=25.0, extra_g=6.0)
    edges = speed_bin_edges(under_test.speed_kmh)
    measured = summarise(under_test, edges)
    draws = rng.uniform(110, 150, 30)
    s0 = summarise(_period(draws, np.random.default_rng(3), noise_g=0.0), edges)
    discrepancy = BaselineDiscrepancy.between(matched_summary(baseline, measured), s0)
    with_effect = summarise(_period(draws, np.random.default_rng(3), noise_g=0.0, extra_g=6.0), edges)
    wrong_effect = summarise(_period(draws, np.random.default_rng(3), noise_g=0.0, extra_g=-6.0), edges)
    before = misfit(measured, discrepancy.apply(s0))
    after = misfit(measured, discrepancy.apply(with_effect))
    assert after < 0.3 * before
    assert misfit(measured, discrepancy.apply(wrong_effect)) > before


def test_the_baseline_noise_floor_falls_with_more_wheels():
    rng = np.random.default_rng(4)
    like = summarise(_period(rng.uniform(110, 150, 40), rng), speed_bin_edges(rng.uniform(110, 150, 40)))
    few = matched_noise_floor(_period(rng.uniform(110, 150, 30), rng, noise_g=3.0), like)
    many = matched_noise_floor(_period(rng.uniform(110, 150, 240), rng, noise_g=3.0), like)
    assert 0 < many < 0.5 * few


def test_the_shrinkage_carries_the_model_form_and_leaves_the_scatter():
    # seed-independent arithmetic of discrepancy.shrinkage_weight: residual = model form + one noise floor
    assert shrinkage_weight(0.46, 0.005) == pytest.approx(1 - 0.005 / 0.46)
    assert shrinkage_weight(0.010, 0.012) == 0.0          # the calibration is at the scatter: nothing to carry
    assert 0.4 < shrinkage_weight(0.03, 0.012) < 0.7
    assert shrinkage_weight(0.0, 0.01) == 0.0


def test_a_shrunk_discrepancy_moves_the_model_part_of_the_way():
    rng = np.random.default_rng(5)
    baseline = _period(rng.uniform(110, 150, 60), rng, ringing_g=25.0)
    edges = speed_bin_edges(baseline.speed_kmh)
    matched = matched_summary(baseline, summarise(baseline, edges))
    s0 = summarise(_period(rng.uniform(110, 150, 30), rng, noise_g=0.0), edges)
    half = BaselineDiscrepancy.between(matched, s0, 0.5).apply(s0)
    for b in range(len(edges) - 1):
        np.testing.assert_allclose(half.mean_history_g[b], 0.5 * (matched.mean_history_g[b] + s0.mean_history_g[b]))
    full = BaselineDiscrepancy.between(matched, s0, 1.0).apply(s0)
    assert misfit(matched, full) < misfit(matched, half) < misfit(matched, s0)
