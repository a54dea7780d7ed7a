"""``shm simulate``: run the embedded MBS for one case (docs/spec/interfaces.md)."""

from __future__ import annotations

import json
import sys

from service.cli._progress import progress_display, wanted


def configure(parser) -> None:
    parser.add_argument("--angle", default="1:9", help="crossing angle 1:N")
    parser.add_argument("--rail", default="54E1", help="rail profile")
    parser.add_argument("--direction", default="facing", choices=["facing", "trailing"],
                        help="direction of travel over the crossing")
    parser.add_argument("--speed-kmh", type=float, default=140.0, help="train speed, km/h")
    parser.add_argument("--profiles", default=None, metavar="FILE", help="crossing-profiles/1 document (default: the designed geometry)")
    parser.add_argument("--lateral-mm", type=float, default=0.0, help="lateral offset of the wheel, mm")
    parser.add_argument("--effect", action="append", default=[], metavar="ID:key=value,...",
                        help="add a physics effect (repeatable); a range is written x_m=0.1:0.4")
    parser.add_argument("--wheels", type=int, default=1, help="wheels of the Monte Carlo over the lateral spread")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the Monte Carlo")
    parser.add_argument("--parameters", default="Wei2020_VIRM_54E1", help="named parameter set (sim/parameters)")
    parser.add_argument("--track", default="rail_beam", choices=["rail_beam", "moving"],
                        help="track model")
    parser.add_argument("--vehicle", default="car", choices=["wheel", "bogie", "car"],
                        help="vehicle model")
    parser.add_argument("--json", action="store_true", help="print the result as JSON only")


def run(args) -> int:
    from sim.simulation import SimulationOptions, simulate

    options = SimulationOptions.from_cli_effects(
        args.effect, angle=args.angle, rail=args.rail, direction=args.direction, speed_kmh=args.speed_kmh,
        profiles=args.profiles, lateral_mm=args.lateral_mm, wheels=args.wheels, seed=args.seed,
        parameters=args.parameters, track=args.track, vehicle=args.vehicle,
    )
    # simulate() reports no steps: a pulsing bar and the elapsed time while a Monte Carlo runs
    with progress_display(wanted(args) and args.wheels > 1) as display:
        task = display.add(f"simulating {args.wheels} wheels")
        result = simulate(options).to_dict()
        display.finish(task)
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
        return 0
    m = result["model"]
    print(f"{m['direction']} {args.angle} {args.rail} at {m['speed_kmh']:g} km/h, "
          f"{m['vehicle']} on {m['track']} ({m['parameters']}), contact: {m['contact']}")
    for key in ("transition_region_m", "impact_x_m", "impact_g", "max_wheel_drop_mm", "peak_contact_force_kN",
                "contact_loss_m", "fatigue_area_m", "elapsed_s"):
        print(f"  {key:24s} {result.get(key)}")
    return 0
