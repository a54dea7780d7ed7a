"""Every test on one thread of the numerical libraries: results that depend on BLAS/FFT thread counts (sums in
another order) then agree on every machine of this kind. Set in the environment too, so the process pools and
Dask workers the tests start inherit it."""

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_name] = "1"

from threadpoolctl import threadpool_limits  # noqa: E402  (after the environment, so new pools start with it)

threadpool_limits(1)
