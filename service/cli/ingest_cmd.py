"""``shm ingest FILE... [--json]``: validate and process esahm/1 recordings.

Every file is processed before anything is printed, so an invalid file
(exit 2, message on stderr naming the file and the rule) leaves no partial
output on stdout.
"""

from __future__ import annotations

import argparse

from service.cli._progress import progress_display, wanted


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help="esahm/1 MCAP recordings")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from ingest.indicators import compute_indicators
    from ingest.pipeline import process_file

    results = []
    with progress_display(wanted(args)) as display:
        task = display.add("ingesting", total=len(args.files))
        for path in args.files:
            display.update(task, description=f"ingesting {path}")
            results.append(process_file(path))
            display.advance(task)
    wheels = [w for r in results for w in r.wheels]
    indicators = compute_indicators(wheels)
    if args.json:
        json.dump({"recordings": [r.to_dict() for r in results], "indicators": indicators}, sys.stdout)
        sys.stdout.write("\n")
        return 0
    for r in results:
        print(f"{r.file}: crossing {r.installation.crossing_id}, {len(r.passages)} passages, {len(r.wheels)} wheels")
        for p in r.passages:
            regular = sum(w.contact == "regular" for w in p.wheels)
            print(f"  {p.to_dict()['start_time']}  {p.direction:8s} {p.speed_kmh:7.1f} km/h  "
                  f"{p.n_wheels:3d} wheels ({regular} regular)")
    fa = indicators["fatigue_area_m"]
    print(f"indicators: {indicators['n_wheels']} regular unclipped of {indicators['n_wheels_all']} wheels; "
          f"impact {indicators['impact_g_mean']} ± {indicators['impact_g_std']} g; "
          f"fatigue area {fa} m; irregular ratio {indicators['irregular_contact_ratio']}")
    return 0
