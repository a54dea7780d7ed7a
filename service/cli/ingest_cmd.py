"""``shm ingest FILE... [--json] [--csv DIR] [--parquet DIR]``: validate and process esahm/1 recordings.

Every file is processed before anything is printed or written, so an invalid
file (exit 2, message on stderr naming the file and the rule) leaves no
partial output on stdout and no table in DIR. ``--csv DIR`` writes
``wheels.csv``, ``passages.csv`` and ``days.csv`` (per-day indicators, UTC
days); ``--parquet DIR`` the same as Parquet (needs the optional pyarrow).
Columns: :mod:`service.tables`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from service.cli._progress import progress_display, wanted
from service.tables import (
    DAY_COLUMNS,
    PASSAGE_COLUMNS,
    WHEEL_COLUMNS,
    day_rows,
    parquet_available,
    passage_rows,
    to_csv,
    to_parquet,
    wheel_rows,
)

TABLES = ("wheels", "passages", "days")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help="esahm/1 MCAP recordings")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    parser.add_argument("--csv", metavar="DIR", type=Path, default=None,
                        help="also write wheels.csv, passages.csv and days.csv (per-day indicators) into DIR "
                             "(default: no tables)")
    parser.add_argument("--parquet", metavar="DIR", type=Path, default=None,
                        help="also write the same tables as .parquet files into DIR, with pyarrow "
                             "(default: no tables)")


def table_rows(results: list) -> dict[str, tuple[list, tuple]]:
    """The wheels, passages and per-day indicators of ``results``: (rows, columns) per table of TABLES."""
    from ingest.indicators import indicators_per_day

    recordings = [(r.file, [p.to_dict() for p in r.passages]) for r in results]
    return {
        "wheels": ([row for name, passages in recordings for row in wheel_rows(name, passages)], WHEEL_COLUMNS),
        "passages": ([row for name, passages in recordings for row in passage_rows(name, passages)],
                     PASSAGE_COLUMNS),
        "days": (day_rows(indicators_per_day([w for r in results for w in r.wheels])), DAY_COLUMNS),
    }


def write_tables(tables: dict[str, tuple[list, tuple]], directory: Path, *, parquet: bool) -> list[Path]:
    """The :func:`table_rows` ``tables`` as files in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name in TABLES:
        rows, columns = tables[name]
        path = directory / f"{name}.{'parquet' if parquet else 'csv'}"
        if parquet:
            path.write_bytes(to_parquet(rows, columns))
        else:
            path.write_text(to_csv(rows, columns), encoding="utf-8")
        written.append(path)
    return written


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from ingest.indicators import compute_indicators
    from ingest.pipeline import process_file
    from service.cli import UsageError

    if args.parquet is not None and not parquet_available():
        raise UsageError("--parquet needs pyarrow: pip install 'crossing-shm[parquet]'")
    for option, directory in (("--csv", args.csv), ("--parquet", args.parquet)):
        if directory is not None and directory.exists() and not directory.is_dir():
            raise UsageError(f"{option} {directory}: not a folder")
    results = []
    with progress_display(wanted(args)) as display:
        task = display.add("ingesting", total=len(args.files))
        for path in args.files:
            display.update(task, description=f"ingesting {path}")
            results.append(process_file(path))
            display.advance(task)
    wheels = [w for r in results for w in r.wheels]
    indicators = compute_indicators(wheels)
    if args.csv is not None or args.parquet is not None:
        tables = table_rows(results)  # once for both formats
        if args.csv is not None:
            write_tables(tables, args.csv, parquet=False)
        if args.parquet is not None:
            write_tables(tables, args.parquet, parquet=True)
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
