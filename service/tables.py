"""Wheels, passages and per-day indicators as tables: CSV always, Parquet when ``pyarrow`` is installed.

One place decides the columns, so ``shm ingest --csv DIR`` and the API's
``Accept: text/csv`` answers have the same ones: the fields of ``shm ingest
--json`` (interfaces.md; units in the names), ranges split into ``_min`` and
``_max`` columns, lists joined with ``;``. Empty cells are nulls.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

CSV_MEDIA_TYPE = "text/csv"
PARQUET_MEDIA_TYPE = "application/vnd.apache.parquet"

WHEEL_COLUMNS = ("recording", "passage_index", "index", "time", "time_at_tp", "direction", "speed_kmh", "impact_g",
                 "lateral_g", "x_m", "contact", "clipped")
PASSAGE_COLUMNS = ("recording", "passage_index", "start_time", "end_time", "direction", "speed_kmh", "n_wheels",
                   "n_axles", "axle_spacings_m")
INDICATOR_COLUMNS = ("n_wheels", "impact_g_mean", "impact_g_std", "fatigue_area_m_min", "fatigue_area_m_max",
                     "fatigue_area_size_m", "impact_x_m_mean", "impact_x_m_std", "n_wheels_all",
                     "irregular_contact_ratio", "n_flange_nose", "n_flange_wing", "n_clipped", "speed_kmh_mean")
DAY_COLUMNS = ("day", *INDICATOR_COLUMNS)


class ParquetUnavailable(RuntimeError):
    """Parquet needs the optional ``pyarrow`` (``pip install 'crossing-shm[parquet]'``)."""


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def wheel_rows(recording: str, passages: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows of WHEEL_COLUMNS from passages as ``shm ingest --json`` prints them."""
    return [{"recording": recording, "passage_index": p_index, **wheel}
            for p_index, passage in enumerate(passages) for wheel in passage.get("wheels", [])]


def passage_rows(recording: str, passages: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [{"recording": recording, "passage_index": p_index,
             **{key: value for key, value in passage.items() if key != "wheels"}}
            for p_index, passage in enumerate(passages)]


def day_rows(per_day: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows of DAY_COLUMNS from ``indicators_per_day`` entries (the fatigue area as two columns)."""
    rows = []
    for day in per_day:
        area = day.get("fatigue_area_m") or (None, None)
        rows.append({**day, "fatigue_area_m_min": area[0], "fatigue_area_m_max": area[1]})
    return rows


def _cell(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return ";".join(str(v) for v in value)
    return value


def to_csv(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """CSV text with a header line; booleans as true/false, nulls as empty cells."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow(["" if (v := row.get(c)) is None else ("true" if v is True else "false" if v is False
                                                                else _cell(v)) for c in columns])
    return out.getvalue()


def to_parquet(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]) -> bytes:
    """A Parquet file's bytes (types inferred per column by pyarrow); ParquetUnavailable without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise ParquetUnavailable("Parquet needs pyarrow: pip install 'crossing-shm[parquet]'") from exc
    rows = list(rows)
    table = pa.table({c: [_cell(row.get(c)) for row in rows] for c in columns})
    sink = io.BytesIO()
    pq.write_table(table, sink)
    return sink.getvalue()
