"""The misfit, the locate step and the significance rule on arrays."""

import numpy as np
import pytest

from service.diagnosis.fitting import CandidateFit, decide, penalised
from service.diagnosis.locate import locate, residual_peaks, track_peaks
from service.diagnosis.metric import core_wheels, misfit, misfit_parts, split_half_noise_floor, summarise
from service.diagnosis.responses import ResponseSet, speed_bin_edges
from service.diagnosis.signatures import screen

FS = 10000.0
PRE = 50


def _impacts(n, speed_kmh, rng, extra=None, noise_g=0.5):
    t = (np.arange(550) - PRE) / FS
    rows = []
    for v in speed_kmh:
        h = np.where(t >= 0, -60 * np.exp(-t / 0.004) * np.cos(2 * np.pi * 300 * t), 0.0)
        h += np.where(t >= 0, 8 * np.exp(-t / 0.03) * np.sin(2 * np.pi * 40 * t), 0.0)
        if extra is not None:
            h += extra(t, v)
        rows.append(h + noise_g * rng.standard_normal(t.size))
    rows = np.array(rows)
    return ResponseSet(rows, rng.normal(0.24, 0.01, n), np.abs(rows[:, PRE]), np.asarray(speed_kmh, float), FS, PRE)


def test_misfit_is_zero_for_identical_responses_and_grows_with_gain_error():
    rng = np.random.default_rng(0)
    r = _impacts(30, rng.uniform(110, 150, 30), rng)
    edges = speed_bin_edges(r.speed_kmh)
    s = summarise(r, edges)
    assert misfit(s, s) == pytest.approx(0.0, abs=1e-12)
    scaled = ResponseSet(1.3 * r.histories_g, r.impact_x_m, r.impact_g, r.speed_kmh, FS, PRE)
    m13 = misfit(s, summarise(scaled, edges))
    scaled2 = ResponseSet(2.0 * r.histories_g, r.impact_x_m, r.impact_g, r.speed_kmh, FS, PRE)
    assert 0 < m13 < misfit(s, summarise(scaled2, edges))
    # a zero simulation scores the time and spectral weights (0.8) plus no location term here
    zero = ResponseSet(0 * r.histories_g, r.impact_x_m, r.impact_g, r.speed_kmh, FS, PRE)
    assert misfit(s, summarise(zero, edges)) == pytest.approx(0.8, rel=1e-6)


def test_location_term_sees_a_shift_of_the_impacts():
    rng = np.random.default_rng(1)
    r = _impacts(40, rng.uniform(110, 150, 40), rng)
    edges = speed_bin_edges(r.speed_kmh)
    shifted = ResponseSet(r.histories_g, r.impact_x_m + 0.02, r.impact_g, r.speed_kmh, FS, PRE)
    parts = misfit_parts(summarise(r, edges), summarise(shifted, edges))
    assert parts.location == pytest.approx(np.log1p((0.02 / 0.025) ** 2), rel=1e-6)
    assert parts.time == pytest.approx(0.0, abs=1e-12)


def test_core_wheels_keep_the_nose_impacts_when_a_third_of_the_wheels_hit_the_knuckle():
    # the trailing MBS baseline (lateral 1.2 +- 3.6 mm): 28 of 80 wheels take their largest hit at the wing
    # rail's knuckle, x = -0.43 to -0.31 m, the rest at the nose near 0.2 m (docs/diagnosis.md, "Trailing")
    rng = np.random.default_rng(7)
    nose = rng.normal(0.21, 0.012, 52)
    knuckle = rng.uniform(-0.43, -0.31, 28)
    x = np.concatenate([nose, knuckle])
    core = core_wheels(x)
    assert not core[52:].any()
    assert core[:52].mean() > 0.95
    # an interquartile range over all wheels would span both places and keep every wheel
    q25, q50, q75 = np.percentile(x, [25, 50, 75])
    assert np.all(np.abs(x - q50) <= 3.0 * (q75 - q25) / 1.349)
    # impacts spread along an irregularity, with a gap between the nose's and the second ones, all count
    spread = np.concatenate([rng.uniform(0.14, 0.28, 50), rng.uniform(0.6, 0.8, 30)])
    assert core_wheels(spread).all()


def test_the_nose_side_counts_while_it_holds_a_quarter_of_the_wheels():
    # the trailing plasticity period: a softer contact weakens the nose impact and 45 % of the wheels take
    # their largest hit at the knuckle; a side taken from the median then flips with a few wheels
    from service.diagnosis.metric import impact_side, robust_centre_sigma

    rng = np.random.default_rng(11)
    for n_nose in (36, 44, 20):           # 45 %, 55 % and 25 % of 80 wheels at the nose
        x = np.concatenate([rng.normal(0.22, 0.01, n_nose), rng.uniform(-0.45, -0.43, 80 - n_nose)])
        assert impact_side(x)[:n_nose].all() and not impact_side(x)[n_nose:].any()
        centre, _ = robust_centre_sigma(x)
        assert 0.19 < centre < 0.25
        assert core_wheels(x)[:n_nose].mean() > 0.9 and not core_wheels(x)[n_nose:].any()
    # fewer than a quarter at the nose: the knuckle's impacts are the period's
    x = np.concatenate([rng.normal(0.22, 0.01, 15), rng.uniform(-0.45, -0.43, 65)])
    assert robust_centre_sigma(x)[0] < -0.4
    assert impact_side(np.full(5, -0.44)).all()


