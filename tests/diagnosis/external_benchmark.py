"""``benchmarks/diagnosis_external.py`` as a module (its verdict, recovery rules and even/odd split), loaded by
path: benchmarks/ on sys.path would shadow the service package with benchmarks/service.py."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXTERNAL = ROOT.parent / "shared" / "data" / "external"

_spec = importlib.util.spec_from_file_location("diagnosis_external", ROOT / "benchmarks" / "diagnosis_external.py")
benchmark = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(benchmark)
