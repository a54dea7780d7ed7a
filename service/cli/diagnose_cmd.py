"""``shm diagnose``: differential model-discrepancy diagnosis (docs/diagnosis.md, docs/spec/interfaces.md)."""

from __future__ import annotations

import argparse
import json
import sys

from service.cli._progress import progress_display, wanted

# The diagnosis modules import scipy and the simulator (about a second): run() imports them, so `shm --help`
# and the other commands do not pay for them.

STEPS = {"features": "reading the change", "calibration": "calibrating the model on the baseline",
         "candidates": "fitting the candidates"}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--baseline", required=True, metavar="DIR", help="recordings of a healthy period of the crossing")
    parser.add_argument("--recordings", required=True, metavar="DIR", help="recordings under test")
    parser.add_argument("--profiles", metavar="FILE",
                        help="crossing-profiles/1 measured profiles, wear is then background "
                             "(default: the designed crossing)")
    parser.add_argument("--assessment", metavar="FILE",
                        help="shm assess --json output of the crossing: its unexplained residuals are reported with the "
                             "diagnosis (default: none reported)")
    parser.add_argument("--plot", metavar="FILE",
                        help="write the measured-against-model change plot (PNG) here (default: no plot)")
    parser.add_argument("--workers", type=int, default=2, help="processes fitting candidates in parallel")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args) -> int:
    from service.diagnosis.diagnose import diagnose
    from service.diagnosis.loading import load_period_directories
    from service.diagnosis.residuals import residuals_from_assessment_file
    from service.jobs.diagnosis import candidate_executor, candidate_mechanisms

    residuals = residuals_from_assessment_file(args.assessment) if args.assessment else None
    # one direction of travel in both periods (the one they share with the most wheels)
    baseline, under_test = load_period_directories(args.baseline, args.recordings)
    mechanisms = candidate_mechanisms(args.profiles)
    with candidate_executor(args.workers) as executor, progress_display(wanted(args)) as display:
        task = display.add("starting")

        def tell(step: str, done: int, total: int) -> None:
            display.update(task, description=STEPS.get(step, step), completed=done, total=total or None)

        report = diagnose(baseline, under_test, under_test.crossing_id, mechanisms=mechanisms, executor=executor,
                          plot_path=args.plot, residuals=residuals, profiles=args.profiles, progress=tell)
    if args.json:
        json.dump(report, sys.stdout, default=float)
        sys.stdout.write("\n")
        return 0
    m, fit = report["mismatch"], report["fit"]
    print(f"crossing {report['crossing_id']}: {report['n_wheels']['under_test']} wheels under test against "
          f"{report['n_wheels']['baseline']} baseline, {report['model']['direction']}")
    where = [f"impacts x {m['x_m'][0]:.3f}-{m['x_m'][1]:.3f} m"]
    if m["time_s_after_impact"]:
        where.append(f"{m['time_s_after_impact'][0] * 1e3:.0f}-{m['time_s_after_impact'][1] * 1e3:.0f} ms after impact")
    if m["band_hz"]:
        where.append(f"{m['band_hz'][0]:.0f}-{m['band_hz'][1]:.0f} Hz")
    print("change: " + ", ".join(where))
    for mechanism, entry in report["screening"].items():
        print(f"  screen {mechanism:22s} {'present' if entry['present'] else 'absent ':8s} {entry['why']}")
    print(f"mechanism: {report['mechanism']} {report['parameters']}")
    print(f"fit ({fit['metric']}): before {fit['before']:.2f}, after {fit['after']:.2f}, noise floor {fit['noise_floor']:.2f}")
    print(f"rule: {report['significance']['why']}")
    for row in report["ranking"]:
        print(f"  {row['mechanism']:22s} fit_after {row['fit_after']:.2f} score {row['score']:.2f}")
    for warning in report["calibration"]["warnings"]:
        print(f"warning: {warning}")
    return 0
