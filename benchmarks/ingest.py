"""Ingest throughput and peak memory against the generic decoder (issue 2 "Performance", issue 21).

    python benchmarks/ingest.py [--passages 150] [--hours 24] [--compression zstd] [--block-size 500] [--profile]

Generates (once, in benchmarks/out/) a 24-hour-like recording: N passages
(150 is about 750 s of signal at 10 kHz) spread over --hours, each a
triggered window written with the project's own writer (ingest.writer) in
blocks of --block-size samples, then measures, each in a fresh
single-threaded process with start-up and imports excluded from the time:

* decompress: every chunk read and decompressed, nothing else (the share of
          the work both readers must pay);
* naive:  every message through the generic mcap protobuf decoder
          (mcap_protobuf.DecoderFactory) and np.array per field, no processing;
* full:   ingest.pipeline.process_file (validation, pulse detection, wheels,
          impacts, contact classes) + ingest.indicators.compute_indicators.

Prints signal seconds / CPU seconds of the work ("x real time on one core";
CPU time, because the machine is shared and wall time depends on the load;
wall time is printed too; the best of --repeat runs, the three kinds run in
turn so that a load spike weighs on each alike), the ratio full/naive against
the targets (2000 x real time, goal 3000 x; 2 x the generic decoder; peak
under 100 MB), and peak resident memory (VmHWM) of each process and its
increase over the process after imports. Run with --passages 600 to see
memory stay flat with a file four times larger. --profile also prints the
full ingest's cProfile (functions by their own time).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"
ONE_CORE_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def rss_mb() -> float:
    """Peak resident memory of this process (MB): VmHWM on Linux (ru_maxrss can
    carry the parent's peak over fork + exec), ru_maxrss elsewhere."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def generate(path: Path, n_passages: int, compression: str, block_size: int = 500, hours: float = 24.0) -> dict:
    """Write the benchmark file passage by passage (bounded memory); returns its facts."""
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from ingest import schema as sch
    from ingest.synthetic import ImpactSpec, PassageSpec, default_installation, make_recording, train_axle_positions_m
    from ingest.writer import EsahmWriter

    inst = default_installation()
    rng = np.random.default_rng(2026)
    t0 = 1_793_599_272_100_000_000
    signal_s = 0.0
    n_wheels = 0
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        w = EsahmWriter(f, compression=compression)
        w.add_metadata(inst.to_metadata())
        start = t0
        for k in range(n_passages):
            axles = train_axle_positions_m(int(rng.integers(3, 7)))
            speed = float(rng.uniform(100.0, 160.0))
            impacts = [ImpactSpec(float(max(10.0, g)), float(x), float(lat))
                       for g, x, lat in zip(rng.normal(47.15, 17.65, len(axles)), rng.normal(0.235, 0.014, len(axles)),
                                            rng.normal(0.0, 10.0, len(axles)))]
            spec = PassageSpec(start, ("facing", "trailing")[k % 2], axles, speed, impacts,
                               pre_trigger_s=0.8, post_trigger_s=0.8)
            rec = make_recording(inst, [spec], seed=k)
            acc, ind = rec.blocks(block_size=block_size)
            for a, b in zip(acc, ind):
                w.add_block(sch.ACCELERATION_TOPIC, a[0], inst.sample_rate_hz, list(a[1:]))
                w.add_block(sch.INDUCTIVE_TOPIC, b[0], inst.sample_rate_hz, list(b[1:]))
            signal_s += len(rec.windows[0].z) / inst.sample_rate_hz
            n_wheels += len(axles)
            start += int(hours * 3600e9 / n_passages)  # the trains evenly over the day, as triggered windows
        w.finish()
    tmp.rename(path)
    facts = {"passages": n_passages, "wheels": n_wheels, "signal_s": signal_s, "bytes": path.stat().st_size,
             "compression": compression, "block_size": block_size, "hours": hours}
    path.with_suffix(".json").write_text(json.dumps(facts))
    return facts


def measure(kind: str, path: str) -> dict:
    sys.path.insert(0, str(ROOT))
    import numpy as np

    if kind == "naive":
        from mcap.reader import make_reader
        from mcap_protobuf.decoder import DecoderFactory

        def work():
            n = 0
            with open(path, "rb") as f:
                reader = make_reader(f, decoder_factories=[DecoderFactory()])
                for _schema, channel, _message, msg in reader.iter_decoded_messages():
                    if channel.topic == "/esahm/acceleration":
                        arrays = (np.array(msg.x), np.array(msg.y), np.array(msg.z))
                    else:
                        arrays = (np.array(msg.a), np.array(msg.b))
                    n += len(arrays[0])
            return {"samples": n}
    elif kind == "decompress":
        import struct

        import lz4.frame
        import zstandard

        def work():
            """Reading and decompressing every chunk, as both readers must: chunk
            records found by their lengths, read, decompressed, nothing else."""
            out = 0
            with open(path, "rb") as f:
                f.seek(8)
                while True:
                    head = f.read(9)
                    if len(head) < 9:
                        break
                    opcode, length = struct.unpack("<BQ", head)
                    if opcode == 0x02:  # footer
                        break
                    if opcode != 0x06:
                        f.seek(length, os.SEEK_CUR)
                        continue
                    body = memoryview(f.read(length))  # chunk: start, end, size, crc, compression, data
                    (comp_len,) = struct.unpack_from("<I", body, 28)
                    compression = bytes(body[32 : 32 + comp_len]).decode()
                    chunk = body[32 + comp_len + 8 :]
                    if compression == "zstd":
                        out += len(zstandard.ZstdDecompressor().decompress(chunk))
                    elif compression == "lz4":
                        out += len(lz4.frame.decompress(chunk))
                    else:
                        out += len(chunk)
            return {"uncompressed_bytes": out}
    else:  # full, or profile: the full ingest under cProfile
        from ingest.indicators import compute_indicators
        from ingest.pipeline import process_file

        def work():
            result = process_file(path)
            ind = compute_indicators(result.wheels)
            return {"wheels": len(result.wheels), "passages": len(result.passages), "n_wheels_regular": ind["n_wheels"]}

    before = rss_mb()
    # CPU time, not the default wall clock: on a shared machine the waits would land on whatever runs
    profile = cProfile.Profile(time.process_time) if kind == "profile" else None
    if profile is not None:
        profile.enable()
    start, cpu_start = time.perf_counter(), time.process_time()
    info = work()
    cpu = time.process_time() - cpu_start
    elapsed = time.perf_counter() - start
    if profile is not None:
        profile.disable()
        pstats.Stats(profile, stream=sys.stdout).sort_stats("tottime").print_stats(25)
    return {"kind": kind, "cpu_s": cpu, "wall_s": elapsed, "peak_rss_mb": rss_mb(), "rss_after_imports_mb": before, **info}


def run_child(kind: str, path: Path, core: int = 0) -> dict:
    """One measurement in a fresh process pinned to one core; what it printed
    before its result (the profile) is passed on."""
    env = dict(os.environ, **ONE_CORE_ENV)
    cmd = [sys.executable, __file__, "--measure", kind, str(path)]
    if sys.platform.startswith("linux"):
        cmd = ["taskset", "-c", str(core)] + cmd
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    *printed, result = done.stdout.strip().splitlines()
    if printed:
        print("\n".join(printed))
    return json.loads(result)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--passages", type=int, default=150)
    parser.add_argument("--hours", type=float, default=24.0, help="the span the passages are spread over")
    parser.add_argument("--compression", default="zstd", choices=["zstd", "lz4", "none"])
    # 500 samples (50 ms at 10 kHz): the file on which the naive baseline runs at about 1000 x real time on this
    # machine, the reference the issue states its target against (docs/ingest.md, "Performance": the sweep)
    parser.add_argument("--block-size", type=int, default=500,
                        help="samples per message (esahm/1 leaves it to the device) [500: 50 ms at 10 kHz]")
    parser.add_argument("--repeat", type=int, default=3, help="runs per kind; the best time is reported")
    parser.add_argument("--profile", action="store_true", help="also print the full ingest's cProfile")
    parser.add_argument("--core", type=int, default=0, help="the CPU the measurements are pinned to")
    parser.add_argument("--measure", nargs=2, metavar=("KIND", "FILE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(*args.measure)))
        return 0
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"bench_{args.passages}_{args.compression}_b{args.block_size}_{args.hours:g}h.mcap"
    if not path.exists():
        t = time.perf_counter()
        generate(path, args.passages, None if args.compression == "none" else args.compression, args.block_size,
                 args.hours)
        print(f"generated {path} in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    facts = json.loads(path.with_suffix(".json").read_text())
    print(f"file: {path.name}: {facts['passages']} passages, {facts['wheels']} wheels, "
          f"{facts['signal_s']:.1f} s of signal at 10 kHz, {facts['bytes'] / 1e6:.1f} MB ({facts['compression']}, "
          f"{facts['block_size']}-sample blocks, over {facts['hours']:g} h)")
    results = {}
    kinds = ("decompress", "naive", "full")
    # the kinds interleaved, so that the other users' load weighs on each alike
    all_runs = {kind: [] for kind in kinds}
    for _ in range(args.repeat):
        for kind in kinds:
            all_runs[kind].append(run_child(kind, path, args.core))
    for kind in kinds:
        runs = all_runs[kind]
        best = min(runs, key=lambda r: r["cpu_s"])
        best["peak_rss_mb"] = max(r["peak_rss_mb"] for r in runs)
        results[kind] = best
        rt = facts["signal_s"] / best["cpu_s"]
        print(f"{kind:10s}: {best['cpu_s']:.3f} s CPU ({best['wall_s']:.3f} s wall) = {rt:6.0f} x real time on one core   "
              f"peak RSS {best['peak_rss_mb']:.0f} MB (after imports {best['rss_after_imports_mb']:.0f} MB)")
    ratio = results["naive"]["cpu_s"] / results["full"]["cpu_s"]
    full_rt = facts["signal_s"] / results["full"]["cpu_s"]
    peak = results["full"]["peak_rss_mb"]
    print(f"full ingest / naive baseline speed: {ratio:.2f} x")
    for what, value, target, met in (
            ("full ingest, x real time", f"{full_rt:.0f}", ">= 2000 (goal 3000)", full_rt >= 2000),
            ("full ingest / generic decoder", f"{ratio:.2f}", ">= 2", ratio >= 2),
            ("full ingest peak RSS, MB", f"{peak:.0f}", "< 100", peak < 100)):
        print(f"  target {what}: {value} {target}: {'met' if met else 'NOT met'}")
    share = results["decompress"]["cpu_s"] / results["naive"]["cpu_s"]
    print(f"reading + decompressing the chunks alone (paid by both): {results['decompress']['cpu_s']:.3f} s CPU"
          f" = {share:.0%} of the naive baseline; 2 x naive leaves the full ingest "
          f"{results['naive']['cpu_s'] / 2 - results['decompress']['cpu_s']:.3f} s for everything else")
    print(f"full ingest found {results['full']['wheels']} wheels in {results['full']['passages']} passages (truth {facts['wheels']})")
    if args.profile:
        run_child("profile", path, args.core)
    return 0


if __name__ == "__main__":
    sys.exit(main())
