"""Seed-versus-model validation figures (the table of docs/validation.md).

Run:  .venv/bin/python -m sim.outputs_validation
"""

from __future__ import annotations

import numpy as np

from sim.profiles import DATA_DIR
from sim.simulation import SimulationOptions, simulate
from sim.wavelet import global_wavelet_spectrum, spectral_peaks_hz

SEED002_SPEED_KMH = 21.0 * 3.6   # seed 002 §2: 21 m/s


def seed000(direction: str = "facing", vehicle: str = "car") -> dict:
    return simulate(SimulationOptions(direction=direction, vehicle=vehicle)).to_dict()


# Seed 002's crossing is an in-service 54E1-195-1:9 (its geometry is not published). Our designed
# 1:9 nose (docs/geometry.md, version 2) is as gentle as seed 000's new crossing and gives at 21 m/s
# too small an impact to excite the track and wheelset modes; the measured UK 1:9.25 benchmark
# crossing (shared/data, CONTACT S&C benchmark) stands in as the excitation.
SEED002_PROFILES = DATA_DIR / "uk_56E1_R245_1in9.25_profiles.json"
SEED002_ANGLE = "1:9.25"


def seed002_options(flexible: bool = False) -> SimulationOptions:
    """Seed 002's case: Table 1 set on the co-running track, one wheelset, 21 m/s, facing."""
    effects = [("wheelset_flexibility", {})] if flexible else []
    return SimulationOptions(parameters="Shen2016_MBD", track="moving", vehicle="wheel",
                             speed_kmh=SEED002_SPEED_KMH, effects=effects,
                             profiles=str(SEED002_PROFILES), angle=SEED002_ANGLE)


def seed002_axlebox_gws(flexible: bool = False, window_s: float = 0.07):
    """Normalised GWS of the axle-box acceleration, window of 0.07 s from the impact (seed 002 §3.1)."""
    r = simulate(seed002_options(flexible))
    aba = r.axlebox_acc_g - r.axlebox_acc_g[0]
    k = _impact_index(r)
    seg = aba[max(k - 50, 0): k + int(window_s / 1e-4)]
    f = np.geomspace(15.0, 1000.0, 240)
    f, gws = global_wavelet_spectrum(seg, 1e4, f, normalise=True)
    return f, gws, r


def _impact_index(r) -> int:
    aba = r.axlebox_acc_g - r.axlebox_acc_g[0]
    zone = (r.wheel_x_m > 0.0) & (r.wheel_x_m < 1.0)
    return int(np.argmax(np.where(zone, np.abs(aba), 0.0)))


def seed002_impact_x_m(r) -> float:
    """Wheel position (m) of the largest axle-box |acceleration| on the nose, the GWS window's start."""
    return float(r.wheel_x_m[_impact_index(r)])


def peak_near(f, gws, lo, hi, min_relative=0.01):
    peaks = [p for p in spectral_peaks_hz(f, gws, min_relative) if lo <= p <= hi]
    if not peaks:
        return None
    return float(max(peaks, key=lambda p: gws[np.argmin(np.abs(f - p))]))


def main() -> None:
    facing = seed000("facing")
    trailing = seed000("trailing")
    mc = simulate(SimulationOptions(wheels=200)).to_dict()
    f, g, _ = seed002_axlebox_gws(False)
    ff, gf, _ = seed002_axlebox_gws(True)
    rows = [
        ("000 §3.1 facing transition region (m)", "0.196-0.227", facing["transition_region_m"]),
        ("000 §3.2 facing impact location (m)", "0.231 (fatigue area 0.221-0.249)", facing["impact_x_m"]),
        ("000 §3.2 facing impact acceleration (g)", "MBS in [29.5, 64.8]", facing["impact_g"]),
        ("000 §3.3.1 max wheel displacement relative to the rail (mm at m)", "1.71 at 0.231",
         f"{facing['max_wheel_drop_mm']} at {facing['max_wheel_drop_x_m']}"),
        ("000 §3.3.2 peak contact force (kN)", "235 at 0.235 m", facing["peak_contact_force_kN"]),
        ("000 §3.3.2 peak contact force location (m)", "0.235", facing["peak_contact_force_x_m"]),
        ("000 §3.2 fatigue area, 200 wheels (m)", "0.221-0.249 (measured)", mc["fatigue_area_m"]),
        ("000 §4.1.2 trailing transition region (m)", "0.182-0.225", trailing["transition_region_m"]),
        ("000 §4.1.2 trailing impact (g)", "95", trailing["impact_g"]),
        ("000 §4.1.2 trailing impact location (m)", "0.213", trailing["impact_x_m"]),
        ("002 §3 full-track mode in ABA GWS (Hz)", "~40", peak_near(f, g, 25, 60)),
        ("002 §3 anti-sleeper mode in ABA GWS (Hz)", "420-450", peak_near(f, g, 200, 600, 0.005)),
        ("002 §5 flexible wheelset resonance (Hz)", "~115", peak_near(ff, gf, 90, 150, 0.005)),
    ]
    print("| seed, quantity | seed | ours |\n|---|---|---|")
    for name, seed, ours in rows:
        print(f"| {name} | {seed} | {ours} |")


if __name__ == "__main__":
    main()
