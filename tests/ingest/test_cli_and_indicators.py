"""``shm ingest`` (docs/spec/interfaces.md) and the indicators over wheels."""

import json

import numpy as np
import pytest

from ingest.indicators import compute_indicators, indicators_per_day
from ingest.model import Wheel
from ingest.synthetic import ImpactSpec, PassageSpec, make_recording, train_axle_positions_m
from service.cli import main
from tests.ingest.conftest import T0_NS

DAY_NS = 86_400_000_000_000


def _wheel(i, impact_g, x_m, contact="regular", clipped=False, direction="facing", speed_kmh=140.0, day=0):
    t = T0_NS + day * DAY_NS + i * 1_000_000
    return Wheel(index=i, time_ns=t, speed_kmh=speed_kmh, impact_g=impact_g, lateral_g=1.0, x_m=x_m, contact=contact,
                 clipped=clipped, direction=direction, passage_index=0, time_at_tp_ns=t, sensor_a_time_ns=t,
                 sensor_b_time_ns=t)


def test_indicators_use_regular_unclipped_wheels():
    wheels = [_wheel(0, 40.0, 0.22), _wheel(1, 50.0, 0.24), _wheel(2, 60.0, 0.23),
              _wheel(3, 400.0, 0.30, contact="flange_nose"), _wheel(4, 500.0, 0.23, clipped=True)]
    ind = compute_indicators(wheels)
    assert ind["n_wheels"] == 3 and ind["n_wheels_all"] == 5
    assert ind["impact_g_mean"] == pytest.approx(50.0)
    assert ind["impact_g_std"] == pytest.approx(10.0)  # sample standard deviation
    assert ind["fatigue_area_m"] == pytest.approx([0.22, 0.24], abs=1e-4)  # [mean - sd, mean + sd], seed 000 s2.1
    assert ind["fatigue_area_size_m"] == pytest.approx(0.02, abs=1e-4)
    assert ind["irregular_contact_ratio"] == pytest.approx(0.2)
    assert ind["n_clipped"] == 1


def test_indicator_filters_and_days():
    wheels = [_wheel(0, 40.0, 0.22, speed_kmh=80.0), _wheel(1, 50.0, 0.24, direction="trailing"),
              _wheel(2, 60.0, 0.23, day=1), _wheel(3, 70.0, 0.25, day=1)]
    assert compute_indicators(wheels, speed_kmh=(100, 200))["n_wheels_all"] == 3
    assert compute_indicators(wheels, direction="trailing")["impact_g_mean"] == 50.0
    assert compute_indicators(wheels, start_ns=T0_NS + DAY_NS // 2)["n_wheels"] == 2
    days = indicators_per_day(wheels)
    assert [d["day"] for d in days] == ["2026-11-02", "2026-11-03"]
    assert [d["n_wheels"] for d in days] == [2, 2]
    assert compute_indicators([])["impact_g_mean"] is None


@pytest.fixture
def recording_file(tmp_path, installation):
    rng = np.random.default_rng(2)
    passages = [PassageSpec(T0_NS + k * 30_000_000_000, d, train_axle_positions_m(2), s,
                            [ImpactSpec(float(g), float(x), 4.0) for g, x in zip(rng.normal(47, 8, 8), rng.normal(0.235, 0.01, 8))])
                for k, (d, s) in enumerate([("facing", 140.0), ("trailing", 120.0)])]
    rec = make_recording(installation, passages)
    return rec.write(tmp_path / "a.mcap"), rec


def test_shm_ingest_json(recording_file, capsys):
    path, rec = recording_file
    assert main(["ingest", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (r,) = out["recordings"]
    assert r["file"] == str(path) and r["crossing_id"] == "XO-0142-L"
    assert [p["direction"] for p in r["passages"]] == ["facing", "trailing"]
    p = r["passages"][0]
    assert p["start_time"].endswith("Z") and p["n_wheels"] == 8
    assert set(p["wheels"][0]) >= {"index", "time", "speed_kmh", "impact_g", "lateral_g", "x_m", "contact", "clipped"}
    assert p["wheels"][0]["time"].startswith("2026-11-02T06:01:1") and p["wheels"][0]["time"].endswith("Z")
    ind = out["indicators"]
    assert ind["n_wheels"] == 16 and ind["n_wheels_all"] == 16
    truth = [w.impact_g for w in rec.wheels]
    assert ind["impact_g_mean"] == pytest.approx(np.mean(truth), rel=0.01)
    assert set(ind) >= {"impact_g_mean", "impact_g_std", "fatigue_area_m", "fatigue_area_size_m", "irregular_contact_ratio"}


def test_shm_ingest_invalid_file_exits_2(recording_file, tmp_path, capsys):
    path, _ = recording_file
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    assert main(["ingest", str(path), str(bad), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # no partial results
    assert str(bad) in captured.err and "MCAP" in captured.err


def test_shm_ingest_text(recording_file, capsys):
    path, _ = recording_file
    assert main(["ingest", str(path)]) == 0
    assert "2 passages" in capsys.readouterr().out


def test_shm_ingest_process_exit_codes(recording_file, tmp_path):
    import subprocess
    import sys

    path, _ = recording_file
    ok = subprocess.run([sys.executable, "-m", "service", "ingest", str(path), "--json"], capture_output=True, text=True)
    assert ok.returncode == 0 and json.loads(ok.stdout)["indicators"]["n_wheels"] == 16
    missing = tmp_path / "nope.mcap"
    bad = subprocess.run([sys.executable, "-m", "service", "ingest", str(missing)], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stdout == "" and str(missing) in bad.stderr
