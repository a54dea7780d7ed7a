"""The diagnosis' forward model is the project's MBS: its calibrated values and the candidates' effects reach
``sim`` (service/diagnosis/mbs_model.py)."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from service.diagnosis import mbs_model
from service.diagnosis.candidates import CANDIDATES
from service.diagnosis.model import EffectSettings, WheelCases
from sim.effects import make_effect

CASES = WheelCases(np.full(3, 130.0), np.array([-1.0, 0.0, 1.0]))
WINDOW_S = (-0.005, 0.05)
SAMPLE_PROFILES = Path(__file__).resolve().parents[2] / "sample_data" / "worn" / "profiles.json"


@pytest.fixture(scope="module")
def designed():
    return mbs_model.simulate(CASES, mbs_model.DEFAULT, window_s=WINDOW_S)


def test_every_candidate_start_is_a_valid_sim_effect():
    context = {"fatigue_area_m": [0.19, 0.24], "impact_x_slope_m_per_mm": -8e-3, "calibrated": mbs_model.DEFAULT}
    for mechanism, candidate in CANDIDATES.items():
        for start in candidate.starts(context)[:3]:
            values = {p.name: float(np.clip(start[p.name], *p.bounds)) for p in candidate.parameters}
            for effect_id, params in mbs_model.sim_effects(candidate.settings(values, context)):
                make_effect(effect_id, **params)   # raises on a value sim refuses


def test_calibrated_values_reach_the_simulator(designed):
    assert designed.histories_g.shape == (3, 550)
    # the pre-impact sample is the largest |a| in the crossing zone, at the designed impact (0.17-0.26 m)
    assert np.all(np.abs(designed.histories_g[:, 50]) >= np.abs(designed.histories_g).max(axis=1) - 1e-9)
    assert np.all((designed.impact_x_m > 0.15) & (designed.impact_x_m < 0.27))
    gained = mbs_model.simulate(CASES, replace(mbs_model.DEFAULT, sensor_gain=0.5), window_s=WINDOW_S)
    np.testing.assert_allclose(gained.histories_g, 0.5 * designed.histories_g, rtol=1e-9, atol=1e-12)
    shifted = mbs_model.simulate(CASES, replace(mbs_model.DEFAULT, geometry_shift_m=0.04), window_s=WINDOW_S)
    assert np.median(shifted.impact_x_m - designed.impact_x_m) == pytest.approx(0.04, abs=0.006)
    filtered = mbs_model.simulate(CASES, replace(mbs_model.DEFAULT, sensor_cutoff_hz=300.0), window_s=WINDOW_S)
    assert np.abs(filtered.histories_g).max() < 0.8 * np.abs(designed.histories_g).max()


def test_the_lateral_spread_effect_moves_the_wheels_not_the_model():
    wide = mbs_model.lateral_offsets_mm(CASES, mbs_model.DEFAULT, EffectSettings(lateral_std_change_mm=2.0))
    base = mbs_model.lateral_offsets_mm(CASES, mbs_model.DEFAULT, EffectSettings())
    np.testing.assert_allclose(wide[[0, 2]], base[[0, 2]] * (mbs_model.DEFAULT.lateral_std_mm + 2.0)
                               / mbs_model.DEFAULT.lateral_std_mm)
    assert mbs_model.sim_effects(EffectSettings(lateral_std_change_mm=2.0)) == []
    far = mbs_model.lateral_offsets_mm(WheelCases(np.full(1, 130.0), np.array([50.0])), mbs_model.DEFAULT, EffectSettings())
    assert far[0] == mbs_model.LATERAL_LIMIT_MM


def test_measured_profiles_replace_the_designed_contact_tables(designed):
    worn = replace(mbs_model.DEFAULT, profiles_json=json.dumps(json.loads(SAMPLE_PROFILES.read_text()), sort_keys=True))
    out = mbs_model.simulate(CASES, worn, window_s=WINDOW_S)
    # the worn sample crossing (nose 1.0 mm, wing 0.7 mm deeper) drops the wheel further: the nose takes it
    # later and harder (measured 0.34 m, 84-108 g against 0.19-0.22 m, 35-48 g designed)
    assert np.median(out.impact_x_m) > np.median(designed.impact_x_m) + 0.05
    assert np.median(out.impact_g) > 1.5 * np.median(designed.impact_g)


def test_the_proofs_other_vehicle_and_track_reach_the_simulator_beside_the_calibrated_values(designed):
    from service.diagnosis.proof import OTHER_VEHICLE_TRACK, hidden_crossing

    other = hidden_crossing("designed", "other")
    overrides = other.overrides()
    assert overrides["vehicle"] == OTHER_VEHICLE_TRACK["vehicle"]
    # the calibrated values stay in their section beside the other track's damping and bending stiffness
    assert overrides["track"]["pad_stiffness_N_per_m"] == other.pad_stiffness_N_per_m
    assert overrides["track"]["pad_damping_Ns_per_m"] == OTHER_VEHICLE_TRACK["track"]["pad_damping_Ns_per_m"]
    assert mbs_model.DEFAULT.overrides().keys() == {"track", "contact"}
    heavier = mbs_model.simulate(CASES, replace(mbs_model.DEFAULT, other_overrides_json=other.other_overrides_json),
                                 window_s=WINDOW_S)
    assert not np.allclose(heavier.histories_g, designed.histories_g, atol=0.5)
    with pytest.raises(ValueError, match="vehicle_track"):
        hidden_crossing("designed", "another")


def test_the_simulated_sensor_sits_where_the_recordings_accelerometer_is(designed):
    at_default = mbs_model.simulate(replace(CASES, sensor_x_m=0.30), mbs_model.DEFAULT, window_s=WINDOW_S)
    np.testing.assert_allclose(at_default.histories_g, designed.histories_g, rtol=1e-9, atol=1e-9)
    # a sensor 0.6 m further on (past the next sleeper) sees the impact near 0.21 m weaker
    far = mbs_model.simulate(replace(CASES, sensor_x_m=0.90), mbs_model.DEFAULT, window_s=WINDOW_S)
    assert np.abs(far.histories_g[:, 50]).mean() < 0.8 * np.abs(designed.histories_g[:, 50]).mean()
