"""The joint under bending: rocking response against frequency, and the theta-t map."""

from __future__ import annotations

import numpy as np

from .common import new_axes


def plot_bending_response(resp, ax=None):
    """Rocking amplitude (deg) against frequency per sweep direction; failed points missing."""
    ax = new_axes(ax)
    for sw in resp.sweeps:
        order = np.argsort(sw.freqs)
        r = np.where(sw.converged, sw.rocking_deg, np.nan)[order]
        ax.plot(sw.freqs[order], r, "-" if sw.direction == "up" else "--", lw=1.6,
                label=f"rocking, {sw.direction}")
        bad = ~sw.converged[order]
        if bad.any():
            ax.plot(sw.freqs[order][bad], np.zeros(bad.sum()), "x", color="red", ms=5,
                    label="failed point")
    if resp.input_axes != "lateral":
        tw = ax.twinx()
        for sw in resp.sweeps:
            order = np.argsort(sw.freqs)
            tw.plot(sw.freqs[order], np.where(sw.converged, sw.z_amplitude_m, np.nan)[order]
                    * 1e3, ":", color="0.4", lw=1.0)
        tw.set_ylabel("payload axial amplitude (mm, dotted)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("payload rocking amplitude (deg)")
    level = (f"{resp.acceleration_g:g} g" if resp.acceleration_g is not None
             else f"{resp.sweeps[0].amplitude_m[0] * 1e3:g} mm")
    ax.set_title(f"{resp.input_axes} base input {level}, {resp.sectors} sectors", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_theta_time(m, levels, ax=None):
    """Tension line load over the angle and one period (a colour map), gap onset contoured."""
    ax = new_axes(ax)
    th = np.degrees(m.theta)
    order = np.argsort(th)
    T = m.t * m.frequency_hz  # in excitation periods
    pc = ax.pcolormesh(th[order], T, m.line_load[:, order] / 1e3, shading="nearest",
                       cmap="RdBu_r")
    ax.figure.colorbar(pc, ax=ax, label="tension line load (kN/m)")
    if m.line_load.max() > levels["gap_onset"] > m.line_load.min() and th.size > 1:
        ax.contour(th[order], T, m.line_load[:, order], levels=[levels["gap_onset"]],
                   colors="k", linewidths=0.8)
    ax.set_xlabel("angle theta (deg)")
    ax.set_ylabel("time (excitation periods)")
    ax.set_title(f"{m.frequency_hz:g} Hz ({m.direction}); black: gap onset", fontsize=9)
    return ax


def plot_rocking_levels(res, ax=None):
    """Rocking peak frequency against the lateral level; dotted: joint closed."""
    ax = new_axes(ax)
    ax.errorbar(res.levels_g, res.peak_hz, yerr=0.5 * res.step_hz, fmt="o-", capsize=3,
                label=f"peak of the up sweep ({res.sectors} sectors)")
    ax.axhline(res.linear_hz, color="0.4", ls=":", label="joint closed (linear)")
    ax.set_xlabel("lateral base acceleration (g)")
    ax.set_ylabel("rocking resonance (Hz)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax
