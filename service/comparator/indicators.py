"""Measured and simulated indicators as plain numbers, side by side.

Both sides use the names of docs/spec/interfaces.md (`impact_g_mean`, `fatigue_area_m`,
...). A simulated side is a Monte Carlo of the simulator (seed 000 ran one
wheel; we run a distribution so both sides carry a spread).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from service.comparator.scale import FATIGUE_AREA_SIGMAS


def _pair(value) -> tuple[float, float] | None:
    if value is None:
        return None
    a, b = (float(v) for v in value)
    return (min(a, b), max(a, b))


def fatigue_area(impact_x_m) -> tuple[float, float] | None:
    """[mu - k sigma, mu + k sigma] of impact locations, m (seed 000 section 2.1)."""
    x = np.asarray(impact_x_m, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return None
    mu, sigma = float(np.mean(x)), float(np.std(x, ddof=1))
    return (mu - FATIGUE_AREA_SIGMAS * sigma, mu + FATIGUE_AREA_SIGMAS * sigma)


def excess_kurtosis(values) -> float | None:
    """Sample excess kurtosis (dimensionless, 0 for a normal sample); None for fewer than 4 finite values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 4 or np.std(v) == 0:
        return None
    d = v - v.mean()
    return float(np.mean(d ** 4) / np.mean(d ** 2) ** 2 - 3.0)


def _range_size_m(range_m: tuple[float, float] | None) -> float | None:
    """Width of an x range (m), None when there is no range."""
    return None if range_m is None else range_m[1] - range_m[0]


@dataclass(frozen=True)
class MeasuredIndicators:
    """Indicators of the measured wheels used (regular contact, unclipped).

    `impact_g_*` in g, `fatigue_area_m` [lo, hi] m from the TP.
    """

    n_wheels: int
    impact_g_mean: float
    impact_g_std: float
    fatigue_area_m: tuple[float, float] | None
    n_wheels_all: int | None = None
    irregular_contact_ratio: float | None = None
    speed_kmh: tuple[float, float] | None = None
    direction: str | None = None
    # excess kurtosis of the impacts and of the impact locations (dimensionless, 0 for a normal sample): the
    # standard error of a standard deviation grows with it (a few far impacts make the fatigue area uncertain)
    impact_g_kurtosis: float | None = None
    impact_x_m_kurtosis: float | None = None

    @property
    def fatigue_area_size_m(self) -> float | None:
        return _range_size_m(self.fatigue_area_m)

    @classmethod
    def from_dict(cls, d: dict) -> "MeasuredIndicators":
        return cls(
            n_wheels=int(d["n_wheels"]),
            impact_g_mean=float(d["impact_g_mean"]),
            impact_g_std=float(d["impact_g_std"]),
            fatigue_area_m=_pair(d.get("fatigue_area_m")),
            n_wheels_all=None if d.get("n_wheels_all") is None else int(d["n_wheels_all"]),
            irregular_contact_ratio=None if d.get("irregular_contact_ratio") is None else float(d["irregular_contact_ratio"]),
            speed_kmh=_pair(d.get("speed_kmh")),
            direction=d.get("direction"),
            impact_g_kurtosis=None if d.get("impact_g_kurtosis") is None else float(d["impact_g_kurtosis"]),
            impact_x_m_kurtosis=None if d.get("impact_x_m_kurtosis") is None else float(d["impact_x_m_kurtosis"]),
        )

    def to_dict(self) -> dict:
        out = asdict(self)
        out["fatigue_area_size_m"] = self.fatigue_area_size_m
        return out


@dataclass(frozen=True)
class SimulatedIndicators:
    """One simulated condition (designed or worn) under the measured traffic.

    `impact_g` is the Monte Carlo mean (or the single wheel's value),
    `impact_g_std` its spread (0 for one wheel); `impact_x_m` the mean
    impact location, `fatigue_area_m` the Monte Carlo's [mu - sigma, mu + sigma]
    (None for one wheel, as in seed 000 section 4.1.2).
    """

    impact_g: float
    impact_x_m: float
    impact_g_std: float = 0.0
    fatigue_area_m: tuple[float, float] | None = None
    transition_region_m: tuple[float, float] | None = None
    peak_contact_force_kN: float | None = None
    max_wheel_drop_mm: float | None = None
    contact_loss_m: list = field(default_factory=list)
    n_wheels: int = 1

    @property
    def fatigue_area_size_m(self) -> float | None:
        return _range_size_m(self.fatigue_area_m)

    @classmethod
    def from_dict(cls, d: dict) -> "SimulatedIndicators":
        return cls(
            impact_g=float(d["impact_g"]),
            impact_x_m=float(d["impact_x_m"]),
            impact_g_std=float(d.get("impact_g_std") or 0.0),
            fatigue_area_m=_pair(d.get("fatigue_area_m")),
            transition_region_m=_pair(d.get("transition_region_m")),
            peak_contact_force_kN=None if d.get("peak_contact_force_kN") is None else float(d["peak_contact_force_kN"]),
            max_wheel_drop_mm=None if d.get("max_wheel_drop_mm") is None else float(d["max_wheel_drop_mm"]),
            contact_loss_m=[list(map(float, r)) for r in (d.get("contact_loss_m") or [])],
            n_wheels=int(d.get("n_wheels") or 1),
        )

    @classmethod
    def from_samples(cls, impact_g, impact_x_m, **extra) -> "SimulatedIndicators":
        """From per-wheel Monte Carlo samples (g, m)."""
        g = np.asarray(impact_g, dtype=float)
        x = np.asarray(impact_x_m, dtype=float)
        return cls(
            impact_g=float(np.mean(g)),
            impact_g_std=float(np.std(g, ddof=1)) if g.size > 1 else 0.0,
            impact_x_m=float(np.mean(x)),
            fatigue_area_m=fatigue_area(x),
            n_wheels=int(g.size),
            **extra,
        )

    def to_dict(self) -> dict:
        out = asdict(self)
        out["fatigue_area_size_m"] = self.fatigue_area_size_m
        return out
