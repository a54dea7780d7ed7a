"""The sensor's own noise added to a simulation before it is compared with a recording (change.SensorNoise)."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.model import G0_M_PER_S2
from service.diagnosis.change import WINDOW_S, SensorNoise, wheel_features
from service.diagnosis.loading import QUIET_MARGIN_S, load_files, quiet_windows
from service.diagnosis.responses import ResponseSet
from tests.diagnosis.external_benchmark import EXTERNAL

RATE_HZ = 10_000.0


def _decaying_impacts(n_wheels: int, n_samples: int, pre: int) -> np.ndarray:
    """Impact-like histories, g: a 300 Hz ring decaying with 8 ms, so the window's late slices are quiet."""
    t = (np.arange(n_samples) - pre) / RATE_HZ
    ring = 40.0 * np.exp(-np.clip(t, 0, None) / 0.008) * np.sin(2 * np.pi * 300.0 * t) * (t >= 0)
    return np.tile(ring, (n_wheels, 1)) * np.linspace(0.8, 1.2, n_wheels)[:, None]


def test_a_simulation_with_the_sensor_noise_added_has_the_features_of_the_noisy_recording():
    """Uncorrelated powers add: the noise-free response plus the noise's measured powers gives the features of
    response + noise (within sampling), where the noise-free response alone is tens of dB off late in the
    window."""
    rng = np.random.default_rng(7)
    pre = int(round(-WINDOW_S[0] * RATE_HZ))
    n_samples = pre + int(round(WINDOW_S[1] * RATE_HZ))
    clean = _decaying_impacts(64, n_samples, pre)
    noise_g = 1.5
    noisy = clean + noise_g * rng.standard_normal(clean.shape)
    quiet = noise_g * rng.standard_normal((32, n_samples))
    x = np.full(64, 0.22)
    speed = np.full(64, 140.0)
    recorded = ResponseSet(noisy, x, np.abs(noisy[:, pre]), speed, RATE_HZ, pre, quiet_g=quiet)
    simulated = ResponseSet(clean, x, np.abs(clean[:, pre]), speed, RATE_HZ, pre)
    noise = SensorNoise.of(recorded)
    measured, with_noise, without = (wheel_features(recorded), wheel_features(simulated, noise),
                                     wheel_features(simulated))
    late = slice(-4, None)
    assert np.abs(measured.envelope_db.mean(0) - with_noise.envelope_db.mean(0)).max() < 0.5
    assert np.abs(measured.envelope_db.mean(0)[late] - without.envelope_db.mean(0)[late]).min() > 10.0
    assert np.abs(measured.gws_db.mean(0) - with_noise.gws_db.mean(0)).max() < 1.0
    # a set without quiet windows has no noise to add
    assert SensorNoise.of(simulated) is None


def test_quiet_windows_keep_clear_of_every_wheel():
    length = 650
    start_ns = 0
    z = np.arange(30_000, dtype=float)       # 3 s at 10 kHz; the value is the sample number
    wheels_ns = [1.2e9, 1.8e9]
    windows = quiet_windows([(start_ns, z)], wheels_ns, RATE_HZ, length)
    assert windows.shape[1] == length and windows.shape[0] > 0
    samples = windows * G0_M_PER_S2            # back from g to the sample numbers
    t_s = samples / RATE_HZ
    clear = (t_s < 1.2 - QUIET_MARGIN_S) | (t_s > 1.8 + QUIET_MARGIN_S)
    assert clear.all()
    # before: 0..0.8 s holds 12 whole windows of 65 ms; after: 2.2..3.0 s another 12
    assert windows.shape[0] == 24
    assert quiet_windows([(start_ns, z)], [], RATE_HZ, length).shape == (0, length)


@pytest.mark.skipif(not EXTERNAL.is_dir(), reason="the external recordings are not beside the project")
def test_a_recording_gives_its_quiet_windows():
    path = sorted((EXTERNAL / "ext_baseline_facing").glob("*.mcap"))[0]
    period = load_files([path], "one recording")
    assert period.quiet_g is not None and period.quiet_g.shape[0] >= 4
    # the quiet sensor is far below an impact: tens of dB
    noise = SensorNoise.of(period)
    assert 10 * np.log10(np.median(period.impact_g) ** 2 / noise.slice_power_g2) > 20.0
