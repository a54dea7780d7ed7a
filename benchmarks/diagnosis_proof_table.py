"""Run the diagnosis proof cases and print the table of docs/diagnosis.md.

    /work/venv/bin/python benchmarks/diagnosis_proof_table.py [case ...]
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
            baseline, under_test = proof_periods(name)
            report = diagnose(baseline, under_test, "XO-PROOF", executor=pool)
            verdict = evaluate_case(name, report)
            verdict["elapsed_s"] = round(time.perf_counter() - started, 1)
            verdict["ranking"] = [(r["mechanism"], r["score"]) for r in report["ranking"][:3]]
            verdict["significance"] = report["significance"]["checks"]
            verdict["noise_floor"] = report["significance"]["noise_floor"]
            verdict["best_ranked"] = report["ranking"][0]
            verdict["plausible_by_signature"] = sorted(m for m, e in report["signatures"].items() if e["plausible"])
            rows.append(verdict)
            print(json.dumps(verdict, default=str), flush=True)
    print("\n| case | named | main parameters (true -> found) | fit before -> after | noise floor | best ranked (fit_after) | pass |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        params = ", ".join(f"{k} {v['true']} -> {v['found']}" for k, v in r["parameters"].items()) or "-"
        best = r["best_ranked"]
        print(f"| {r['case']} | {r['mechanism']} | {params} | {r['fit_before']:.3f} -> {r['fit_after']:.3f} | "
              f"{r['noise_floor']:.4f} | {best['mechanism']} ({best['fit_after']:.3f}) | {'yes' if r['passed'] else 'NO'} |")


if __name__ == "__main__":
    main(sys.argv[1:] or list(PROOF_CASES))
