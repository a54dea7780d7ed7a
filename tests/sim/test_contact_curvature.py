"""The Hertz coefficient along x has no isolated jumps (the contact patch sees a smooth curvature).

Before the gap-width curvature (sim/contact/search.py), a second difference over ±1.5 mm read the
kinks of the sampled profiles: on the designed 1:9 crossing the wing's coefficient at x = -0.305 m
jumped 9.0e10 -> 26.9e10 -> 11.6e10 N/m^1.5 for one grid point (a 216 kN force spike in the
dynamics). Measured worst isolated jump of log(C) with that estimate: 1.13 (1:9), 1.20 (1:15),
0.65 (UK); with the gap widths: 0.07, 0.09, 0.23.
"""

import numpy as np
import pytest

from sim.contact import build_contact_table
from sim.geometry import designed_crossing, load_profiles
from sim.profiles import DATA_DIR

UK_FILE = DATA_DIR / "uk_56E1_R245_1in9.25_profiles.json"
ISOLATED_LOG_JUMP = 0.3   # a 35 % excursion at one x whose two neighbours agree within 10 %


def worst_isolated_jump(table, zone=(-0.6, 1.6)):
    x = table.x_m
    inside = (x[1:-1] > zone[0]) & (x[1:-1] < zone[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        log_c = np.log(np.where(table.hertz_N_per_m15 > 0, table.hertz_N_per_m15, np.nan))
    before, mid, after = log_c[:, :-2, :], log_c[:, 1:-1, :], log_c[:, 2:, :]
    isolated = (np.abs(before - after) < 0.1) & inside[None, :, None]
    dev = np.where(isolated, np.minimum(np.abs(mid - before), np.abs(mid - after)), 0.0)
    return float(np.nanmax(dev))


@pytest.mark.parametrize("crossing", ["1:9 54E1", "1:15 60E1", "UK"])
def test_hertz_coefficient_along_x_has_no_isolated_jumps(crossing):
    if crossing == "UK":
        surface = load_profiles(UK_FILE)
    else:
        angle, rail = crossing.split()
        surface = designed_crossing(angle, rail)
    assert worst_isolated_jump(build_contact_table(surface)) < ISOLATED_LOG_JUMP


def test_wing_coefficient_is_smooth_where_the_old_estimate_spiked():
    table = build_contact_table(designed_crossing())
    x = table.x_m
    sel = (x > -0.33) & (x < -0.28)
    wing = table.hertz_N_per_m15[0, sel, table.lateral_mm.tolist().index(0.0)]
    assert wing.max() / wing.min() < 1.3
