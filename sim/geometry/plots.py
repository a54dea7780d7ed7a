"""Matplotlib figures of a crossing: surface, critical cross-sections, kinematic wheel trajectory."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

# files only, never a window: the backend is chosen before pyplot is imported (this module is imported only
# when figures are asked for: service/cli/geometry_cmd.py)
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Seed 000 section 2.2 / Fig. 8-9: critical and control sections of the 1:9 cast crossing (x from the TP, m).
CRITICAL_SECTIONS_M = {"CC": -0.50, "DD (TP)": 0.0, "DD-1": 0.09, "DD-2": 0.18, "EE": 0.515, "EE-1": 0.63,
                       "FF": 1.51}


def _save(fig, path: Path) -> Path:
    """Write one figure as PNG and release it (the CLI may draw many crossings in one process)."""
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def write_figures(surface, table, trajectory, directory) -> list[Path]:
    """Write surface.png, sections.png and trajectory.png into ``directory``; returns the paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []

    # Surface: height map over the crossing zone.
    x = np.linspace(-0.6, 1.6, 441)
    y = np.linspace(-5.0, 140.0, 581)
    z = surface.full_surface_on_grid(x, y)
    fig, ax = plt.subplots(figsize=(10, 4.5))
    mesh = ax.pcolormesh(x, y, np.clip(z, -15, 5).T, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="z (mm, up from the plain-rail top)")
    ax.set_xlabel("x (m from the TP)")
    ax.set_ylabel("y (mm from the through gauge line)")
    ax.set_title(f"{surface.crossing_id}: running surface")
    for name, xs in CRITICAL_SECTIONS_M.items():
        ax.axvline(xs, color="w", lw=0.6, ls="--")
        ax.text(xs, y[-1], name, color="w", fontsize=7, va="top", rotation=90)
    paths.append(_save(fig, out / "surface.png"))

    # Cross-sections at the seed's critical sections.
    fig, ax = plt.subplots(figsize=(10, 5))
    yy = np.linspace(-5.0, 140.0, 1451)
    for name, xs in CRITICAL_SECTIONS_M.items():
        ax.plot(yy, surface.z_mm(xs, yy), lw=1.0, label=f"{name}  x = {xs:+.3f} m")
    ax.set_ylim(-32, 6)
    ax.set_xlabel("y (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"{surface.crossing_id}: cross-sections at the critical sections (seed 000 Fig. 8-9)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "sections.png"))

    # Kinematic trajectory and the part rises.
    sample = table.at(table.x_m, trajectory.lateral_mm)
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for p, part in enumerate(table.parts):
        rise = np.where(np.isfinite(sample.rise_mm[p]), sample.rise_mm[p], np.nan)
        ax.plot(table.x_m, rise, lw=0.8, ls="--", label=f"first touch, {part}")
    ax.plot(trajectory.x_m, trajectory.wheel_z_mm, "k", lw=1.5, label="rigid wheel trajectory")
    ax.plot(trajectory.x_m, trajectory.loaded_wheel_z_mm, "r", lw=1.0,
            label=f"under {trajectory.load_kn:.1f} kN (Hertz)")
    if trajectory.transition_region_m:
        a, b = trajectory.transition_region_m
        ax.axvspan(a - 0.0025, b + 0.0025, color="orange", alpha=0.3, label=f"transition {a:.3f}-{b:.3f} m")
    ax.set_xlim(-0.6, 1.0)
    ax.set_ylim(-4, 1)
    ax.set_xlabel("x (m from the TP)")
    ax.set_ylabel("wheel z (mm)")
    ax.set_title(f"{surface.crossing_id}: kinematic wheel trajectory, lateral {trajectory.lateral_mm:+.1f} mm, "
                 f"max drop {trajectory.max_wheel_drop_mm:.2f} mm")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "trajectory.png"))
    return paths
