"""Solver and vehicle checks against analytic cases (no contact geometry needed)."""

import math

import numpy as np
import pytest

from sim.parameters import get_parameters
from sim.solver import CoupledSystem, HHTSolver
from sim.vehicle import GRAVITY_M_PER_S2, build_vehicle


def _free_system(M, C, K, q0, f=None, n_out=2000, substeps=1, observers=None, rise=-1.0, hertz=0.0, rows=None):
    n = M.shape[0]
    n_sub = n_out * substeps
    rows = np.zeros((n_sub + 1, n)) if rows is None else np.tile(rows, (n_sub + 1, 1))
    return CoupledSystem(
        mass=M, damping=C, stiffness=K, force_const_N=np.zeros(n) if f is None else f, contact_rows=rows,
        rise_m=np.full((n_sub + 1, 1, 1), rise), hertz_N_per_m15=np.full((n_sub + 1, 1, 1), hertz),
        q0=np.atleast_2d(q0), observers=observers or {"q0": np.eye(3 * n)[0]}, parts=("rail",),
    )


def test_sdof_frequency():
    """Undamped mass-spring, HHT alpha=0 (trapezoidal): period error (w dt)^2 / 12, here < 0.1 %."""
    m, k = 550.0, 1.15e6 * 40
    f_n = math.sqrt(k / m) / (2 * math.pi)
    sys_ = _free_system(np.array([[m]]), np.zeros((1, 1)), np.array([[k]]), [1e-3], n_out=4000)
    res = HHTSolver(alpha=0.0, substeps=1).integrate(sys_, 4000)
    q = res.observed["q0"][:, 0]
    crossings = np.flatnonzero((q[:-1] > 0) & (q[1:] <= 0))
    t = res.time_s
    tc = t[crossings] + (t[crossings + 1] - t[crossings]) * q[crossings] / (q[crossings] - q[crossings + 1])
    f_measured = 1.0 / np.mean(np.diff(tc))
    assert f_measured == pytest.approx(f_n, rel=1e-3)
    # trapezoidal rule keeps the amplitude of an undamped oscillator
    assert np.max(np.abs(q[-500:])) == pytest.approx(1e-3, rel=1e-3)


def test_hht_alpha_damps_only_unresolved_frequencies():
    m = 1.0
    for f_hz, max_loss in ((100.0, 0.01), (4000.0, None)):
        k = m * (2 * math.pi * f_hz) ** 2
        sys_ = _free_system(np.array([[m]]), np.zeros((1, 1)), np.array([[k]]), [1.0], n_out=2000)
        q = HHTSolver(alpha=-0.05, substeps=1).integrate(sys_, 2000).observed["q0"][:, 0]
        decay = np.max(np.abs(q[-200:]))
        if max_loss is not None:
            assert decay > 1 - max_loss
        else:
            assert decay < 0.5


def test_energy_balance_without_damping_through_hertz_contact():
    """A wheel dropped on a sprung rail mass, Hertz contact, no damping, alpha = 0: energy drift < 0.5 %."""
    m_w, m_r, k_r, C_h = 550.0, 60.0, 50e6, 8e10
    M = np.diag([m_r, m_w])
    K = np.diag([k_r, 0.0])
    f = np.array([0.0, -m_w * GRAVITY_M_PER_S2])
    n = 2
    obs = {"u_r": np.eye(3 * n)[0], "u_w": np.eye(3 * n)[1], "v_r": np.eye(3 * n)[2], "v_w": np.eye(3 * n)[3]}
    # wheel 0.2 mm above the rail, at rest; contact row g = u_r - u_w
    sys_ = _free_system(M, np.zeros((2, 2)), K, [0.0, 0.2e-3], f=f, n_out=3000, substeps=8, observers=obs,
                        rise=0.0, hertz=C_h, rows=np.array([1.0, -1.0]))
    res = HHTSolver(alpha=0.0, substeps=8, newton_tol_N=1e-6).integrate(sys_, 3000)
    o = {k: v[:, 0] for k, v in res.observed.items()}
    delta = np.clip(o["u_r"] - o["u_w"], 0, None)
    energy = (0.5 * m_r * o["v_r"] ** 2 + 0.5 * m_w * o["v_w"] ** 2 + 0.5 * k_r * o["u_r"] ** 2
              + C_h / 2.5 * delta**2.5 + m_w * GRAVITY_M_PER_S2 * o["u_w"])
    assert res.contact_force_N.max() > 5e3  # the wheel did hit the rail
    scale = m_w * GRAVITY_M_PER_S2 * 0.2e-3 + 0.5 * m_w * np.max(o["v_w"] ** 2)
    assert np.max(np.abs(energy - energy[0])) < 5e-3 * scale


