"""The simulated side: the designed and the worn crossing under the measured traffic (via :mod:`sim`).

Each condition is a Monte Carlo of the simulator over the parameter set's
wheel-to-wheel spread (``wheels`` > 1), at the median measured speed of the
selected traffic and in its direction, so both sides of the comparison are
distributions. The Monte Carlo's most central wheel (lateral offset nearest
the mean) gives the curves of the report (contact forces), the transition
region and the peak force, the counterpart of seed 000's single ideal wheel;
the sensor window is the Monte Carlo mean aligned on each wheel's impact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from service.comparator.indicators import SimulatedIndicators
from service.comparator.measured import Traffic


@dataclass
class SimulatedSide:
    indicators: SimulatedIndicators
    impact_x_m_samples: list[float]
    impact_g_samples: list[float]
    aligned_time_s: list[float] | None
    aligned_g: list[float] | None
    contact_force: dict | None
    summary: dict  # the simulator's own JSON (model, parameters, elapsed_s)
    wall_s: float = 0.0  # wall time of simulate_condition, s


def _options(installation, traffic, profiles, wheels: int, seed: int):
    from sim.simulation import SimulationOptions

    # the simulated sensor sits where the recordings' accelerometer is (docs/spec/recording-format.md accelerometer_x_m),
    # not at the parameter set's 0.30 m
    return SimulationOptions(angle=installation.crossing_angle, rail=installation.rail_profile,
                             direction=traffic.direction, speed_kmh=traffic.speed_kmh_median,
                             profiles=profiles, wheels=wheels, seed=seed,
                             parameter_overrides={"track": {"sensor_x_m": float(installation.accelerometer_x_m)}})


def simulate_condition(installation, traffic, profiles=None, wheels: int = 200, seed: int = 0) -> SimulatedSide:
    """Monte Carlo of ``wheels`` wheels for ``profiles`` (None: the designed crossing).

    Impact level and location come from the whole Monte Carlo; the curves
    (sensor window, contact forces), the transition region and the peak force
    from its most central wheel (lateral offset nearest the mean), the
    counterpart of seed 000's single ideal wheel.
    """
    import time

    from sim.simulation import simulate

    started = time.perf_counter()
    result = simulate(_options(installation, traffic, profiles, max(wheels, 1), seed))
    summary = result.to_dict()
    lateral = np.atleast_1d(result.lateral_mm)
    centre = int(np.argmin(np.abs(lateral - lateral.mean())))
    wheel = result.per_wheel[centre]
    g = np.array([w["impact_g"] for w in result.per_wheel], dtype=float)
    x = np.array([w["impact_x_m"] for w in result.per_wheel], dtype=float)
    indicators = SimulatedIndicators.from_samples(
        g, x,
        transition_region_m=None if not wheel.get("transition_region_m") else tuple(wheel["transition_region_m"]),
        peak_contact_force_kN=wheel.get("peak_contact_force_kN"),
        max_wheel_drop_mm=wheel.get("max_wheel_drop_mm"),
        contact_loss_m=[list(r) for r in wheel.get("contact_loss_m") or []],
    )
    aligned = np.asarray(result.aligned_sensor_g, dtype=float)
    aligned_mean = aligned.mean(axis=1) if aligned.ndim == 2 else aligned
    forces = np.asarray(result.contact_force_N, dtype=float)
    forces = forces[:, centre, :] if forces.ndim == 3 else forces
    contact_force = {"x_m": np.asarray(result.wheel_x_m, dtype=float).tolist(),
                     "total_kN": (forces.sum(axis=1) / 1e3).tolist()}
    for i, part in enumerate(result.parts):
        contact_force[f"{part}_kN"] = (forces[:, i] / 1e3).tolist()
    summary.pop("distribution", None)
    return SimulatedSide(indicators=indicators, impact_x_m_samples=x.tolist(), impact_g_samples=g.tolist(),
                         aligned_time_s=np.asarray(result.aligned_time_s, dtype=float).tolist(),
                         aligned_g=aligned_mean.tolist(), contact_force=contact_force, summary=summary,
                         wall_s=time.perf_counter() - started)


SPEED_TREND_WHEELS = 40  # Monte Carlo wheels per speed: the mean impact of one centred wheel jumps with speed


def designed_speed_trend(installation, direction: str, speeds_kmh: tuple[float, float], *,
                         wheels: int = SPEED_TREND_WHEELS, seed: int = 0) -> dict:
    """The designed crossing's Monte Carlo mean impact (g) and location (m) at two speeds (km/h).

    For history mode when the two periods share no usable speed range: the model's speed trend of the impact
    carries the reference period's impacts to the recordings' speed (the trend, not the level, is taken
    from the model). The locations are reported, not used: the model's impact location moves between its
    two sensor peaks with speed (docs/validation.md, "Facing impact location: two sensor peaks").
    """
    from sim.simulation import simulate

    out = {}
    for name, speed in zip(("from", "to"), speeds_kmh):
        traffic = Traffic(direction=direction, speed_kmh=(float(speed), float(speed)), speed_kmh_median=float(speed))
        per_wheel = simulate(_options(installation, traffic, None, wheels, seed)).per_wheel
        out[name] = {"speed_kmh": float(speed),
                     "impact_g": float(np.mean([w["impact_g"] for w in per_wheel])),
                     "impact_x_m": float(np.mean([w["impact_x_m"] for w in per_wheel]))}
    out["monte_carlo_wheels"] = wheels
    return out
