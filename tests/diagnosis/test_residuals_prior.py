"""The comparator's unexplained residuals feed the diagnosis: indicators of the mismatch, a prior for ties only."""

import json

import numpy as np
import pytest

from service.cli import main
from service.comparator import MeasuredIndicators, SimulatedIndicators, assess
from service.comparator.sources import residuals as comparator_residuals
from service.diagnosis.fitting import CandidateFit, decide, rank
from service.diagnosis.jobs import payload_residuals, run_diagnosis
from service.diagnosis.residuals import prior_rank, residuals_from_assessment_file
from service.exceptions import InvalidRequest


def _deficit_residuals():
    """The comparator's own residuals of a crossing whose impacts stay below the designed model's (seed 000 sec. 4.2)."""
    rng = np.random.default_rng(3)
    measured = MeasuredIndicators(n_wheels=60, impact_g_mean=80.0, impact_g_std=10.0, fatigue_area_m=(0.20, 0.24),
                                  n_wheels_all=64, irregular_contact_ratio=0.05, speed_kmh=(110, 150), direction="facing")
    designed = SimulatedIndicators.from_samples(rng.normal(120, 5, 40), rng.normal(0.26, 0.003, 40))
    return comparator_residuals(measured, designed, "designed")


def _fit(mechanism, score):
    return CandidateFit(mechanism, {}, {}, fit_after=score, score=score, n_evaluations=1)


def test_comparator_residuals_name_the_suspects_in_order():
    found = _deficit_residuals()
    assert [r["indicator"] for r in found] == ["impact_g_mean", "impact_x_m"]
    prior = prior_rank(found, ("rail_pad_degradation", "hanging_sleeper", "contact_plasticity", "lateral_wheel_spread"))
    # impact_g_deficit suspects contact_plasticity, lateral_wheel_spread; impact_x_m suspects hanging_sleeper
    assert sorted(prior, key=prior.get) == ["contact_plasticity", "lateral_wheel_spread", "hanging_sleeper",
                                            "rail_pad_degradation"]


def test_prior_breaks_ties_only_and_never_overrides_the_score():
    prior = {"contact_plasticity": 0, "rail_pad_degradation": 1}
    tie = [_fit("rail_pad_degradation", 0.1), _fit("contact_plasticity", 0.1)]
    assert [f.mechanism for f in rank(tie, prior)] == ["contact_plasticity", "rail_pad_degradation"]
    assert [f.mechanism for f in rank(tie)] == ["rail_pad_degradation", "contact_plasticity"]   # no prior: as fitted
    better = [_fit("rail_pad_degradation", 0.0999), _fit("contact_plasticity", 0.1)]
    assert rank(better, prior)[0].mechanism == "rail_pad_degradation"
    assert decide(tie, 0.5, 0.001, 0.05, prior).mechanism == "contact_plasticity"
    assert decide(better, 0.5, 0.001, 0.05, prior).mechanism == "rail_pad_degradation"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    from service.diagnosis.loading import write_recording_from_responses
    from service.diagnosis.model import EffectSettings
    from service.diagnosis.proof import simulate_period

    folder = tmp_path_factory.mktemp("residuals")
    baseline = simulate_period(n_wheels=48, seed=31, window_s=(-0.008, 0.06))
    under_test = simulate_period(EffectSettings(pad_stiffness_ratio=0.3, pad_x_m=(-0.35, 0.75)), n_wheels=48, seed=32,
                                 window_s=(-0.008, 0.06))
    (folder / "baseline").mkdir()
    (folder / "under_test").mkdir()
    write_recording_from_responses(folder / "baseline" / "a.mcap", baseline, seed=1)
    write_recording_from_responses(folder / "under_test" / "a.mcap", under_test, seed=2,
                                   start_time_ns=1_790_100_000_000_000_000)
    return folder


