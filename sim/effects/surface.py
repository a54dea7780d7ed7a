"""Effects on the running surface and the contact: irregularity, wear, plasticity, lateral spread."""

from __future__ import annotations

import numpy as np

from sim.effects.base import Effect, ModelSpec, ParameterSpec, smooth_window


class SurfaceIrregularity(Effect):
    id = "surface_irregularity"
    description = ("short-wave sinusoidal irregularity on the nose and wing running surfaces over x_m "
                   "(fixed wavelength: its frequency scales with speed), cosine-tapered ends")
    PARAMETERS = (
        ParameterSpec("wavelength_m", 0.08, (0.01, 2.0), "m", "irregularity wavelength (seed 002: 70-80 mm)"),
        ParameterSpec("amplitude_mm", 0.1, (0.0, 3.0), "mm", "half peak-to-peak height"),
        ParameterSpec("x_m", (0.1, 0.6), (-4.0, 4.0), "m", "extent along the crossing", kind="range"),
        ParameterSpec("phase_rad", 0.0, (-7.0, 7.0), "rad", "phase of the sine at phase_x_m (default: at the start of x_m)"),
        ParameterSpec("phase_x_m", None, (-4.0, 4.0), "m", "where phase_rad is taken (unset: the start of x_m)"),
    )

    def apply(self, model: ModelSpec) -> None:
        lam = self.params["wavelength_m"]
        amp = self.params["amplitude_mm"]
        lo, hi = self.params["x_m"]
        phase = self.params["phase_rad"]
        x_ref = lo if self.params["phase_x_m"] is None else self.params["phase_x_m"]

        def modify(x_m, parts, rise_mm):
            bump = amp * np.sin(2 * np.pi * (x_m - x_ref) / lam + phase) * smooth_window(x_m, lo, hi, 0.1)
            return rise_mm + bump[None, :]

        model.rise_modifiers.append(modify)


class RailGeometryWear(Effect):
    id = "rail_geometry_wear"
    description = ("worn / plastically deformed wing and nose: running surfaces lowered by nose_mm and wing_mm "
                   "over x_m (cosine-tapered), or measured crossing-profiles/1 profiles")
    PARAMETERS = (
        ParameterSpec("nose_mm", 0.5, (0.0, 10.0), "mm", "largest wear depth on the nose"),
        ParameterSpec("wing_mm", 0.5, (0.0, 10.0), "mm", "largest wear depth on the wing rail"),
        ParameterSpec("x_m", (0.1, 0.4), (-2.0, 3.0), "m", "extent of the wear", kind="range"),
        ParameterSpec("profiles", None, (0, 0), "", "crossing-profiles/1 document or path; replaces the parametric wear", kind="str"),
    )

    def apply(self, model: ModelSpec) -> None:
        if self.params["profiles"] is not None:
            model.profiles = self.params["profiles"]
            return
        lo, hi = self.params["x_m"]
        depth = {"nose": self.params["nose_mm"], "wing": self.params["wing_mm"]}

        def modify(x_m, parts, rise_mm):
            w = smooth_window(x_m, lo, hi, 0.5)
            out = rise_mm.copy()
            for i, part in enumerate(parts):
                out[i] = out[i] - depth.get(part, 0.0) * w
            return out

        model.rise_modifiers.append(modify)


class ContactPlasticity(Effect):
    id = "contact_plasticity"
    description = ("energy lost in plastic deformation at the contact, represented as seed 002 section 4.2 does: "
                   "a lower Hertz contact stiffness (coefficient times stiffness_factor)")
    PARAMETERS = (
        ParameterSpec("stiffness_factor", 0.5, (0.05, 1.0), "1", "Hertz coefficient / calibrated coefficient"),
    )

    def apply(self, model: ModelSpec) -> None:
        model.hertz_factor *= self.params["stiffness_factor"]


class LateralWheelSpread(Effect):
    id = "lateral_wheel_spread"
    description = ("wheels pass with a spread of lateral positions instead of the ideal centred wheel; "
                   "changes the parameter set's calibrated mean and standard deviation (Monte Carlo, --wheels)")
    PARAMETERS = (
        ParameterSpec("mean_mm", 0.0, (-10.0, 10.0), "mm", "change of the mean lateral offset"),
        ParameterSpec("std_mm", 1.0, (-5.0, 10.0), "mm", "change of the standard deviation (total clipped at 0)"),
    )

    def apply(self, model: ModelSpec) -> None:
        model.lateral_mean_change_mm += self.params["mean_mm"]
        model.lateral_std_change_mm += self.params["std_mm"]
