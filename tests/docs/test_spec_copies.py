"""docs/spec/ holds the shared contracts unchanged: each copy matches its checksum in SHA256SUMS and, where the
shared specification is beside the repository (../shared/spec), that file's bytes."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "docs" / "spec"
SHARED = ROOT.parent / "shared" / "spec"


def _sums() -> dict[str, str]:
    lines = (SPEC / "SHA256SUMS").read_text().splitlines()
    return {name: digest for digest, name in (line.split() for line in lines if line.strip())}


def test_every_copy_matches_its_checksum():
    sums = _sums()
    assert set(sums) == {p.name for p in SPEC.glob("*.md")} - {"README.md"}
    for name, digest in sums.items():
        assert hashlib.sha256((SPEC / name).read_bytes()).hexdigest() == digest, f"docs/spec/{name} was edited"


@pytest.mark.skipif(not SHARED.is_dir(), reason="no shared specification beside the repository")
def test_the_copies_are_the_shared_specification():
    for name in _sums():
        shared = SHARED / name
        assert shared.is_file(), f"{name} is no longer in the shared specification"
        assert (SPEC / name).read_bytes() == shared.read_bytes(), f"the shared {name} changed: copy it again"
