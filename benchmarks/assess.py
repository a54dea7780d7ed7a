"""Assessment of one crossing: 1000 measured wheels, designed and worn Monte Carlo of 200 wheels each.

    .venv/bin/python benchmarks/assess.py [--wheels 1000] [--mc 200]

Target (issue 6): at most 60 s on two cores, start-up excluded. Prints the
time of each stage (ingest of the recordings, designed and worn Monte
Carlo, comparator, report page) and, as the baseline measured in the same
run, single-wheel simulations repeated one by one (extrapolated from a few)
for the same 2 x ``mc`` wheels: the ratio says what the batched Monte Carlo and
running the two conditions side by side buy. The measured wheels are synthetic (``ingest.synthetic`` impacts with a
degraded crossing's spread), written to a temporary folder first (not timed).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "sample_data"))


def make_recordings(folder: Path, n_wheels: int, seed: int = 1) -> int:
    from ingest.synthetic import ImpactSpec, PassageSpec, default_installation, make_recording, train_axle_positions_m

    rng = np.random.default_rng(seed)
    axles = train_axle_positions_m(4, car_length_m=27.0, bogie_centres_m=19.5)
    n_trains = int(np.ceil(n_wheels / len(axles)))
    t0 = 1_793_000_000 * 10**9
    per_file = 16
    made = 0
    for f in range(0, n_trains, per_file):
        specs = []
        for k in range(f, min(n_trains, f + per_file)):
            impacts = [ImpactSpec(impact_g=float(max(20, rng.normal(330, 40))), impact_x_m=float(rng.normal(0.17, 0.01)),
                                  lateral_g=float(rng.normal(0, 30))) for _ in axles]
            specs.append(PassageSpec(start_time_ns=t0 + k * 5400 * 10**9, direction="trailing", axle_positions_m=axles,
                                     speed_kmh=float(rng.uniform(125, 145)), impacts=impacts))
            made += len(axles)
        make_recording(default_installation(crossing_id="XO-BENCH"), specs, seed=f).write(folder / f"bench_{f:03d}.mcap")
    return made


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--wheels", type=int, default=1000)
    parser.add_argument("--mc", type=int, default=200)
    parser.add_argument("--baseline-runs", type=int, default=5)
    args = parser.parse_args()

    import make_sample_data
    from ingest.pipeline import process_file
    from service.comparator import crossing
    from service.comparator.measured import select_traffic
    from service.report.html import report_page
    from sim.simulation import SimulationOptions, simulate

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        # Contact tables on disk, so the comparator's worker processes load rather than rebuild them.
        os.environ.setdefault("SHM_CONTACT_CACHE_DIR", str(folder / "contact-cache"))
        n_made = make_recordings(folder, args.wheels)
        profiles = make_sample_data.worn_surface("1:9", "54E1", 1.0, "XO-BENCH", "2026-11-05T12:00:00Z").to_profiles_document("XO-BENCH")
        print(f"cores available: {os.cpu_count()}; SHM_SIM_WORKERS={os.environ.get('SHM_SIM_WORKERS', 'unset')}")
        print(f"measured wheels written: {n_made}")

        # Warm the contact tables (built once per geometry and cached, as in a running service).
        t = time.perf_counter()
        simulate(SimulationOptions(direction="trailing", wheels=1))
        simulate(SimulationOptions(direction="trailing", wheels=1, profiles=profiles))
        warm_s = time.perf_counter() - t

        stages = {}
        t_all = time.perf_counter()
        t = time.perf_counter()
        results = [process_file(p, keep_aligned=True) for p in sorted(folder.glob("*.mcap"))]
        stages["ingest"] = time.perf_counter() - t

        t = time.perf_counter()
        doc = crossing.assess_recordings(results, profiles, mc_wheels=args.mc)
        assess_s = time.perf_counter() - t
        stages["designed Monte Carlo"] = doc["timing_s"]["designed_simulation"]
        stages["worn Monte Carlo"] = doc["timing_s"]["worn_simulation"]
        stages["both Monte Carlos, wall"] = assess_s  # includes the comparator; the two run side by side
        t = time.perf_counter()
        page = report_page(doc)
        stages["report page"] = time.perf_counter() - t
        total = time.perf_counter() - t_all

        traffic = select_traffic([w for r in results for w in r.wheels])
        t = time.perf_counter()
        for i in range(args.baseline_runs):
            simulate(SimulationOptions(direction=traffic.direction, speed_kmh=traffic.speed_kmh_median, wheels=1,
                                       lateral_mm=float(i) * 0.3, profiles=profiles if i % 2 else None))
        per_wheel = (time.perf_counter() - t) / args.baseline_runs
        baseline = per_wheel * 2 * args.mc

    print(f"contact tables warmed in {warm_s:.1f} s (not counted)")
    for name, seconds in stages.items():
        print(f"  {name:24s} {seconds:7.2f} s")
    print(f"assessment total: {total:.1f} s for {doc['counts']['n_wheels_recorded']} recorded wheels "
          f"({doc['measured']['n_wheels']} used), 2 x {args.mc} simulated; target <= 60 s: "
          f"{'met' if total <= 60 else 'NOT met'} (ratio {total / 60:.2f} of the budget)")
    print(f"baseline, single-wheel simulations one by one: {per_wheel:.3f} s/wheel -> {baseline:.1f} s for "
          f"2 x {args.mc} wheels; assessment is {baseline / max(1e-9, total):.1f}x faster")
    print(f"stage {doc['stage']}, sources {[s['id'] for s in doc['damage_sources']]}, page {len(page) / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
