"""``shm assess --recordings DIR [--profiles FILE] [--reference DIR] [--json]``: condition stage and damage source.

With ``--reference`` (recordings of the same crossing in a healthy period) the stage is decided against that
period (history mode); without it against the designed simulation with the model's validated error as margin
(design mode). docs/comparator.md, "Modes".
"""

from __future__ import annotations

import argparse
import sys

from service.cli._progress import progress_display, wanted


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--recordings", required=True, metavar="DIR",
                        help="directory of esahm/1 recordings (*.mcap) of one crossing, or one file")
    parser.add_argument("--profiles", metavar="FILE",
                        help="measured crossing profiles (crossing-profiles/1): also simulate the worn crossing "
                             "(default: the designed crossing only)")
    parser.add_argument("--reference", metavar="DIR",
                        help="recordings of the same crossing in a healthy reference period (after installation or "
                             "maintenance): decide against them (history mode; default: design mode)")
    parser.add_argument("--wheels", type=int, default=200,
                        help="Monte Carlo wheels per simulated condition")
    parser.add_argument("--seed", type=int, default=0, help="Monte Carlo seed")
    parser.add_argument("--timezone", default="UTC", metavar="ZONE", type=_time_zone_name,
                        help="IANA time zone whose days the per-day indicators and the trend count (the crossing's "
                             "local days, e.g. Europe/Amsterdam)")
    parser.add_argument("--html", metavar="FILE", help="also write the report page to FILE (default: no page)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _time_zone_name(name: str) -> str:
    """``--timezone``'s check (argparse answers exit 2 naming the option)."""
    from ingest.indicators import time_zone  # here, not at the top: ingest imports numpy, `shm --help` need not

    try:
        time_zone(name)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc
    return name


def summary_lines(doc: dict) -> list[str]:
    """The human-readable report (also used by ``shm demo``)."""
    m = doc["measured"]
    band = f", {m['speed_kmh'][0]:.0f}-{m['speed_kmh'][1]:.0f} km/h" if m.get("speed_kmh") else ""
    lines = [
        f"crossing {doc.get('crossing_id')}: {doc['stage'].replace('_', ' ')} (trend: {doc['trend']}; "
        f"{doc.get('mode', 'design')} mode, {_against(doc)})",
        f"  period {doc.get('period', {}).get('from')} to {doc.get('period', {}).get('to')}; "
        f"{m['n_wheels']} regular unclipped wheels used of {m.get('n_wheels_all')}, {m.get('direction')}{band}",
        "  decided by:",
        *[f"    - {t}" for t in doc.get("decided_by", [])],
        "  criteria (value / threshold / margin -> clearance):",
        *[f"    {c['criterion']}: {_num(c.get('value'))} / {_num(c.get('threshold'))} / {_num(c.get('margin'))} -> "
          f"{_num(c.get('clearance'))}{' (met)' if c.get('met') else ''}"
          for c in (doc.get("decision") or {}).get("criteria", [])],
    ]
    if doc.get("damage_sources"):
        lines.append("  damage sources:")
        for s in doc["damage_sources"]:
            text = s["evidence"].get("text") or "; ".join(s["evidence"].get("signature", []))
            lines.append(f"    {s['rank']}. {s['id']} ({s['status']}): {text}")
    else:
        lines.append("  damage sources: none")
    for r in doc.get("residuals", []):
        lines.append(f"  residual for the diagnosis: {r['text']}")
    return [line for line in lines if line]


def _num(value) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k} {_num(v)}" for k, v in value.items())
    return "-" if value is None else f"{value:.4g}"


def _against(doc: dict) -> str:
    if doc.get("mode") == "history":
        period = (doc.get("reference") or {}).get("period") or {}
        return f"against the reference period {period.get('from')} to {period.get('to')}"
    return "against the designed simulation, margins = the model's error against seed 000"


def run(args: argparse.Namespace) -> int:
    from service.cli import UsageError
    from service.comparator.crossing import assess_crossing, dumps

    if args.wheels < 1:
        raise UsageError(f"--wheels must be at least 1, got {args.wheels}")
    with progress_display(wanted(args)) as display:
        # assess_crossing tells its steps as text, with no count: a pulsing bar under the current step
        task = display.add("assessing")
        doc = assess_crossing(args.recordings, args.profiles, mc_wheels=args.wheels, seed=args.seed,
                              progress=lambda text: display.update(task, description=text),
                              reference=args.reference, timezone=args.timezone)
        display.finish(task)
    if args.html:
        from service.report.html import report_page

        with open(args.html, "w", encoding="utf-8") as fh:
            fh.write(report_page(doc))
    if args.json:
        sys.stdout.write(dumps(doc) + "\n")
    else:
        print("\n".join(summary_lines(doc)))
    return 0
