"""The dynamics at rest and the static contact (``shm contact``) carry the wheel load the same way;
the wheel drop is measured relative to the rail.

The contact table's coefficient gives the *normal* force from the vertical
penetration; only its vertical part ``F_N cos(gamma)`` balances the load of a
wheel with a vertical freedom (issue 17, review finding 1). A wheel standing
on one cross-section of the designed 1:9 crossing (the section at ``x`` made
uniform along the track, so that the moving wheel meets no slope) must sit at
the static contact's height and press with its normal force.
"""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from sim.contact.build import build_contact_table
from sim.contact.static import static_contact
from sim.contact.table import ContactTable
from sim.geometry import designed_crossing
from sim.outputs import wheel_outputs
from sim.simulation import SimulationOptions, build_case, run_case

# x step of the static search for one wheel position (sim.contact.search._internal_x_grid): the
# table is built on the same step so that both see the same rise and Hertz coefficient.
STATIC_SEARCH_STEP_M = 1e-3


@pytest.fixture(scope="module")
def surface():
    return designed_crossing(angle="1:9", rail="54E1")


def _uniform_section_table(surface, x_m: float, lateral_mm: float) -> ContactTable:
    table = build_contact_table(surface, x_m=x_m + STATIC_SEARCH_STEP_M * np.arange(-2, 3),
                                lateral_mm=[lateral_mm - 0.5, lateral_mm, lateral_mm + 0.5], cache=False)

    def section(a):
        return np.broadcast_to(a[:, 2:3, 1:2], (a.shape[0], 2, 2)).copy()

    return ContactTable(x_m=np.array([-5.0, 5.0]), lateral_mm=np.array([-30.0, 30.0]), parts=table.parts,
                        rise_mm=section(table.rise_mm), hertz_N_per_m15=section(table.hertz_N_per_m15),
                        contact_y_mm=section(table.contact_y_mm), contact_angle_rad=section(table.contact_angle_rad),
                        rolling_radius_m=section(table.rolling_radius_m))


@pytest.mark.parametrize("x_m, lateral_mm, angle_deg", [
    (0.3, 0.0, 6.8),    # on the nose's crown
    (0.3, 8.0, 70.0),   # on the nose's gauge corner (flange root)
])
def test_wheel_at_rest_sits_at_the_static_contact_equilibrium(surface, x_m, lateral_mm, angle_deg):
    # 1 km/h over 0.2 mm: eight output steps of a wheel that hardly moves on the rail beam
    options = SimulationOptions(vehicle="wheel", speed_kmh=1.0, x_window_m=(x_m, x_m + 2e-4))
    case = dataclasses.replace(build_case(options), table=_uniform_section_table(surface, x_m, lateral_mm))
    integ, _, _, _, _ = run_case(case, np.array([lateral_mm]))
    load_n = float(case.vehicle.static_wheel_loads_N[0])
    static = static_contact(surface, x_m=x_m, lateral_mm=lateral_mm, load_kn=load_n / 1e3)
    (patch,) = static.patches
    assert patch.contact_angle_deg == pytest.approx(angle_deg, abs=0.5)

    # wheel height relative to the rail under it (mm): the old F_N-as-vertical law put it 0.65 um
    # higher on the crown and 0.36 mm higher on the gauge corner; the rail beam's own drift is 12 nm.
    wheel_over_rail_mm = -integ.gap_m[:, 0] * 1e3
    np.testing.assert_allclose(wheel_over_rail_mm, static.wheel_z_mm, atol=1e-4)
    vertical_n = integ.contact_force_N[:, 0, :]
    np.testing.assert_allclose(vertical_n.sum(axis=1), load_n, rtol=1e-3)
    part = case.table.parts.index(patch.rail)
    normal_n = vertical_n[:, part] / np.cos(case.table.contact_angle_rad[part, 0, 0])
    # the old law gave the normal force equal to the load: 0.7 % low on the crown, x2.9 on the gauge corner
    np.testing.assert_allclose(normal_n, patch.normal_force_kN * 1e3, rtol=1e-3)


def test_wheel_drop_is_measured_relative_to_the_rail_under_the_wheel():
    """Seed 000 §3.3.1: a wheel that sinks with a deflecting rail has not dropped; one that falls into a
    gap of the running surface on a rail that stays put has. Synthetic histories: the rail under the
    wheel deflects 1.0 mm and the wheel follows it; at x = 0.2 m the wheel alone falls 0.5 mm more."""
    x = np.linspace(-1.0, 1.0, 201)
    rail_m = -1.0e-3 * np.clip((x + 0.5) / 0.5, 0.0, 1.0)
    wheel_m = rail_m - 0.5e-3 * np.exp(-((x - 0.2) / 0.02) ** 2)
    n = len(x)
    integ = SimpleNamespace(
        observed={"sensor_acc": np.zeros((n, 1)), "wheel_z": wheel_m[:, None]},
        contact_force_N=np.full((n, 1, 2), 49e3), max_contact_force_N=np.full((n, 1), 98e3),
        gap_m=(rail_m - wheel_m)[:, None])
    asm = SimpleNamespace(system=SimpleNamespace(parts=("wing", "nose")))
    (out,) = wheel_outputs(integ, x, SimulationOptions(), asm)
    assert out["max_wheel_drop_mm"] == pytest.approx(0.5, rel=1e-6)
    assert out["max_wheel_drop_x_m"] == pytest.approx(0.2, abs=1e-9)
    # the absolute wheel height fell 1.5 mm: kept as min_wheel_z_mm
    assert out["min_wheel_z_mm"] == pytest.approx(-1.5, rel=1e-6)
