"""The precomputed contact table: the only thing the dynamics reads of the geometry.

Convention (shared by geometry, contact and dynamics, see docs/architecture.md):

* ``x_m``: wheel centre position along the crossing frame, metres.
* ``lateral_mm``: the wheel's lateral offset from the centred position
  (taping line at y = +32.5 mm), positive towards +y (docs/spec/recording-format.md).
* The wheel's vertical position ``wheel_z_mm`` is the height of the lowest
  point of its nominal rolling circle (the taping line) above z = 0, the
  nominal top of the plain rail. On undeformed plain rail a rigid wheel sits
  at ``wheel_z_mm = 0``.
* ``rise_mm[p, i, j]``: the ``wheel_z_mm`` at which the rigid wheel at
  ``x_m[i]``, ``lateral_mm[j]`` first touches rail part ``parts[p]``
  (``-inf`` where that part is absent or out of reach). The rigid-body
  (kinematic) trajectory is ``max_p rise_mm[p]``.
* Penetration of part p, with the rail displaced up by ``rail_u_mm``:
  ``delta_mm = rise_mm[p] + rail_u_mm - wheel_z_mm``; normal force (Hertz)
  ``F_N = hertz_N_per_m15[p] * (delta_mm * 1e-3) ** 1.5`` where ``delta > 0``;
  its vertical part ``F_N cos(contact_angle_rad[p])`` is what the dynamics
  applies (:attr:`ContactSample.vertical_hertz_N_per_m15`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ContactSample:
    """Contact quantities of every part at one or more x (arrays of shape (n_parts, n))."""

    parts: tuple[str, ...]
    rise_mm: np.ndarray
    hertz_N_per_m15: np.ndarray
    contact_y_mm: np.ndarray
    contact_angle_rad: np.ndarray
    rolling_radius_m: np.ndarray
    contact_x_offset_m: np.ndarray | None = None

    @property
    def vertical_hertz_N_per_m15(self) -> np.ndarray:
        """Coefficient of the *vertical* force from the vertical penetration, N/m^1.5: ``F_z = C cos(gamma) delta_v^1.5``.

        ``hertz_N_per_m15`` gives the normal force; a model with the wheel's vertical freedom only
        balances the load with the normal force's vertical part (as :func:`sim.contact.static.static_contact`
        does). The lateral part, ``F_N sin(gamma)``, has no freedom to act on and is dropped.
        """
        return self.hertz_N_per_m15 * np.cos(self.contact_angle_rad)


@dataclass(frozen=True)
class ContactTable:
    """Contact quantities over a grid of wheel positions (x) and lateral offsets.

    Arrays of shape ``(n_parts, n_x, n_lateral)``; see the module docstring
    for the conventions and units.
    """

    x_m: np.ndarray
    lateral_mm: np.ndarray
    parts: tuple[str, ...]
    rise_mm: np.ndarray
    hertz_N_per_m15: np.ndarray
    contact_y_mm: np.ndarray
    contact_angle_rad: np.ndarray
    rolling_radius_m: np.ndarray
    geometry_hash: str = ""
    meta: dict = field(default_factory=dict)
    # Optional (added by the geometry part): contact point x minus wheel-centre x, m (the wheel
    # meets a rising nose ahead of its centre). None in tables that do not carry it.
    contact_x_offset_m: np.ndarray | None = None

    def at(self, x_m, lateral_mm: float) -> ContactSample:
        """Interpolate (linear in x and in lateral offset) at wheel positions ``x_m``.

        Outside the grid the nearest edge value is used. ``-inf`` rises stay
        ``-inf`` (a part that is absent at either neighbour is absent).
        """
        x = np.atleast_1d(np.asarray(x_m, dtype=float))
        lat = float(np.clip(lateral_mm, self.lateral_mm[0], self.lateral_mm[-1]))
        j = int(np.clip(np.searchsorted(self.lateral_mm, lat) - 1, 0, len(self.lateral_mm) - 2))
        wj = (lat - self.lateral_mm[j]) / (self.lateral_mm[j + 1] - self.lateral_mm[j])
        xc = np.clip(x, self.x_m[0], self.x_m[-1])
        i = np.clip(np.searchsorted(self.x_m, xc) - 1, 0, len(self.x_m) - 2)
        wi = (xc - self.x_m[i]) / (self.x_m[i + 1] - self.x_m[i])

        def interp(a: np.ndarray) -> np.ndarray:
            a00 = a[:, i, j]
            a10 = a[:, i + 1, j]
            a01 = a[:, i, j + 1]
            a11 = a[:, i + 1, j + 1]
            with np.errstate(invalid="ignore"):
                out = (1 - wi) * ((1 - wj) * a00 + wj * a01) + wi * ((1 - wj) * a10 + wj * a11)
            absent = ~(np.isfinite(a00) & np.isfinite(a10) & np.isfinite(a01) & np.isfinite(a11))
            return np.where(absent, -np.inf if a is self.rise_mm else 0.0, out)

        return ContactSample(
            parts=self.parts,
            rise_mm=interp(self.rise_mm),
            hertz_N_per_m15=interp(self.hertz_N_per_m15),
            contact_y_mm=interp(self.contact_y_mm),
            contact_angle_rad=interp(self.contact_angle_rad),
            rolling_radius_m=interp(self.rolling_radius_m),
            contact_x_offset_m=None if self.contact_x_offset_m is None else interp(self.contact_x_offset_m),
        )

    def penetration_mm(self, x_m, lateral_mm: float, wheel_z_mm, rail_u_mm=0.0) -> np.ndarray:
        """Per part ``rise_mm + rail_u_mm - wheel_z_mm`` (n_parts, n): positive = penetration, negative = gap.

        Absent parts give ``-inf`` (an infinite gap).
        """
        rise = self.at(x_m, lateral_mm).rise_mm
        return rise + np.asarray(rail_u_mm, dtype=float) - np.asarray(wheel_z_mm, dtype=float)

    def kinematic_rise_mm(self, lateral_mm: float = 0.0) -> np.ndarray:
        """Rigid wheel trajectory ``max_p rise_mm`` along ``x_m`` (mm)."""
        return self.at(self.x_m, lateral_mm).rise_mm.max(axis=0)
