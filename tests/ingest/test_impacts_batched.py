"""Impacts of several passages in one set of array calls are those of one passage at a time."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ingest.impacts import extract_impacts, extract_impacts_many
from ingest.model import G0_M_PER_S2

RATE_HZ = 10_000.0
RANGE_G = 50.0


def _job(rng, n_samples, n_wheels, clip_y, edge):
    """Acceleration of one passage and its wheels' zones [lo, hi]: some zones
    cut by the ends of the record (not covered), some at its very first or last
    samples (``edge``), some samples at the accelerometer range."""
    z = (rng.normal(0.0, 3.0, n_samples) * G0_M_PER_S2).astype(np.float32)
    y = (rng.normal(0.0, 2.0, n_samples) * G0_M_PER_S2).astype(np.float32)
    if clip_y:
        y[rng.integers(0, n_samples, 3)] = RANGE_G * G0_M_PER_S2
    z[rng.integers(0, n_samples, 2)] = -RANGE_G * G0_M_PER_S2
    width = rng.integers(1, min(600, n_samples), n_wheels)
    lo = rng.integers(-50, n_samples, n_wheels)
    if edge:
        lo[0] = 0
        lo[-1] = n_samples - width[-1]
    hi = lo + width - 1
    covered = (lo >= 0) & (hi < n_samples) & (hi >= lo)
    return z, y, lo.astype(np.int64), hi.astype(np.int64), covered


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_jobs=st.integers(1, 6))
def test_many_jobs_give_the_numbers_of_one_job_at_a_time(seed, n_jobs):
    rng = np.random.default_rng(seed)
    jobs = [_job(rng, int(rng.integers(5, 3000)), int(rng.integers(1, 25)), bool(rng.integers(0, 2)),
                 bool(rng.integers(0, 2))) for _ in range(n_jobs)]
    together = extract_impacts_many(jobs, RATE_HZ, RANGE_G)
    assert len(together) == n_jobs
    for job, got in zip(jobs, together):
        alone = extract_impacts(*job, RATE_HZ, RANGE_G)
        for name in ("valid", "sample_index", "impact_g", "lateral_g", "lateral_peak_g", "clipped"):
            np.testing.assert_array_equal(getattr(got, name), getattr(alone, name), err_msg=name)
        assert got.contact == alone.contact


def test_no_jobs():
    assert extract_impacts_many([], RATE_HZ, RANGE_G) == []


def _one_at_a_time(self, staged, every):
    """StreamProcessor._build_passage for each staged passage, as before batching."""
    from ingest.pipeline import _split_impacts

    impacts = _split_impacts(every, [len(jobs[0][5]) for _, _, jobs in staged])
    for (p, index, jobs), imp in zip(staged, impacts):
        self._build_passage(p, index, jobs, [imp])


@pytest.mark.parametrize("keep_aligned", [False, True])
def test_passages_built_together_equal_one_at_a_time(tmp_path, installation, monkeypatch, keep_aligned):
    """Several passages (facing and trailing, one of them with its first wheel's
    zone cut off by the start of its acceleration record, so that wheel has no
    impact) give the same passages whether built together or one by one."""
    from ingest.pipeline import StreamProcessor, process_file
    from ingest.synthetic import PassageSpec, make_recording, train_axle_positions_m

    t0 = 1_793_599_272_100_000_000
    specs = [PassageSpec(t0 + k * 20_000_000_000, ("facing", "trailing")[k % 2], train_axle_positions_m(2),
                         float(80 + 20 * k)) for k in range(5)]
    rec = make_recording(installation, specs, seed=3)
    first = rec.truth[2][0].impact_time_ns
    cut = (specs[2].start_time_ns - 5_000_000_000, first + 1_000_000)  # from before the passage to inside wheel 0's zone
    path = rec.write(tmp_path / "r.mcap", drop_acceleration_ns=[cut])
    together = process_file(path, keep_aligned=keep_aligned)
    assert together.passages[2].wheels[0].impact_g is None
    assert all(w.impact_g is not None for w in together.passages[2].wheels[1:])
    monkeypatch.setattr(StreamProcessor, "_build_passages_together", _one_at_a_time)
    alone = process_file(path, keep_aligned=keep_aligned)
    assert len(together.passages) == len(alone.passages) == 5
    for a, b in zip(together.passages, alone.passages):
        assert a.wheels == b.wheels
        assert (a.index, a.start_time_ns, a.end_time_ns, a.direction, a.speed_kmh, a.axle_spacings_m) == \
            (b.index, b.start_time_ns, b.end_time_ns, b.direction, b.speed_kmh, b.axle_spacings_m)
        if keep_aligned:
            np.testing.assert_array_equal(a.aligned.z_g, b.aligned.z_g)
            np.testing.assert_array_equal(a.aligned.y_g, b.aligned.y_g)
            assert a.aligned.wheel_ids == b.aligned.wheel_ids
