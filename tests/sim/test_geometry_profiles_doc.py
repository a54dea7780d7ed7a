"""crossing-profiles/1 documents: round trip of the designed geometry, validation (docs/spec/profile-format.md)."""

import copy
import json

import numpy as np
import pytest

from sim.contact import build_contact_table
from sim.exceptions import ProfileError
from sim.geometry import designed_crossing, load_profiles
from sim.profiles import DATA_DIR

UK_FILE = DATA_DIR / "uk_56E1_R245_1in9.25_profiles.json"


@pytest.fixture(scope="module")
def designed():
    return designed_crossing()


def test_designed_round_trip_gives_the_same_contact_table(designed, tmp_path):
    doc = designed.to_profiles_document(crossing_id="XO-TEST")
    assert doc["format"] == "crossing-profiles/1" and doc["kind"] == "designed"
    path = tmp_path / "designed.json"
    path.write_text(json.dumps(doc))
    loaded = load_profiles(path)
    assert loaded.crossing_id == "XO-TEST"
    x = np.round(np.arange(-100, 101) * 0.005, 6)
    a = build_contact_table(designed, x_m=x, cache=False)
    b = build_contact_table(loaded, x_m=x, cache=False)
    finite = np.isfinite(a.rise_mm)
    assert np.array_equal(finite, np.isfinite(b.rise_mm))
    # The document rounds coordinates to 1e-6 mm.
    assert np.max(np.abs(a.rise_mm[finite] - b.rise_mm[finite])) < 1e-3
    assert np.allclose(a.hertz_N_per_m15, b.hertz_N_per_m15, rtol=0.02)


def test_uk_crossing_loads_with_its_148_slices():
    surface = load_profiles(UK_FILE)
    assert len(surface.sections) == 148
    # Slices with a flangeway have both parts.
    assert any(len(r) == 2 for r in surface.part_ranges)


def _doc():
    return json.loads(UK_FILE.read_text())


@pytest.mark.parametrize(
    "mutate,section,point,rule",
    [
        (lambda d: d["sections"][5]["points_mm"][7].__setitem__(1, float("nan")), 5, 7, "finite"),
        (lambda d: d["sections"][3]["points_mm"][4].__setitem__(0, d["sections"][3]["points_mm"][3][0]), 3, 4,
         "strictly increasing"),
        (lambda d: d["sections"][9].__setitem__("x_m", d["sections"][8]["x_m"]), 9, None, "x_m"),
        (lambda d: d["sections"][2].__setitem__("points_mm", d["sections"][2]["points_mm"][:5]), 2, None,
         "at least 10"),
        (lambda d: d["sections"][4]["points_mm"].__setitem__(slice(-80, None), []), 4, None, "60"),
    ],
)
def test_invalid_documents_name_section_and_point(mutate, section, point, rule):
    doc = _doc()
    mutate(doc)
    with pytest.raises(ProfileError) as info:
        load_profiles(doc)
    assert info.value.section == section
    if point is not None:
        assert info.value.point == point
    assert rule in str(info.value)


def test_document_level_rules():
    doc = _doc()
    doc["kind"] = "measured"
    with pytest.raises(ProfileError, match="measured_at"):
        load_profiles(doc)
    doc["measured_at"] = "2026-11-02T09:30:00Z"
    assert load_profiles(doc).kind == "measured"
    bad = copy.deepcopy(doc)
    bad["format"] = "crossing-profiles/2"
    with pytest.raises(ProfileError, match="format"):
        load_profiles(bad)
    bad = copy.deepcopy(doc)
    bad["sections"] = bad["sections"][:1]
    with pytest.raises(ProfileError, match="two sections"):
        load_profiles(bad)


def test_unreadable_file_is_a_profile_error(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{not json")
    with pytest.raises(ProfileError, match="broken.json"):
        load_profiles(path)
