"""Soak: concurrent clients upload recordings and read reports while the server is killed and restarted.

    .venv/bin/python benchmarks/soak.py [--duration-s 300] [--clients 20] [--kills 10] [--files 200]
        [--database-url URL]

Loopback only, bounded in count (``--files`` distinct recordings, written with
ingest's synthesiser) and in time (``--duration-s``). ``--clients`` threads take
files from a shared list and upload each until it is acknowledged (202, or 200
for bytes already stored: uploads are idempotent, so a retry after a lost
answer is safe); every third request of a client reads its crossing's report
instead. A killer sends the server SIGKILL ``--kills`` times, evenly over the
run (its job and validator processes with it) and starts it again on the same
port and data. At the end, with the server up, every acknowledged recording
must be stored once and ingested. Printed: uploads acknowledged, recordings
stored, ids lost or not acknowledged, 5xx count, p50/p95 latency of upload and
report (answered requests only), and the wall time of the calm drain.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import httpx  # noqa: E402

from tests.service.factories import ADMIN_KEY, CROSSING_ID, DAY0_NS, HOUR_NS, auth, crossing_body  # noqa: E402
from tests.service.factories import write_recording  # noqa: E402
from tests.service.server import Server  # noqa: E402

API = "/api/v1"


def _percentile(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


class Soak:
    def __init__(self, args: argparse.Namespace, work: Path):
        self.args = args
        self.files = [write_recording(work / f"s{i:04d}.mcap", start_ns=DAY0_NS + i * HOUR_NS, seed=1000 + i)
                      for i in range(args.files)]
        env = {"SHM_DATA_DIR": str(work / "data"), "SHM_ADMIN_KEY": ADMIN_KEY, "SHM_LOG_LEVEL": "WARNING",
               "SHM_JOB_POLL_S": "0.5"}
        if args.database_url:
            env["SHM_DATABASE_URL"] = args.database_url
        self.server = Server(env, log_path=work / "server.log")
        self.lock = threading.Lock()
        self.pending = list(range(len(self.files)))
        self.acknowledged: dict[int, str] = {}  # file index -> recording id
        self.upload_s: list[float] = []
        self.report_s: list[float] = []
        self.server_errors = 0
        self.stop = threading.Event()

    def _next_file(self) -> int | None:
        with self.lock:
            return self.pending.pop(0) if self.pending else None

    def client(self, seed: int) -> None:
        rng = random.Random(seed)
        headers = auth(ADMIN_KEY)
        n = 0
        with httpx.Client(base_url=self.server.url, headers=headers, timeout=60) as http:
            while not self.stop.is_set():
                n += 1
                try:
                    if n % 3 == 0:
                        t0 = time.perf_counter()
                        answer = http.get(f"{API}/crossings/{CROSSING_ID}/report")
                        if answer.status_code >= 500:
                            with self.lock:
                                self.server_errors += 1
                        elif answer.status_code < 300 or answer.status_code == 404:
                            self.report_s.append(time.perf_counter() - t0)
                        continue
                    index = self._next_file()
                    if index is None:
                        time.sleep(0.05)
                        continue
                    body = self.files[index].read_bytes()
                    while not self.stop.is_set():
                        try:
                            t0 = time.perf_counter()
                            answer = http.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body)
                        except httpx.TransportError:  # the server is down: the same file again
                            time.sleep(0.2 + rng.random() * 0.2)
                            continue
                        if answer.status_code in (200, 202):
                            self.upload_s.append(time.perf_counter() - t0)
                            with self.lock:
                                self.acknowledged[index] = answer.json()["id"]
                            break
                        if answer.status_code >= 500:
                            with self.lock:
                                self.server_errors += 1
                        time.sleep(0.2 + rng.random() * 0.2)  # 429, 503: try the same file later
                    else:
                        with self.lock:
                            self.pending.insert(0, index)
                except httpx.TransportError:
                    time.sleep(0.2)

    def killer(self) -> None:
        every = self.args.duration_s / (self.args.kills + 1)
        for _ in range(self.args.kills):
            if self.stop.wait(every):
                return
            for pid in self.server.kill():
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            self.server.start()

    def run(self) -> int:
        self.server.start()
        with httpx.Client(base_url=self.server.url, headers=auth(ADMIN_KEY), timeout=60) as http:
            http.post(f"{API}/crossings", json=crossing_body()).raise_for_status()
        threads = [threading.Thread(target=self.client, args=(i,)) for i in range(self.args.clients)]
        killer = threading.Thread(target=self.killer)
        started = time.monotonic()
        for thread in (*threads, killer):
            thread.start()
        self.stop.wait(self.args.duration_s)
        self.stop.set()
        for thread in (*threads, killer):
            thread.join()
        soak_s = time.monotonic() - started
        drain_started = time.monotonic()
        stored, not_done = self._drain()
        drain_s = time.monotonic() - drain_started
        self.server.stop()
        acked = set(self.acknowledged.values())
        lost = acked - stored
        unacked = stored - acked  # stored, but its upload's answer never reached the client
        print(f"soak {soak_s:.0f} s, {self.args.clients} clients, {self.args.kills} SIGKILLs, "
              f"database {'PostgreSQL' if self.args.database_url else 'SQLite'}")
        print(f"uploads acknowledged: {len(acked)} of {len(self.files)} files; recordings stored: {len(stored)}; "
              f"acknowledged but not stored: {len(lost)}; stored but never acknowledged: {len(unacked)}")
        print(f"5xx answers: {self.server_errors}; recordings not ingested after the drain: {not_done} "
              f"(drain {drain_s:.1f} s)")
        print(f"upload latency p50 {_percentile(self.upload_s, 0.5) * 1000:.0f} ms, "
              f"p95 {_percentile(self.upload_s, 0.95) * 1000:.0f} ms ({len(self.upload_s)} answered)")
        print(f"report latency p50 {_percentile(self.report_s, 0.5) * 1000:.0f} ms, "
              f"p95 {_percentile(self.report_s, 0.95) * 1000:.0f} ms ({len(self.report_s)} answered)")
        return 0 if not lost and not self.server_errors and not not_done else 1

    def _drain(self, timeout_s: float = 600.0) -> tuple[set[str], int]:
        """The stored recordings' ids, once every one is done or failed (or the timeout passed)."""
        deadline = time.monotonic() + timeout_s
        with httpx.Client(base_url=self.server.url, headers=auth(ADMIN_KEY), timeout=60) as http:
            while True:
                items, cursor = [], None
                while True:
                    params = {"limit": 1000, **({"cursor": cursor} if cursor else {})}
                    page = http.get(f"{API}/crossings/{CROSSING_ID}/recordings", params=params).json()
                    items += page["items"]
                    cursor = page["next"]
                    if cursor is None:
                        break
                not_done = sum(item["status"] not in ("done", "failed") for item in items)
                if not not_done or time.monotonic() > deadline:
                    return {item["id"] for item in items}, not_done
                time.sleep(0.5)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration-s", type=float, default=300.0)
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--kills", type=int, default=10)
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--database-url", default=None, help="default: SQLite in the temporary data folder")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="shm-soak-"))
    return Soak(args, work).run()


if __name__ == "__main__":
    sys.exit(main())
