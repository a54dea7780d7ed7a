"""The Monte Carlo over wheels, under the name it has been imported by (``sim.montecarlo.run_batched``).

It lives in :mod:`sim.run` beside the run of one case it chunks (issue 17: one module per job,
no import circle between the run and the Monte Carlo).
"""

from sim.run import BATCH_SIZE, run_batched

__all__ = ["BATCH_SIZE", "run_batched"]