@pytest.mark.parametrize("level", ["wheel", "bogie", "car"])
def test_vehicle_static_loads_and_layout(level):
    """Seed 000 masses: (68000 + 2*3800 + 4*1100) / 8 = 10000 kg per wheel (98.1 kN)."""
    v = build_vehicle(get_parameters("Wei2020_VIRM_54E1")["vehicle"], level)
    assert v.static_wheel_loads_N == pytest.approx(np.full(len(v.wheel_dofs), 10000 * GRAVITY_M_PER_S2))
    assert -v.gravity_force_N.sum() == pytest.approx(10000 * GRAVITY_M_PER_S2 * len(v.wheel_dofs))
    assert all(name.count(".") == 1 for name in v.dof_names)
    np.testing.assert_allclose(v.stiffness, v.stiffness.T)
    if level == "car":
        np.testing.assert_allclose(v.wheel_offsets_m, [0.0, 2.5, 19.5, 22.0])


def test_static_start_is_in_equilibrium():
    """The initial state solves the static problem: the initial accelerations vanish."""
    from sim.simulation import SimulationOptions, build_case, run_case

    case = build_case(SimulationOptions())
    integ, x, _, asm, solver = run_case(case, np.array([0.0]))
    s0 = solver.initial_state(asm.system)
    n = asm.system.n
    acc = s0[0, 2 * n:]
    assert np.max(np.abs(acc[asm.n_track:])) < 1e-6
    assert np.max(np.abs(acc[:asm.n_track])) < 1e-3
    # far from the crossing the sensor sees only the moving load over discrete sleepers
    far = (x > -1.5) & (x < -1.0)
    assert np.max(np.abs(integ.observed["sensor_acc"][far, 0] - integ.observed["sensor_acc"][0, 0])) / 9.81 < 2.0


def test_batched_and_single_paths_agree():
    from sim.montecarlo import run_batched
    from sim.simulation import SimulationOptions, build_case, run_case

    case = build_case(SimulationOptions())
    single, *_ = run_case(case, np.array([1.0]))
    batch, *_ = run_case(case, np.array([1.0, 1.0]))
    np.testing.assert_allclose(batch.observed["sensor_acc"][:, 1], single.observed["sensor_acc"][:, 0],
                               rtol=1e-6, atol=1e-6)
    chunked, *_ = run_batched(case, np.array([1.0, -1.0, 0.5]))
    assert chunked.observed["sensor_acc"].shape[1] == 3


def test_substep_convergence_of_the_impact():
    """Output step 1e-4 s with 2 sub-steps is within 3 % of 8 sub-steps at the default 3 kHz track cut-off.

    (With a 6 kHz cut-off the sensor peak keeps growing with the sub-steps:
    200, 201, 213, 219 g for 2, 4, 8, 16; docs/dynamics.md.)
    """
    from sim.simulation import SimulationOptions, simulate

    a2 = simulate(SimulationOptions(substeps=2)).to_dict()
    a8 = simulate(SimulationOptions(substeps=8)).to_dict()
    assert a2["impact_g"] == pytest.approx(a8["impact_g"], rel=0.03)
    assert a2["peak_contact_force_kN"] == pytest.approx(a8["peak_contact_force_kN"], rel=0.03)
    assert a2["impact_x_m"] == pytest.approx(a8["impact_x_m"], abs=0.01)


def _dip_run(wing_slope, nose_slope, speed_kmh):
    from sim.outputs import wheel_outputs
    from sim.simulation import SimulationOptions, build_case, run_case
    from sim.track.analytic_contact import analytic_contact_table

    case = build_case(SimulationOptions(speed_kmh=speed_kmh))
    case.table = analytic_contact_table(wing_slope_mm_per_m=wing_slope, nose_slope_mm_per_m=nose_slope)
    integ, x, _, asm, _ = run_case(case, np.array([0.0]))
    return wheel_outputs(integ, x, case.options, asm)[0]


def test_impact_force_follows_the_dip_angle_times_speed():
    """Jenkins et al. (1974): the dip-joint impact P1 - P0 grows with 2*alpha*V. The same 2*alpha*V by a
    doubled angle at half speed gives the same peak force (within 10 %), and doubling 2*alpha*V raises the
    dynamic increment by 1.6-2.4x (about linear)."""
    a = _dip_run(-3.0, 9.0, 140.0)["peak_contact_force_kN"]    # 12 mrad, 0.47 m/s
    b = _dip_run(-6.0, 18.0, 70.0)["peak_contact_force_kN"]    # 24 mrad, 0.47 m/s
    c = _dip_run(-6.0, 18.0, 140.0)["peak_contact_force_kN"]   # 24 mrad, 0.93 m/s
    static = 98.07
    assert a == pytest.approx(b, rel=0.10)
    assert 1.6 <= (c - static) / (a - static) <= 2.4


def test_trailing_is_the_mirror_of_facing():
    """A crossing symmetric about x = 0 (a V-shaped dip, symmetric crossing block and sleepers): a trailing
    move with the sensor at -0.3 m sees what a facing move sees with the sensor at +0.3 m."""
    import sim.parameters as P
    from sim.contact.table import ContactTable
    from sim.outputs import wheel_outputs
    from sim.simulation import SimulationOptions, build_case, run_case

    x = np.arange(-3.0, 3.0001, 0.005)
    lat = np.array([-5.0, 5.0])
    rise = np.full((1, len(x), 2), 0.0)
    rise[0] = (-1.0 + np.minimum(1.0, 8.0 * np.abs(x)))[:, None]   # 1 mm deep, 8 mm/m sides
    shape = rise.shape
    table = ContactTable(x_m=x, lateral_mm=lat, parts=("rail",), rise_mm=rise, hertz_N_per_m15=np.full(shape, 8e10),
                         contact_y_mm=np.zeros(shape), contact_angle_rad=np.zeros(shape),
                         rolling_radius_m=np.full(shape, 0.46))
    out = {}
    original = P.PARAMETER_SETS["Wei2020_VIRM_54E1"]
    try:
        for direction, sensor in (("facing", 0.3), ("trailing", -0.3)):
            def params(sensor=sensor):
                p = original()
                p["track"].update(crossing_x_m=(-1.5, 1.5), sensor_x_m=sensor)
                return p
            P.PARAMETER_SETS["Wei2020_VIRM_54E1"] = params
            case = build_case(SimulationOptions(direction=direction, x_window_m=(-1.5, 1.5)))
            case.table = table
            integ, xs, _, asm, _ = run_case(case, np.array([0.0]))
            out[direction] = (integ.observed["sensor_acc"][:, 0], wheel_outputs(integ, xs, case.options, asm)[0])
    finally:
        P.PARAMETER_SETS["Wei2020_VIRM_54E1"] = original
    np.testing.assert_allclose(out["trailing"][0], out["facing"][0], atol=1e-6 * np.abs(out["facing"][0]).max())
    assert out["trailing"][1]["impact_x_m"] == pytest.approx(-out["facing"][1]["impact_x_m"], abs=1e-9)


def test_float_newton_of_two_parts_takes_the_array_newtons_iterates():
    """The small-batch float loop must give the array Newton's numbers exactly (same operations, same order),
    with wheels out of contact, on one part only and on both parts in one batch."""
    rng = np.random.default_rng(7)
    solver = HHTSolver()
    for _ in range(200):
        B = int(rng.integers(1, 12))
        rise = rng.uniform(-2e-4, 1e-4, (B, 2))
        hertz = rng.uniform(5e10, 2e11, (B, 2))
        d0 = rng.uniform(-1e-4, 2e-4, B)
        lam = rng.uniform(0.0, 2e5, B)
        G = float(rng.uniform(1e-10, 1e-9))
        expected = solver._solve_batch(rise, hertz, d0, G, lam)
        got = solver._solve_pairs(rise[:, 0].tolist(), rise[:, 1].tolist(), hertz[:, 0].tolist(),
                                  hertz[:, 1].tolist(), d0.tolist(), G, lam.tolist())
        assert np.array_equal(np.array(got), expected)
