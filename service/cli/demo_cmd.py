"""``shm demo``: ingest ``sample_data/``, print a short summary per crossing and the URL, serve it."""

from __future__ import annotations

import argparse
from pathlib import Path

from service.cli._progress import Display, progress_display, wanted

# ingest_folder's stages, as the display names them
STAGES = {"stored": "storing recordings", "ingested": "ingesting"}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sample-dir", type=Path, default=Path("sample_data"), help="folder to ingest")
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on")
    parser.add_argument("--port", type=int, default=8000, help="TCP port")
    parser.add_argument("--no-serve", action="store_true", help="ingest and print the summary, then exit")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")


def _format_summary(summary: dict) -> str:
    ind = summary["indicators"] or {}

    def number(key: str, fmt: str = ".1f") -> str:
        value = ind.get(key)
        return "-" if value is None else format(value, fmt)

    area = ind.get("fatigue_area_m")
    area_text = "-" if not area else f"{area[0]:.3f}-{area[1]:.3f} m"
    recordings = ", ".join(f"{n} {status}" for status, n in sorted(summary["recordings"].items())) or "none"
    return (f"{summary['crossing_id']}: recordings {recordings}; {summary['n_passages']} passages over "
            f"{summary['days']} days; {ind.get('n_wheels', 0)} regular wheels, impact "
            f"{number('impact_g_mean')} ± {number('impact_g_std')} g, fatigue area {area_text}, "
            f"irregular contact {number('irregular_contact_ratio', '.1%')}")


def _assess_all(runtime, summaries: list[dict], display: Display) -> dict:
    """Condition stage of every crossing (stored as done assessment jobs, so the pages answer at once)."""
    from service.exceptions import ServiceError
    from service.report.reports import assessed_report

    out = {}
    task = display.add("assessing", total=len(summaries))
    for summary in summaries:
        cid = summary["crossing_id"]
        display.update(task, description=f"assessing {cid}")
        try:
            doc = assessed_report(runtime, cid)
        except (ServiceError, ValueError) as exc:
            out[cid] = {"error": str(exc)}
            continue
        finally:
            display.advance(task)
        slim = {k: v for k, v in doc.items() if k != "plot_data"}
        out[cid] = {"stage": doc["stage"], "trend": doc["trend"],
                    "damage_sources": [s["id"] for s in doc["damage_sources"]], "report": slim}
    display.update(task, description="assessed")
    return out


def _ingest_progress(display: Display):
    """``ingest_folder``'s ``progress(done, total, stage)`` as one task per stage of the display."""
    tasks: dict[str, int | None] = {}

    def tell(done: int, total: int, stage: str) -> None:
        if stage not in tasks:
            tasks[stage] = display.add(STAGES.get(stage, stage), total=total)
        display.update(tasks[stage], completed=done, total=total)

    return tell


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from sqlalchemy import select

    from service.cli import UsageError
    from service.core.demo import crossing_summaries, ingest_folder
    from service.core.keys import create_key
    from service.db.models import ApiKey
    from service.logs import configure_logging
    from service.runtime import Runtime
    from service.settings import Settings

    if not args.sample_dir.is_dir():
        raise UsageError(f"{args.sample_dir}: no such folder (shm demo ingests the sample data folder)")
    settings = Settings()
    configure_logging("WARNING")
    runtime = Runtime.start(settings.model_copy(update={"run_schedules": False}))
    try:
        with progress_display(wanted(args)) as display:
            report = ingest_folder(runtime, args.sample_dir, progress=_ingest_progress(display))
            summaries = crossing_summaries(runtime)
            assessments = _assess_all(runtime, summaries, display)
        new_key = None
        with runtime.db.session() as session:
            if session.scalar(select(ApiKey.id).where(ApiKey.role == "admin").limit(1)) is None:
                new_key = create_key(session=session, role="admin")
    finally:
        runtime.close()
    url = f"http://{args.host}:{args.port}"
    if args.json:
        print(json.dumps({"ingest": report, "crossings": summaries, "assessments": assessments, "url": url,
                          "admin_key": new_key}))
    else:
        print(f"shm demo: {report['n_files']} recordings in {args.sample_dir} ({report['n_new_jobs']} new), "
              f"{report['n_profiles']} profiles documents")
        for rejected in report["rejected"]:
            print(f"  rejected {rejected['file']}: {rejected['error']}")
        for summary in summaries:
            print("  " + _format_summary(summary))
            assessed = assessments.get(summary["crossing_id"]) or {}
            if assessed.get("stage"):
                from service.cli.assess_cmd import summary_lines

                print("\n".join("    " + line for line in summary_lines(assessed["report"])))
                print(f"    report page: {url}/crossings/{summary['crossing_id']}  (first time: add ?key=<your API key>)")
            elif assessed.get("error"):
                print(f"    not assessed: {assessed['error']}")
        if new_key:
            print(f"admin key (shown once, stored hashed): {new_key}")
        verb = "would serve" if args.no_serve else "serving"
        print(f"{verb} {url}  (API {url}/api/v1, docs {url}/docs)")
    sys.stdout.flush()
    if args.no_serve:
        return 0
    from service.cli.serve_cmd import serve

    configure_logging(settings.log_level)
    return serve(host=args.host, port=args.port, settings=settings, announce_json=False)
