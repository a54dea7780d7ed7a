"""Recordings -> responses (through ingest), the CLI's input errors and the job's payload errors."""

import numpy as np
import pytest

from service.cli import main
from service.diagnosis.jobs import run_diagnosis
from service.diagnosis.loading import load_directory, write_recording_from_responses
from service.diagnosis.proof import simulate_period
from service.exceptions import InvalidRequest


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recordings")
    # the reduced model's histories: one clean impact per wheel, so the round trip checks the loading itself
    # (the MBS puts a few far-off wheels' largest peak at the wing knuckle, where ingest's zone rule decides)
    period = simulate_period(n_wheels=16, seed=5, window_s=(-0.008, 0.06), forward="reduced")
    write_recording_from_responses(folder / "a.mcap", period.subset(np.arange(8)), wheels_per_passage=8, seed=1)
    write_recording_from_responses(folder / "b.mcap", period.subset(np.arange(8, 16)), wheels_per_passage=4, seed=2)
    return folder, period


def test_recordings_round_trip_through_ingest(recorded):
    folder, period = recorded
    loaded = load_directory(folder)
    assert loaded.n_wheels == period.n_wheels
    assert loaded.crossing_id == "XO-PROOF"
    order = np.argsort(loaded.speed_kmh)
    truth = np.argsort(period.speed_kmh)
    np.testing.assert_allclose(loaded.speed_kmh[order], period.speed_kmh[truth], rtol=0.01)
    # the impact located by ingest is the sample the simulation put at the wheel's impact x, except where the
    # ringing of the axle ahead (2.5 m, ~65 ms earlier) is still larger in this wheel's zone: real data do that too
    close = np.abs(loaded.impact_x_m[order] - period.impact_x_m[truth]) < 0.005
    assert close.mean() >= 0.85
    w = period.window((-0.005, 0.05))
    # the tails of the neighbouring axles of a bogie add to a history's first and last milliseconds
    correlations = [np.corrcoef(loaded.histories_g[i], w.histories_g[j])[0, 1] for i, j in zip(order[close], truth[close])]
    assert np.median(correlations) > 0.95 and min(correlations) > 0.6


def test_cli_names_the_folder_without_recordings(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    code = main(["diagnose", "--baseline", str(tmp_path / "empty"), "--recordings", str(tmp_path / "empty"), "--json"])
    assert code == 2
    err = capsys.readouterr()
    assert "empty" in err.err and "no esahm/1 recordings" in err.err
    assert err.out == ""


def test_cli_rejects_a_missing_folder(tmp_path, capsys):
    assert main(["diagnose", "--baseline", str(tmp_path / "nope"), "--recordings", str(tmp_path), "--json"]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_job_rejects_an_empty_period():
    with pytest.raises(InvalidRequest, match="baseline period"):
        run_diagnosis({"baseline": [], "recordings": [], "crossing": {"id": "XO-1"}})
