"""Effects on the track's supports: hanging sleeper, rail pad degradation."""

from __future__ import annotations

import numpy as np

from sim.effects.base import Effect, ParameterSpec, TrackSpec
from sim.exceptions import ParameterError

DEFAULT_SLEEPER_SPACING_M = 0.6   # the rail-beam sets' spacing, for a parameter set that does not give one


class HangingSleeper(Effect):
    id = "hanging_sleeper"
    description = ("voided sleeper(s): ballast settlement leaves a gap under `count` consecutive sleepers "
                   "centred on the one nearest sleeper_x_m; no ballast support until a sleeper has moved down "
                   "by gap_mm (non-linear)")
    PARAMETERS = (
        ParameterSpec("sleeper_x_m", 0.30, (-3.5, 3.5), "m",
                      "position of the (middle) voided sleeper (nearest sleeper is used)"),
        ParameterSpec("gap_mm", 1.0, (0.0, 10.0), "mm", "gap between sleeper and ballast at rest"),
        # settlement is seldom confined to one sleeper: a void under a crossing spreads over a run of them
        ParameterSpec("count", 1, (1, 7), "sleepers",
                      "consecutive voided sleepers; an even count puts the extra one on the +x side", kind="int"),
    )

    def sleepers_x_m(self, spacing_m: float = DEFAULT_SLEEPER_SPACING_M) -> list[float]:
        """Positions asked for, m (the model snaps each to its nearest sleeper)."""
        count = int(self.params["count"])
        offsets = range(-((count - 1) // 2), count // 2 + 1)
        return [self.params["sleeper_x_m"] + k * spacing_m for k in offsets]

    def apply_track(self, track: TrackSpec) -> None:
        if not track.fixed_in_space:
            # a co-running track has no sleeper at a place along the crossing to void
            raise ParameterError("hanging_sleeper needs a track fixed in space (track='rail_beam')")
        # a fixed track's spacing is always given: its sleeper positions were placed with it
        spacing = float(track.parameters["sleeper_spacing_m"])
        gap_m = self.params["gap_mm"] * 1e-3
        for x_m in self.sleepers_x_m(spacing):
            i = int(np.argmin(np.abs(track.sleeper_x_m - x_m)))
            if abs(track.sleeper_x_m[i] - x_m) > 0.5 * spacing:
                # snapped to the end sleeper it would void that one again (its ballast support counted twice)
                raise ParameterError(
                    f"hanging_sleeper: the run of {self.params['count']} sleepers reaches x = {x_m:.2f} m, beyond "
                    f"the modelled sleepers ({track.sleeper_x_m[0]:.2f} to {track.sleeper_x_m[-1]:.2f} m)")
            track.ballast_gaps.append((i, gap_m))


class RailPadDegradation(Effect):
    id = "rail_pad_degradation"
    description = "rail pad stiffness (and damping) multiplied by stiffness_ratio for the sleepers inside x_m"
    PARAMETERS = (
        ParameterSpec("x_m", (-0.3, 0.9), (-4.2, 4.2), "m", "range of sleepers whose pads degrade", kind="range"),
        ParameterSpec("stiffness_ratio", 0.5, (0.01, 2.0), "1", "degraded / calibrated pad stiffness"),
    )

    def apply_track(self, track: TrackSpec) -> None:
        lo, hi = self.params["x_m"]
        track.pad_factors.append((lo, hi, self.params["stiffness_ratio"]))
