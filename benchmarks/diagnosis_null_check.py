"""The significance rule on no-change data: pairs of independent healthy periods, each diagnosed.

    /work/venv/bin/python benchmarks/diagnosis_null_check.py

The proof's `none` case is two halves of one healthy period. Here the baseline and the period under test
are two separate healthy periods of the same hidden crossing: other trains (seeds), other speed mixes and
fewer wheels, on both crossing geometries, both vehicles and tracks and both directions. Nothing changed
between them, so every answer must be `none`. Per pair it prints the answer and how far the best-ranked
candidate got towards each rule: its drop in noise floors (rule 4 asks 3) and the share of the excess it
removes (rule 3 asks half). One JSON line per pair, then a table (docs/diagnosis.md, "Ranking and the
significance rule").
"""

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, ".")
from service.diagnosis.diagnose import diagnose  # noqa: E402
from service.diagnosis.proof import hidden_crossing, simulate_period  # noqa: E402

# (label, geometry, vehicle and track, direction, wheels per period, baseline speeds, tested speeds, seeds)
PAIRS = (
    ("designed, same speeds", "designed", "same", "facing", 80, (110.0, 150.0), (110.0, 150.0), (301, 302)),
    ("designed, faster period", "designed", "same", "facing", 80, (110.0, 135.0), (125.0, 150.0), (303, 304)),
    ("designed, 40 wheels each", "designed", "same", "facing", 40, (110.0, 150.0), (110.0, 150.0), (305, 306)),
    ("designed, trailing", "designed", "same", "trailing", 80, (110.0, 150.0), (110.0, 150.0), (307, 308)),
    ("designed, other vehicle and track", "designed", "other", "facing", 80, (110.0, 150.0), (115.0, 145.0), (309, 310)),
    ("UK 1:9.25 crossing", "uk", "same", "facing", 80, (110.0, 150.0), (115.0, 145.0), (311, 312)),
)


def main():
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for label, geometry, vehicle_track, direction, n, speeds_b, speeds_t, (seed_b, seed_t) in PAIRS:
            started = time.perf_counter()
            crossing = hidden_crossing(geometry, vehicle_track)
            baseline = simulate_period(n_wheels=n, speed_kmh=speeds_b, seed=seed_b, crossing=crossing, direction=direction)
            under_test = simulate_period(n_wheels=n, speed_kmh=speeds_t, seed=seed_t, crossing=crossing, direction=direction)
            report = diagnose(baseline, under_test, "XO-NULL", executor=pool)
            significance = report["significance"]
            best = report["ranking"][0]
            floor = significance["noise_floor"]
            before = report["fit"]["before"]
            residual = significance.get("baseline_residual") or 0.0
            excess = max(before - residual, 1e-12)
            row = {"pair": label, "mechanism": report["mechanism"], "fit_before": before,
                   "fit_before_floors": round(before / floor, 2),
                   "best_ranked": best["mechanism"], "best_fit_after": best["fit_after"],
                   "best_drop_floors": round((before - best["fit_after"]) / floor, 2),
                   "best_excess_removed": round((before - best["score"]) / excess, 2),
                   "noise_floor": floor, "checks": significance["checks"],
                   "calibration_misfit": round(report["calibration"]["fit"]["misfit"], 4),
                   "elapsed_s": round(time.perf_counter() - started, 1)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    print("\n| pair | answer | fit before (noise floors) | best ranked: fit after | its drop (floors; rule 4 asks 3) "
          "| share of the excess removed (rule 3 asks 0.5) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['pair']} | {r['mechanism']} | {r['fit_before']:.3f} ({r['fit_before_floors']}) | "
              f"{r['best_ranked']}: {r['best_fit_after']:.3f} | {r['best_drop_floors']} | {r['best_excess_removed']} |")
    wrong = [r["pair"] for r in rows if r["mechanism"] != "none"]
    print(f"\n{len(rows) - len(wrong)} of {len(rows)} pairs answered none" + (f"; not: {wrong}" if wrong else ""))


if __name__ == "__main__":
    main()
