"""Figures in the paper's style. matplotlib is imported here only."""

from __future__ import annotations

import numpy as np


def _axes(ax=None, figsize=(6.4, 4.4)):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def plot_static(result, ax=None, extensometer: bool = True, label: str | None = None):
    """Axial force against relative axial displacement, Fig. 11."""
    ax = _axes(ax)
    S = result.params.S
    name = label or f"S = {S / 1e3:g} kN"
    ax.plot(result.Z_R * 1e3, result.T / 1e3, "-", lw=1.8, label=f"Eq. (23), {name}")
    if extensometer:
        ax.plot(result.Z_R_extensometer * 1e3, result.T / 1e3, "--", lw=1.2,
                label=f"extensometer reading, {name}")
    ax.axhline(result.slip_capacity_N / 1e3, color="0.5", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0], result.slip_capacity_N / 1e3, " T_max", va="bottom",
            color="0.4", fontsize=8)
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("relative axial displacement Z_R (mm)")
    ax.set_ylabel("axial force T (kN)")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return ax


def mark_jumps(ax, jumps_hz, **kw):
    for f in np.atleast_1d(jumps_hz):
        ax.axvline(f, color="tab:red", ls="--", lw=0.9, **kw)