def test_split_half_noise_floor_scales_with_the_noise():
    rng = np.random.default_rng(2)
    speeds = rng.uniform(110, 150, 60)
    quiet = _impacts(60, speeds, np.random.default_rng(3), noise_g=0.5)
    loud = _impacts(60, speeds, np.random.default_rng(3), noise_g=5.0)
    edges = speed_bin_edges(speeds)
    assert split_half_noise_floor(loud, edges) > 2 * split_half_noise_floor(quiet, edges)


def _ringing(frequency_of_speed, amplitude_g=6.0):
    return lambda t, v: np.where(t >= 0.005, amplitude_g * np.exp(-(t - 0.005) / 0.02)
                                 * np.sin(2 * np.pi * frequency_of_speed(v) * t), 0.0)


def test_locate_finds_the_band_and_time_window_of_a_late_ringing():
    rng = np.random.default_rng(4)
    speeds = rng.uniform(110, 150, 60)
    simulated = _impacts(60, speeds, np.random.default_rng(5))
    measured = _impacts(60, speeds, np.random.default_rng(6), extra=_ringing(lambda v: 115.0))
    edges = speed_bin_edges(speeds)
    ms, ss = summarise(measured, edges), summarise(simulated, edges)
    found = locate(measured, simulated, ms, ss)
    lo, hi = found["band_hz"]
    assert lo <= 115 <= hi and hi / lo < 4
    t0, t1 = found["time_s_after_impact"]
    assert t0 < 0.02 and t1 > 0.01
    assert found["x_m"][0] < 0.24 < found["x_m"][1]


def test_signature_of_a_fixed_wavelength_versus_a_fixed_frequency():
    rng = np.random.default_rng(7)
    speeds = np.concatenate([rng.uniform(95, 105, 30), rng.uniform(140, 150, 30)])
    edges = speed_bin_edges(speeds)
    simulated = _impacts(60, speeds, np.random.default_rng(8))
    wavelength_m = 0.08
    irregular = _impacts(60, speeds, np.random.default_rng(9), extra=_ringing(lambda v: v / 3.6 / wavelength_m))
    tracks = track_peaks(residual_peaks(summarise(irregular, edges), summarise(simulated, edges)), len(edges) - 1)
    strongest = max(tracks, key=lambda t: t["excess_decades"])
    assert strongest["speed_exponent"] == pytest.approx(1.0, abs=0.3)
    assert strongest["wavelength_m"] == pytest.approx(wavelength_m, rel=0.15)
    flexible = _impacts(60, speeds, np.random.default_rng(9), extra=_ringing(lambda v: 115.0))
    ms, ss = summarise(flexible, edges), summarise(simulated, edges)
    evidence, hints = screen(locate(flexible, simulated, ms, ss)["indicators"])
    assert evidence["wheelset_flexibility"]["plausible"]
    assert any(abs(f / 115.0 - 1) < 0.15 for f in hints["fixed_peak_guesses_hz"])
    ms, ss = summarise(irregular, edges), summarise(simulated, edges)
    evidence, hints = screen(locate(irregular, simulated, ms, ss)["indicators"])
    assert evidence["surface_irregularity"]["plausible"]
    assert any(abs(w / wavelength_m - 1) < 0.15 for w in hints["wavelength_guesses_m"])


def _fit(name, after, k):
    return CandidateFit(name, {}, {}, after, penalised(after, k), 0)


def test_significance_rule_accepts_a_clear_improvement_and_rejects_noise():
    fits = [_fit("hanging_sleeper", 0.05, 2), _fit("rail_pad_degradation", 0.2, 1)]
    accepted = decide(fits, fit_before=0.3, noise_floor=0.01, baseline_residual=0.02)
    assert accepted.mechanism == "hanging_sleeper"
    # same fits, but the mismatch is no larger than what the calibration left on the baseline
    assert decide(fits, fit_before=0.3, noise_floor=0.01, baseline_residual=0.295).mechanism == "none"
    # within the noise floor
    assert decide(fits, fit_before=0.3, noise_floor=0.2, baseline_residual=0.02).mechanism == "none"
    # an improvement of 10 % does not earn its place: it explains less than half of the excess over the baseline
    assert decide([_fit("contact_plasticity", 0.27, 1)], fit_before=0.3, noise_floor=0.001,
                  baseline_residual=0.0).mechanism == "none"
    # with a model-form residual of 0.25 on the baseline, removing 0.06 of an excess of 0.05 is enough
    assert decide([_fit("rail_pad_degradation", 0.23, 1)], fit_before=0.3, noise_floor=0.005,
                  baseline_residual=0.25).mechanism == "rail_pad_degradation"


def test_an_effect_that_also_fits_the_baseline_better_is_not_what_changed():
    """Rule 5: the effect fitted to the period under test, added to the calibrated model, scored on the baseline."""
    fits = [_fit("surface_irregularity", 0.05, 3)]
    kw = dict(fit_before=0.3, noise_floor=0.01, baseline_residual=0.2, baseline_noise_floor=0.01)
    assert decide(fits, baseline_with_effect=0.25, **kw).mechanism == "surface_irregularity"   # worse there: changed
    assert decide(fits, baseline_with_effect=0.185, **kw).mechanism == "surface_irregularity"  # within 3 floors
    declined = decide(fits, baseline_with_effect=0.12, **kw)    # fits the baseline much better too: model form
    assert declined.mechanism == "none" and declined.reasons["checks"]["absent_from_baseline"] is False
    assert "absent_from_baseline" not in decide(fits, **kw).reasons["checks"]   # not asked: rules 1-4 only


def test_parameter_penalty_orders_equal_fits_by_parameter_count():
    assert penalised(0.1, 2) > penalised(0.1, 1) > penalised(0.1, 0) == 0.1
