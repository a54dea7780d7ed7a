"""``shm diagnose``: model-discrepancy diagnosis (diagnosis.md, interfaces.md)."""

from __future__ import annotations

import argparse
import json
import sys


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--baseline", required=True, metavar="DIR", help="recordings of a healthy period (calibration)")
    parser.add_argument("--recordings", required=True, metavar="DIR", help="recordings under test")
    parser.add_argument("--profiles", metavar="FILE", help="crossing-profiles/1 measured profiles (wear is then background)")
    parser.add_argument("--assessment", metavar="FILE",
                        help="shm assess --json output of the crossing: its unexplained residuals feed the diagnosis")
    parser.add_argument("--plot", metavar="FILE", help="write the before/after plot (PNG) here")
    parser.add_argument("--workers", type=int, default=2, help="processes fitting candidates in parallel [2]")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args) -> int:
    from service.diagnosis.diagnose import diagnose
    from service.diagnosis.jobs import candidate_executor, candidate_mechanisms
    from service.diagnosis.loading import load_period_directories
    from service.diagnosis.residuals import residuals_from_assessment_file

    residuals = residuals_from_assessment_file(args.assessment) if args.assessment else None
    # one direction of travel in both periods (the one they share with the most wheels)
    baseline, under_test = load_period_directories(args.baseline, args.recordings)
    mechanisms = candidate_mechanisms(args.profiles)
    with candidate_executor(args.workers) as executor:
        report = diagnose(baseline, under_test, under_test.crossing_id, mechanisms=mechanisms, executor=executor,
                          plot_path=args.plot, residuals=residuals, profiles=args.profiles)
    if args.json:
        json.dump(report, sys.stdout, default=float)
        sys.stdout.write("\n")
        return 0
    m = report["mismatch"]
    print(f"crossing {report['crossing_id']}: {report['n_wheels']['under_test']} wheels under test, "
          f"{report['n_wheels']['baseline']} baseline, {report['model']['direction']}")
    print(f"mismatch: impacts x {m['x_m'][0]:.3f}-{m['x_m'][1]:.3f} m, "
          f"{m['time_s_after_impact'][0] * 1e3:.1f}-{m['time_s_after_impact'][1] * 1e3:.1f} ms after impact, "
          f"{m['band_hz'][0]:.0f}-{m['band_hz'][1]:.0f} Hz")
    print(f"mechanism: {report['mechanism']} {report['parameters']}")
    print(f"fit ({report['fit']['metric']}): before {report['fit']['before']:.3f}, after {report['fit']['after']:.3f}")
    for row in report["ranking"]:
        print(f"  {row['mechanism']:22s} fit_after {row['fit_after']:.3f} score {row['score']:.3f}")
    return 0
