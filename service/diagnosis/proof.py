"""Concealed-effect periods for the proof cases and the benchmark (docs/diagnosis.md, "Proof cases").

A period is simulated with a hidden "true" crossing (parameters the
diagnosis does not know: other stiffnesses, sensor gain and cut-off,
lateral spread), a finer time step, random speeds and random lateral
draws (not the stratified draws the diagnosis simulates with), then
sensor noise and a jitter of the measured impact location are added.
"""

from __future__ import annotations

import json
from dataclasses import replace
from functools import lru_cache

import numpy as np

from . import mbs_model, model
from .model import EffectSettings, WheelCases
from .responses import ResponseSet

# The crossing the proof recordings come from: values the diagnosis does not know (its defaults are the
# parameter set's), so it must calibrate them on the baseline.
HIDDEN_CROSSING = replace(
    mbs_model.DEFAULT,
    ballast_stiffness_N_per_m=62e6, pad_stiffness_N_per_m=1.05e9, hertz_factor=0.85, crossing_mass_kg_per_m=165.0,
    sleeper_mass_kg=135.0, sensor_gain=0.45, sensor_cutoff_hz=1400.0, geometry_shift_m=0.01,
    lateral_mean_mm=1.2, lateral_std_mm=3.6,
)
UK_CROSSING_PROFILES = "uk_56E1_R245_1in9.25_profiles.json"   # sim/data: the S&C benchmark's measured crossing

# Another vehicle and track than the diagnosis' parameter set (Wei2020_VIRM_54E1), none of them among the
# calibrated values: a heavier wheelset on stiffer primary springs (the Manchester benchmark vehicle's
# 1.22 MN/m and 4 kNs/m; a wheelset of 1400 kg, between the VIRM's 1100 and that vehicle's 1813), the pad
# and ballast damping of seed 002 Table 1 (Shen2016_MBD: 67.5 and 64 kNs/m against seed 000's 45 and 32)
# and a casting half as stiff again in bending. An independent simulator has a vehicle and a track of its own.
OTHER_VEHICLE_TRACK = {
    "vehicle": {"wheelset_mass_kg": 1400.0, "primary_stiffness_N_per_m": 1.22e6, "primary_damping_Ns_per_m": 4.0e3},
    "track": {"pad_damping_Ns_per_m": 67.5e3, "ballast_damping_Ns_per_m": 64e3,
              "crossing_second_moment_m4": 3 * 2.338e-5},
}
VEHICLE_TRACKS = ("same", "other")


@lru_cache(maxsize=None)
def hidden_crossing(geometry: str = "designed", vehicle_track: str = "same"):
    """The hidden crossing of the MBS periods. ``"designed"``: the diagnosis' own designed 1:9 crossing;
    ``"uk"``: the measured UK 56E1 1:9.25 benchmark crossing (crossing-profiles/1), another crossing geometry
    than the one the diagnosis simulates, standing in for an independent simulator's own crossing design.
    ``vehicle_track="other"``: run by another vehicle on another track (OTHER_VEHICLE_TRACK)."""
    if vehicle_track not in VEHICLE_TRACKS:
        raise ValueError(f"vehicle_track must be one of {', '.join(VEHICLE_TRACKS)}, got {vehicle_track!r}")
    crossing = HIDDEN_CROSSING
    if vehicle_track == "other":
        crossing = replace(crossing, other_overrides_json=json.dumps(OTHER_VEHICLE_TRACK))
    if geometry == "designed":
        return crossing
    if geometry == "uk":
        from sim.profiles import DATA_DIR
        return replace(crossing, profiles_json=(DATA_DIR / UK_CROSSING_PROFILES).read_text(), geometry_shift_m=0.0)
    raise ValueError(f"geometry must be 'designed' or 'uk', got {geometry!r}")


# The same for the second model form (the reduced moving-track model of model.py)
HIDDEN_CROSSING_REDUCED = replace(
    model.DEFAULT,
    ballast_stiffness_N_per_m=62e6, pad_stiffness_N_per_m=1.05e9, hertz_N_per_m15=0.85e11,
    sensor_gain=0.45, sensor_cutoff_hz=1400.0, lateral_mean_mm=1.2, lateral_std_mm=3.6,
)


def simulate_period(effect: EffectSettings = EffectSettings(), n_wheels: int = 80, speed_kmh=(115.0, 150.0), seed: int = 0,
                    noise_g: float = 1.5, crossing=HIDDEN_CROSSING, direction: str = "facing",
                    window_s=(-0.008, 0.065), crossing_id: str = "XO-PROOF", forward: str = "mbs") -> ResponseSet:
    """Measured-like impact-aligned responses of one period (g), with the given hidden effect.

    ``forward="mbs"``: the project's simulator, each wheel at its own random speed and lateral offset, the
    full car (the diagnosis simulates one wheel with a sprung mass) and two solver sub-steps per output step
    (the diagnosis one). ``forward="reduced"``: the reduced moving-track model, another model form.
    """
    rng = np.random.default_rng(seed)
    cases = WheelCases(rng.uniform(*speed_kmh, n_wheels), rng.standard_normal(n_wheels), direction)
    if forward == "mbs":
        out = mbs_model.simulate(cases, crossing, effect, sample_rate_hz=10000.0, window_s=window_s, substeps=2,
                                 vehicle="car")
    else:
        if crossing is HIDDEN_CROSSING:
            crossing = HIDDEN_CROSSING_REDUCED
        out = model.simulate(cases, crossing, effect, sample_rate_hz=10000.0, window_s=window_s, dt_s=2.0e-5)
    histories = out.histories_g + noise_g * rng.standard_normal(out.histories_g.shape)
    impact_x = out.impact_x_m + rng.normal(0.0, 0.002, n_wheels)   # inductive-sensor timing scatter
    impact_g = np.abs(histories[:, out.pre_impact_samples])
    return ResponseSet(histories, impact_x, impact_g, out.speed_kmh, 10000.0, out.pre_impact_samples, direction, crossing_id)


