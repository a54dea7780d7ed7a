"""Impacts of several passages in one set of array calls are those of one passage at a time."""

import numpy as np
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
