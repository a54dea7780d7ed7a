"""Why seed 001's designed 1:15 crossing loads harder than our 1:9 (issue 17, item 5; docs/validation.md).

For each crossing: the kinematic transition and wheel drop (rigid wheel, static load), the slopes
of the nose's and the wing's first-touch heights under the centred wheel at the kinematic transfer
(their difference is the dip angle the wheel meets), and the
dynamic peak vertical force, impact, wheel drop relative to the rail and contact loss of the
centred wheel, facing, at 80 / 140 / 160 km/h (seed 001 RUN 8 / our default / RUN 7), with the
default model (VIRM-like car, rail-beam track, Wei2020_VIRM_54E1); then the 1:15 and the UK
1:9.25 benchmark crossing with seed 001's own vehicle and track (Manchester_benchmark on the
co-running track) at RUN 7's and RUN 8's speeds.

Run:  python benchmarks/sim_1in15_rule.py      (about 3 minutes)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

# the repository first: benchmarks/sim.py would otherwise shadow the sim package
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.contact.build import build_contact_table  # noqa: E402
from sim.geometry import designed_crossing  # noqa: E402
from sim.geometry.kinematics import kinematic_trajectory  # noqa: E402
from sim.profiles import DATA_DIR  # noqa: E402
from sim.simulation import SimulationOptions, simulate  # noqa: E402

UK_PROFILES = str(DATA_DIR / "uk_56E1_R245_1in9.25_profiles.json")
# seed 001 section 3.1's lowering rule z = 1/tg(alpha) - 0.5 dy applied to the 1:9 as written
RULE_1IN9 = dict(lowering_control_x_m=None, lowering_control_mm=None, nose_lowering_at_tp_mm=9.0,
                 nose_lowering_per_width=0.5, wing_elevation_mm=0.0)
# our 1:9 default's nose heights (seed 000 control sections DD, DD-1, DD-2, EE) at 15/9 the distance
STRETCHED_1IN9_NOSE = dict(lowering_control_x_m=(0.0, 0.15, 0.30, 0.858), lowering_control_mm=(12.5, 4.0, 1.475, 0.0))
SPEEDS_KMH = (80.0, 140.0, 160.0)

CROSSINGS = [
    ("1:9 54E1, default (version 2, docs/geometry.md)", "1:9", "54E1", None),
    ("1:9 54E1, seed 001 rule a = 9, b = 0.5, no wing elevation", "1:9", "54E1", RULE_1IN9),
    ("1:15 60E1, seed 001 rule a = 15, b = 0.5 (default)", "1:15", "60E1", None),
    ("1:15 60E1, rule + 1.0 mm wing elevation", "1:15", "60E1", dict(wing_elevation_mm=1.0)),
    ("1:15 60E1, the 1:9 default's nose heights stretched by 15/9", "1:15", "60E1", STRETCHED_1IN9_NOSE),
    ("UK 56E1 1:9.25, measured (CONTACT S&C benchmark)", "1:9.25", "54E1", "measured"),
]


def _options(angle, rail, design):
    if design == "measured":
        return build_contact_table(UK_PROFILES), dict(angle=angle, profiles=UK_PROFILES)
    surface = designed_crossing(angle=angle, rail=rail, **(design or {}))
    kwargs = dict(angle=angle, rail=rail)
    if design is not None:
        kwargs["profiles"] = surface.to_profiles_document()
    return build_contact_table(surface), kwargs


def dip_at_transfer(table, transfer_x_m: float) -> tuple[float, float]:
    """Slopes (mm/m) of the nose's and the wing's first-touch heights at ``transfer_x_m``, centred wheel."""
    sample = table.at(table.x_m, 0.0)
    i = int(np.argmin(np.abs(table.x_m - transfer_x_m)))
    span_m = table.x_m[i + 2] - table.x_m[i - 2]
    wing, nose = (table.parts.index(part) for part in ("wing", "nose"))
    return tuple(float((sample.rise_mm[p, i + 2] - sample.rise_mm[p, i - 2]) / span_m) for p in (nose, wing))


def _line(d: dict) -> str:
    return (f"{d['peak_contact_force_kN']:.0f} kN at {d['peak_contact_force_x_m']:.3f} m, {d['impact_g']:.1f} g, "
            f"drop {d['max_wheel_drop_mm']:.2f} mm at {d['max_wheel_drop_x_m']:.3f} m, "
            f"transition {d['transition_region_m']}, contact loss {d['contact_loss_m']}")


def main() -> None:
    for name, angle, rail, design in CROSSINGS:
        table, kwargs = _options(angle, rail, design)
        k = kinematic_trajectory(table)
        nose, wing = dip_at_transfer(table, k.transition_region_m[0])
        print(f"{name}: kinematic transition {k.transition_region_m}, drop {k.max_wheel_drop_mm:.2f} mm "
              f"at {k.max_wheel_drop_x_m:.3f} m; at the transfer the nose rises {nose:.1f} mm/m, the wing "
              f"{wing:.1f} mm/m: dip {nose - wing:.1f} mrad", flush=True)
        for speed in SPEEDS_KMH:
            print(f"  {speed:.0f} km/h: {_line(simulate(SimulationOptions(speed_kmh=speed, **kwargs)).to_dict())}",
                  flush=True)
        if design in (None, "measured") and angle != "1:9":
            for speed in (160.0, 80.0):
                d = simulate(SimulationOptions(parameters="Manchester_benchmark", track="moving", speed_kmh=speed,
                                               **kwargs)).to_dict()
                print(f"  Manchester_benchmark, co-running track, {speed:.0f} km/h: {_line(d)}", flush=True)


if __name__ == "__main__":
    main()
