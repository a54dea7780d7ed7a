"""The diagnosis' forward model: the project's MBS (``sim``) with a calibrated crossing.

Every evaluation of the diagnosis runs ``sim`` itself — the rail-beam
track fixed in space with the accelerometer at x = 0.30 m, the contact
tables of the designed crossing, the HHT-alpha solver, and the physics
effects of ``sim.effects`` (diagnosis.md ids) — so what the diagnosis adds
and fits is the simulator's own effect, not a copy of it.

Calibrated on the baseline (seed 002 section 4, "parametric analysis"):
ballast and pad stiffness, the contact (Hertz) stiffness factor, the
crossing block's mass per metre and the sleeper mass (they shift the track
modes, seed 002 Figs. 9-10), the sensor's mounting low-pass cut-off and
gain, where the running surface takes the load (a shift along x) and the
wheels' lateral spread. Those are parameter overrides of ``sim`` (its
``parameter_overrides``) and a sensor filter applied to its output.

Speed: the wheels of one speed run as one batch of the solver (one time
path, one lateral offset per batch member), so the simulated wheels are
grouped by speed (``evaluation.design_cases``). The diagnosis integrates at
the output step (one sub-step); recordings are made finer.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfilt

from sim.montecarlo import run_batched
from sim.parameters import get_parameters
from sim.simulation import SimulationOptions, build_case

from .fitted import FittedParameter
from .model import EffectSettings, SimulatedResponses, WheelCases, align_on_impact

PARAMETER_SET = "Wei2020_VIRM_54E1"
G = 9.80665
_SET = get_parameters(PARAMETER_SET)


# The designed crossing's lengths are scaled about where its wheels move from the wing rail to the nose
# (impacts near 0.21 m), so a scale changes the dip's length around the landing; the shift, calibrated with
# it, places the impact.
GEOMETRY_SCALE_CENTRE_M = 0.2


@dataclass(frozen=True)
class CalibratedCrossing:
    """The uncertain values of the MBS crossing, defaults from the parameter set (seed 000 Tables 1-2)."""

    ballast_stiffness_N_per_m: float = _SET["track"]["ballast_stiffness_N_per_m"]
    pad_stiffness_N_per_m: float = _SET["track"]["pad_stiffness_N_per_m"]
    crossing_mass_kg_per_m: float = _SET["track"]["crossing_mass_kg_per_m"]
    sleeper_mass_kg: float = _SET["track"]["sleeper_mass_kg"]
    hertz_factor: float = 1.0               # multiplies the contact tables' Hertz coefficients
    sensor_gain: float = 1.0
    sensor_cutoff_hz: float = 4500.0        # mounting low-pass (2nd order Butterworth); 4500 Hz ~ none at 10 kHz
    geometry_shift_m: float = 0.0           # the running surface as built lies this far further along x
    geometry_x_scale: float = 1.0           # its lengths about GEOMETRY_SCALE_CENTRE_M, as a multiple of the designed ones
    geometry_rise_scale: float = 1.0        # the running parts' heights under the wheel, as a multiple
    lateral_mean_mm: float = _SET["contact"]["lateral_spread_mean_mm"]
    lateral_std_mm: float = max(_SET["contact"]["lateral_spread_std_mm"], 1.5)
    # measured crossing-profiles/1 document (JSON text) for the period under test: the contact tables of the
    # worn crossing instead of the designed one (diagnosis.md: with measured profiles the wear is background)
    profiles_json: str | None = None
    # values of the parameter set replaced beyond the ones above, as JSON {section: {name: value}}: the proof's
    # hidden crossing of another vehicle and track (proof.hidden_crossing); the diagnosis never sets it
    other_overrides_json: str | None = None

    def overrides(self) -> dict:
        other = json.loads(self.other_overrides_json) if self.other_overrides_json else {}
        own = self._own_overrides()
        return {section: {**own.get(section, {}), **other.get(section, {})} for section in {*own, *other}}

    def _own_overrides(self) -> dict:
        return {"track": {"ballast_stiffness_N_per_m": self.ballast_stiffness_N_per_m,
                          "pad_stiffness_N_per_m": self.pad_stiffness_N_per_m,
                          "crossing_mass_kg_per_m": self.crossing_mass_kg_per_m,
                          "sleeper_mass_kg": self.sleeper_mass_kg},
                "contact": {"hertz_factor": self.hertz_factor, "x_shift_m": self.geometry_shift_m,
                            "x_scale": self.geometry_x_scale, "x_scale_centre_m": GEOMETRY_SCALE_CENTRE_M,
                            "rise_scale": self.geometry_rise_scale}}


DEFAULT = CalibratedCrossing()

CALIBRATED = (
    FittedParameter("ballast_stiffness_N_per_m", (10e6, 200e6), "N/m", log_scale=True),
    FittedParameter("pad_stiffness_N_per_m", (200e6, 5e9), "N/m", log_scale=True),
    FittedParameter("hertz_factor", (0.2, 4.0), "", log_scale=True),
    FittedParameter("crossing_mass_kg_per_m", (50.0, 500.0), "kg/m", log_scale=True),
    FittedParameter("sleeper_mass_kg", (50.0, 500.0), "kg", log_scale=True),
    FittedParameter("sensor_cutoff_hz", (150.0, 4500.0), "Hz", log_scale=True),
    FittedParameter("geometry_shift_m", (-0.15, 0.25), "m"),
    FittedParameter("geometry_x_scale", (0.3, 1.6), "", log_scale=True),
    FittedParameter("geometry_rise_scale", (0.3, 2.0), "", log_scale=True),
    FittedParameter("lateral_std_mm", (0.2, 12.0), "mm", log_scale=True),
)

# Where the calibration starts in the crossing's shape (calibrate.best_start): the designed one and shorter,
# shallower or deeper dips; the misfit is rugged in these two values, so a local search needs a start near.
CALIBRATION_STARTS = tuple({"geometry_x_scale": xs, "geometry_rise_scale": rs}
                           for xs in (0.45, 0.7, 1.0, 1.4) for rs in (0.4, 0.7, 1.0, 1.4))
SHAPE_PARAMETERS = ("geometry_x_scale", "geometry_rise_scale")   # calibrated after the others (calibrate.py)
SHAPE_BLOCK = SHAPE_PARAMETERS + ("geometry_shift_m",)   # the second block: the shape with where it puts the impact
SHAPE_EVALUATIONS = 40

LATERAL_LIMIT_MM = 12.0     # inside the contact tables' lateral range


def sim_effects(e: EffectSettings) -> list:
    """The diagnosis' effect description as ``sim.effects`` (diagnosis.md ids and parameters)."""
    effects = []
    if e.nose_wear_mm or e.wing_wear_mm:
        effects.append(("rail_geometry_wear", {"nose_mm": e.nose_wear_mm, "wing_mm": e.wing_wear_mm,
                                               "x_m": tuple(e.wear_x_m)}))
    if e.hanging_sleeper_x_m is not None and e.hanging_gap_mm > 0:
        effects.append(("hanging_sleeper", {"sleeper_x_m": e.hanging_sleeper_x_m, "gap_mm": e.hanging_gap_mm}))
    if e.pad_stiffness_ratio != 1.0:
        effects.append(("rail_pad_degradation", {"stiffness_ratio": e.pad_stiffness_ratio, "x_m": tuple(e.pad_x_m)}))
    if e.bending_frequency_hz is not None:
        effects.append(("wheelset_flexibility", {"frequency_hz": e.bending_frequency_hz,
                                                 "damping_ratio": e.bending_damping_ratio}))
    if e.irregularity_wavelength_m and e.irregularity_amplitude_mm:
        effects.append(("surface_irregularity", {"wavelength_m": e.irregularity_wavelength_m,
                                                 "amplitude_mm": e.irregularity_amplitude_mm,
                                                 "x_m": tuple(e.irregularity_x_m),
                                                 "phase_rad": e.irregularity_phase_rad,
                                                 "phase_x_m": e.irregularity_phase_x_m}))
    if e.contact_stiffness_factor != 1.0:
        effects.append(("contact_plasticity", {"stiffness_factor": e.contact_stiffness_factor}))
    # lateral_wheel_spread acts on the wheels' offsets (lateral_offsets_mm), not on one wheel's model
    return effects


