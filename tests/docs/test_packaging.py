"""pyproject.toml: each distribution listed once, lower bounds only (one documented exception), and no module of
the installed package imports a distribution that only the test extra provides."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("ingest", "sim", "service", "migrations")
# APScheduler 4 is a rewrite without the BackgroundScheduler the service uses (pyproject.toml says so too)
UPPER_BOUNDS = {"apscheduler": "<4"}
# import names of distributions of the test extra (the installed package must not need them)
TEST_ONLY_IMPORTS = {"mcap-protobuf-support": "mcap_protobuf", "grpcio-tools": "grpc_tools", "jsonschema": "jsonschema",
                     "pyyaml": "yaml", "pytest": "pytest", "hypothesis": "hypothesis", "schemathesis": "schemathesis",
                     "selenium": "selenium", "pytest-timeout": "pytest_timeout"}


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def test_each_distribution_once_and_lower_bounds_only():
    project = _project()
    requirements = [Requirement(text) for text in project["dependencies"]]
    names = [canonicalize_name(r.name) for r in requirements]
    # an extra brings its distributions too: dask[distributed] is distributed
    provided = names + [canonicalize_name(extra) for r in requirements for extra in r.extras]
    assert len(provided) == len(set(provided)), sorted(n for n in set(provided) if provided.count(n) > 1)
    for extra, texts in project["optional-dependencies"].items():
        extra_names = [canonicalize_name(Requirement(t).name) for t in texts]
        assert len(extra_names) == len(set(extra_names)), extra
        assert not set(extra_names) & set(names), f"{extra} repeats a main dependency"
    for requirement in requirements + [Requirement(t) for ts in project["optional-dependencies"].values() for t in ts]:
        name = canonicalize_name(requirement.name)
        uppers = sorted(str(s) for s in requirement.specifier if s.operator not in (">=", ">"))
        assert uppers == ([UPPER_BOUNDS[name]] if name in UPPER_BOUNDS else []), f"{requirement}: lower bounds only"


def _imported_top_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_the_installed_package_imports_no_test_only_distribution():
    test_extra = {canonicalize_name(Requirement(t).name) for t in _project()["optional-dependencies"]["test"]}
    main = {canonicalize_name(Requirement(t).name) for t in _project()["dependencies"]}
    test_only = {TEST_ONLY_IMPORTS[name] for name in test_extra - main if name in TEST_ONLY_IMPORTS}
    assert "mcap_protobuf" in test_only
    offenders = [f"{path.relative_to(ROOT)} imports {name}"
                 for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))
                 for name in _imported_top_names(path) & test_only]
    assert not offenders, offenders
