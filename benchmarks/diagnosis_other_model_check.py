"""Acceptance-style check: the proof cases on periods made by another model form than the diagnosis' own.

The diagnosis fits with the project's MBS (``sim``); here the recordings come from the reduced one-wheel
moving-track model of ``service/diagnosis/model.py`` (a co-running track with no point fixed in space, its
own running-surface shape, a sensor seeing the rail mass through a distance decay), standing in for the
independent simulator of the acceptance.

    /work/venv/bin/python benchmarks/diagnosis_other_model_check.py [case ...]

Prints one JSON line per case and a table (docs/diagnosis.md, "Another model form").
"""

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, ".")
from service.diagnosis.diagnose import diagnose  # noqa: E402
from service.diagnosis.proof import PROOF_CASES, evaluate_case, proof_periods  # noqa: E402


def main(names):
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for name in names:
            started = time.perf_counter()
            baseline, under_test = proof_periods(name, forward="reduced")
            report = diagnose(baseline, under_test, "XO-OTHER", executor=pool)
            row = evaluate_case(name, report)
            row.update(calibration_misfit=round(report["calibration"]["fit"]["misfit"], 4),
                       ranking=[(r["mechanism"], r["score"]) for r in report["ranking"][:3]],
                       checks=report["significance"]["checks"], noise_floor=report["significance"]["noise_floor"],
                       plausible_by_signature=sorted(m for m, e in report["signatures"].items() if e["plausible"]),
                       elapsed_s=round(time.perf_counter() - started, 1))
            rows.append(row)
            print(json.dumps(row, default=str), flush=True)
    print("\n| case (reduced-model data) | named | true -> found | fit before -> after | calibration misfit | pass |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        params = ", ".join(f"{k} {v['true']} -> {v['found']}" for k, v in r["parameters"].items()) or "-"
        print(f"| {r['case']} | {r['mechanism']} | {params} | {r['fit_before']:.3f} -> {r['fit_after']:.3f} | "
              f"{r['calibration_misfit']:.3f} | {'yes' if r['passed'] else 'NO'} |")


if __name__ == "__main__":
    main(sys.argv[1:] or list(PROOF_CASES))
