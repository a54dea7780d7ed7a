"""Static contact: a rigid-bodied wheel with elastic Hertz patches pressed on the crossing (``shm contact``).

The wheel (S1002, radius 0.46 m) stands at ``x_m`` with lateral offset
``lateral_mm`` and carries the vertical force F. Each rail part's first-touch
height and Hertz coefficient come from the contact search
(:mod:`sim.contact.search`); the wheel height is found where the vertical
components of the patch forces add up to F (Brent's method). Per patch:
rail-side contact point (y, z, crossing frame, mm), normal approach (mm),
normal force (kN), contact stiffness dF/d(approach) (N/m), Hertz semi-axes
[along the rolling direction, across it] (mm) and peak pressure (MPa).

A patch is named ``rail`` (rather than ``wing``/``nose``) where the surface is
plain rail (:attr:`CrossingSurface.plain_rail_x_m`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq

from sim.contact.build import plain_rail_rise_mm
from sim.contact.hertz import hertz_patch
from sim.contact.search import contact_grid
from sim.exceptions import ParameterError
from sim.geometry.surface import CrossingSurface, load_profiles


@dataclass(frozen=True)
class Patch:
    rail: str
    y_mm: float
    z_mm: float
    x_m: float
    approach_mm: float
    normal_force_kN: float
    stiffness_N_per_m: float
    semi_axes_mm: tuple[float, float]
    peak_pressure_MPa: float
    contact_angle_deg: float
    rolling_radius_mm: float

    def to_dict(self) -> dict:
        d = asdict(self)
        rounding = {"y_mm": 3, "z_mm": 3, "x_m": 4, "approach_mm": 5, "normal_force_kN": 3,
                    "peak_pressure_MPa": 1, "contact_angle_deg": 3, "rolling_radius_mm": 3}
        for key, nd in rounding.items():
            d[key] = round(float(d[key]), nd)
        d["stiffness_N_per_m"] = float(f"{self.stiffness_N_per_m:.4g}")
        d["semi_axes_mm"] = [round(float(v), 3) for v in self.semi_axes_mm]
        return d


@dataclass(frozen=True)
class StaticContact:
    x_m: float
    lateral_mm: float
    load_kN: float
    wheel_z_mm: float
    patches: list[Patch]

    def to_dict(self) -> dict:
        return {
            "x_m": self.x_m,
            "lateral_mm": self.lateral_mm,
            "load_kN": self.load_kN,
            "wheel_z_mm": round(self.wheel_z_mm, 5),
            "patches": [p.to_dict() for p in self.patches],
        }


def static_contact(surface, *, x_m: float, lateral_mm: float = 0.0, load_kn: float = 50.0,
                   wheel: str = "S1002", wheel_radius_m: float = 0.46) -> StaticContact:
    """Press the wheel with vertical force ``load_kn`` at (``x_m``, ``lateral_mm``); see the module docstring."""
    if not isinstance(surface, CrossingSurface):
        surface = load_profiles(surface)
    if not (load_kn > 0 and np.isfinite(load_kn)):
        raise ParameterError(f"load {load_kn} kN: must be a positive number")
    if not np.isfinite(x_m) or not np.isfinite(lateral_mm):
        raise ParameterError("x_m and lateral_mm must be finite")
    grid = contact_grid(surface, [x_m], [lateral_mm], wheel=wheel, wheel_radius_m=wheel_radius_m)
    rise = grid.rise_mm[:, 0, 0]
    present = np.flatnonzero(np.isfinite(rise))
    if len(present) == 0:
        raise ParameterError(f"no running surface under the wheel at x = {x_m} m")
    c_vert = grid.hertz_N_per_m15[:, 0, 0]
    cos = np.cos(grid.contact_angle_rad[:, 0, 0])
    load_n = load_kn * 1e3

    def excess(z):
        pen = np.clip(rise[present] - z, 0.0, None) * 1e-3
        return float((c_vert[present] * pen**1.5 * cos[present]).sum()) - load_n

    top = float(rise[present].max())
    lo = top - 0.5
    while excess(lo) < 0:
        lo = top - 2 * (top - lo)
    z = brentq(excess, lo, top, xtol=1e-9, rtol=1e-12)
    before, after = surface.plain_rail_x_m
    plain = x_m <= before or x_m >= after
    patches = []
    for p in present:
        pen_v = rise[p] - z
        if pen_v <= 0:
            continue
        force = c_vert[p] * (pen_v * 1e-3) ** 1.5
        h = hertz_patch(0.5 * grid.curvature_rolling_per_m[p, 0, 0], 0.5 * grid.curvature_lateral_per_m[p, 0, 0], force)
        patches.append(Patch(
            rail="rail" if plain else grid.parts[p],
            y_mm=float(grid.contact_y_mm[p, 0, 0]),
            z_mm=float(grid.contact_z_mm[p, 0, 0]),
            x_m=float(grid.contact_x_m[p, 0, 0]),
            approach_mm=float(h["approach_m"]) * 1e3,
            normal_force_kN=float(force) / 1e3,
            stiffness_N_per_m=float(h["stiffness_n_per_m"]),
            semi_axes_mm=(float(h["semi_axis_a_m"]) * 1e3, float(h["semi_axis_b_m"]) * 1e3),
            peak_pressure_MPa=float(h["peak_pressure_pa"]) / 1e6,
            contact_angle_deg=float(np.degrees(grid.contact_angle_rad[p, 0, 0])),
            rolling_radius_mm=float(grid.rolling_radius_m[p, 0, 0]) * 1e3,
        ))
    datum = plain_rail_rise_mm(surface, wheel=wheel, wheel_radius_m=wheel_radius_m)
    return StaticContact(x_m=float(x_m), lateral_mm=float(lateral_mm), load_kN=float(load_kn),
                         wheel_z_mm=float(z) - datum, patches=patches)
