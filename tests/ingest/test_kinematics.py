"""Pulse pairing, direction and speed (pure functions)."""

import numpy as np
import pytest

from ingest.kinematics import axle_spacings_m, pair_wheels
from ingest.pulses import PulseDetector

A_X, B_X = -7.2, -6.0


def _times(axles_m, speed_kmh, direction="facing", t0=10.0):
    v = speed_kmh / 3.6
    s = 1 if direction == "facing" else -1
    t_tp = t0 + np.asarray(axles_m) / v
    return t_tp + s * A_X / v, t_tp + s * B_X / v


@pytest.mark.parametrize("direction", ["facing", "trailing"])
def test_pairing_with_axles_closer_than_the_sensors(direction):
    # 0.9 m between axles < 1.2 m between sensors: pulses of two wheels interleave
    axles = [0.0, 0.9, 1.8, 20.0]
    ta, tb = _times(axles, 100.0, direction)
    kin = pair_wheels(ta, tb, A_X, B_X)
    assert kin.direction_sign == (1 if direction == "facing" else -1)
    assert np.allclose(kin.speed_m_per_s * 3.6, 100.0)
    assert np.allclose(axle_spacings_m(kin), np.diff(axles))


@pytest.mark.parametrize("missing", ["a", "b"])
def test_a_missed_pulse_drops_only_that_wheel(missing):
    axles = [0.0, 2.5, 19.0, 21.5]
    ta, tb = _times(axles, 140.0)
    if missing == "a":
        ta = np.delete(ta, 2)
    else:
        tb = np.delete(tb, 2)
    kin = pair_wheels(ta, tb, A_X, B_X)
    assert len(kin) == 3
    assert np.allclose(kin.speed_m_per_s * 3.6, 140.0)


def test_direction_from_sensor_positions_not_names():
    ta, tb = _times([0.0, 2.5], 80.0, "facing")
    # the same pulse times with the sensors' positions swapped is a trailing move
    assert pair_wheels(ta, tb, A_X, B_X).direction_sign == 1
    assert pair_wheels(tb, ta, A_X, B_X).direction_sign == -1


@pytest.mark.parametrize("phase", [0.0, 0.25, 0.5, 0.77])
def test_centroid_timing_is_sub_sample(phase):
    rate = 10000.0
    t = np.arange(2000) / rate
    centre = 0.1 + phase / rate
    volts = (3.0 * np.exp(-0.5 * ((t - centre) / 0.0008) ** 2)).astype(np.float32)
    found, peak, *_ = PulseDetector().detect(volts)
    assert len(found) == 1
    # without noise the thresholded centroid is off by ~0.001 sample (discretisation)
    assert abs(found[0] / rate - centre) < 1e-2 / rate
