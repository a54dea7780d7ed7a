"""One simulation case: options -> model (parameters + effects) -> solver -> outputs.

The public API, gathered from the modules that do each job:

* :mod:`sim.options`: :class:`SimulationOptions` (what defines a case, its checks);
* :mod:`sim.case`: :func:`build_case` (parameters + effects -> track, vehicle, contact
  table) with the contact-table cache (:func:`contact_table_for`);
* :mod:`sim.run`: :func:`run_case`, the Monte Carlo over wheels (:func:`run_batched`) and
  :func:`simulate` -> :class:`SimulationResult` (``to_dict()`` is the ``shm simulate --json``
  document);
* :mod:`sim.train`: :func:`simulate_train_passage` (the sensor signal of a whole train at 10 kHz).

Defaults: the designed 1:9 54E1 crossing, facing, 140 km/h, the VIRM-like
*car* (four wheelsets, half-vehicle pitch-plane model) on the rail-beam
track with parameter set ``Wei2020_VIRM_54E1``.
"""

from __future__ import annotations

from sim.case import Case, build_case, contact_table_for
from sim.options import DIRECTIONS, TRACKS, SimulationOptions
from sim.outputs import SimulationResult
from sim.run import as_built_sample, run_batched, run_case, simulate
from sim.train import simulate_train_passage

__all__ = ["DIRECTIONS", "TRACKS", "Case", "SimulationOptions", "SimulationResult", "as_built_sample",
           "build_case", "contact_table_for", "run_batched", "run_case", "simulate", "simulate_train_passage"]