def test_job_reports_the_residuals_and_screens_their_suspects_first_without_overriding_the_fit(recorded, tmp_path):
    found = _deficit_residuals()
    assessment = tmp_path / "assessment.json"   # the part of a shm assess --json output the diagnosis reads
    assessment.write_text(json.dumps({"stage": "moderate_degradation", "residuals": found}))
    report = run_diagnosis({"baseline": [str(recorded / "baseline" / "a.mcap")],
                            "recordings": [str(recorded / "under_test" / "a.mcap")],
                            "crossing": {"id": "XO-PROOF"}, "workers": 1, "assessment_path": str(assessment),
                            "mechanisms": ["rail_pad_degradation", "contact_plasticity"],
                            "max_evaluations": 20, "calibration_evaluations": 30})
    fed = report["mismatch"]["indicators"]["comparator_residuals"]
    assert fed["impact_x_m"]["measured"] == [0.20, 0.24] and fed["impact_x_m"]["simulated"] == found[1]["simulated"]
    assert fed["impact_g_mean"]["suspected_sources"] == ["contact_plasticity", "lateral_wheel_spread"]
    assert report["mismatch"]["indicators"]["impact_x_m"]["simulated"] != found[1]["simulated"]  # its own kept
    assert report["screening_order"] == ["contact_plasticity", "rail_pad_degradation"]
    assert report["signatures"]["contact_plasticity"]["suspected_by_comparator"] == ["impact_g_mean"]
    # the residual suspects plasticity, the degraded pads fit far better: the fit decides the ranking (whether
    # 48 wheels are enough to accept it is the significance rule's business, tested by the proof cases)
    assert report["ranking"][0]["mechanism"] == "rail_pad_degradation"
    assert report["ranking"][0]["score"] < report["ranking"][1]["score"]
    assert report["mechanism"] in ("rail_pad_degradation", "none")


def _assessment_inputs():
    rng = np.random.default_rng(4)
    measured = MeasuredIndicators(n_wheels=60, impact_g_mean=80.0, impact_g_std=10.0, fatigue_area_m=(0.20, 0.24),
                                  n_wheels_all=64, irregular_contact_ratio=0.05, speed_kmh=(110, 150), direction="facing")
    return measured, SimulatedIndicators.from_samples(rng.normal(120, 5, 40), rng.normal(0.26, 0.003, 40))


def test_assessment_file_of_shm_assess_gives_its_residuals(tmp_path):
    doc = assess(*_assessment_inputs())
    path = tmp_path / "assess.json"
    path.write_text(json.dumps(doc))
    assert residuals_from_assessment_file(path) == doc["residuals"] and doc["residuals"]


def test_bad_assessment_file_is_named(tmp_path, capsys):
    bad = tmp_path / "nope.json"
    bad.write_text(json.dumps({"stage": "degraded"}))
    with pytest.raises(InvalidRequest, match="nope.json.*no 'residuals'"):
        residuals_from_assessment_file(bad)
    with pytest.raises(InvalidRequest, match="residual 0 needs"):
        payload_residuals({"residuals": [{"indicator": "impact_x_m"}]})
    (tmp_path / "d").mkdir()
    code = main(["diagnose", "--baseline", str(tmp_path / "d"), "--recordings", str(tmp_path / "d"),
                 "--assessment", str(tmp_path / "missing.json"), "--json"])
    assert code == 2 and "missing.json: assessment file not found" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_takes_the_assessment_file_with_all_candidates(recorded, tmp_path, capsys):
    """shm diagnose --assessment: all seven candidates, full budget (~30 s on two cores)."""
    assessment = tmp_path / "assessment.json"
    assessment.write_text(json.dumps({"stage": "moderate_degradation", "residuals": _deficit_residuals()}))
    assert main(["diagnose", "--baseline", str(recorded / "baseline"), "--recordings", str(recorded / "under_test"),
                 "--assessment", str(assessment), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["screening_order"][:3] == ["contact_plasticity", "lateral_wheel_spread", "hanging_sleeper"]
    assert set(report["mismatch"]["indicators"]["comparator_residuals"]) == {"impact_g_mean", "impact_x_m"}
    assert report["mechanism"] == "rail_pad_degradation"
    assert report["fit"]["after"] <= 0.5 * report["fit"]["before"]
