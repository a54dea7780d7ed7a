"""The comparator's unexplained residuals as input to the diagnosis (issue 7, "Interfaces").

The assessment (``service.comparator``, ``shm assess --json``) names what its
designed or worn MBS model still gets wrong (``residuals``: indicator,
measured, simulated, model, kind, handed_to, suspected_sources). The
diagnosis takes them in two ways:

* as indicators of the located mismatch: ``mismatch.indicators["comparator_residuals"]``
  keyed by the residual's indicator (``impact_x_m: {"measured": [lo, hi],
  "simulated": x, ...}``); they sit under their own key because the
  diagnosis' own ``impact_x_m`` compares with the MBS calibrated on the
  baseline, the comparator's with the designed or worn MBS of its parameter set;
* as a prior on the candidates: the mechanisms a residual suspects are
  screened (fitted) first, in the order the residuals name them, and break
  ties of the penalised score. The prior never overrides the fit-based
  ranking: a candidate with a lower score ranks first whatever the prior.
"""

from __future__ import annotations

import json
from pathlib import Path

from .exceptions import DiagnosisInputError as InvalidRequest

RESIDUAL_FIELDS = ("indicator", "measured", "simulated")


def check_residuals(residuals, label: str) -> list[dict]:
    """The residual list, checked: each an object with indicator, measured, simulated. InvalidRequest naming ``label``."""
    if residuals is None:
        return []
    if not isinstance(residuals, list):
        raise InvalidRequest(f"{label}: 'residuals' must be a list of the assessment's residuals")
    for i, r in enumerate(residuals):
        if not isinstance(r, dict) or any(k not in r for k in RESIDUAL_FIELDS):
            raise InvalidRequest(f"{label}: residual {i} needs the fields {', '.join(RESIDUAL_FIELDS)}")
        sources = r.get("suspected_sources", [])
        if not isinstance(sources, list) or not all(isinstance(s, str) for s in sources):
            raise InvalidRequest(f"{label}: residual {i}: 'suspected_sources' must be a list of mechanism ids")
    return residuals


def residuals_from_assessment_file(path) -> list[dict]:
    """The ``residuals`` of a ``shm assess --json`` output file. InvalidRequest naming the file otherwise."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise InvalidRequest(f"{path}: assessment file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InvalidRequest(f"{path}: not a JSON assessment (shm assess --json): {exc}") from None
    if not isinstance(doc, dict) or "residuals" not in doc:
        raise InvalidRequest(f"{path}: not an assessment: it has no 'residuals' (write it with shm assess --json)")
    return check_residuals(doc["residuals"], str(path))


def residual_indicators(residuals: list[dict]) -> dict:
    """``{indicator: {"measured", "simulated", "model", "kind", "suspected_sources", "text"}}`` for the mismatch."""
    out = {}
    for r in residuals:
        entry = {"measured": r["measured"], "simulated": r["simulated"]}
        for key in ("model", "kind", "suspected_sources", "text", "measured_band", "distance_outside_m"):
            if key in r:
                entry[key] = r[key]
        out[r["indicator"]] = entry
    return out


def prior_rank(residuals: list[dict], mechanisms) -> dict[str, int]:
    """mechanism -> rank of the prior (0 first): suspects in the order the residuals name them, then the rest."""
    order: list[str] = []
    for r in residuals:
        for mechanism in r.get("suspected_sources", []):
            if mechanism in mechanisms and mechanism not in order:
                order.append(mechanism)
    order += [m for m in mechanisms if m not in order]
    return {m: i for i, m in enumerate(order)}
