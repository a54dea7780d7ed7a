"""The candidate mechanisms: which parameters of each ``sim.effects`` effect the diagnosis fits, over which
range, and what it holds fixed (docs/diagnosis.md, "Candidates").

Search ranges lie inside the effect's own ``ParameterSpec`` bounds (checked at import); they are wide ranges
of what a crossing shows, not grids around known answers. A candidate is turned into effects as
``[(effect id, parameters)]``, the one form ``sim`` takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.effects import EFFECTS

from .fitted import FittedParameter

MECHANISMS = ("rail_geometry_wear", "hanging_sleeper", "rail_pad_degradation", "wheelset_flexibility",
              "surface_irregularity", "lateral_wheel_spread", "contact_plasticity")

SLEEPER_SPACING_M = 0.6
SLEEPER_REFERENCE_X_M = 0.30        # a sleeper at the accelerometer's clip (seed 000 section 4.1.1)
# voided sleepers and softened pads matter near the crossing: three spacings either side of the sensor's
SUPPORT_SEARCH_X_M = (-1.5, 2.7)
# a void spreads over a run of sleepers as the ballast settles (seed 000 section 4.2.2: uneven settlement); the
# search takes runs of one to four (up to 2.4 m), every one with each sleeper of the support range as its middle
HANGING_SLEEPER_COUNTS = (1, 2, 3, 4)
PAD_WINDOW_SLEEPERS = 3             # softened pads come in runs under a crossing (seed 002 section 4); three sleepers
# an irregularity lies on the nose beyond the impact (before it the wheel runs on the wing rail), over a
# nose's running length before it reaches full width
IRREGULARITY_LENGTH_M = 0.75
IRREGULARITY_WAVELENGTH_RANGE = (0.8, 1.25)   # about the screen's wavelength: the scan's resolution is ~4 %
WEAR_HALF_LENGTH_M = 0.15                     # worn length either side of the fatigue area's centre (seed 000 Fig. 24)


@dataclass(frozen=True)
class Candidate:
    mechanism: str
    fitted: tuple            # FittedParameter, in the effect's units
    n_parameters: int        # counted by the score's penalty, a discrete choice (which sleeper) included

    def alternatives(self, context: dict) -> list[dict]:
        """The discrete alternatives scanned before the continuous fit (e.g. which sleeper), as fixed parameters."""
        if self.mechanism == "hanging_sleeper":
            return [{"sleeper_x_m": float(x), "count": n} for n in HANGING_SLEEPER_COUNTS for x in sleeper_positions()]
        if self.mechanism == "rail_pad_degradation":
            half = (PAD_WINDOW_SLEEPERS / 2 - 0.4) * SLEEPER_SPACING_M
            return [{"x_m": (round(x - half, 3), round(x + half, 3))} for x in sleeper_positions()]
        if self.mechanism == "surface_irregularity":
            start = context["impact_x_m"]
            return [{"x_m": (round(start, 3), round(start + IRREGULARITY_LENGTH_M, 3))}]
        if self.mechanism == "rail_geometry_wear":
            centre = context["impact_x_m"]
            return [{"x_m": (round(centre - WEAR_HALF_LENGTH_M, 3), round(centre + WEAR_HALF_LENGTH_M, 3))}]
        return [{}]

    def bounds(self, context: dict) -> tuple:
        if self.mechanism == "surface_irregularity" and context.get("wavelength_m"):
            lam = context["wavelength_m"]
            lo, hi = IRREGULARITY_WAVELENGTH_RANGE
            return (FittedParameter("wavelength_m", (lam * lo, lam * hi), "m", log_scale=True),) + self.fitted[1:]
        if self.mechanism == "lateral_wheel_spread":
            # the total spread stays positive: the change is bounded below by the calibrated spread
            std = context.get("lateral_std_mm", 2.0)
            return (FittedParameter("std_mm", (-0.9 * std, 8.0), "mm"),)
        return self.fitted

    def effects(self, values: dict, fixed: dict) -> list[tuple[str, dict]]:
        return [(self.mechanism, {**fixed, **values})]

    def reported(self, parameters: dict) -> dict:
        """The effect's parameters as the report gives them: a run of voided sleepers also lists every sleeper
        of the run (``sleepers_x_m``, diagnosis.md's vocabulary)."""
        out = {k: (list(v) if isinstance(v, tuple) else v) for k, v in parameters.items()}
        if self.mechanism == "hanging_sleeper" and parameters:
            out["sleepers_x_m"] = [round(x, 3) for x in EFFECTS["hanging_sleeper"](**parameters).sleepers_x_m(SLEEPER_SPACING_M)]
        return out


def sleeper_positions() -> np.ndarray:
    k = np.arange(-10, 11)
    x = SLEEPER_REFERENCE_X_M + SLEEPER_SPACING_M * k
    return x[(x >= SUPPORT_SEARCH_X_M[0] - 1e-9) & (x <= SUPPORT_SEARCH_X_M[1] + 1e-9)]


CANDIDATES = {c.mechanism: c for c in (
    Candidate("rail_geometry_wear", (FittedParameter("nose_mm", (0.02, 4.0), "mm", log_scale=True),
                                     FittedParameter("wing_mm", (0.02, 4.0), "mm", log_scale=True)), 2),
    Candidate("hanging_sleeper", (FittedParameter("gap_mm", (0.05, 6.0), "mm", log_scale=True),), 3),
    Candidate("rail_pad_degradation", (FittedParameter("stiffness_ratio", (0.04, 1.8), "1", log_scale=True),), 2),
    Candidate("wheelset_flexibility", (FittedParameter("frequency_hz", (45.0, 350.0), "Hz", log_scale=True),), 1),
    Candidate("surface_irregularity", (FittedParameter("wavelength_m", (0.02, 1.0), "m", log_scale=True),
                                       FittedParameter("amplitude_mm", (0.004, 0.6), "mm", log_scale=True)), 2),
    Candidate("lateral_wheel_spread", (FittedParameter("std_mm", (-1.0, 8.0), "mm"),), 1),
    Candidate("contact_plasticity", (FittedParameter("stiffness_factor", (0.06, 1.0), "1", log_scale=True),), 1),
)}


def _check_bounds() -> None:
    for c in CANDIDATES.values():
        specs = {p.name: p for p in EFFECTS[c.mechanism].PARAMETERS}
        for f in c.fitted:
            lo, hi = specs[f.name].bounds
            if not (lo <= f.bounds[0] < f.bounds[1] <= hi):
                raise ValueError(f"{c.mechanism}.{f.name}: search range {f.bounds} outside the effect's {lo, hi}")


_check_bounds()
