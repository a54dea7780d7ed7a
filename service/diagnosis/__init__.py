"""Model-discrepancy diagnosis (diagnosis.md, docs/diagnosis.md).

Locates where recordings and the calibrated model differ (the model carrying
the model-form discrepancy the calibration left on the baseline, so what is
located is what changed since then), screens the seven mechanisms of
diagnosis.md by their signatures, fits each as an effect of the project's
MBS (``sim``), ranks them with a parameter penalty and answers ``none``
unless one improves the fit significantly.

Public surface:

* :func:`service.diagnosis.diagnose.diagnose` ``(baseline, under_test, crossing_id, mechanisms, executor,
  plot_path) -> dict``: the report of diagnosis.md, on :class:`~service.diagnosis.responses.ResponseSet`.
* :func:`service.diagnosis.loading.load_directory` / ``load_files``: esahm/1 recordings -> ResponseSet.
* :func:`service.diagnosis.jobs.run_diagnosis` ``(payload) -> dict``: the service's ``diagnosis`` job.
* :mod:`service.diagnosis.residuals`: the comparator's residuals as mismatch indicators and a tie-only prior
  (``diagnose(..., residuals=)``, payload ``residuals`` / ``assessment`` / ``assessment_path``).
* :data:`service.diagnosis.candidates.MECHANISMS`: the seven mechanism ids.
* :data:`service.diagnosis.metric.METRIC_NAME`: the misfit reported in ``fit.metric``.
"""
