"""The seven mechanisms of diagnosis.md as fit candidates of the reduced model.

Each candidate names its fitted parameters (bounds, unit, scale), the
parameters it takes from the located mismatch instead of fitting them
(x ranges), how its values become :class:`~.model.EffectSettings`, and the
starting points its signature suggests (a wavelength from v / f of a
speed-scaling peak, a bending frequency from a fixed peak...), so the
bounded local fit starts in the right basin of a multimodal misfit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .fitted import FittedParameter
from .model import EffectSettings


@dataclass(frozen=True)
class Candidate:
    mechanism: str
    parameters: tuple[FittedParameter, ...]
    settings: Callable[[dict, dict], EffectSettings]      # (values, context) -> settings
    fixed: Callable[[dict], dict]                          # context -> reported, not fitted, parameters
    starts: Callable[[dict], list]                         # context -> list of value dicts
    physics: str = ""
    # label of the misfit basin a starting point lies in: the best start of each basin is refined, so a
    # shallow basin next to a deep one is not lost to a coarse start (a sleeper ahead of / behind the impact)
    basin: Callable[[dict, dict], str] | None = None
    # a second scan around the best starts of the first (values of the best, context) -> more starts
    second_scan: Callable[[dict, dict], list] | None = None

    def report_parameters(self, values: dict, context: dict) -> dict:
        out = {k: round(float(v), 4) for k, v in values.items()}
        out.update(self.fixed(context))
        if self.mechanism == "rail_geometry_wear":   # diagnosis.md names the range x_m
            out["x_m"] = [WEAR_START_X_M, out.pop("x_end_m")]
        return out


WEAR_START_X_M = 0.0   # wear of wing and nose starts near the TP (seed 000 Fig. 24: 0.00-0.27 m)


def _fatigue(context) -> tuple[float, float]:
    return tuple(context["fatigue_area_m"])


def _pad_x(context):
    lo, hi = _fatigue(context)
    return [round(lo - 0.45, 3), round(hi + 0.45, 3)]


def _irregularity_x(context):
    """From just before the first impacts over 0.7 m: an irregularity spreads the impacts along itself, so the
    upper end of the fatigue area under test would stretch the range with the effect it is to model."""
    lo, _ = _fatigue(context)
    return [round(lo - 0.05, 3), round(lo + 0.65, 3)]


def _grid(**axes) -> list[dict]:
    names = list(axes)
    mesh = np.meshgrid(*[np.asarray(axes[n], float) for n in names], indexing="ij")
    return [{n: float(m.flat[i]) for n, m in zip(names, mesh)} for i in range(mesh[0].size)]


IRREGULARITY_SCAN_STEP = 0.06   # relative wavelength step of the scan: the misfit's basin in wavelength is ~ +-5 % wide


def _irregularity_starts(context):
    """A scan in wavelength and phase: the aligned history makes the misfit oscillate in wavelength
    (the phase moves by 2 pi per wavelength of distance from the phase reference), so only a scan finds the
    basin. A wavelength from a speed-scaling peak (v / f) narrows the scan to +-25 % around it."""
    guesses = [g for g in context.get("wavelength_guesses_m", []) if 0.025 <= g <= 0.5]
    if guesses:
        wavelengths = np.concatenate([g * np.exp(np.arange(-4, 5) * IRREGULARITY_SCAN_STEP) for g in guesses])
    else:
        wavelengths = np.exp(np.arange(np.log(0.035), np.log(0.4), IRREGULARITY_SCAN_STEP))
    # two depths: once the wheel loses contact over the irregularity the response is strongly non-linear in
    # the depth, and one depth can rank the wavelengths wrongly (measured on the MBS irregularity period:
    # at 0.03 mm the true 0.080 m scores 0.77 against 0.57 at 0.097 m; at 0.06 mm 0.40 against 0.52)
    return _grid(wavelength_m=np.unique(np.round(wavelengths, 5)), amplitude_mm=[0.03, 0.06],
                 phase_rad=[0.0, 2 * np.pi / 3, 4 * np.pi / 3])


def _irregularity_second_scan(best: dict, context) -> list:
    """Depth and phase around the best wavelength: the response is strongly non-linear in the depth once the
    wheel loses contact over the irregularity (measured: at 0.081 m the misfit ranges 0.31-1.16 over depths
    0.045-0.08 mm and six phases), so the first scan's single depth does not find the basin."""
    return _grid(wavelength_m=[best["wavelength_m"]], amplitude_mm=[0.015, 0.03, 0.045, 0.06, 0.08],
                 phase_rad=list(np.arange(6) * np.pi / 3))


def _flex_starts(context):
    guesses = [g for g in context.get("fixed_peak_guesses_hz", []) if 50 <= g <= 250] or [80.0, 115.0, 160.0]
    return _grid(frequency_hz=guesses, damping_ratio=[0.03])


def _lateral_starts(context):
    p = context["calibrated"]
    # how far the simulated impact moves per mm of lateral offset (diagnose.py: regression on the calibrated run)
    slope_m_per_mm = context.get("impact_x_slope_m_per_mm") or 2.7e-3
    dx_mean = context.get("impact_x_mean_change_m", 0.0)
    std_ratio = context.get("impact_x_std_ratio", 1.0)
    mean_guess = float(np.clip(dx_mean / slope_m_per_mm, -7.5, 7.5))
    std_guess = float(np.clip(p.lateral_std_mm * (std_ratio - 1.0), -0.9 * p.lateral_std_mm, 7.5))
    # and a scan of the spread change: past a few mm, wheels far off the centre meet the wing knuckle instead
    # of the nose, so the impact-location spread (the guess) is no longer proportional to the lateral one
    scan = [{"mean_mm": mean_guess, "std_mm": float(d)} for d in (-1.0, 1.0, 2.0, 3.0, 4.5, 6.0)]
    return [{"mean_mm": mean_guess, "std_mm": std_guess}, {"mean_mm": 0.0, "std_mm": 0.0}] + scan


