"""The joint under bending: the F-M capacity envelope and the line load around the ring."""

from __future__ import annotations

import numpy as np

from .common import new_axes

_LEVEL_STYLE = {"gap_onset": ("tab:blue", "gap onset"), "slip_onset": ("tab:orange",
                "slip onset"), "ultimate": ("tab:red", "wedge slips out")}


def plot_envelope(env, ax=None):
    """Bending moment against axial load for each level; dashed: the line-load formula."""
    ax = new_axes(ax)
    F = env.axial_N / 1e3
    for level, (color, label) in _LEVEL_STYLE.items():
        ax.plot(F, env.moment[level] / 1e3, "-", color=color, lw=1.8,
                label=f"{label} ({env.sectors} sectors)")
        ax.plot(F, env.moment_linear[level] / 1e3, "--", color=color, lw=1.0,
                label=f"{label}, line-load formula")
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("axial load F (kN, tension > 0)")
    ax.set_ylabel("bending moment M (kN m)")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    ax.set_title("capacity envelope of the clamp band joint", fontsize=9)
    return ax


def plot_line_load(dist, ax=None):
    """Line load per sector against the angle, with the formula and the three levels."""
    ax = new_axes(ax)
    th = np.degrees(dist.theta)
    order = np.argsort(th)
    ax.plot(th[order], dist.line_load[order] / 1e3, "o-", ms=3, lw=1.5,
            label=f"{dist.sectors} sectors")
    lin = np.broadcast_to(dist.line_load_linear, dist.theta.shape)
    ax.plot(th[order], lin[order] / 1e3, "--", color="0.3", lw=1.0,
            label="line-load formula")
    for level, (color, label) in _LEVEL_STYLE.items():
        ax.axhline(getattr(dist.levels, level) / 1e3, color=color, lw=0.8, ls=":",
                   label=label)
    ax.set_xlabel("angle theta (deg)")
    ax.set_ylabel("tension line load (kN/m)")
    ax.set_title(f"F = {dist.F / 1e3:g} kN, M = {dist.M / 1e3:g} kN m", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax
