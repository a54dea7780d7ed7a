"""Reduced vehicle-crossing model: the second model form of the diagnosis' robustness checks.

A moving-track model in the manner of seed 002 section 2 (Fig. 2a): one
wheel (half wheelset, optionally with a flexible bending mode), Hertz
contact, a rail mass on a rail pad, a sleeper mass on ballast, moving with
the wheel. The crossing enters as the running-surface rise under the wheel
(wing rail falling away, nose rail rising, seed 000 Fig. 18), so the
impact is where the nose takes the load. The output is the vertical
acceleration the crossing accelerometer sees (gain, distance decay and the
mounting low-pass cut-off), sampled at the recording rate.

The diagnosis fits with the project's MBS (``mbs_model``: ``sim`` itself).
This model is another model form — a track moving with the wheel, no
point fixed in space, its own running-surface shape — so recordings made
with it test that the diagnosis calibrates on the baseline and relies on
physical signatures rather than on quirks of its own model
(``proof.simulate_period(forward="reduced")``,
``benchmarks/diagnosis_proof_table.py --forward reduced``). It also serves as a forward
model itself (``diagnose(..., forward="reduced")``). ``EffectSettings`` is
the diagnosis' effect description for both forward models.

All quantities SI inside (m, s, N, kg); mm and g only in names that say so.
Every state array has one entry per simulated wheel: wheels are integrated
together, vectorised.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.signal import butter, sosfilt

from .fitted import FittedParameter

G = 9.80665


@dataclass(frozen=True)
class TrackVehicleParameters:
    """Model parameters. Sources: seed 000 Table 1-2 (VIRM, 54E1 track), seed 002 Table 1."""

    wheel_mass_kg: float = 550.0            # half of the 1100 kg wheelset (seed 000 Table 1)
    static_load_N: float = 49.0e3           # 10 t axle load / 2 (seed 000 section 2.4)
    rail_mass_kg: float = 150.0             # crossing rail mass under the wheel (cast nose block plus the rail length that moves with it)
    sleeper_mass_kg: float = 122.0          # half of the 244 kg sleeper (seed 002 Table 1)
    pad_stiffness_N_per_m: float = 1.3e9    # seed 000 Table 2
    pad_damping_Ns_per_m: float = 45.0e3    # seed 000 Table 2
    ballast_stiffness_N_per_m: float = 45.0e6  # seed 000 Table 2
    ballast_damping_Ns_per_m: float = 32.0e3   # seed 000 Table 2
    hertz_N_per_m15: float = 1.0e11         # F = C delta^1.5, r = 0.46 m wheel on a nose of ~0.3 m transverse radius
    sensor_gain: float = 1.0                # multiplies the acceleration the sensor reports
    sensor_cutoff_hz: float = 2000.0        # mounting low-pass (2nd order Butterworth)
    sensor_x_m: float = 0.30                # accelerometer position (recording-format.md)
    sensor_decay_length_m: float = 0.6      # rail response decays with wheel-sensor distance
    lateral_mean_mm: float = 0.0            # wheel lateral offset distribution (recording-format.md)
    lateral_std_mm: float = 3.0
    # running surface (facing move; the trailing move runs the same surface backwards)
    wing_drop_start_x_m: float = 0.05       # the wing rail starts falling away under the taping line
    wing_slope_mm_per_m: float = 6.0
    nose_slope_mm_per_m: float = 12.0
    nose_top_x_m: float = 0.3215            # nose reaches the plain-rail level (centred wheel)
    nose_shift_mm_per_mm: float = 4.0       # nose_top_x shifts 4 mm per mm of lateral offset (1:9 nose, half the 9 mm/mm widening at the contact point)
    geometry_shift_m: float = 0.0           # the whole running surface shifted along x (calibrated: where the impact falls)
    flexible_modal_mass_fraction: float = 0.3  # share of the wheel mass in the bending mode when flexible
    sleeper_spacing_m: float = 0.6
    support_coupling_length_m: float = 0.5  # how far along the rail a sleeper's support is felt


@dataclass(frozen=True)
class EffectSettings:
    """The effects the reduced model can carry (ids of diagnosis.md); neutral values = no effect."""

    nose_wear_mm: float = 0.0
    wing_wear_mm: float = 0.0
    wear_x_m: tuple = (0.0, 0.5)
    hanging_sleeper_x_m: float | None = None
    hanging_gap_mm: float = 0.0
    pad_stiffness_ratio: float = 1.0
    pad_x_m: tuple = (-0.3, 0.9)
    bending_frequency_hz: float | None = None
    bending_damping_ratio: float = 0.03
    irregularity_wavelength_m: float | None = None
    irregularity_amplitude_mm: float = 0.0
    irregularity_x_m: tuple = (0.15, 0.8)
    irregularity_phase_rad: float = 0.0   # phase of the irregularity at irregularity_phase_x_m (unknown in the field, so fitted)
    irregularity_phase_x_m: float = 0.0
    lateral_mean_change_mm: float = 0.0
    lateral_std_change_mm: float = 0.0
    contact_stiffness_factor: float = 1.0


@dataclass
class WheelCases:
    """The wheels to simulate: one entry per wheel."""

    speed_kmh: np.ndarray
    lateral_draw: np.ndarray   # standard-normal draw, scaled by the lateral spread
    direction: str = "facing"
    sensor_x_m: float | None = None   # the accelerometer's position (m); None: the model's own (0.30 m)


@dataclass
class SimulatedResponses:
    """Impact-aligned sensor histories (g) and the impact indicators of each wheel."""

    histories_g: np.ndarray          # (n_wheels, n_window)
    impact_x_m: np.ndarray
    impact_g: np.ndarray
    speed_kmh: np.ndarray
    sample_rate_hz: float
    pre_impact_samples: int
    extras: dict = field(default_factory=dict)


def _window(x, x_range, taper_m=0.03):
    """Smooth 0..1 window over x_range with cosine tapers (so the fit sees a smooth objective)."""
    lo, hi = min(x_range), max(x_range)
    w = np.clip((x - lo) / taper_m + 0.5, 0, 1) * np.clip((hi - x) / taper_m + 0.5, 0, 1)
    return 0.5 - 0.5 * np.cos(np.pi * w)


def _bell(x, x_range):
    """Raised-cosine depth profile over x_range, deepest in the middle: worn surfaces have no steps
    (seed 000 Fig. 24: the deepest wear where the impacts fall)."""
    lo, hi = min(x_range), max(x_range)
    u = np.clip((x - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(2 * np.pi * u)


def running_surface_rise_m(x_m, lateral_mm, p: TrackVehicleParameters, e: EffectSettings):
    """Rise of the running surface under the taping line (m) at wheel positions x_m, per wheel lateral."""
    wing = -p.wing_slope_mm_per_m * np.maximum(0.0, x_m - p.wing_drop_start_x_m - p.geometry_shift_m)
    nose_top_x = p.nose_top_x_m + p.geometry_shift_m + p.nose_shift_mm_per_mm * 1e-3 * lateral_mm
    nose = np.minimum(0.0, p.nose_slope_mm_per_m * (x_m - nose_top_x))
    if e.nose_wear_mm or e.wing_wear_mm:
        w = _bell(x_m, e.wear_x_m)
        wing = wing - e.wing_wear_mm * w
        nose = nose - e.nose_wear_mm * w
    rise_mm = np.maximum(wing, nose)
    if e.irregularity_wavelength_m and e.irregularity_amplitude_mm:
        w = _window(x_m, e.irregularity_x_m, 0.05)
        rise_mm = rise_mm + e.irregularity_amplitude_mm * w * np.sin(
            2 * np.pi * (x_m - e.irregularity_phase_x_m) / e.irregularity_wavelength_m + e.irregularity_phase_rad)
    return rise_mm * 1e-3


def impact_x_kinematic_m(lateral_mm, p: TrackVehicleParameters) -> np.ndarray:
    """Where the nose takes over from the wing (designed surface), m."""
    nose_top_x = p.nose_top_x_m + p.nose_shift_mm_per_mm * 1e-3 * np.asarray(lateral_mm)
    s_w, s_n = p.wing_slope_mm_per_m, p.nose_slope_mm_per_m
    return (s_n * nose_top_x + s_w * p.wing_drop_start_x_m) / (s_w + s_n) + p.geometry_shift_m


def simulate(
    cases: WheelCases,
    p: TrackVehicleParameters,
    e: EffectSettings = EffectSettings(),
    sample_rate_hz: float = 10000.0,
    window_s: tuple = (-0.005, 0.060),
    lead_m: float = 0.35,
    dt_s: float = 5.0e-5,
) -> SimulatedResponses:
    """Simulate every wheel of ``cases`` and return impact-aligned sensor histories.

    Each wheel starts in static equilibrium ``lead_m`` before its kinematic
    impact point and runs until ``window_s[1]`` after it plus a margin.
    """
    speed = np.asarray(cases.speed_kmh, float) / 3.6
    n = speed.size
    lateral_mm = (p.lateral_mean_mm + e.lateral_mean_change_mm) + max(0.0, p.lateral_std_mm + e.lateral_std_change_mm) * np.asarray(cases.lateral_draw, float)
    sign = 1.0 if cases.direction == "facing" else -1.0
    x_kin = impact_x_kinematic_m(lateral_mm, p)
    x0 = x_kin - sign * lead_m
    t_end = lead_m / speed.min() + window_s[1] + 0.012
    n_steps = int(np.ceil(t_end / dt_s))
    decim = max(1, int(round(1.0 / (sample_rate_hz * dt_s))))
    fs_sim = 1.0 / (decim * dt_s)

    m_total = p.wheel_mass_kg
    flexible = e.bending_frequency_hz is not None
    m_flex = p.flexible_modal_mass_fraction * m_total if flexible else 0.0
    m_w = m_total - m_flex
    if flexible:
        omega = 2 * np.pi * e.bending_frequency_hz
        k_f = m_flex * omega ** 2
        c_f = 2 * e.bending_damping_ratio * m_flex * omega
    C = p.hertz_N_per_m15 * e.contact_stiffness_factor
    W = p.static_load_N
    k_b_full = p.ballast_stiffness_N_per_m
    gap_m = e.hanging_gap_mm * 1e-3 if e.hanging_sleeper_x_m is not None else 0.0

    def support_coupling(x):
        if not gap_m:
            return np.zeros_like(x)
        d = np.abs(x - e.hanging_sleeper_x_m)
        return 0.75 * np.exp(-d / p.support_coupling_length_m)

    def pad_k(x):
        if e.pad_stiffness_ratio == 1.0:
            return p.pad_stiffness_N_per_m
        return p.pad_stiffness_N_per_m * (1.0 - (1.0 - e.pad_stiffness_ratio) * _window(x, e.pad_x_m, 0.1))

    # static equilibrium at the start (displacements downward positive for track, z up for wheel)
    x = x0.copy()
    cpl = support_coupling(x)
    k_always = k_b_full * (1 - cpl)
    u_s = W / k_always  # sleeper down deflection if the gap stays open
    closed = u_s > gap_m * cpl / np.maximum(cpl, 1e-12) if gap_m else np.ones(n, bool)
    if gap_m:
        closed = u_s > gap_m
        u_s = np.where(closed, (W + k_b_full * cpl * gap_m) / k_b_full, u_s)
    u_r = u_s + W / pad_k(x)
    delta0 = (W / C) ** (2 / 3)
    rise = running_surface_rise_m(x, lateral_mm, p, e)
    z_w = rise - u_r - delta0  # wheel lowest point; penetration = rise - u_r - z_w
    z_f = z_w.copy() if flexible else None
    v_w = np.zeros(n)
    v_f = np.zeros(n)
    v_r = np.zeros(n)
    v_s = np.zeros(n)
    acc_r = np.zeros(n)
    n_out = n_steps // decim + 1
    out_acc = np.zeros((n_out, n))
    out_x = np.zeros((n_out, n))
    out_force = np.zeros((n_out, n))
    grav_w = m_w * G
    susp = W - m_total * G  # car body share, applied as a constant force
    k_p_const = np.isscalar(pad_k(x))
    kp = pad_k(x)
    for step in range(n_steps):
        rise = running_surface_rise_m(x, lateral_mm, p, e)
        delta = rise - u_r - z_w
        F = C * np.maximum(delta, 0.0) ** 1.5
        if not k_p_const:
            kp = pad_k(x)
        f_pad = kp * (u_r - u_s) + p.pad_damping_Ns_per_m * (v_r - v_s)
        if gap_m:
            cpl = support_coupling(x)
            f_bal = k_b_full * (1 - cpl) * u_s + k_b_full * cpl * np.maximum(u_s - gap_m, 0.0) + p.ballast_damping_Ns_per_m * v_s * np.where(u_s > gap_m, 1.0, 1 - cpl)
        else:
            f_bal = k_b_full * u_s + p.ballast_damping_Ns_per_m * v_s
        a_w = (F - grav_w - susp) / m_w
        if flexible:
            f_flex = k_f * (z_f - z_w) + c_f * (v_f - v_w)
            a_w = a_w + f_flex / m_w
            v_f += (-f_flex - m_flex * G) / m_flex * dt_s
            z_f += v_f * dt_s
        acc_r = (F - f_pad) / p.rail_mass_kg  # downward positive
        a_s = (f_pad - f_bal) / p.sleeper_mass_kg
        v_w += a_w * dt_s
        z_w += v_w * dt_s
        v_r += acc_r * dt_s
        u_r += v_r * dt_s
        v_s += a_s * dt_s
        u_s += v_s * dt_s
        x = x + sign * speed * dt_s
        if step % decim == 0:
            k = step // decim
            out_acc[k] = -acc_r  # up positive, as the recording's z axis
            out_x[k] = x
            out_force[k] = F
    # sensor: distance decay, gain, mounting low-pass
    sensor_x_m = p.sensor_x_m if cases.sensor_x_m is None else cases.sensor_x_m
    decay = np.exp(-np.abs(out_x - sensor_x_m) / p.sensor_decay_length_m)
    sensed = out_acc * decay * p.sensor_gain
    if p.sensor_cutoff_hz < 0.45 * fs_sim:
        sos = butter(2, p.sensor_cutoff_hz, fs=fs_sim, output="sos")
        sensed = sosfilt(sos, sensed, axis=0)
    sensed_g = (sensed / G).T  # (n, n_out)
    out_x = out_x.T
    return align_on_impact(sensed_g, out_x, speed * 3.6, fs_sim, window_s, sample_rate_hz, extras={"force_N": out_force.T})


def align_on_impact(sensed_g, x_m, speed_kmh, fs_sim, window_s, sample_rate_hz, extras=None, zone_m=(-0.5, 1.0)):
    """Cut each history around its impact: the largest |a| while the wheel is in the crossing zone."""
    n, n_out = sensed_g.shape
    pre = int(round(-window_s[0] * sample_rate_hz))
    post = int(round(window_s[1] * sample_rate_hz))
    length = pre + post
    histories = np.zeros((n, length))
    impact_x = np.zeros(n)
    impact_g = np.zeros(n)
    in_zone = (x_m >= zone_m[0]) & (x_m <= zone_m[1])
    magnitude = np.where(in_zone, np.abs(sensed_g), -1.0)
    for i in range(n):
        k = int(np.argmax(magnitude[i]))
        impact_x[i] = x_m[i, k]
        impact_g[i] = abs(sensed_g[i, k])
        lo = k - pre
        seg = sensed_g[i, max(lo, 0): k + post]
        start = max(0, -lo)
        histories[i, start:start + seg.size] = seg
    return SimulatedResponses(histories, impact_x, impact_g, np.asarray(speed_kmh), sample_rate_hz, pre, extras or {})


DEFAULT = TrackVehicleParameters()

# what the calibration fits when this reduced model is the forward model (robustness checks)
CALIBRATED = (
    FittedParameter("ballast_stiffness_N_per_m", (10e6, 200e6), "N/m", log_scale=True),
    FittedParameter("pad_stiffness_N_per_m", (200e6, 5e9), "N/m", log_scale=True),
    FittedParameter("hertz_N_per_m15", (2e10, 4e11), "N/m^1.5", log_scale=True),
    FittedParameter("rail_mass_kg", (40.0, 600.0), "kg", log_scale=True),
    FittedParameter("sleeper_mass_kg", (40.0, 600.0), "kg", log_scale=True),
    FittedParameter("sensor_cutoff_hz", (150.0, 4000.0), "Hz", log_scale=True),
    FittedParameter("geometry_shift_m", (-0.15, 0.25), "m"),
    FittedParameter("lateral_std_mm", (0.2, 12.0), "mm", log_scale=True),
)


def with_updates(p: TrackVehicleParameters, **changes) -> TrackVehicleParameters:
    return replace(p, **changes)