def lateral_offsets_mm(cases: WheelCases, p: CalibratedCrossing, e: EffectSettings) -> np.ndarray:
    mean = p.lateral_mean_mm + e.lateral_mean_change_mm
    std = max(0.0, p.lateral_std_mm + e.lateral_std_change_mm)
    return np.clip(mean + std * np.asarray(cases.lateral_draw, float), -LATERAL_LIMIT_MM, LATERAL_LIMIT_MM)


def path_window_m(direction: str, speed_kmh: float, window_s) -> tuple[float, float]:
    """The wheel's path: from before the crossing's impact zone to where the window after the impact ends."""
    reach = 0.45 + speed_kmh / 3.6 * window_s[1] + 0.15
    # facing wheels run upwards from -0.45 m; trailing ones downwards from +0.95 m (impact near 0.21 m)
    return (-0.45, -0.45 + max(reach, 1.6)) if direction == "facing" else (0.95 - max(reach, 1.6), 0.95)


def simulate(cases: WheelCases, p: CalibratedCrossing, e: EffectSettings = EffectSettings(),
             sample_rate_hz: float = 10000.0, window_s: tuple = (-0.005, 0.060), substeps: int = 1,
             vehicle: str = "wheel") -> SimulatedResponses:
    """Simulate every wheel of ``cases`` with ``sim`` and return impact-aligned sensor histories (g)."""
    if abs(sample_rate_hz - 1e4) > 1e-6:
        raise ValueError("the MBS writes at its output step, 10000 Hz")
    speed_kmh = np.asarray(cases.speed_kmh, float)
    lateral = lateral_offsets_mm(cases, p, e)
    effects = sim_effects(e)
    overrides = p.overrides()
    if cases.sensor_x_m is not None:
        # the recordings' accelerometer (recording-format.md accelerometer_x_m), not the parameter set's 0.30 m
        overrides["track"] = {**overrides.get("track", {}), "sensor_x_m": float(cases.sensor_x_m)}
    n = speed_kmh.size
    records, positions = {}, {}
    for v in np.unique(speed_kmh):
        idx = np.flatnonzero(speed_kmh == v)
        options = SimulationOptions(speed_kmh=float(v), direction=cases.direction, effects=effects, vehicle=vehicle,
                                    substeps=substeps, x_window_m=path_window_m(cases.direction, float(v), window_s),
                                    parameter_overrides=overrides, parameters=PARAMETER_SET,
                                    profiles=json.loads(p.profiles_json) if p.profiles_json else None)
        integ, x_out, *_ = run_batched(build_case(options), lateral[idx], workers=1)
        acc = integ.observed["sensor_acc"]          # (n_out, B), m/s^2, up positive
        for j, k in enumerate(idx):
            records[k], positions[k] = acc[:, j], x_out
    length = min(len(r) for r in records.values())
    acc = np.stack([records[k][:length] for k in range(n)], axis=1)
    x_m = np.stack([positions[k][:length] for k in range(n)], axis=1)
    if p.sensor_cutoff_hz < 0.45 * sample_rate_hz:
        acc = sosfilt(butter(2, p.sensor_cutoff_hz, fs=sample_rate_hz, output="sos"), acc, axis=0)
    sensed_g = (acc * p.sensor_gain / G).T
    return align_on_impact(sensed_g, x_m.T, speed_kmh, sample_rate_hz, window_s, sample_rate_hz,
                           extras={"lateral_mm": lateral})
