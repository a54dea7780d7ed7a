"""``shm ingest --csv DIR`` and ``--parquet DIR``: the ``--json`` output as tables (service.tables)."""

from __future__ import annotations

import csv
import json

import pyarrow.parquet as pq
import pytest

from service.cli import main
from service.tables import DAY_COLUMNS, PASSAGE_COLUMNS, WHEEL_COLUMNS
from tests.service.factories import DAY0_NS, HOUR_NS, write_recording


def _rows(path):
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_tables_hold_what_json_prints(tmp_path, capsys):
    # three UTC days: 06:00 on day 0, 02:00 on day 1 (a.mcap), 08:00 on day 2 (b.mcap)
    files = [write_recording(tmp_path / "a.mcap", n_passages=2, passage_every_ns=20 * HOUR_NS, seed=1),
             write_recording(tmp_path / "b.mcap", start_ns=DAY0_NS + 50 * HOUR_NS, seed=2)]
    assert main(["ingest", *map(str, files), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert main(["ingest", *map(str, files), "--csv", str(tmp_path / "csv"),
                 "--parquet", str(tmp_path / "pq")]) == 0

    wheels = _rows(tmp_path / "csv" / "wheels.csv")
    expected = [(rec["file"], p, w) for rec in printed["recordings"]
                for p, passage in enumerate(rec["passages"]) for w in passage["wheels"]]
    assert tuple(wheels[0]) == WHEEL_COLUMNS and len(wheels) == len(expected)
    for row, (file, p_index, wheel) in zip(wheels, expected):
        assert row["recording"] == file and int(row["passage_index"]) == p_index
        assert row["time"] == (wheel["time"] or "") and row["contact"] == (wheel["contact"] or "")
        assert (float(row["impact_g"]) if row["impact_g"] else None) == wheel["impact_g"]

    passages = _rows(tmp_path / "csv" / "passages.csv")
    assert tuple(passages[0]) == PASSAGE_COLUMNS and len(passages) == 3
    first = printed["recordings"][0]["passages"][0]
    assert passages[0]["start_time"] == first["start_time"]
    assert [float(v) for v in passages[0]["axle_spacings_m"].split(";")] == first["axle_spacings_m"]

    days = _rows(tmp_path / "csv" / "days.csv")
    assert tuple(days[0]) == DAY_COLUMNS and len(days) == 3
    assert sum(int(d["n_wheels_all"]) for d in days) == printed["indicators"]["n_wheels_all"]

    table = pq.read_table(tmp_path / "pq" / "wheels.parquet")
    assert table.column_names == list(WHEEL_COLUMNS)
    assert table.column("impact_g").to_pylist() == [w["impact_g"] for _, _, w in expected]
    assert pq.read_table(tmp_path / "pq" / "days.parquet").num_rows == 3


def test_an_invalid_file_writes_no_table(tmp_path, capsys):
    good = write_recording(tmp_path / "a.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    assert main(["ingest", str(good), str(bad), "--csv", str(tmp_path / "out")]) == 2
    assert "bad.mcap" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_parquet_without_pyarrow_is_refused(tmp_path, monkeypatch, capsys):
    import service.cli.ingest_cmd as ingest_cmd

    monkeypatch.setattr(ingest_cmd, "parquet_available", lambda: False)
    good = write_recording(tmp_path / "a.mcap")
    assert main(["ingest", str(good), "--parquet", str(tmp_path / "out")]) == 2
    assert "pyarrow" in capsys.readouterr().err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("option", ["--csv", "--parquet"])
def test_a_file_is_not_a_folder(tmp_path, option, capsys):
    good = write_recording(tmp_path / "a.mcap")
    assert main(["ingest", str(good), option, str(good)]) == 2
    assert "not a folder" in capsys.readouterr().err
