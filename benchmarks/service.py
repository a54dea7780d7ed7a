"""Service overhead: upload-to-wheels latency and sustained ingest throughput, next to ``shm ingest``.

    .venv/bin/python benchmarks/service.py [--files 40] [--clients 20] [--passages 1]
        [--database-url URL] [--dask tcp://127.0.0.1:58790] [--sqlite-synchronous FULL|NORMAL]

Writes ``--files`` one-passage recordings with ingest's synthesiser, then in
the same run measures:

* baseline: ``shm ingest FILE...`` on all files (one process, start-up
  included) and ``ingest.pipeline.process_file`` per file in this process;
* latency: one upload at a time to a real ``shm serve`` on loopback, from
  the first byte sent to ``GET /recordings/{id}/wheels`` answering with the
  wheels (median and max over ``--latency-runs`` files);
* throughput: ``--clients`` concurrent clients upload all other files; time
  until every ingest job is done.

The ratios are service time / ``shm ingest`` time on the same files.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import httpx  # noqa: E402

from tests.service.factories import (ADMIN_KEY, CROSSING_ID, DAY0_NS, HOUR_NS, auth, crossing_body,  # noqa: E402
                                     write_recording)
from tests.service.server import Server  # noqa: E402

API = "/api/v1"


def _wait_done(client: httpx.Client, recording_id: str, timeout_s: float = 300.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        status = client.get(f"{API}/recordings/{recording_id}").json()["status"]
        if status == "done":
            return
        if status == "failed":
            raise RuntimeError(f"recording {recording_id} failed")
        time.sleep(0.005)
    raise TimeoutError(recording_id)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--files", type=int, default=40)
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--passages", type=int, default=1, help="passages per file")
    parser.add_argument("--latency-runs", type=int, default=5)
    parser.add_argument("--database-url", default=None, help="default: SQLite in the temporary data folder")
    parser.add_argument("--dask", default=None, help="run jobs on this Dask scheduler")
    parser.add_argument("--sqlite-synchronous", choices=("FULL", "NORMAL"), default="FULL",
                        help="SHM_SQLITE_SYNCHRONOUS of the server (run both to see what FULL costs)")
    args = parser.parse_args()

    work = Path(tempfile.mkdtemp(prefix="shm-bench-"))
    files = [write_recording(work / f"r{i:03d}.mcap", start_ns=DAY0_NS + i * 2 * HOUR_NS, seed=i,
                             n_passages=args.passages) for i in range(args.files)]
    total_mb = sum(f.stat().st_size for f in files) / 1e6
    print(f"{len(files)} recordings, {args.passages} passage(s) each, {total_mb:.1f} MB in {work}")

    # Baseline 1: the shm ingest command on all files (one process, start-up included).
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "service", "ingest", "--json", *map(str, files)], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)
    cli_s = time.perf_counter() - started
    # Baseline 2: the pipeline in this process (no start-up).
    from ingest.pipeline import process_file

    process_file(files[0])  # warm imports and caches
    per_file = []
    for path in files:
        t0 = time.perf_counter()
        process_file(path)
        per_file.append(time.perf_counter() - t0)
    pipeline_s = sum(per_file)
    print(f"shm ingest (all files, one process):      {cli_s:8.3f} s  ({len(files) / cli_s:7.1f} files/s)")
    print(f"process_file in-process (sum over files): {pipeline_s:8.3f} s  "
          f"(median {statistics.median(per_file) * 1000:.1f} ms/file)")

    env = {"SHM_DATA_DIR": str(work / "data"), "SHM_ADMIN_KEY": ADMIN_KEY, "SHM_LOG_LEVEL": "WARNING",
           "SHM_SQLITE_SYNCHRONOUS": args.sqlite_synchronous}
    if args.database_url:
        env["SHM_DATABASE_URL"] = args.database_url
    if args.dask:
        env["SHM_DASK_SCHEDULER"] = args.dask
    server = Server(env, log_path=work / "server.log").start()
    try:
        headers = auth(ADMIN_KEY)
        with httpx.Client(base_url=server.url, headers=headers, timeout=300) as client:
            client.post(f"{API}/crossings", json=crossing_body()).raise_for_status()
            latencies = []
            latency_files = files[: args.latency_runs]
            for path in latency_files:
                body = path.read_bytes()
                t0 = time.perf_counter()
                answer = client.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body)
                answer.raise_for_status()
                rid = answer.json()["id"]
                _wait_done(client, rid)
                wheels = client.get(f"{API}/recordings/{rid}/wheels").json()
                latencies.append(time.perf_counter() - t0)
                assert wheels["passages"], "wheels are served"
            median_latency = statistics.median(latencies)
            median_pipeline = statistics.median(per_file[: args.latency_runs])
            print(f"upload-to-wheels latency, one passage:    median {median_latency * 1000:7.1f} ms, "
                  f"max {max(latencies) * 1000:7.1f} ms  (process_file {median_pipeline * 1000:.1f} ms: "
                  f"ratio {median_latency / median_pipeline:.1f}x)")

        rest = files[args.latency_runs:]

        def upload(path: Path) -> str:
            with httpx.Client(base_url=server.url, headers=headers, timeout=300) as own:
                answer = own.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=path.read_bytes())
                answer.raise_for_status()
                return answer.json()["id"]

        t0 = time.perf_counter()
        with ThreadPoolExecutor(max_workers=args.clients) as pool:
            ids = list(pool.map(upload, rest))
        uploaded_s = time.perf_counter() - t0
        with httpx.Client(base_url=server.url, headers=headers, timeout=300) as client:
            for rid in ids:
                _wait_done(client, rid)
        throughput_s = time.perf_counter() - t0
        rest_pipeline_s = sum(per_file[args.latency_runs:])
        rest_mb = sum(p.stat().st_size for p in rest) / 1e6
        cli_rest_s = cli_s * len(rest) / len(files)
        print(f"service, {args.clients} concurrent clients, {len(rest)} files: all stored in {uploaded_s:.3f} s, "
              f"all ingested in {throughput_s:.3f} s ({len(rest) / throughput_s:.1f} files/s, "
              f"{rest_mb / throughput_s:.1f} MB/s)")
        print(f"overhead ratio vs shm ingest (same files, pro rata): {throughput_s / cli_rest_s:.2f}x; "
              f"vs process_file alone: {throughput_s / rest_pipeline_s:.2f}x")
        health = httpx.get(f"{server.url}{API}/health", headers=auth(ADMIN_KEY)).json()
        print(f"(database {health['database_dialect']}, executor {health['executor']})")
    finally:
        server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
