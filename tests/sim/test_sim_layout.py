"""sim/'s layout (issue 17): effects own their physics through hooks, one module per job, imports at module top."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.case import build_case
from sim.effects import EFFECTS, Effect, ParameterSpec, TrackSpec
from sim.exceptions import ParameterError
from sim.options import SimulationOptions
from sim.parameters import get_parameters
from sim.run import simulate

ROOT = Path(__file__).resolve().parents[2]


class BallastStiffening(Effect):
    """A test effect written as a new one would be: one class overriding one hook, nothing in sim.case."""

    id = "ballast_stiffening"
    description = "ballast stiffness times factor under every sleeper"
    PARAMETERS = (ParameterSpec("factor", 2.0, (0.1, 10.0), "1", "stiffened / calibrated ballast stiffness"),)

    def apply_track(self, track: TrackSpec) -> None:
        k = track.parameters["ballast_stiffness_N_per_m"]
        track.parameters = {**track.parameters, "ballast_stiffness_N_per_m": k * self.params["factor"]}


def test_every_registered_effect_changes_the_model_through_its_hooks():
    hooks = {effect_id: cls.hooks() for effect_id, cls in EFFECTS.items()}
    assert all(hooks.values()), hooks  # an effect without a hook would change nothing
    # the track and vehicle physics that sim.simulation held before issue 17
    assert hooks["hanging_sleeper"] == ("apply_track",)
    assert hooks["rail_pad_degradation"] == ("apply_track",)
    assert hooks["wheelset_flexibility"] == ("apply_vehicle",)


def test_a_new_effect_is_one_class_and_a_registry_entry(monkeypatch):
    monkeypatch.setitem(EFFECTS, BallastStiffening.id, BallastStiffening)
    options = SimulationOptions.from_cli_effects(["ballast_stiffening:factor=3"], vehicle="wheel")
    stiff = simulate(options)
    k = get_parameters("Wei2020_VIRM_54E1")["track"]["ballast_stiffness_N_per_m"]
    same = simulate(SimulationOptions(vehicle="wheel",
                                      parameter_overrides={"track": {"ballast_stiffness_N_per_m": 3 * k}}))
    plain = simulate(SimulationOptions(vehicle="wheel"))
    # the hook's track is the track the solver integrates: the same as the parameter set changed directly
    np.testing.assert_array_equal(stiff.sensor_vertical_g, same.sensor_vertical_g)
    assert np.abs(stiff.sensor_vertical_g - plain.sensor_vertical_g).max() > 0.1
    assert stiff.to_dict()["model"]["effects"] == [{"id": "ballast_stiffening", "parameters": {"factor": 3.0}}]


def test_hanging_sleeper_voids_a_run_of_sleepers_in_its_track_hook():
    case = build_case(SimulationOptions(effects=[("hanging_sleeper", {"count": 3, "gap_mm": 0.5,
                                                                      "sleeper_x_m": 0.3})]))
    spec = case.track_spec
    indices = [i for i, _ in spec.ballast_gaps]
    assert [round(float(spec.sleeper_x_m[i]), 3) for i in indices] == [-0.3, 0.3, 0.9]
    assert [gap for _, gap in spec.ballast_gaps] == [0.5e-3] * 3
    assert [s.name for s in case.supports] == [f"sleeper_{i}" for i in indices]
    # the linear ballast is gone under those sleepers only (full FE stiffness: pad + ballast on a sleeper)
    M, C, K, node_x, n_beam = case.track.meta["_full"]
    kp = spec.parameters["pad_stiffness_N_per_m"]
    kb = spec.parameters["ballast_stiffness_N_per_m"]
    diagonal = np.diag(K)[n_beam:]
    np.testing.assert_allclose(diagonal[indices], kp)
    others = np.delete(diagonal, indices)
    np.testing.assert_allclose(others, kp + kb)


def test_a_voided_run_beyond_the_modelled_sleepers_is_refused():
    """Snapped to the end sleeper, the run's outer sleepers voided it three times (its ballast counted thrice)."""
    with pytest.raises(ParameterError, match="beyond the modelled sleepers"):
        build_case(SimulationOptions(effects=[("hanging_sleeper", {"sleeper_x_m": 3.5, "count": 7})]))
    # the diagnosis's farthest run (4 sleepers around 2.7 m: service/diagnosis/candidates.py) is modelled
    spec = build_case(SimulationOptions(effects=[("hanging_sleeper", {"sleeper_x_m": 2.7, "count": 4})])).track_spec
    indices = [i for i, _ in spec.ballast_gaps]
    assert len(set(indices)) == 4 and np.allclose(spec.sleeper_x_m[indices], [2.1, 2.7, 3.3, 3.9])


def test_hanging_sleeper_on_a_co_running_track_is_refused():
    with pytest.raises(ParameterError, match="fixed in space"):
        build_case(SimulationOptions(parameters="Shen2016_MBD", track="moving", vehicle="wheel",
                                     effects=[("hanging_sleeper", {})]))


def test_wheelset_flexibility_splits_the_leading_wheel_in_its_vehicle_hook():
    rigid = build_case(SimulationOptions(vehicle="wheel")).vehicle
    case = build_case(SimulationOptions(vehicle="wheel", effects=[
        ("wheelset_flexibility", {"frequency_hz": 100.0, "modal_mass_ratio": 0.25, "damping_ratio": 0.0})]))
    v = case.vehicle
    axle, mode = v.axlebox_dofs[0], v.wheel_dofs[0]
    assert v.dof_names[mode] == "wheel1.bending" and axle == rigid.wheel_dofs[0]
    m_w = rigid.mass[axle, axle]
    assert v.mass[mode, mode] == pytest.approx(0.25 * m_w) and v.mass[axle, axle] == pytest.approx(0.75 * m_w)
    assert v.gravity_force_N.sum() == pytest.approx(rigid.gravity_force_N.sum())
    # the spring between the modal mass and the axle is tuned to 100 Hz on the modal mass
    assert v.stiffness[mode, mode] == pytest.approx(0.25 * m_w * (2 * np.pi * 100.0) ** 2)
    assert v.stiffness[mode, axle] == pytest.approx(-v.stiffness[mode, mode])
    with pytest.raises(ParameterError, match="given twice"):
        build_case(SimulationOptions(effects=[("wheelset_flexibility", {}), ("wheelset_flexibility", {})]))


@pytest.mark.parametrize("module", ["sim.options", "sim.case", "sim.run", "sim.train", "sim.montecarlo",
                                    "sim.simulation", "sim.validation_cases"])
def test_each_module_imports_first_in_a_fresh_interpreter(module):
    """No import circle: each module of the split imports on its own (imports are at module top)."""
    done = subprocess.run([sys.executable, "-c", f"import {module}"], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]



def test_imports_in_sim_are_at_module_top_unless_a_comment_gives_a_start_up_cost():
    """An import inside a function hides an import circle or a dependency; the exceptions say why."""
    found = []
    for path in sorted((ROOT / "sim").rglob("*.py")):
        source = path.read_text(encoding="utf-8")
        lines = source.splitlines()
        for node in ast.walk(ast.parse(source)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for inner in ast.walk(node):
                if isinstance(inner, (ast.Import, ast.ImportFrom)):
                    context = " ".join(lines[max(inner.lineno - 3, 0): inner.lineno])
                    if "start-up" not in context:
                        found.append(f"{path.relative_to(ROOT)}:{inner.lineno}: {lines[inner.lineno - 1].strip()}")
    assert not found, found
