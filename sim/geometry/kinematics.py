"""Kinematic (rigid-surface) wheel trajectory, wheel drop and transition region.

``kinematic_trajectory(table_or_surface, lateral_mm=0.0)`` returns a
:class:`KinematicTrajectory`:

* ``wheel_z_mm``: the rigid wheel's height ``max_p rise_mm[p]`` along ``x_m``
  (0 on the plain rail); the same for facing and trailing moves, since rigid
  kinematics has no direction.
* ``max_wheel_drop_mm``: the deepest fall of that trajectory, inside the
  crossing zone, below the highest level it reached earlier in the zone, and
  where it occurs. On a crossing whose wing rail is not raised this is the
  fall below the plain-rail level (seed 000 section 3.3.1 shifts the initial
  points to zero); on a raised wing rail (the UK benchmark crossing) it is the
  fall below the wing-rail level.
* ``transition_region_m``: seed 000 section 3.1 defines it as the interval
  from the start of wheel–nose contact to the end of wheel–wing contact. With
  rigid surfaces two-point contact is a single point, so the wheel is pressed
  with its static load (``load_kn``, default 49.05 kN: seed 000's 10 t axle
  load over two wheels) and the transition region is where the Hertz
  approaches let both parts carry load: from the first x where the nose
  carries load to the last x where the wing does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.contact.build import build_contact_table
from sim.contact.table import ContactTable
from sim.exceptions import ParameterError

DEFAULT_LOAD_KN = 10_000 * 9.81 / 2 / 1000  # seed 000 Table 1: 10 t axle load
ZONE_M = (-0.6, 1.6)


@dataclass(frozen=True)
class KinematicTrajectory:
    """Rigid wheel trajectory over ``x_m`` at one lateral offset (mm) and its summary figures."""

    x_m: np.ndarray
    wheel_z_mm: np.ndarray
    loaded_wheel_z_mm: np.ndarray
    part_loads_kn: np.ndarray
    parts: tuple[str, ...]
    lateral_mm: float
    load_kn: float
    transition_region_m: tuple[float, float] | None
    two_point_x_m: tuple[float, float] | None
    max_wheel_drop_mm: float
    max_wheel_drop_x_m: float

    def __iter__(self):
        """Unpacks as ``x_m, wheel_z_mm, transition_region_m, max_wheel_drop_mm``."""
        return iter((self.x_m, self.wheel_z_mm, self.transition_region_m, self.max_wheel_drop_mm))

    def to_dict(self) -> dict:
        def r(v, nd=4):
            return None if v is None else [round(float(a), nd) for a in v]

        return {
            "lateral_mm": self.lateral_mm,
            "load_kN": round(self.load_kn, 3),
            "transition_region_m": r(self.transition_region_m),
            "max_wheel_drop_mm": round(self.max_wheel_drop_mm, 4),
            "max_wheel_drop_x_m": round(self.max_wheel_drop_x_m, 4),
            "trajectory": {"x_m": r(self.x_m), "wheel_z_mm": r(self.wheel_z_mm)},
        }


def static_equilibrium(rise_mm: np.ndarray, coefficient_n_per_m15: np.ndarray, angle_rad: np.ndarray,
                       load_n: float, iterations: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Wheel heights where the vertical sum of Hertz forces equals ``load_n``, vectorised over columns.

    ``rise_mm``, ``coefficient_n_per_m15`` and ``angle_rad`` have shape
    (n_parts, n); returns ``(wheel_z_mm (n,), normal_forces_n (n_parts, n))``.
    The coefficient gives the normal force from the vertical penetration
    (table convention); the vertical component is ``F_N cos(gamma)``.
    """
    rise = np.where(np.isfinite(rise_mm), rise_mm, -np.inf)
    top = rise.max(axis=0)
    cos = np.cos(angle_rad)

    def vertical(z):
        pen = np.clip(rise - z[None, :], 0.0, None) * 1e-3
        return (coefficient_n_per_m15 * pen**1.5 * cos).sum(axis=0)

    hi = top.copy()
    lo = top - 1.0
    # Widen the bracket where 1 mm of approach does not reach the load (soft contacts).
    for _ in range(8):
        short = vertical(lo) < load_n
        if not short.any():
            break
        lo = np.where(short, top - 2.0 * (top - lo), lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        heavy = vertical(mid) > load_n
        lo = np.where(heavy, mid, lo)
        hi = np.where(heavy, hi, mid)
    z = 0.5 * (lo + hi)
    pen = np.clip(rise - z[None, :], 0.0, None) * 1e-3
    return z, coefficient_n_per_m15 * pen**1.5


def kinematic_trajectory(table_or_surface, lateral_mm: float = 0.0, *, load_kn: float = DEFAULT_LOAD_KN,
                         zone_m: tuple[float, float] = ZONE_M, direction: str = "facing") -> KinematicTrajectory:
    """Rigid wheel trajectory, wheel drop and transition region (module docstring) at ``lateral_mm``.

    ``direction`` ("facing" or "trailing") is accepted for symmetry with the
    dynamics and checked, but rigid kinematics is the same both ways; the
    result is always given along increasing x.
    """
    if direction not in ("facing", "trailing"):
        raise ParameterError(f"direction {direction!r}: expected 'facing' or 'trailing'")
    if isinstance(table_or_surface, ContactTable):
        table = table_or_surface
    else:
        table = build_contact_table(table_or_surface)
    sample = table.at(table.x_m, lateral_mm)
    x = table.x_m
    wheel_z = sample.rise_mm.max(axis=0)
    loaded_z, forces = static_equilibrium(sample.rise_mm, sample.hertz_N_per_m15, sample.contact_angle_rad,
                                          load_kn * 1e3)
    parts = table.parts
    in_zone = (x >= zone_m[0]) & (x <= zone_m[1])
    # The wheel drop: the deepest fall below the highest level reached earlier in the zone
    # (a raised wing rail first lifts the wheel, then falls away under it).
    z_before = np.maximum.accumulate(np.where(in_zone, wheel_z, -np.inf))
    fall = np.where(in_zone, z_before - wheel_z, -np.inf)
    i_min = int(np.argmax(fall))
    drop = float(fall[i_min])

    transition = None
    two_point = None
    if "wing" in parts and "nose" in parts:
        # A part "carries load" above 0.1 % of the wheel load (ignores round-off contact).
        threshold = 1e-3 * load_kn * 1e3
        wing_on = (forces[parts.index("wing")] > threshold) & in_zone
        nose_on = (forces[parts.index("nose")] > threshold) & in_zone
        if nose_on.any():
            start = x[np.argmax(nose_on)]
            wing_after = wing_on & (x >= start - 1e-12)
            end = x[len(x) - 1 - np.argmax(wing_on[::-1])] if wing_on.any() else start
            if wing_after.any():
                end = x[len(x) - 1 - np.argmax(wing_after[::-1])]
            transition = (float(start), float(max(end, start)))
        both = wing_on & nose_on
        if both.any():
            two_point = (float(x[np.argmax(both)]), float(x[len(x) - 1 - np.argmax(both[::-1])]))
    return KinematicTrajectory(
        x_m=x, wheel_z_mm=wheel_z, loaded_wheel_z_mm=loaded_z, part_loads_kn=forces / 1e3, parts=parts,
        lateral_mm=float(lateral_mm), load_kn=float(load_kn), transition_region_m=transition,
        two_point_x_m=two_point, max_wheel_drop_mm=drop, max_wheel_drop_x_m=float(x[i_min]),
    )
