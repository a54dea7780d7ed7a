"""A report document built from the seed 000 section 4 numbers plus made-up per-wheel samples.

The per-wheel samples are drawn from normal distributions with the seed's
moments (216 +/- 68 g, fatigue area 0.207-0.243 m), so the plots have the
shapes a track engineer would see; the pages are tested, not the numbers.
"""

import numpy as np
import pytest

from service.comparator import MeasuredIndicators, SimulatedIndicators, assess


def _pulse(t, peak_g, f_hz, decay_s):
    return peak_g * np.exp(-np.clip(t, 0, None) / decay_s) * np.cos(2 * np.pi * f_hz * t) * (t >= 0)


@pytest.fixture(scope="session")
def report_doc():
    rng = np.random.default_rng(0)
    g = rng.normal(216, 68, 78).clip(20)
    x = rng.normal(0.225, 0.018, 78)
    measured = MeasuredIndicators(n_wheels=78, impact_g_mean=float(g.mean()), impact_g_std=float(g.std(ddof=1)),
                                  fatigue_area_m=(float(x.mean() - x.std(ddof=1)), float(x.mean() + x.std(ddof=1))),
                                  n_wheels_all=96, irregular_contact_ratio=0.19, speed_kmh=(128, 144), direction="trailing")
    designed = SimulatedIndicators.from_samples(rng.normal(95, 6, 50), rng.normal(0.213, 0.004, 50),
                                                transition_region_m=(0.182, 0.225), peak_contact_force_kN=270.0)
    worn = SimulatedIndicators.from_samples(rng.normal(214, 10, 50), rng.normal(0.256, 0.004, 50),
                                            transition_region_m=(0.244, 0.264), peak_contact_force_kN=438.0,
                                            contact_loss_m=[[0.27, 0.46]])
    per_day = [{"day": f"2026-11-0{i + 1}", "n_wheels": 20, "impact_g_mean": 200 + 6 * i, "impact_g_std": 60,
                "fatigue_area_m": [0.207, 0.243]} for i in range(4)]
    doc = assess(measured, designed, worn, per_day)
    t = np.arange(-0.005, 0.03, 1e-4)
    xs = np.linspace(-0.5, 1.0, 300)
    doc.update({
        "crossing_id": "XO-TEST-1", "per_day": per_day,
        "period": {"from": "2026-11-01", "to": "2026-11-04"},
        "versions": {"model": "test"},
        "plot_data": {
            "measured_impact_g": g.tolist(), "measured_impact_x_m": x.tolist(),
            "simulated_impact_x_m": {"designed": rng.normal(0.213, 0.004, 50).tolist(),
                                     "worn": rng.normal(0.256, 0.004, 50).tolist()},
            "aligned": {"time_s": t.tolist(), "measured_mean_g": _pulse(t, 216, 300, 0.004).tolist(),
                        "measured_std_g": (np.abs(_pulse(t, 68, 300, 0.004)) + 3).tolist(), "n_measured": 78,
                        "designed_g": _pulse(t, 95, 320, 0.004).tolist(), "worn_g": _pulse(t, 214, 300, 0.004).tolist()},
            "contact_force": {name: {"x_m": xs.tolist(), "total_kN": (50 + peak * np.exp(-((xs - x0) / 0.02) ** 2)).tolist()}
                              for name, peak, x0 in (("designed", 220, 0.22), ("worn", 388, 0.26))},
        },
    })
    return doc


def _run_small_diagnosis(folder, effect, plot: bool) -> dict:
    """A real diagnosis job result: ``run_diagnosis`` on small simulated esahm/1 recordings (as tests/diagnosis
    makes them); two candidates and a small budget keep it at a few seconds."""
    from service.jobs.diagnosis import run_diagnosis
    from service.diagnosis.loading import write_recording_from_responses
    from service.diagnosis.proof import simulate_period

    baseline = simulate_period(n_wheels=48, seed=21, crossing_id="XO-TEST-1")
    under_test = simulate_period(effect, n_wheels=48, seed=22, crossing_id="XO-TEST-1")
    write_recording_from_responses(folder / "baseline.mcap", baseline, seed=1)
    write_recording_from_responses(folder / "under_test.mcap", under_test, seed=2,
                                   start_time_ns=1_790_100_000_000_000_000)
    return run_diagnosis({"baseline": [str(folder / "baseline.mcap")], "recordings": [str(folder / "under_test.mcap")],
                          "crossing": {"id": "XO-TEST-1"}, "workers": 1,
                          "mechanisms": ["rail_pad_degradation", "contact_plasticity"],
                          "max_evaluations": 20, "calibration_evaluations": 30,
                          **({"plot_path": str(folder / "diagnosis.png")} if plot else {})})


@pytest.fixture(scope="session")
def diagnosis_result(tmp_path_factory):
    """Degraded pads (stiffness ratio 0.3) under test, with its plot (the differential rule declines this small
    in-sample case: docs/diagnosis.md)."""
    return _run_small_diagnosis(tmp_path_factory.mktemp("diagnosis"),
                                [("rail_pad_degradation", {"stiffness_ratio": 0.3, "x_m": (-0.35, 0.75)})], plot=True)


@pytest.fixture(scope="session")
def diagnosis_none_result(tmp_path_factory):
    """A healthy period under test: the significance rule answers none; no plot stored."""
    return _run_small_diagnosis(tmp_path_factory.mktemp("diagnosis-none"), [], plot=False)
