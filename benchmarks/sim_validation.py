"""Seed-versus-model validation figures: prints the table of docs/validation.md.

Run:  .venv/bin/python benchmarks/sim_validation.py

The cases and the figures read from them are sim.validation_cases' (the validation tests and the
comparator's design margins use the same functions); this script only prints them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# the repository first: this folder's sim.py would otherwise shadow the sim package
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.options import SimulationOptions  # noqa: E402
from sim.run import simulate  # noqa: E402
from sim.validation_cases import peak_near, seed000, seed002_axlebox_gws  # noqa: E402


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(description=__doc__.split("\n")[0]).parse_args(argv)
    facing = seed000("facing")
    trailing = seed000("trailing")
    mc = simulate(SimulationOptions(wheels=200)).to_dict()
    f, g, _ = seed002_axlebox_gws(False)
    ff, gf, _ = seed002_axlebox_gws(True)
    rows = [
        ("000 §3.1 facing transition region (m)", "0.196-0.227", facing["transition_region_m"]),
        ("000 §3.2 facing impact location (m)", "0.231 (fatigue area 0.221-0.249)", facing["impact_x_m"]),
        ("000 §3.2 facing impact acceleration (g)", "MBS in [29.5, 64.8]", facing["impact_g"]),
        ("000 §3.3.1 max wheel displacement relative to the rail (mm at m)", "1.71 at 0.231",
         f"{facing['max_wheel_drop_mm']} at {facing['max_wheel_drop_x_m']}"),
        ("000 §3.3.2 peak contact force (kN)", "235 at 0.235 m", facing["peak_contact_force_kN"]),
        ("000 §3.3.2 peak contact force location (m)", "0.235", facing["peak_contact_force_x_m"]),
        ("000 §3.2 fatigue area, 200 wheels (m)", "0.221-0.249 (measured)", mc["fatigue_area_m"]),
        ("000 §4.1.2 trailing transition region (m)", "0.182-0.225", trailing["transition_region_m"]),
        ("000 §4.1.2 trailing impact (g)", "95", trailing["impact_g"]),
        ("000 §4.1.2 trailing impact location (m)", "0.213", trailing["impact_x_m"]),
        ("002 §3 full-track mode in ABA GWS (Hz)", "~40", peak_near(f, g, 25, 60)),
        ("002 §3 anti-sleeper mode in ABA GWS (Hz)", "420-450", peak_near(f, g, 200, 600, 0.005)),
        ("002 §5 flexible wheelset resonance (Hz)", "~115", peak_near(ff, gf, 90, 150, 0.005)),
    ]
    print("| seed, quantity | seed | ours |\n|---|---|---|")
    for name, seed, ours in rows:
        print(f"| {name} | {seed} | {ours} |")


if __name__ == "__main__":
    main()
