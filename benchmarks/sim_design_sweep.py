"""Seed 000 figures of designed 1:9 crossings with changed free design parameters (docs/validation.md).

Each argument is a JSON object of ``CrossingDesign`` fields (docs/geometry.md) applied to the
default 1:9 54E1 design; ``{}`` is the default. For each design: the facing transition region (m),
impact (g) and its location (m), maximum wheel drop (mm), peak contact force (kN) and its location
(m), and the trailing transition region, impact and location; default car, rail-beam track,
140 km/h, parameters unchanged (sim.validation_cases.design_figures).

Run:  .venv/bin/python benchmarks/sim_design_sweep.py '{}' '{"wing_elevation_end_x_m": 0.2}'
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# the repository first: this folder's sim.py would otherwise shadow the sim package
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.validation_cases import design_figures  # noqa: E402


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("designs", nargs="*", default=["{}"], metavar="JSON",
                        help="a JSON object of CrossingDesign fields per design ('{}': the default)")
    argv = parser.parse_args(argv).designs
    print("| design | facing: transition (m), impact (g) at (m), drop (mm), force (kN) at (m) | "
          "trailing: transition (m), impact (g) at (m) |\n|---|---|---|")
    for text in argv:
        r = design_figures(**json.loads(text))
        f, t = r["facing"], r["trailing"]
        print(f"| `{text}` | {f['transition_region_m']}, {f['impact_g']} at {f['impact_x_m']}, "
              f"{f['max_wheel_drop_mm']}, {f['peak_contact_force_kN']} at {f['peak_contact_force_x_m']} | "
              f"{t['transition_region_m']}, {t['impact_g']} at {t['impact_x_m']} |")


if __name__ == "__main__":
    main(sys.argv[1:])
