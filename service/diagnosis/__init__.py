"""Differential model-discrepancy diagnosis (diagnosis.md, docs/diagnosis.md).

Compares the *change* from a baseline period to a period under test with the change the calibrated MBS
(``sim``, ``forward.py``) predicts, screens every mechanism's signature in the measured change first
(``screening.py``), fits the candidates whose signature is present with ``sim.effects`` and names one only
when the significance rule holds (``fitting.decide``). Public surface: ``diagnose.diagnose``,
``loading.load_period_directories``, ``candidates.MECHANISMS``, ``change.METRIC_NAME``. The service's job is
``service.jobs.diagnosis.run_diagnosis``.
"""
