"""Contact-table build time (target: <= 2 s on one core for x every 5 mm over 4 m, y every 0.5 mm over ±10 mm).

Run: .venv/bin/python benchmarks/geometry.py [--repeat 3]

Prints the build time of the default table (801 x 41 wheel positions, two
parts) for the designed 1:9 crossing and the UK benchmark crossing, the time of
a cached lookup, and, as a baseline measured in the same run, the time of one
numpy pass over the same number of surface samples (a lower bound for any
implementation that touches every (x, lateral, y) triple once), with the ratio.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402


def _time(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    from sim.contact import build_contact_table
    from sim.contact.search import Y_STEP_MM
    from sim.geometry import designed_crossing, load_profiles
    from sim.profiles import DATA_DIR

    surfaces = {
        "designed 1:9 54E1": designed_crossing(),
        "UK 56E1 1:9.25 (148 slices)": load_profiles(DATA_DIR / "uk_56E1_R245_1in9.25_profiles.json"),
    }
    print(f"cpu count {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    for name, surface in surfaces.items():
        build = _time(lambda: build_contact_table(surface, cache=False), args.repeat)
        table = build_contact_table(surface)
        cached = _time(lambda: build_contact_table(surface), args.repeat)
        n_x, n_l = table.rise_mm.shape[1:]
        n_y = int(round(200 / Y_STEP_MM))
        z = np.random.default_rng(0).random((2, n_x, n_y), dtype=np.float32)
        baseline = _time(lambda: [np.argmax(z + np.float32(j), axis=2) for j in range(n_l)], args.repeat)
        print(f"{name}: table {n_x} x {n_l} positions, build {build:.3f} s (target <= 2 s), "
              f"cached lookup {cached * 1e3:.2f} ms, baseline pass {baseline:.3f} s, ratio {build / baseline:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
