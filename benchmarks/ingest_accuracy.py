"""Accuracy of ingest against synthetic truth, per speed and direction.

    .venv/bin/python benchmarks/ingest_accuracy.py

Each case: 5 passages of a 4-car train (16 axles), impacts drawn around the
seed 000 statistics (47.15 +- 17.65 g, section 3.2; locations around 0.235 m),
default synthetic noise (accelerometer 0.1 g, inductive 0.02 V). Prints the
largest error over all wheels: speed (%), impact time (us), impact location
(mm), peak (%), and the wheel count found / true.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ingest.pipeline import process_file  # noqa: E402
from ingest.synthetic import ImpactSpec, PassageSpec, default_installation, make_recording, train_axle_positions_m  # noqa: E402

T0 = 1_793_599_272_100_000_000


def case(speed_kmh: float, direction: str, seed: int) -> dict:
    inst = default_installation()
    rng = np.random.default_rng(seed)
    axles = train_axle_positions_m(4)
    passages = []
    for k in range(5):
        impacts = [ImpactSpec(float(max(10.0, g)), float(x), float(lat)) for g, x, lat in
                   zip(rng.normal(47.15, 17.65, len(axles)), rng.normal(0.235, 0.014, len(axles)), rng.normal(0, 5, len(axles)))]
        passages.append(PassageSpec(T0 + k * 60_000_000_000, direction, axles, speed_kmh, impacts))
    rec = make_recording(inst, passages, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        result = process_file(rec.write(Path(tmp) / "r.mcap"))
    found = [w for p in result.passages for w in p.wheels]
    truth = rec.wheels
    pairs = list(zip(found, truth))
    return {
        "count": f"{len(found)}/{len(truth)}",
        "speed_pct": max(abs(w.speed_kmh - t.speed_kmh) / t.speed_kmh * 100 for w, t in pairs),
        "time_us": max(abs(w.time_ns - t.impact_time_ns) / 1e3 for w, t in pairs),
        "x_mm": max(abs(w.x_m - t.impact_x_m) * 1e3 for w, t in pairs),
        "peak_pct": max(abs(w.impact_g - t.impact_g) / t.impact_g * 100 for w, t in pairs),
    }


def main() -> int:
    print("| speed km/h | direction | wheels found/true | max speed error % | max impact time error us | max location error mm | max peak error % |")
    print("|---|---|---|---|---|---|---|")
    for speed in (40.0, 80.0, 140.0, 160.0):
        for direction in ("facing", "trailing"):
            r = case(speed, direction, seed=int(speed) + (direction == "trailing"))
            print(f"| {speed:.0f} | {direction} | {r['count']} | {r['speed_pct']:.4f} | {r['time_us']:.1f} | {r['x_mm']:.2f} | {r['peak_pct']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
