"""Run the diagnosis proof cases and print the tables of docs/diagnosis.md.

    /work/venv/bin/python benchmarks/diagnosis_proof_table.py [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --forward reduced [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --no-discrepancy [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --geometry uk [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --direction trailing [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --geometry uk --profiles [case ...]
    /work/venv/bin/python benchmarks/diagnosis_proof_table.py --vehicle-track other [case ...]

``--forward mbs`` (default): the periods are made with the project's MBS (``sim``) on a hidden crossing,
the proof cases of issue 7. ``--forward reduced``: the same cases made with the reduced moving-track model of
``service/diagnosis/model.py``, another model form standing in for the independent simulator of the
acceptance ("Another model form"). ``--geometry uk``: MBS periods on the measured UK 56E1 1:9.25 benchmark
crossing instead of the designed 1:9 one the diagnosis simulates ("Another crossing geometry"). The diagnosis
always fits with the MBS on the designed crossing. ``--direction trailing``: both periods of trailing
trains ("Trailing"). ``--profiles``: the hidden crossing's measured profiles are given to the diagnosis, as
``shm diagnose --profiles`` does (with ``--geometry uk``: the UK crossing's; "Decisions and gaps").
``--vehicle-track other``: MBS periods run by another vehicle on another track (``proof.OTHER_VEHICLE_TRACK``:
wheelset mass, primary suspension, pad and ballast damping, the casting's bending stiffness; "Another vehicle
and track").
One JSON line per case, then a table.
"""

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, ".")
from service.diagnosis.diagnose import diagnose  # noqa: E402
from service.diagnosis.jobs import candidate_mechanisms  # noqa: E402
from service.diagnosis.proof import PROOF_CASES, evaluate_case, proof_periods  # noqa: E402


def main(names, forward, model_discrepancy=True, geometry="designed", direction="facing", with_profiles=False,
         vehicle_track="same"):
    rows = []
    profiles = None
    if with_profiles:
        from service.diagnosis.proof import UK_CROSSING_PROFILES
        from sim.profiles import DATA_DIR

        if geometry != "uk":
            raise SystemExit("--profiles needs a hidden crossing with measured profiles (--geometry uk)")
        profiles = str(DATA_DIR / UK_CROSSING_PROFILES)
    with ProcessPoolExecutor(2) as pool:
        for name in names:
            started = time.perf_counter()
            baseline, under_test = proof_periods(name, forward=forward, geometry=geometry, direction=direction,
                                                 vehicle_track=vehicle_track)
            report = diagnose(baseline, under_test, "XO-PROOF", executor=pool, model_discrepancy=model_discrepancy,
                              profiles=profiles, mechanisms=candidate_mechanisms(profiles))
            verdict = evaluate_case(name, report)
            verdict.update(elapsed_s=round(time.perf_counter() - started, 1),
                           ranking=[(r["mechanism"], r["score"]) for r in report["ranking"][:3]],
                           significance=report["significance"]["checks"],
                           noise_floor=report["significance"]["noise_floor"],
                           calibration_misfit=round(report["calibration"]["fit"]["misfit"], 4),
                           discrepancy_weight=round(report["calibration"]["discrepancy"]["weight"], 3),
                           calibrated_on=report["calibration"]["crossing"],
                           best_ranked=report["ranking"][0],
                           plausible_by_signature=sorted(m for m, e in report["signatures"].items() if e["plausible"]))
            rows.append(verdict)
            print(json.dumps(verdict, default=str), flush=True)
    print(f"\n| case ({forward} periods, {geometry} crossing, {vehicle_track} vehicle and track, {direction}) | named | main parameters (true -> found) | fit before -> after | noise floor "
          "| calibration misfit | discrepancy weight | best ranked (fit_after) | pass |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        params = ", ".join(f"{k} {v['true']} -> {v['found']}" for k, v in r["parameters"].items()) or "-"
        best = r["best_ranked"]
        print(f"| {r['case']} | {r['mechanism']} | {params} | {r['fit_before']:.3f} -> {r['fit_after']:.3f} | "
              f"{r['noise_floor']:.4f} | {r['calibration_misfit']:.3f} | {r['discrepancy_weight']:.2f} | {best['mechanism']} ({best['fit_after']:.3f}) | "
              f"{'yes' if r['passed'] else 'NO'} |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--forward", choices=("mbs", "reduced"), default="mbs",
                        help="the model the periods are made with [mbs]")
    parser.add_argument("--no-discrepancy", action="store_true",
                        help="compare the calibrated simulation as it is, without the baseline's model-form discrepancy")
    parser.add_argument("--geometry", choices=("designed", "uk"), default="designed",
                        help="the hidden crossing's geometry of the MBS periods [designed]")
    parser.add_argument("--direction", choices=("facing", "trailing"), default="facing",
                        help="the trains' direction over the crossing [facing]")
    parser.add_argument("--profiles", action="store_true",
                        help="give the diagnosis the hidden crossing's measured profiles (needs --geometry uk)")
    parser.add_argument("--vehicle-track", choices=("same", "other"), default="same",
                        help="the MBS periods' vehicle and track: the diagnosis' own or another [same]")
    parser.add_argument("cases", nargs="*", metavar="case", help=f"proof cases [all]: {', '.join(PROOF_CASES)}")
    args = parser.parse_args()
    unknown = [c for c in args.cases if c not in PROOF_CASES]
    if unknown:
        parser.error(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(PROOF_CASES)}")
    if (args.geometry != "designed" or args.vehicle_track != "same") and args.forward != "mbs":
        parser.error("--geometry and --vehicle-track need the MBS periods (--forward mbs)")
    main(args.cases or list(PROOF_CASES), args.forward, not args.no_discrepancy, args.geometry, args.direction,
         args.profiles, args.vehicle_track)
