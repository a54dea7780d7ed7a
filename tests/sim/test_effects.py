"""Each diagnosis.md effect alone (direction of its change, and its neutral setting), and in combination."""

import numpy as np
import pytest

from sim.effects import EFFECTS, Effect, make_effect
from sim.exceptions import ParameterError
from sim.simulation import SimulationOptions, simulate
from sim.wavelet import global_wavelet_spectrum

DIAGNOSIS_IDS = {"rail_geometry_wear", "hanging_sleeper", "rail_pad_degradation", "wheelset_flexibility",
                 "surface_irregularity", "lateral_wheel_spread", "contact_plasticity"}


@pytest.fixture(scope="module")
def designed():
    return simulate(SimulationOptions())


def run(*effects, **kw):
    return simulate(SimulationOptions(effects=list(effects), **kw))


# The effects that act through the strength of the nose impact are shown on a crossing with a strong
# one: the version-1 1:9 design (nose lowering 12.5/7.5/2.5/0 mm at DD/DD-1/DD-2/EE, 222 g, 590 kN;
# docs/geometry.md). On the default gentle nose (43 g, 262 kN) they are smaller (measured: a soft pad
# adds 0.019 mm at the sensor, Hertz x 0.5 changes 43.2 -> 42.9 g, the 78 Hz power ratio is 2.0 because
# the default nose ramp runs to EE at 0.515 m, inside the 0.4-1.0 m window).
@pytest.fixture(scope="module")
def steep_doc():
    from sim.geometry import designed_crossing

    return designed_crossing(lowering_control_mm=(12.5, 7.5, 2.5, 0.0)).to_profiles_document(crossing_id="V1")


@pytest.fixture(scope="module")
def steep(steep_doc):
    return simulate(SimulationOptions(profiles=steep_doc))


def test_registry_has_the_seven_mechanisms_with_parameter_specs():
    assert set(EFFECTS) == DIAGNOSIS_IDS
    for effect_id, cls in EFFECTS.items():
        assert issubclass(cls, Effect) and cls.id == effect_id
        d = cls.describe()
        assert d["parameters"] and all(p["unit"] is not None for p in d["parameters"])
        make_effect(effect_id)  # defaults are valid


@pytest.mark.parametrize("effect_id, params, match", [
    ("hanging_sleeper", {"gap_mm": 11}, "outside"),
    ("hanging_sleeper", {"count": 2.5}, "whole number"),
    ("hanging_sleeper", {"count": 0}, "whole number"),
    ("rail_pad_degradation", {"x_m": (0.5, 0.1)}, "lo <= hi"),
    ("wheelset_flexibility", {"frequency": 100}, "unknown parameter"),
    ("contact_plasticity", {"stiffness_factor": "soft"}, "must be a number"),
    ("nonsense", {}, "unknown effect"),
])
def test_bad_effect_parameters(effect_id, params, match):
    with pytest.raises(ParameterError, match=match):
        make_effect(effect_id, **params)


def test_hanging_sleeper_gap_zero_is_the_designed_track_and_a_gap_softens_it(designed):
    """Non-linear support: with gap 0 the one-sided ballast carries as the linear one while the sleeper is
    pressed down; it differs only where the bending wave ahead of the wheel lifts the sleeper (no tension):
    tens of micrometres, against hundreds for a 1 mm gap."""
    closed = run(("hanging_sleeper", {"sleeper_x_m": 0.3, "gap_mm": 0.0}))
    np.testing.assert_allclose(closed.sensor_displacement_m, designed.sensor_displacement_m, atol=50e-6)
    open_ = run(("hanging_sleeper", {"sleeper_x_m": 0.3, "gap_mm": 1.0}))
    assert open_.sensor_displacement_m.min() < designed.sensor_displacement_m.min() - 0.15e-3
    # the gap closes under load only if it is small enough: 3 mm never closes, so it sags more than 1 mm
    wide = run(("hanging_sleeper", {"sleeper_x_m": 0.3, "gap_mm": 3.0}))
    assert wide.sensor_displacement_m.min() < open_.sensor_displacement_m.min()


def test_a_run_of_voided_sleepers_is_centred_and_sags_more_than_one():
    """``count`` consecutive sleepers, the extra one of an even run on the +x side; a run of three voided
    sleepers under the sensor's leaves the rail less support than the middle one alone."""
    assert make_effect("hanging_sleeper", sleeper_x_m=0.9, count=3).sleepers_x_m(0.6) == pytest.approx([0.3, 0.9, 1.5])
    assert make_effect("hanging_sleeper", sleeper_x_m=0.9, count=2).sleepers_x_m(0.6) == pytest.approx([0.9, 1.5])
    one = run(("hanging_sleeper", {"sleeper_x_m": 0.3, "gap_mm": 1.0}))
    three = run(("hanging_sleeper", {"sleeper_x_m": 0.3, "gap_mm": 1.0, "count": 3}))
    assert three.sensor_displacement_m.min() < one.sensor_displacement_m.min() - 0.1e-3


def test_rail_pad_degradation_increases_rail_deflection_at_the_sensor(steep, steep_doc):
    soft = run(("rail_pad_degradation", {"x_m": (0.0, 0.6), "stiffness_ratio": 0.3}), profiles=steep_doc)
    assert soft.sensor_displacement_m.min() < steep.sensor_displacement_m.min() - 0.05e-3
    same = run(("rail_pad_degradation", {"x_m": (0.0, 0.6), "stiffness_ratio": 1.0}), profiles=steep_doc)
    np.testing.assert_allclose(same.sensor_vertical_g, steep.sensor_vertical_g, atol=1e-9)


def test_wheelset_flexibility_adds_a_bending_dof_that_unloads_the_impact(designed):
    flex = run(("wheelset_flexibility", {"frequency_hz": 115.0}))
    assert flex.to_dict()["peak_contact_force_kN"] < designed.to_dict()["peak_contact_force_kN"]
    # the axle box (rigid part) no longer moves with the contact point
    assert not np.allclose(flex.observed["axlebox_acc"], flex.observed["wheel_acc"])
    np.testing.assert_allclose(designed.observed["axlebox_acc"], designed.observed["wheel_acc"])


def test_surface_irregularity_excites_its_passing_frequency(steep, steep_doc):
    """Fixed wavelength: power at V / wavelength (38.9 m/s / 0.5 m = 78 Hz) grows.

    (A 0.1 mm, 80 mm irregularity at 140 km/h already lifts the wheel off: its
    surface acceleration is about 95 g.)"""
    designed = steep
    amp0 = run(("surface_irregularity", {"amplitude_mm": 0.0, "x_m": (0.4, 1.0)}), profiles=steep_doc)
    np.testing.assert_allclose(amp0.sensor_vertical_g, designed.sensor_vertical_g, atol=1e-9)
    rough = run(("surface_irregularity", {"amplitude_mm": 0.2, "wavelength_m": 0.5, "x_m": (0.4, 1.0)}),
                profiles=steep_doc)
    sel = (designed.wheel_x_m > 0.4) & (designed.wheel_x_m < 1.0)
    f = np.array([140.0 / 3.6 / 0.5])
    _, p0 = global_wavelet_spectrum(designed.sensor_vertical_g[sel], 1e4, f)
    _, p1 = global_wavelet_spectrum(rough.sensor_vertical_g[sel], 1e4, f)
    assert p1[0] > 3 * p0[0]


def test_contact_plasticity_lowers_the_impact(steep, steep_doc, designed):
    soft = run(("contact_plasticity", {"stiffness_factor": 0.5}), profiles=steep_doc).to_dict()
    assert soft["impact_g"] < 0.8 * steep.to_dict()["impact_g"]
    assert soft["peak_contact_force_kN"] < steep.to_dict()["peak_contact_force_kN"]
    # On the default gentle nose the force still falls (Jenkins: P1 - P0 ~ sqrt(k_H)): 262 -> 245 kN.
    soft_default = run(("contact_plasticity", {"stiffness_factor": 0.5})).to_dict()
    assert soft_default["peak_contact_force_kN"] < designed.to_dict()["peak_contact_force_kN"]


def test_rail_geometry_wear_of_the_nose_delays_the_transition(designed):
    worn = run(("rail_geometry_wear", {"nose_mm": 1.0, "wing_mm": 0.0, "x_m": (0.1, 0.4)})).to_dict()
    assert worn["transition_region_m"][0] > designed.to_dict()["transition_region_m"][0] + 0.01
    wing = run(("rail_geometry_wear", {"nose_mm": 0.0, "wing_mm": 1.0, "x_m": (0.1, 0.4)})).to_dict()
    assert wing["transition_region_m"][0] < designed.to_dict()["transition_region_m"][0] - 0.01


def test_rail_geometry_wear_with_the_designed_profiles_is_the_designed_crossing(designed):
    from sim.geometry import designed_crossing

    doc = designed_crossing().to_profiles_document(crossing_id="TEST")
    same = run(("rail_geometry_wear", {"profiles": doc})).to_dict()
    ref = designed.to_dict()
    assert same["impact_x_m"] == pytest.approx(ref["impact_x_m"], abs=0.01)
    assert same["peak_contact_force_kN"] == pytest.approx(ref["peak_contact_force_kN"], rel=0.05)


def test_lateral_wheel_spread_widens_the_simulated_fatigue_area():
    narrow = run(wheels=40).to_dict()
    wide = run(("lateral_wheel_spread", {"std_mm": 2.0}), wheels=40).to_dict()
    size = lambda d: d["fatigue_area_m"][1] - d["fatigue_area_m"][0]  # noqa: E731
    assert size(wide) > size(narrow)
    assert len(wide["distribution"]["impact_g"]) == 40
    shifted = run(("lateral_wheel_spread", {"mean_mm": 3.0, "std_mm": 0.0})).to_dict()
    assert shifted["impact_x_m"] != pytest.approx(run().to_dict()["impact_x_m"], abs=1e-4)


