"""Make ``sample_data/``: esahm/1 recordings of two instrumented 1:9 crossings, made by the simulator.

    .venv/bin/python sample_data/make_sample_data.py [--out sample_data] [--days 4] [--trains-per-day 3]

* ``healthy/`` crossing XO-0101-R, passed facing, designed geometry.
* ``worn/`` crossing XO-0142-L, passed trailing (seed 000 section 4), worn and
  deformed nose and wing rails (wear on both in 0.18-0.27 m, on the wing also
  0.00-0.18 m, as seed 000 Fig. 24 describes), with its measured profiles
  ``worn/profiles.json`` (crossing-profiles/1). The wear grows a little over
  the days (``WEAR_GROWTH``), the profiles are measured on the last day.

Each train is VIRM-like (4 cars, bogie wheelbase 2.5 m, bogie centres
19.5 m), at a speed drawn from 125-145 km/h; each wheel has its own lateral
offset (the parameter set's spread) and static load (+/- 8 %, in 5 % steps so
the simulator builds few cases). The sensor signal of a whole train comes
from :func:`sim.simulation.simulate_train_passage`; the lateral channel,
which the simulator does not model, is a per-wheel fraction of the vertical
response (regular contacts) or larger than it (flange contacts, a share of
the wheels, with a higher vertical impact, seed 000 Fig. 13). Sensor noise
is added and every channel is quantised (``ACC_STEP_MS2``, ``INDUCTIVE_STEP_V``). ``truth.json`` records every drawn parameter. The recordings go
through :mod:`ingest.synthetic` (inductive pulses, windows) and
:mod:`ingest.writer`.

This is the one place (with the tests) where ``ingest`` and ``sim`` are
composed directly (docs/architecture.md).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from ingest.model import G0_M_PER_S2  # noqa: E402
from ingest.synthetic import AccelerationSeries, PassageSpec, default_installation, make_recording  # noqa: E402
from ingest.synthetic import train_axle_positions_m  # noqa: E402

START = dt.datetime(2026, 11, 2, 6, 0, tzinfo=dt.timezone.utc)
SPEED_KMH = (125.0, 145.0)
LOAD_STD = 0.08  # wheel-to-wheel static load spread (fraction)
LOAD_STEP = 0.05  # load factors rounded to this step: the simulator builds one case per distinct value
NOISE_G = 0.4  # accelerometer noise, standard deviation (g)
# Quantisation steps: binary fractions so the float32 samples compress. The acceleration step, 0.051 g,
# is that of a 14-bit converter over +/- 500 g (0.061 g), 0.1 % of a 50 g impact.
ACC_STEP_MS2 = 2.0**-1
INDUCTIVE_STEP_V = 2.0**-7
INDUCTIVE_NOISE_V = 0.01
LATERAL_REGULAR = (0.05, 0.35)  # |a_y| / |a_z| of regular contacts (uniform)
FLANGE_SHARE = {"healthy": 0.10, "worn": 0.15}  # share of flange contacts
FLANGE_VERTICAL_GAIN = (1.3, 2.5)  # flange contacts hit harder (seed 000 section 3.2: up to 10x)
PROFILE_STEP_MM = 1.0  # point spacing of the measured profiles
WEAR_MM = {"nose_mm": 1.0, "wing_mm": 0.7}  # peak wear depth on the last day
WEAR_GROWTH = (0.95, 1.0)  # wear depth, first to last day, as a fraction of WEAR_MM
CROSSINGS = {
    "healthy": {"crossing_id": "XO-0101-R", "direction": "facing", "worn": False},
    "worn": {"crossing_id": "XO-0142-L", "direction": "trailing", "worn": True},
}


def _smooth_step(x, a, b):
    t = np.clip((x - a) / (b - a), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def wear_depth_mm(x_m, part: str, scale: float = 1.0):
    """Wear depth (mm) along x: plateau 0.18-0.27 m on both rails, on the wing from 0.00 m (seed 000 Fig. 24)."""
    x = np.asarray(x_m, dtype=float)
    if part == "nose":
        shape = _smooth_step(x, 0.10, 0.18) * (1 - _smooth_step(x, 0.27, 0.36))
        return scale * WEAR_MM["nose_mm"] * shape
    shape = (0.5 + 0.5 * _smooth_step(x, 0.12, 0.18)) * _smooth_step(x, -0.10, 0.0) * (1 - _smooth_step(x, 0.27, 0.36))
    return scale * WEAR_MM["wing_mm"] * shape


def _measured_section(x_m: float) -> bool:
    """Sections a survey takes: every 0.02 m over the crossing panel (-0.6 to 1.2 m), every 0.5 m beyond."""
    step = 0.02 if -0.6 - 1e-9 <= x_m <= 1.2 + 1e-9 else 0.5
    return abs(x_m / step - round(x_m / step)) < 1e-6


def worn_surface(angle: str, rail: str, scale: float, crossing_id: str, measured_at: str):
    """The designed surface with the running tops of nose and wing worn down by ``wear_depth_mm``."""
    from sim.geometry import designed_crossing
    from sim.geometry.surface import CrossingSurface, Section

    designed = designed_crossing(angle, rail)
    sections = []
    for s, ranges in zip(designed.sections, designed.part_ranges):
        if not _measured_section(s.x_m):
            continue
        z = np.array(s.z_mm, dtype=float)
        for part, (i0, i1) in ranges.items():
            depth = float(wear_depth_mm(s.x_m, part, scale))
            if depth <= 0:
                continue
            seg = slice(i0, i1 + 1)
            top = z[seg].max()
            # Wear takes the running top: full depth within 4 mm of the top, none 12 mm below it.
            weight = 1 - _smooth_step(top - z[seg], 4.0, 12.0)
            z[seg] = z[seg] - depth * weight
        # A profile gauge's resolution: a point every PROFILE_STEP_MM across the section.
        y = np.array(s.y_mm, dtype=float)
        y_grid = np.append(np.arange(y[0], y[-1], PROFILE_STEP_MM), y[-1])
        sections.append(Section(x_m=s.x_m, y_mm=y_grid, z_mm=np.interp(y_grid, y, z)))
    return CrossingSurface(sections=sections, crossing_id=crossing_id, kind="measured", measured_at=measured_at,
                           source="sample_data/make_sample_data.py")


def _load_factors(rng, n):
    raw = rng.normal(1.0, LOAD_STD, n)
    return np.round(raw / LOAD_STEP) * LOAD_STEP


def make_passage(rng, installation, direction, start_ns, profiles, lateral_std_mm, flange_share):
    """One train: simulated sensor signal + synthetic lateral channel -> PassageSpec and its truth."""
    from sim.simulation import SimulationOptions, simulate_train_passage

    axles = train_axle_positions_m(4, car_length_m=27.0, bogie_centres_m=19.5, wheelbase_m=2.5)
    n = len(axles)
    speed = float(rng.uniform(*SPEED_KMH))
    lateral = rng.normal(0.0, lateral_std_mm, n)
    loads = _load_factors(rng, n)
    options = SimulationOptions(angle=installation.crossing_angle, rail=installation.rail_profile, direction=direction,
                                speed_kmh=speed, profiles=profiles)
    time_s, z_g, wheel_t_s = simulate_train_passage(options, axles, lateral_mm=lateral, load_factors=loads)
    y_g = np.zeros_like(z_g)
    v = speed / 3.6
    flange = rng.random(n) < flange_share
    contact = []
    for k in range(n):
        # Samples while wheel k is in the crossing zone (x in [-0.5, 1.0] m) and its response rings down.
        if direction == "facing":
            t0, t1 = wheel_t_s[k] - 0.5 / v, wheel_t_s[k] + 1.0 / v
        else:
            t0, t1 = wheel_t_s[k] - 1.0 / v, wheel_t_s[k] + 0.5 / v
        sl = slice(max(0, int(t0 * 1e4)), min(len(z_g), int((t1 + 0.02) * 1e4)))
        if flange[k]:
            gain = rng.uniform(*FLANGE_VERTICAL_GAIN)
            z_g[sl] *= gain
            sign = 1.0 if rng.random() < 0.5 else -1.0  # flange-nose (+) or flange-wing (-)
            y_g[sl] = sign * rng.uniform(1.2, 2.0) * np.abs(z_g[sl])
            contact.append("flange_nose" if sign > 0 else "flange_wing")
        else:
            y_g[sl] = rng.uniform(*LATERAL_REGULAR) * z_g[sl] * (1 if rng.random() < 0.5 else -1)
            contact.append("regular")
    z_g = z_g + rng.normal(0.0, NOISE_G, len(z_g))
    y_g = y_g + rng.normal(0.0, NOISE_G, len(y_g))
    first_ns = start_ns - int(round(wheel_t_s[0] * 1e9))
    series = AccelerationSeries(first_sample_time_ns=first_ns, z_ms2=z_g * G0_M_PER_S2, y_ms2=y_g * G0_M_PER_S2)
    spec = PassageSpec(start_time_ns=start_ns, direction=direction, axle_positions_m=axles, speed_kmh=speed,
                       impacts=None, acceleration=series)
    truth = {"start_time_ns": start_ns, "speed_kmh": speed,
             "lateral_mm": np.round(lateral, 3).tolist(), "load_factors": np.round(loads, 3).tolist(), "contact": contact}
    return spec, truth


def make_crossing(name: str, out: Path, days: int, trains_per_day: int, seed: int) -> dict:
    from sim.simulation import SimulationOptions, build_case

    cfg = CROSSINGS[name]
    rng = np.random.default_rng([seed, list(CROSSINGS).index(name)])
    installation = default_installation(crossing_id=cfg["crossing_id"])
    folder = out / name
    folder.mkdir(parents=True, exist_ok=True)
    lateral_std_mm = build_case(SimulationOptions(direction=cfg["direction"])).lateral_std_mm
    truth = {"crossing_id": cfg["crossing_id"], "direction": cfg["direction"], "worn": cfg["worn"],
             "lateral_std_mm": lateral_std_mm, "days": []}
    for day in range(days):
        date = START + dt.timedelta(days=day)
        profiles = None
        scale = None
        if cfg["worn"]:
            scale = WEAR_GROWTH[0] + (WEAR_GROWTH[1] - WEAR_GROWTH[0]) * (day / max(1, days - 1))
            surface = worn_surface(installation.crossing_angle, installation.rail_profile, scale,
                                   cfg["crossing_id"], date.strftime("%Y-%m-%dT%H:%M:%SZ"))
            profiles = surface.to_profiles_document(cfg["crossing_id"])
            if day == days - 1:
                profiles_doc = surface.to_profiles_document(cfg["crossing_id"], measured_at=(date + dt.timedelta(hours=15)).strftime("%Y-%m-%dT%H:%M:%SZ"))
                (folder / "profiles.json").write_text(json.dumps(profiles_doc), encoding="utf-8")
        specs, passages = [], []
        for k in range(trains_per_day):
            start = date + dt.timedelta(hours=3.5 * k, minutes=float(rng.uniform(0, 20)))
            start_ns = int(start.timestamp()) * 10**9
            spec, t = make_passage(rng, installation, cfg["direction"], start_ns, profiles, lateral_std_mm,
                                   FLANGE_SHARE[name])
            t["start_time"] = start.isoformat()
            specs.append(spec)
            passages.append(t)
        rec = make_recording(installation, specs, noise_g=NOISE_G, inductive_noise_v=INDUCTIVE_NOISE_V,
                             seed=int(rng.integers(1 << 31)))
        for w in rec.windows:
            for channel, step in (("x", ACC_STEP_MS2), ("y", ACC_STEP_MS2), ("z", ACC_STEP_MS2),
                                  ("a", INDUCTIVE_STEP_V), ("b", INDUCTIVE_STEP_V)):
                setattr(w, channel, (np.round(getattr(w, channel) / step) * step).astype(np.float32))
        path = folder / f"{cfg['crossing_id']}_{date:%Y-%m-%d}.mcap"
        rec.write(path)
        truth["days"].append({"day": f"{date:%Y-%m-%d}", "file": path.name, "wear_scale": scale, "passages": passages})
        print(f"{path.relative_to(out.parent) if out.parent in path.parents else path}: {len(specs)} trains, "
              f"{path.stat().st_size / 1e6:.2f} MB", file=sys.stderr)
    return truth


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--days", type=int, default=4)
    parser.add_argument("--trains-per-day", type=int, default=3)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--only", choices=sorted(CROSSINGS), help="make one crossing only")
    args = parser.parse_args(argv)
    truth = {"generator": "sample_data/make_sample_data.py", "seed": args.seed,
             "wear_mm": WEAR_MM, "wear_growth": WEAR_GROWTH, "noise_g": NOISE_G, "load_std": LOAD_STD,
             "flange_share": FLANGE_SHARE, "crossings": {}}
    for name in ([args.only] if args.only else list(CROSSINGS)):
        truth["crossings"][name] = make_crossing(name, args.out, args.days, args.trains_per_day, args.seed)
    (args.out / "truth.json").write_text(json.dumps(truth, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
