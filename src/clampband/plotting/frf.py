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
    ax.set_title(f"Z_H = {frf.excitation.amplitude_m * 1e3:g} mm, method: {frf.method}", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return ax


def plot_started_sweeps(halves, start_hz: float, start_amplitude_m: float,
                        period_multiple: int, reference_m=None, ax=None, log: bool = True):
    """Stepped sines started on one attractor: ``halves`` ``{"up": FrfResult, "down": ...}``
    (each its own single-direction sweep from ``start_hz``), the start marked, and the
    rings-fixed linear response ``reference_m`` (Eq. (24), over the up half's grid)."""
    ax = new_axes(ax, figsize=(7.5, 4.6))
    styles = {"up": ("-", "tab:blue"), "down": ("--", "tab:orange")}
    for d, fr in halves.items():
        ls, col = styles[d]
        ax.plot(fr.frequency_hz, fr.ascending(d, "amplitude") * 1e3, ls, color=col, lw=1.4,
                marker=".", ms=3, label=f"stepped sine {d} from the k = {period_multiple} "
                                        "attractor")
        for j in fr.jumps_hz:
            ax.axvline(j, color="tab:red", ls=":", lw=0.9)
    if reference_m is not None:
        f, z = reference_m
        ax.plot(f, np.asarray(z) * 1e3, ":", color="k", lw=1.0,
                label="rings fixed together, Eq. (24) (k_s/2)")
    ax.plot([start_hz], [start_amplitude_m * 1e3], "o", color="tab:green", label="start")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel("payload amplitude (mm)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return ax