def test_effects_combine(designed):
    combo = run(("hanging_sleeper", {"gap_mm": 1.0}), ("rail_pad_degradation", {"stiffness_ratio": 0.5}),
                ("contact_plasticity", {"stiffness_factor": 0.7}), ("wheelset_flexibility", {}),
                ("surface_irregularity", {}), ("rail_geometry_wear", {}))
    d = combo.to_dict()
    assert [e["id"] for e in d["model"]["effects"]] == ["hanging_sleeper", "rail_pad_degradation",
                                                       "contact_plasticity", "wheelset_flexibility",
                                                       "surface_irregularity", "rail_geometry_wear"]
    assert np.isfinite(combo.sensor_vertical_g).all()
    assert d["impact_g"] != pytest.approx(designed.to_dict()["impact_g"], rel=1e-3)


def test_parameter_overrides_replace_the_set_values_and_calibrate_the_contact(designed):
    """What the diagnosis calibrates (service/diagnosis/mbs_model.py) reaches the model: a shifted running
    surface moves the impact by the shift; the Hertz factor composes with contact_plasticity's."""
    base = designed.to_dict()
    shifted = run(parameter_overrides={"contact": {"x_shift_m": 0.03}}).to_dict()
    assert shifted["impact_x_m"] == pytest.approx(base["impact_x_m"] + 0.03, abs=0.004)
    halved = run(parameter_overrides={"contact": {"hertz_factor": 0.5}}).to_dict()
    plastic = run(("contact_plasticity", {"stiffness_factor": 0.5})).to_dict()
    assert halved["peak_contact_force_kN"] == pytest.approx(plastic["peak_contact_force_kN"], rel=1e-9)
    both = run(("contact_plasticity", {"stiffness_factor": 0.5}), parameter_overrides={"contact": {"hertz_factor": 2.0}})
    assert both.to_dict()["peak_contact_force_kN"] == pytest.approx(base["peak_contact_force_kN"], rel=1e-9)
    soft = run(parameter_overrides={"track": {"pad_stiffness_N_per_m": 0.3e9}}).to_dict()
    # softer pads lower the track's rail-on-pad resonance (seed 002 Fig. 10)
    assert soft["track_characteristic_frequencies_hz"] != base["track_characteristic_frequencies_hz"]
    with pytest.raises(ParameterError, match="parameter_overrides"):
        run(parameter_overrides={"track": 1.0})


def test_as_built_shape_maps_the_designed_table_and_changes_the_landing(designed):
    """contact.x_scale reads the designed table at centre + (x - shift - centre) / scale and
    contact.rise_scale multiplies its heights (what the diagnosis calibrates for a crossing as built,
    mbs_model.CALIBRATED). A longer or shallower dip lands the wheel on the nose more gently (measured:
    262 kN designed; x 1.3: 214 kN; x 0.8: 325 kN; heights x 0.5: 156 kN; x 1.5: 362 kN)."""
    from sim.simulation import as_built_sample, build_case

    table = build_case(SimulationOptions(vehicle="wheel")).table
    x = np.linspace(-0.4, 0.9, 27)
    mapped = as_built_sample(table, x, 1.2, {"x_shift_m": 0.01, "x_scale": 0.6, "x_scale_centre_m": 0.2,
                                             "rise_scale": 0.7})
    direct = table.at(0.2 + (x - 0.01 - 0.2) / 0.6, 1.2)
    np.testing.assert_allclose(mapped.rise_mm, 0.7 * direct.rise_mm)
    np.testing.assert_allclose(mapped.hertz_N_per_m15, direct.hertz_N_per_m15)
    base = designed.to_dict()["peak_contact_force_kN"]
    force = {k: run(parameter_overrides={"contact": c}).to_dict()["peak_contact_force_kN"]
             for k, c in {"longer": {"x_scale": 1.3}, "shorter": {"x_scale": 0.8},
                          "shallower": {"rise_scale": 0.5}, "deeper": {"rise_scale": 1.5}}.items()}
    assert force["longer"] < base < force["shorter"]
    assert force["shallower"] < base < force["deeper"]
    with pytest.raises(ParameterError, match="x_scale"):
        run(parameter_overrides={"contact": {"x_scale": 0.0}})


def test_irregularity_phase_moves_the_sine_along_the_crossing():
    from sim.effects.base import ModelSpec

    x = np.linspace(0.1, 0.6, 501)
    rise = np.zeros((1, x.size))
    at_start = ModelSpec(parameters={})
    make_effect("surface_irregularity", wavelength_m=0.08, amplitude_mm=0.1, x_m=(0.1, 0.6)).apply(at_start)
    quarter = ModelSpec(parameters={})
    make_effect("surface_irregularity", wavelength_m=0.08, amplitude_mm=0.1, x_m=(0.1, 0.6), phase_rad=np.pi / 2,
                phase_x_m=0.1).apply(quarter)
    a = at_start.rise_modifiers[0](x, ("nose",), rise)[0]
    b = quarter.rise_modifiers[0](x, ("nose",), rise)[0]
    # a quarter period of phase is the same sine 20 mm earlier (inside the taper-free middle)
    mid = (x > 0.25) & (x < 0.45)
    shifted = np.interp(x[mid] + 0.02, x, a)
    np.testing.assert_allclose(b[mid], shifted, atol=2e-3)
    assert np.abs(b[mid] - a[mid]).max() > 0.05
