"""Soak: concurrent clients upload recordings and read reports while the server is killed and restarted.

    .venv/bin/python benchmarks/soak.py [--duration-s 300] [--clients 20] [--kills 10] [--files 200]
        [--ratio-files 40] [--database-url URL]
    .venv/bin/python benchmarks/soak.py --short    # 60 s, 2 SIGKILLs, 60 files (each flag given wins)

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

Then, after the drain, on the same server and data and with no kill (the
un-killed phase), the upload-to-wheels ratio: ``--clients`` clients upload
``--ratio-files`` further distinct recordings at once, timed from the first
byte sent until every one of them is ``done`` (its wheels are served; checked
after the clock stops), and then ``shm ingest FILE...`` is timed on the same
files (one process, start-up included, as ``benchmarks/service.py``'s
baseline). The ratio is API time / ``shm ingest`` time (issue 20: at most 2x,
goal 1.2x); beside it, API time / the sum of ``process_file`` on the files in
this process (no start-up). Before the phase the soak waits until no job is
queued or running (its report reads queue assessment jobs), so the ratio is
upload and ingest alone. The ratios are printed; they do not change the exit
status, which is about losses, 5xx answers and unfinished ingests.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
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
        # distinct from the soak's files (seed and start), so their uploads are new recordings to ingest
        self.ratio_files = [write_recording(work / f"r{i:04d}.mcap", start_ns=DAY0_NS + (args.files + i) * HOUR_NS,
                                            seed=500_000 + i) for i in range(args.ratio_files)]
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
        try:
            ratio = self._ratio() if self.ratio_files else None
        finally:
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
        if ratio is not None:
            api_s, cli_s, pipeline_s = ratio
            verdict = ("goal met" if api_s / cli_s <= 1.2 else "target met" if api_s / cli_s <= 2.0
                       else "target not met")
            print(f"then {self.quiet_s:.1f} s until no job was queued or running (the report reads' "
                  f"{self.assessments} assessment jobs)")
            print(f"upload-to-wheels, un-killed phase after the drain, {len(self.ratio_files)} new files from "
                  f"{self.args.clients} clients: API {api_s:.2f} s, shm ingest on the same files {cli_s:.2f} s "
                  f"(one process, start-up included): ratio {api_s / cli_s:.2f}x (target <= 2x, goal 1.2x: {verdict}); "
                  f"process_file in this process {pipeline_s:.2f} s: ratio {api_s / pipeline_s:.2f}x")
        return 0 if not lost and not self.server_errors and not not_done else 1

    def _ratio(self) -> tuple[float, float, float]:
        """Seconds from the first byte of ``ratio_files``' uploads until all are done, of ``shm ingest`` on them,
        and of ``process_file`` on them in this process."""
        headers = auth(ADMIN_KEY)
        bodies = [path.read_bytes() for path in self.ratio_files]  # read before the clock starts, as shm ingest's files

        def upload(body: bytes) -> str:
            with httpx.Client(base_url=self.server.url, headers=headers, timeout=300) as own:
                answer = own.post(f"{API}/crossings/{CROSSING_ID}/recordings", content=body)
                if answer.status_code != 202:  # a new file must be a new recording, and no kill happens now
                    raise RuntimeError(f"ratio phase upload answered {answer.status_code}: {answer.text[:200]}")
                return answer.json()["id"]

        # The soak's report reads queued assessment jobs (each new recording is new inputs); waiting for them
        # keeps the ratio about upload and ingest, not about ingest jobs queued behind assessments.
        with httpx.Client(base_url=self.server.url, headers=headers, timeout=300) as http:
            waited = time.monotonic()
            while any(http.get(f"{API}/jobs", params={"status": status, "limit": 1}).json()
                      for status in ("queued", "running")):
                if time.monotonic() - waited > 900:
                    raise TimeoutError("ratio phase: jobs still queued or running after 900 s")
                time.sleep(0.5)
            self.quiet_s = time.monotonic() - waited
            self.assessments = len(http.get(f"{API}/jobs", params={"kind": "assessment", "limit": 1000}).json())
        started = time.perf_counter()
        with ThreadPoolExecutor(max_workers=self.args.clients) as pool:
            ids = set(pool.map(upload, bodies))
        with httpx.Client(base_url=self.server.url, headers=headers, timeout=300) as http:
            deadline = time.monotonic() + 600
            while True:
                status = {item["id"]: item["status"] for item in self._recordings(http) if item["id"] in ids}
                if all(status.get(i) in ("done", "failed") for i in ids):
                    break
                if time.monotonic() > deadline:
                    raise TimeoutError(f"ratio phase: {sum(s != 'done' for s in status.values())} files not ingested")
                time.sleep(0.02)  # one list request per poll: the polling's own load stays small
            api_s = time.perf_counter() - started
            failed = [i for i in ids if status[i] != "done"]
            if failed:
                raise RuntimeError(f"ratio phase: {len(failed)} recordings failed to ingest")
            for recording_id in ids:  # done means the wheels are served: check it, off the clock
                if not http.get(f"{API}/recordings/{recording_id}/wheels").json()["passages"]:
                    raise RuntimeError(f"ratio phase: recording {recording_id} is done but serves no wheels")
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "service", "ingest", "--json", *map(str, self.ratio_files)], cwd=ROOT,
                       check=True, stdout=subprocess.DEVNULL)
        cli_s = time.perf_counter() - started
        # shm ingest's time includes its interpreter's start-up, which a few files do not outweigh: the sum of
        # process_file in this (warm) process is printed beside it, the ingest work alone
        from ingest.pipeline import process_file

        process_file(self.ratio_files[0])
        started = time.perf_counter()
        for path in self.ratio_files:
            process_file(path)
        return api_s, cli_s, time.perf_counter() - started

    @staticmethod
    def _recordings(http: httpx.Client) -> list[dict]:
        items, cursor = [], None
        while True:
            params = {"limit": 1000, **({"cursor": cursor} if cursor else {})}
            page = http.get(f"{API}/crossings/{CROSSING_ID}/recordings", params=params).json()
            items += page["items"]
            cursor = page["next"]
            if cursor is None:
                return items

    def _drain(self, timeout_s: float = 600.0) -> tuple[set[str], int]:
        """The stored recordings' ids, once every one is done or failed (or the timeout passed)."""
        deadline = time.monotonic() + timeout_s
        with httpx.Client(base_url=self.server.url, headers=auth(ADMIN_KEY), timeout=60) as http:
            while True:
                items = self._recordings(http)
                not_done = sum(item["status"] not in ("done", "failed") for item in items)
                if not not_done or time.monotonic() > deadline:
                    return {item["id"] for item in items}, not_done
                time.sleep(0.5)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration-s", type=float, default=None, help="default 300 (--short: 60)")
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--kills", type=int, default=None, help="default 10 (--short: 2)")
    parser.add_argument("--files", type=int, default=None, help="default 200 (--short: 60)")
    parser.add_argument("--ratio-files", type=int, default=40,
                        help="files of the un-killed upload-to-wheels phase against shm ingest (0: none)")
    parser.add_argument("--short", action="store_true", help="a short soak: 60 s, 2 SIGKILLs, 60 files")
    parser.add_argument("--database-url", default=None, help="default: SQLite in the temporary data folder")
    args = parser.parse_args()
    # the short soak keeps the proportions of the full one (a kill every ~20-27 s, files enough for the clients)
    for name, full, short in (("duration_s", 300.0, 60.0), ("kills", 10, 2), ("files", 200, 60)):
        if getattr(args, name) is None:
            setattr(args, name, short if args.short else full)
    work = Path(tempfile.mkdtemp(prefix="shm-soak-"))
    return Soak(args, work).run()


if __name__ == "__main__":
    sys.exit(main())
