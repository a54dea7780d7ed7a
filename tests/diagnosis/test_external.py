"""Proof on recordings our model did not make: ../shared/data/external (an independent simulator, answers in
answer.json). Slow: it runs the diagnosis on every set (benchmarks/diagnosis_external.py prints the table).

What is asserted is what the issue asks of every case: no wrong mechanism is named, and the no-change pairs
answer none; where a mechanism is named right, its main parameter is within the issue's tolerance. Cases the
rule declines are reported in docs/diagnosis.md with their figures, not asserted as passes."""

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXTERNAL = ROOT.parent / "shared" / "data" / "external"
sys.path.insert(0, str(ROOT / "benchmarks"))

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not (EXTERNAL / "ext_baseline_facing").is_dir(), reason="no external recordings here")]


@pytest.fixture(scope="module")
def baseline():
    from service.diagnosis.loading import load_directory

    return load_directory(EXTERNAL / "ext_baseline_facing")


@pytest.mark.parametrize("name", ["ext_hanging_sleeper", "ext_wheelset_flexibility", "ext_surface_irregularity",
                                  "ext_rail_pad_degradation"])
def test_no_wrong_mechanism_is_named_and_a_named_one_is_right(baseline, name):
    from diagnosis_external import verdict
    from service.diagnosis.diagnose import diagnose
    from service.diagnosis.loading import load_directory
    from service.jobs.diagnosis import candidate_executor

    truth = json.loads((EXTERNAL / name / "answer.json").read_text())
    with candidate_executor(2) as executor:
        report = diagnose(baseline, load_directory(EXTERNAL / name), executor=executor)
    assert verdict(report, truth) in ("pass", "declined"), (report["mechanism"], report["parameters"], report["fit"])


@pytest.mark.parametrize("name", ["ext_baseline_facing", "ext_baseline_trailing"])
def test_even_and_odd_files_of_a_healthy_period_answer_none(name):
    from diagnosis_external import halves
    from service.diagnosis.diagnose import diagnose

    even, odd = halves(EXTERNAL / name)
    report = diagnose(even, odd)
    assert report["mechanism"] == "none"
    assert report["fit"]["before"] < 3 * report["fit"]["noise_floor"]
