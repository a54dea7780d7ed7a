"""``shm assess`` on sample_data/ end to end, and its invalid-input answers."""

import json
from pathlib import Path

import pytest

from service.cli import main
from service.report.plots import PLOTS

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data"
MC_WHEELS = "40"  # the default is 200; 40 keeps the test short and still gives a spread


def _assess(capsys, *args):
    rc = main(["assess", *args, "--wheels", MC_WHEELS, "--json"])
    out = capsys.readouterr()
    return rc, (json.loads(out.out) if rc == 0 else None), out.err


@pytest.mark.slow
def test_healthy_crossing_is_as_designed(capsys):
    rc, doc, _ = _assess(capsys, "--recordings", str(SAMPLE / "healthy"))
    assert rc == 0
    assert doc["crossing_id"] == "XO-0101-R" and doc["stage"] == "as_designed"
    assert doc["damage_sources"] == [] and doc["residuals"] == []
    assert doc["trend"] in ("stable", "accelerating") and doc["trend_evidence"]["n_days"] == 4
    assert doc["counts"]["n_recordings"] == 4 and doc["measured"]["n_wheels"] >= 150
    assert doc["versions"]["model"]["parameters"] and doc["versions"]["data"]


@pytest.mark.slow
def test_worn_crossing_is_degraded_by_rail_geometry_wear(capsys, tmp_path):
    page = tmp_path / "report.html"
    rc, doc, _ = _assess(capsys, "--recordings", str(SAMPLE / "worn"), "--profiles", str(SAMPLE / "worn" / "profiles.json"),
                         "--html", str(page))
    assert rc == 0
    assert doc["crossing_id"] == "XO-0142-L" and doc["stage"] in ("degraded", "highly_degraded")
    first = doc["damage_sources"][0]
    # "verified" needs the recordings to come from the simulator as it is now: if the model changed, run
    # sample_data/make_sample_data.py again.
    assert first["id"] == "rail_geometry_wear" and first["rank"] == 1 and first["status"] == "verified", first
    assert doc["simulated"]["worn"]["impact_g"] > 1.5 * doc["simulated"]["designed"]["impact_g"]
    # a worn crossing with its profiles has data for every plot of the page
    html = page.read_text()
    assert html.count('<img class="plot"') == len(PLOTS)
    assert all(f'id="plot-{name}"' in html for name in PLOTS)


def test_missing_folder_is_invalid_input(capsys, tmp_path):
    assert main(["assess", "--recordings", str(tmp_path / "none")]) == 2
    assert "no such file or directory" in capsys.readouterr().err
    assert main(["assess", "--recordings", str(tmp_path)]) == 2
    assert "no *.mcap recording" in capsys.readouterr().err


def test_invalid_profiles_are_rejected_before_simulating(capsys, tmp_path):
    bad = tmp_path / "profiles.json"
    bad.write_text(json.dumps({"format": "crossing-profiles/1", "kind": "measured", "sections": []}))
    recordings = sorted((SAMPLE / "healthy").glob("*.mcap"))[0]
    assert main(["assess", "--recordings", str(recordings), "--profiles", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "profiles.json" in err


def test_assessment_job_checks_the_crossing_before_simulating():
    from service.jobs.registry import execute

    one = sorted((SAMPLE / "healthy").glob("*.mcap"))[:1]
    out = execute("assessment", {"crossing": {"id": "XO-OTHER"}, "recordings": [str(p) for p in one], "wheels": 5})
    assert out["ok"] is False and out["invalid_input"] is True and "XO-0101-R" in out["error"]
    out = execute("assessment", {"crossing": {"id": "XO-OTHER"}, "recordings": []})
    assert out["ok"] is False and "no ingested recording" in out["error"]