# The proof cases (issue 7): the hidden effect, the speed mix and seed of the period under test, and the
# recovery rule on the main parameter (name, true value, test). The diagnosis is never told the effect.
def _within_fraction(fraction):
    return lambda found, true: abs(found - true) <= fraction * abs(true)


def _within(tolerance):
    return lambda found, true: abs(found - true) <= tolerance


PROOF_CASES = {
    "none": dict(effect=EffectSettings(), speed_kmh=(115.0, 150.0), seed=311, checks={}),
    "hanging_sleeper": dict(effect=EffectSettings(hanging_sleeper_x_m=0.3, hanging_gap_mm=1.2), speed_kmh=(100.0, 140.0),
                            seed=101, checks={"sleeper_x_m": (0.3, _within(0.6)), "gap_mm": (1.2, _within_fraction(0.5))}),
    "rail_pad_degradation": dict(effect=EffectSettings(pad_stiffness_ratio=0.3, pad_x_m=(-0.35, 0.75)), speed_kmh=(110.0, 150.0),
                                 seed=102, checks={"stiffness_ratio": (0.3, _within(0.2))}),
    "wheelset_flexibility": dict(effect=EffectSettings(bending_frequency_hz=110.0, bending_damping_ratio=0.04),
                                 speed_kmh=(105.0, 145.0), seed=103, checks={"frequency_hz": (110.0, _within_fraction(0.15))}),
    # 0.05 mm: a short-wave irregularity of a few hundredths of a millimetre (seed 002 section 3 names 70-80 mm
    # wavelengths, no depth); 0.015 mm is under the MBS recordings' noise floor (docs/diagnosis.md)
    "surface_irregularity": dict(effect=EffectSettings(irregularity_wavelength_m=0.08, irregularity_amplitude_mm=0.05,
                                                       irregularity_x_m=(0.2, 0.8)),
                                 speed_kmh=(90.0, 150.0), seed=104,
                                 checks={"wavelength_m": (0.08, _within_fraction(0.15)), "amplitude_mm": (0.05, _within_fraction(0.5))}),
    "lateral_wheel_spread": dict(effect=EffectSettings(lateral_mean_change_mm=2.0, lateral_std_change_mm=4.0),
                                 speed_kmh=(110.0, 145.0), seed=105, checks={"std_mm": (4.0, _within_fraction(0.5))}),
    "contact_plasticity": dict(effect=EffectSettings(contact_stiffness_factor=0.4), speed_kmh=(110.0, 150.0), seed=106,
                               checks={"stiffness_factor": (0.4, _within_fraction(0.5))}),
    "rail_geometry_wear": dict(effect=EffectSettings(nose_wear_mm=1.0, wing_wear_mm=0.4, wear_x_m=(0.05, 0.45)),
                               speed_kmh=(110.0, 145.0), seed=107, checks={"nose_mm": (1.0, _within_fraction(0.5))}),
}
BASELINE_CASE = dict(speed_kmh=(110.0, 150.0), seed=211)


def proof_periods(name: str, n_wheels: int = 80, forward: str = "mbs", geometry: str = "designed",
                  direction: str = "facing", vehicle_track: str = "same") -> tuple[ResponseSet, ResponseSet]:
    """(baseline, under test) of a proof case. 'none' uses two halves of one healthy period.
    ``geometry`` (MBS periods only): the hidden crossing's geometry (``hidden_crossing``); ``direction``:
    the trains' direction over the crossing, both periods; ``vehicle_track`` (MBS periods only): "other" for
    another vehicle and track than the diagnosis' (OTHER_VEHICLE_TRACK)."""
    case = PROOF_CASES[name]
    if (geometry != "designed" or vehicle_track != "same") and forward != "mbs":
        raise ValueError("another crossing geometry, vehicle or track needs the MBS periods")
    common = dict(forward=forward, crossing=hidden_crossing(geometry, vehicle_track), direction=direction)
    if name == "none":
        healthy = simulate_period(n_wheels=2 * n_wheels, speed_kmh=case["speed_kmh"], seed=case["seed"], **common)
        order = np.random.default_rng(case["seed"]).permutation(healthy.n_wheels)
        return healthy.subset(order[:n_wheels]), healthy.subset(order[n_wheels:])
    baseline = simulate_period(n_wheels=n_wheels, **common, **BASELINE_CASE)
    under_test = simulate_period(case["effect"], n_wheels=n_wheels, speed_kmh=case["speed_kmh"], seed=case["seed"],
                                 **common)
    return baseline, under_test


def evaluate_case(name: str, report: dict) -> dict:
    """The proof case's verdict: mechanism named, parameters recovered, fit halved."""
    case = PROOF_CASES[name]
    found = report["parameters"]
    recovered = {key: {"true": true, "found": found.get(key), "ok": key in found and bool(test(found[key], true))}
                 for key, (true, test) in case["checks"].items()}
    before, after = report["fit"]["before"], report["fit"]["after"]
    ok_mechanism = report["mechanism"] == name
    ok_fit = True if name == "none" else after <= 0.5 * before
    return {"case": name, "mechanism": report["mechanism"], "mechanism_ok": ok_mechanism, "parameters": recovered,
            "fit_before": before, "fit_after": after, "fit_ok": ok_fit,
            "passed": ok_mechanism and ok_fit and all(r["ok"] for r in recovered.values())}
