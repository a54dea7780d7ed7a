"""The diagnosis' plot: the measured change against the model's change, without and with the named effect."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend is chosen before pyplot loads)
import numpy as np  # noqa: E402

from .change import ENVELOPE_SLICE_S, FREQUENCIES_HZ, WINDOW_S, Change  # noqa: E402


def plot_change(measured: Change, before: Change, after: Change | None, report: dict, path) -> None:
    """PNG: pooled spectral change (dB) and envelope change (dB) of the measured period against the model's."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, group, x, label in ((axes[0], "gws", FREQUENCIES_HZ, "frequency (Hz)"),
                                (axes[1], "envelope", None, "time after impact (ms)")):
        d, s = measured.pooled(group)
        x = x if x is not None else 1e3 * (WINDOW_S[0] + ENVELOPE_SLICE_S * (np.arange(d.size) + 0.5))
        ax.fill_between(x, d - 2 * s, d + 2 * s, color="0.8", label="measured change +-2 se")
        ax.plot(x, d, "k", lw=1.3, label="measured change")
        ax.plot(x, before.pooled(group)[0], "tab:blue", lw=1.0, label="model, no effect")
        if after is not None:
            ax.plot(x, after.pooled(group)[0], "tab:red", lw=1.0, label=f"model with {report['mechanism']}")
        if group == "gws":
            ax.set_xscale("log")
        ax.axhline(0, color="0.5", lw=0.5)
        ax.set_xlabel(label)
        ax.set_ylabel("change from the baseline (dB)")
        ax.legend(fontsize=8)
    fit = report["fit"]
    fig.suptitle(f"{report.get('crossing_id', '')}: {report['mechanism']}, misfit {fit['before']:.1f} -> "
                 f"{fit['after']:.1f} (noise floor {fit['noise_floor']:.2f})")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
