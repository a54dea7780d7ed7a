"""Instructions one full ingest executes, counted by valgrind's callgrind (issue 21).

    python benchmarks/ingest_instructions.py [--passages 20] [--root DIR]

CPU time on a machine shared with other engineers varies by 10-30 % from run
to run, more than most single changes to the reader are worth; the number of
instructions executed does not depend on the load. This script generates (once,
in benchmarks/out/, with benchmarks/ingest.py's generator) a 24-hour-like file
of --passages passages, runs ``process_file`` + ``compute_indicators`` on it
under callgrind once and three times in fresh processes, and prints the
difference per ingest (the start-up, imports and first-call set-up cancel out),
with the share of zstd's own functions. ``--root`` measures the ``ingest`` of
another checkout (``git worktree add ../before COMMIT``) on the same file.
Needs ``valgrind`` (Debian package valgrind); about a minute per run.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"
CHILD = """
import sys
sys.path.insert(0, sys.argv[1])
from ingest.indicators import compute_indicators
from ingest.pipeline import process_file
for _ in range(int(sys.argv[3])):
    compute_indicators(process_file(sys.argv[2]).wheels)
"""


def _benchmark_module():
    spec = importlib.util.spec_from_file_location("ingest_benchmark", ROOT / "benchmarks" / "ingest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def instructions(root: Path, path: Path, runs: int, workdir: Path) -> tuple[int, int]:
    """(all instructions, those in zstd's source) of a process that ingests ``path`` ``runs`` times."""
    out = workdir / f"callgrind.{runs}"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-c", CHILD,
                    str(root), str(path), str(runs)], check=True, capture_output=True)
    report = subprocess.run(["callgrind_annotate", str(out)], check=True, capture_output=True, text=True).stdout
    total = int(re.search(r"([\d,]+) \(100\.0%\)\s+PROGRAM TOTALS", report).group(1).replace(",", ""))
    zstd = sum(int(m.group(1).replace(",", "")) for m in re.finditer(r"^\s*([\d,]+) \([\s\d.]+%\)\s+\S*zstd\.c:", report, re.M))
    return total, zstd


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--passages", type=int, default=20)
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout whose ingest package is measured")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"bench_{args.passages}_zstd_b500_24h.mcap"
    if not path.exists():
        _benchmark_module().generate(path, args.passages, "zstd", 500, 24.0)
    with tempfile.TemporaryDirectory() as tmp:
        once, zstd_once = instructions(args.root.resolve(), path, 1, Path(tmp))
        thrice, zstd_thrice = instructions(args.root.resolve(), path, 3, Path(tmp))
    per_ingest = (thrice - once) / 2
    zstd = (zstd_thrice - zstd_once) / 2
    print(f"{args.root.resolve().name}: {path.name}: {per_ingest / 1e6:.1f} M instructions per ingest, "
          f"of which zstd {zstd / 1e6:.1f} M ({zstd / per_ingest:.0%})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
