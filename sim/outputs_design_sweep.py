"""Seed 000 figures of designed 1:9 crossings with changed free design parameters (docs/validation.md).

Each argument is a JSON object of ``CrossingDesign`` fields (docs/geometry.md) applied to the
default 1:9 54E1 design; ``{}`` is the default. For each design: the facing transition region (m),
impact (g) and its location (m), maximum wheel drop (mm), peak contact force (kN) and its location
(m), and the trailing transition region, impact and location; default car, rail-beam track,
140 km/h, parameters unchanged.

Run:  .venv/bin/python -m sim.outputs_design_sweep '{}' '{"wing_elevation_end_x_m": 0.2}'
"""

from __future__ import annotations

import json
import sys

from sim.geometry import designed_crossing
from sim.simulation import SimulationOptions, simulate


def design_figures(**design_params) -> dict:
    """Facing and trailing seed-000 figures of the designed 1:9 54E1 crossing with ``design_params``."""
    doc = designed_crossing(**design_params).to_profiles_document()
    out = {}
    for direction in ("facing", "trailing"):
        d = simulate(SimulationOptions(direction=direction, profiles=doc)).to_dict()
        out[direction] = {
            "transition_region_m": d["transition_region_m"],
            "impact_g": round(d["impact_g"], 1),
            "impact_x_m": round(d["impact_x_m"], 4),
            "max_wheel_drop_mm": round(d["max_wheel_drop_mm"], 2),
            "peak_contact_force_kN": round(d["peak_contact_force_kN"]),
            "peak_contact_force_x_m": round(d["peak_contact_force_x_m"], 3),
        }
    return out


def main(argv: list[str]) -> None:
    print("| design | facing: transition (m), impact (g) at (m), drop (mm), force (kN) at (m) | "
          "trailing: transition (m), impact (g) at (m) |\n|---|---|---|")
    for text in argv or ["{}"]:
        r = design_figures(**json.loads(text))
        f, t = r["facing"], r["trailing"]
        print(f"| `{text}` | {f['transition_region_m']}, {f['impact_g']} at {f['impact_x_m']}, "
              f"{f['max_wheel_drop_mm']}, {f['peak_contact_force_kN']} at {f['peak_contact_force_x_m']} | "
              f"{t['transition_region_m']}, {t['impact_g']} at {t['impact_x_m']} |")


if __name__ == "__main__":
    main(sys.argv[1:])