CANDIDATES: dict[str, Candidate] = {
    # the worn length is fitted: worn surfaces move the impact (seed 000 section 4.2.2: 0.213 -> 0.256 m),
    # so the measured impact locations do not bound it
    "rail_geometry_wear": Candidate(
        "rail_geometry_wear",
        (FittedParameter("nose_mm", (0.0, 4.0), "mm"), FittedParameter("wing_mm", (0.0, 4.0), "mm"),
         FittedParameter("x_end_m", (0.25, 0.9), "m")),
        lambda v, c: EffectSettings(nose_wear_mm=v["nose_mm"], wing_wear_mm=v["wing_mm"], wear_x_m=(WEAR_START_X_M, v["x_end_m"])),
        lambda c: {"x_m": [WEAR_START_X_M, None]},
        # a scan: where the worn length ends decides where the wheel lands again, so the misfit is rugged in it
        lambda c: _grid(nose_mm=[0.5, 1.0, 1.6], wing_mm=[0.3], x_end_m=list(np.arange(0.3, 0.71, 0.08))),
        "worn / deformed wing and nose running surfaces deepen the wheel drop",
    ),
    "hanging_sleeper": Candidate(
        "hanging_sleeper",
        (FittedParameter("sleeper_x_m", (-1.2, 1.8), "m"), FittedParameter("gap_mm", (0.1, 4.0), "mm", log_scale=True)),
        lambda v, c: EffectSettings(hanging_sleeper_x_m=v["sleeper_x_m"], hanging_gap_mm=v["gap_mm"]),
        lambda c: {},
        # every sleeper near the crossing (the MBS puts the void under the nearest one, 0.6 m apart from
        # x = 0.30 m): the misfit tells a sleeper ahead of the impact from one behind it only through the
        # growing or fading support under the moving wheel, a shallow difference a local search can miss
        # the gap in 6 log steps: past about 1.5 mm the sleeper no longer reaches the ballast under one wheel,
        # so the misfit flattens there and a coarse start above it would stay
        lambda c: _grid(sleeper_x_m=list(np.arange(-0.9, 1.51, 0.6)), gap_mm=list(np.geomspace(0.3, 2.4, 6).round(3))),
        "a voided sleeper: the support engages only after the gap closes",
    ),
    "rail_pad_degradation": Candidate(
        "rail_pad_degradation",
        (FittedParameter("stiffness_ratio", (0.03, 1.0), "", log_scale=True),),
        lambda v, c: EffectSettings(pad_stiffness_ratio=v["stiffness_ratio"], pad_x_m=tuple(_pad_x(c))),
        lambda c: {"x_m": _pad_x(c)},
        lambda c: _grid(stiffness_ratio=[0.1, 0.3, 0.6]),
        "rail pad stiffness lost under the crossing",
    ),
    "wheelset_flexibility": Candidate(
        "wheelset_flexibility",
        (FittedParameter("frequency_hz", (50.0, 250.0), "Hz", log_scale=True),
         FittedParameter("damping_ratio", (0.005, 0.2), "", log_scale=True)),
        lambda v, c: EffectSettings(bending_frequency_hz=v["frequency_hz"], bending_damping_ratio=v["damping_ratio"]),
        lambda c: {},
        _flex_starts,
        "a wheelset bending mode excited by the impact (seed 002 section 5)",
    ),
    "surface_irregularity": Candidate(
        "surface_irregularity",
        (FittedParameter("wavelength_m", (0.02, 0.6), "m", log_scale=True),
         FittedParameter("amplitude_mm", (0.001, 0.3), "mm", log_scale=True),
         FittedParameter("phase_rad", (0.0, 2 * np.pi), "rad")),
        lambda v, c: EffectSettings(irregularity_wavelength_m=v["wavelength_m"], irregularity_amplitude_mm=v["amplitude_mm"],
                                    irregularity_phase_rad=v["phase_rad"], irregularity_x_m=tuple(_irregularity_x(c)),
                                    # phase taken at the impacts: a change of wavelength then keeps the phase
                                    # where the response is largest, which widens the misfit's basin
                                    irregularity_phase_x_m=float(np.mean(c["fatigue_area_m"]))),
        lambda c: {"x_m": _irregularity_x(c)},
        _irregularity_starts,
        "a fixed-wavelength running-surface irregularity (frequency = speed / wavelength)",
        second_scan=_irregularity_second_scan,
    ),
    "lateral_wheel_spread": Candidate(
        "lateral_wheel_spread",
        (FittedParameter("mean_mm", (-8.0, 8.0), "mm"), FittedParameter("std_mm", (-3.0, 8.0), "mm")),
        lambda v, c: EffectSettings(lateral_mean_change_mm=v["mean_mm"], lateral_std_change_mm=v["std_mm"]),
        lambda c: {},
        _lateral_starts,
        "wheels pass with a changed spread of lateral positions",
    ),
    "contact_plasticity": Candidate(
        "contact_plasticity",
        (FittedParameter("stiffness_factor", (0.05, 1.0), "", log_scale=True),),
        lambda v, c: EffectSettings(contact_stiffness_factor=v["stiffness_factor"]),
        lambda c: {},
        lambda c: _grid(stiffness_factor=[0.2, 0.5]),
        "energy lost in plastic deformation at the contact (seed 002 section 4.2)",
    ),
}

MECHANISMS = tuple(CANDIDATES)
