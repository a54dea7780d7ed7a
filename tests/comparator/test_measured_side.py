"""The comparator's composition with ingest: recordings with known impacts -> measured side and report.

The simulator is replaced here by fixed simulated indicators, so these tests
check the measured side (traffic selection, indicators, aligned histories,
counts) and the assembly of the report document, not the physics.
"""

import numpy as np
import pytest

from ingest.pipeline import process_file
from ingest.synthetic import ImpactSpec, PassageSpec, default_installation, make_recording, train_axle_positions_m
from service.comparator import crossing, simulated
from service.comparator.indicators import SimulatedIndicators
from service.comparator.measured import measured_side, select_traffic

DAY_NS = 86_400 * 10**9
T0 = 1_793_000_000 * 10**9  # 2026-10-26


def _passages(rng, n_per_day, days, direction, mean_g, x_mean, offset_s=0):
    axles = train_axle_positions_m(2)
    out = []
    for day in range(days):
        for k in range(n_per_day):
            speeds = rng.uniform(125, 145) + rng.normal(0, 0.3, len(axles))
            impacts = [ImpactSpec(impact_g=float(max(10, rng.normal(mean_g, 0.25 * mean_g))),
                                  impact_x_m=float(rng.normal(x_mean, 0.012)), lateral_g=3.0) for _ in axles]
            out.append(PassageSpec(start_time_ns=T0 + day * DAY_NS + (k * 3600 + offset_s) * 10**9, direction=direction,
                                   axle_positions_m=axles, speed_kmh=speeds, impacts=impacts))
    return out


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    rng = np.random.default_rng(3)
    passages = _passages(rng, 3, 3, "trailing", 150.0, 0.225) + _passages(rng, 1, 1, "facing", 60.0, 0.23, offset_s=1800)
    passages.sort(key=lambda p: p.start_time_ns)  # windows in time order (docs/spec/recording-format.md rule 3)
    rec = make_recording(default_installation(crossing_id="XO-T"), passages, seed=4)
    path = tmp_path_factory.mktemp("rec") / "a.mcap"
    rec.write(path)
    return rec, process_file(path, keep_aligned=True), path


def test_traffic_is_the_dominant_direction_and_central_speeds(recording):
    _, result, _ = recording
    traffic = select_traffic(result.wheels)
    assert traffic.direction == "trailing"
    assert 124 <= traffic.speed_kmh[0] < traffic.speed_kmh[1] <= 146


def test_measured_side_matches_the_truth(recording):
    rec, result, _ = recording
    side = measured_side([result])
    truth = [w for w in rec.wheels if w.direction == "trailing"
             and side.traffic.speed_kmh[0] <= w.speed_kmh <= side.traffic.speed_kmh[1]]
    assert side.indicators["n_wheels"] == len(truth) == len(side.impact_g)
    assert side.indicators["impact_g_mean"] == pytest.approx(np.mean([w.impact_g for w in truth]), rel=0.03)
    assert len(side.per_day) == 3
    assert side.aligned["n_measured"] == len(truth)
    peak = np.nanmax(np.abs(side.aligned["measured_mean_g"]))
    assert peak == pytest.approx(side.indicators["impact_g_mean"], rel=0.15)
    assert side.counts["other_directions_n_wheels"] == {"facing": 8}


def test_report_document_with_stand_in_simulations(recording, monkeypatch):
    _, result, path = recording

    def fake(installation, traffic, profiles=None, wheels=200, seed=0):
        g, x = (140.0, 0.26) if profiles is not None else (50.0, 0.222)
        rng = np.random.default_rng(seed)
        ind = SimulatedIndicators.from_samples(rng.normal(g, 3, wheels), rng.normal(x, 0.003, wheels),
                                               transition_region_m=(x - 0.03, x - 0.005))
        return simulated.SimulatedSide(ind, [], [], [0.0, 0.01], [-g, 0.0], None, {"model": {"track": "stand-in"}})

    monkeypatch.setenv("SHM_COMPARATOR_WORKERS", "1")  # the stand-in lives in this process only
    monkeypatch.setattr(crossing, "simulate_condition", fake)
    monkeypatch.setattr(crossing, "load_profiles", lambda p: p)
    doc = crossing.assess_recordings([result], {"format": "crossing-profiles/1"}, mc_wheels=20)
    assert doc["crossing_id"] == "XO-T" and doc["stage"] == "highly_degraded"
    assert [s["id"] for s in doc["damage_sources"]][0] == "rail_geometry_wear"
    assert doc["residuals"][0]["indicator"] == "impact_x_m"
    assert doc["trend"] in ("stable", "accelerating")
    assert doc["counts"]["n_wheels_used"] == doc["measured"]["n_wheels"]
    assert doc["period"]["from"].startswith("2026-10-2")
    assert doc["plot_data"]["aligned"]["designed_g"] is not None
    import json
    json.dumps(doc, allow_nan=False)


def test_too_few_wheels_names_the_file(recording):
    from service.comparator.exceptions import AssessmentInputError as InvalidRequest
    from service.comparator.measured import Traffic

    _, result, path = recording
    with pytest.raises(InvalidRequest, match=r"a\.mcap: 0 regular unclipped wheels"):
        measured_side([result], Traffic(direction="trailing", speed_kmh=(10.0, 20.0), speed_kmh_median=15.0))


def test_the_simulated_sensor_is_the_recordings_accelerometer_and_one_per_assessment(recording, tmp_path):
    from dataclasses import replace

    from service.comparator.measured import Traffic
    from service.comparator.exceptions import AssessmentInputError as InvalidRequest
    from sim.simulation import build_case

    _, result, _ = recording
    traffic = Traffic(direction="facing", speed_kmh=(125.0, 145.0), speed_kmh_median=135.0)
    moved = replace(result.installation, accelerometer_x_m=0.55)
    options = simulated._options(moved, traffic, None, wheels=1, seed=0)
    assert build_case(options).track.meta["sensor_x_m"] == 0.55
    assert build_case(simulated._options(result.installation, traffic, None, 1, 0)).track.meta["sensor_x_m"] == 0.30
    passages = _passages(np.random.default_rng(5), 2, 1, "trailing", 150.0, 0.225)
    other = make_recording(default_installation(crossing_id="XO-T", accelerometer_x_m=0.55), passages, seed=5)
    other.write(tmp_path / "b.mcap")
    with pytest.raises(InvalidRequest, match=r"one accelerometer position per assessment.*\[0.3, 0.55\]"):
        measured_side([result, process_file(tmp_path / "b.mcap")])


def test_an_accelerometer_outside_the_modelled_track_is_refused_naming_the_recordings(tmp_path):
    from service.comparator.exceptions import AssessmentInputError as InvalidRequest

    passages = _passages(np.random.default_rng(6), 8, 1, "facing", 60.0, 0.23)
    folder = tmp_path / "far_sensor"
    folder.mkdir()
    make_recording(default_installation(crossing_id="XO-T", accelerometer_x_m=40.0), passages, seed=6).write(folder / "a.mcap")
    with pytest.raises(InvalidRequest, match=r"far_sensor: sensor_x_m 40.0 .* outside the modelled rail beam"):
        crossing.assess_recordings([process_file(folder / "a.mcap")], mc_wheels=1)
