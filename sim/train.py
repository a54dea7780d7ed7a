"""The sensor signal of a whole train: each wheel's passage simulated and the responses superposed."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sim.case import build_case
from sim.exceptions import ParameterError
from sim.options import SimulationOptions
from sim.run import run_batched
from sim.vehicle import GRAVITY_M_PER_S2

__all__ = ["simulate_train_passage"]


def simulate_train_passage(options: SimulationOptions, axle_positions_m, lateral_mm=None, load_factors=None,
                           pre_s: float = 0.5, post_s: float = 0.5, sample_rate_hz: float = 10000.0):
    """Sensor vertical acceleration (g) of a whole train at ``sample_rate_hz``.

    ``axle_positions_m``: distance of each axle behind the first (m, increasing).
    Each wheel's passage is simulated on its own (its own lateral offset and
    load factor; the leading-wheel model of :func:`simulate`) and the sensor
    responses are superposed at the times the wheels reach the sensor; the
    track is linear, and the wheels of one bogie (2.5 m apart) add little
    to each other's response at the sensor. Returns ``(time_s, sensor_g,
    wheel_times_s)`` with ``time_s = 0`` at the start of the record and
    ``wheel_times_s[k]`` when wheel k is at x = 0.
    """
    axles = np.asarray(axle_positions_m, dtype=float)
    n_w = len(axles)
    lateral_mm = np.zeros(n_w) if lateral_mm is None else np.asarray(lateral_mm, dtype=float)
    load_factors = np.ones(n_w) if load_factors is None else np.asarray(load_factors, dtype=float)
    if len(lateral_mm) != n_w or len(load_factors) != n_w:
        raise ParameterError("lateral_mm and load_factors need one value per axle")
    if abs(1e4 - sample_rate_hz) > 1e-6:
        raise ParameterError("the simulator writes at its output step, 10000 Hz")
    speed = options.speed_kmh / 3.6
    lo, hi = options.x_window_m
    t_zero_first = pre_s
    duration = pre_s + axles[-1] / speed + post_s
    n = int(round(duration * sample_rate_hz)) + 1
    signal = np.zeros(n)
    wheel_times = t_zero_first + axles / speed
    groups: dict[float, list[int]] = {}
    for k, lf in enumerate(load_factors):
        groups.setdefault(round(float(lf), 4), []).append(k)
    for lf, idx in groups.items():
        opt = SimulationOptions(**{**asdict(options), "load_factor": lf, "wheels": 1, "effects": list(options.effects)})
        case = build_case(opt)
        integ, x_out, _, _, _ = run_batched(case, lateral_mm[idx])
        acc_g = integ.observed["sensor_acc"] / GRAVITY_M_PER_S2
        # time at which this wheel passes x = 0 inside its own run
        t_x0 = (0.0 - lo) / speed if options.direction == "facing" else (hi - 0.0) / speed
        # 5 ms cosine tapers at both ends of each wheel's window so that its
        # start-up and its cut at x = +-2 m do not step the sum.
        taper = np.ones(acc_g.shape[0])
        n_t = min(50, acc_g.shape[0] // 4)
        ramp = 0.5 * (1 - np.cos(np.pi * np.arange(n_t) / n_t))
        taper[:n_t], taper[-n_t:] = ramp, ramp[::-1]
        for j, k in enumerate(idx):
            start = int(round((wheel_times[k] - t_x0) * sample_rate_hz))
            seg = (acc_g[:, j] - acc_g[0, j]) * taper
            a, b = max(start, 0), min(start + len(seg), n)
            if b > a:
                signal[a:b] += seg[a - start: b - start]
    time_s = np.arange(n) / sample_rate_hz
    return time_s, signal, wheel_times
