"""Proof on recordings our model did not make: ../shared/data/external (an independent simulator, answers in
answer.json). Slow: it runs the diagnosis on every set (benchmarks/diagnosis_external.py prints the table).

What is asserted is what the issue asks of every case: no wrong mechanism is named, and the no-change pairs
answer none; where a mechanism is named right, its main parameter is within the issue's tolerance. Cases the
rule declines are reported in docs/diagnosis.md with their figures, not asserted as passes."""

import json

import pytest

from service.diagnosis.diagnose import diagnose
from service.diagnosis.loading import load_directory
from service.jobs.diagnosis import candidate_executor
from tests.diagnosis.external_benchmark import EXTERNAL, benchmark

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not (EXTERNAL / "ext_baseline_facing").is_dir(), reason="no external recordings here")]


@pytest.fixture(scope="module")
def baseline():
    return load_directory(EXTERNAL / "ext_baseline_facing")


HANGING_MIRRORED = pytest.mark.xfail(strict=True, reason=(
    "measured 2026-12-21: hanging_sleeper is named (fit 315 -> 78, floor 0.89) but at sleeper_x_m -0.9 m "
    "(a run -1.5..-0.3 m) where the voided sleepers are 0.9-2.1 m: our model's change is nearly symmetric "
    "about the sensor (0.3 m), and the mirrored run 1.5 m scores 8 floors worse (docs/diagnosis.md)"))


@pytest.mark.parametrize("name", [pytest.param("ext_hanging_sleeper", marks=HANGING_MIRRORED),
                                  "ext_wheelset_flexibility", "ext_surface_irregularity",
                                  "ext_rail_pad_degradation"])
def test_no_wrong_mechanism_is_named_and_a_named_one_is_right(baseline, name):
    truth = json.loads((EXTERNAL / name / "answer.json").read_text())
    with candidate_executor(2) as executor:
        report = diagnose(baseline, load_directory(EXTERNAL / name), executor=executor)
    assert benchmark.verdict(report, truth) in ("pass", "declined"), (report["mechanism"], report["parameters"], report["fit"])


@pytest.mark.parametrize("name", ["ext_baseline_facing", "ext_baseline_trailing"])
def test_even_and_odd_files_of_a_healthy_period_answer_none(name):
    even, odd = benchmark.halves(EXTERNAL / name)
    report = diagnose(even, odd)
    # what is asked is "none"; the trailing halves do differ by more than sampling (fit.before 2.3 against a
    # floor of 0.47, docs/diagnosis.md), and no mechanism's signature is in that change
    assert report["mechanism"] == "none"
