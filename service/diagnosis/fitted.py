"""A fitted parameter: its bounds, unit and scale, and the unit-cube coordinate the optimisers work in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FittedParameter:
    name: str
    bounds: tuple[float, float]
    unit: str
    log_scale: bool = False

    def to_unit(self, value: float) -> float:
        lo, hi = self.bounds
        if self.log_scale:
            return float((np.log(value) - np.log(lo)) / (np.log(hi) - np.log(lo)))
        return float((value - lo) / (hi - lo))

    def from_unit(self, u: float) -> float:
        lo, hi = self.bounds
        u = float(np.clip(u, 0.0, 1.0))
        if self.log_scale:
            return float(np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))))
        return float(lo + u * (hi - lo))
