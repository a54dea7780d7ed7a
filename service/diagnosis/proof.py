"""In-sample regression periods: recordings-like response sets made by the project's own ``sim``.

These are **in-sample**: the same simulator and effect code make them and fit them, so a diagnosis that passes
here proves only that it is consistent with its own model (a regression test). Proof on data the model did not
make is ``benchmarks/diagnosis_external.py`` on ``../shared/data/external`` (docs/diagnosis.md).

A period is simulated with a crossing the diagnosis does not know (another track and vehicle:
``OTHER_TRACK``), the full car, two solver sub-steps, random speeds and random lateral draws, then sensor noise
and a jitter of the measured impact location are added.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from .forward import DEFAULT, WheelCases, simulate
from .responses import ResponseSet

# values the diagnosis does not know (its defaults are the parameter set's): it must calibrate on the baseline
# or, where it does not calibrate them (damping, the vehicle), let the differential metric cancel them
OTHER_TRACK = replace(
    DEFAULT, ballast_stiffness_N_per_m=71e6, pad_stiffness_N_per_m=0.93e9, hertz_factor=0.87,
    crossing_mass_kg_per_m=171.0, sleeper_mass_kg=133.0, geometry_shift_m=0.013, lateral_mean_mm=0.9,
    lateral_std_mm=3.3,
    other_overrides_json=json.dumps({
        "vehicle": {"wheelset_mass_kg": 1370.0, "primary_stiffness_N_per_m": 1.17e6},
        "track": {"pad_damping_Ns_per_m": 61e3, "ballast_damping_Ns_per_m": 58e3}}),
)

QUIET_WINDOWS = 16


def simulate_period(effects=(), n_wheels: int = 60, speed_kmh=(120.0, 150.0), seed: int = 0, noise_g: float = 1.5,
                    crossing=OTHER_TRACK, direction: str = "facing", crossing_id: str = "XO-PROOF",
                    sensor_x_m: float = 0.30) -> ResponseSet:
    """Recordings-like impact-aligned responses of one period (g) with the given effects; ``file_index``
    groups the wheels by twelve, as trains."""
    rng = np.random.default_rng(seed)
    cases = WheelCases(np.round(rng.uniform(*speed_kmh, n_wheels), 1), rng.standard_normal(n_wheels), direction,
                       sensor_x_m)
    out = simulate(cases, crossing, effects, window_s=(-0.008, 0.065), vehicle="car", substeps=2)
    histories = out.histories_g + noise_g * rng.standard_normal(out.histories_g.shape)
    impact_x = out.impact_x_m + rng.normal(0.0, 0.002, n_wheels)   # inductive-sensor timing scatter
    impact_g = np.abs(histories[:, out.pre_impact_samples])
    # what the sensor records between trains: the same noise with no wheel near
    quiet = noise_g * rng.standard_normal((QUIET_WINDOWS, histories.shape[1]))
    return ResponseSet(histories, impact_x, impact_g, out.speed_kmh, out.sample_rate_hz, out.pre_impact_samples,
                       direction, crossing_id, sensor_x_m, np.arange(n_wheels) // 12, quiet)
