"""Frequency responses from stepped sweeps, Fig. 13."""

from __future__ import annotations

import numpy as np

from .common import new_axes


def mark_jumps(ax, jumps_hz, **kw):
    for f in np.atleast_1d(jumps_hz):
        ax.axvline(f, color="tab:red", ls="--", lw=0.9, **kw)


def plot_frf(frf, ax=None, log: bool = True):
    """Payload amplitude against excitation frequency, with and without the joint (Fig. 13)."""
    ax = new_axes(ax, figsize=(7.5, 4.6))
    f = frf.frequency_hz
    if frf.up is not None:
        ax.plot(f, frf.ascending("up", "amplitude") * 1e3, "-", color="tab:blue", lw=1.4,
                label="clamp band joint, sweep up")
    if frf.down is not None:
        ax.plot(f, frf.ascending("down", "amplitude") * 1e3, "--", color="tab:orange", lw=1.2,
                label="clamp band joint, sweep down")
    ax.plot(f, frf.linear_amplitude * 1e3, ":", color="k", lw=1.2,
            label="rings fixed together, Eq. (24) (k_s/2)")
    ax.plot(f, frf.linear_amplitude_paper * 1e3, ":", color="0.55", lw=1.0,
            label="Eq. (24) with k_s (paper's 242 Hz)")
    for d in ("up", "down"):
        sw = getattr(frf, d)
        if sw is None:
            continue
        pm = frf.ascending(d, "period_multiple")
        sub = pm > 1
        if np.any(sub):
            ax.plot(f[sub], frf.ascending(d, "amplitude")[sub] * 1e3, ".", ms=3,
                    color="tab:green", label=f"subharmonic (k > 1), {d}" if d == "up" else None)
    mark_jumps(ax, frf.jumps_hz)
    if len(frf.jumps_hz):
        ax.plot([], [], color="tab:red", ls="--", lw=0.9, label="jumps")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel("payload amplitude (mm)")
    ax.set_title(f"Z_H = {frf.params.Z_H * 1e3:g} mm, method: {frf.method}", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return ax
