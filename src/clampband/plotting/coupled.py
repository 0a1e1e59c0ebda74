"""The joint between real structures: transmissibility at the output DOFs."""

from __future__ import annotations

import numpy as np

from .common import new_axes


def plot_coupled_response(resp, ax=None):
    """Acceleration transmissibility from the base of each output DOF (failed points missing)."""
    ax = new_axes(ax)
    for sw in resp.sweeps:
        order = np.argsort(sw.freqs)
        for name in resp.outputs:
            tr = np.where(sw.converged, resp.transmissibility(sw, name), np.nan)[order]
            ax.semilogy(sw.freqs[order], tr, "-" if sw.direction == "up" else "--", lw=1.4,
                        label=f"{name} ({sw.direction})")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("acceleration transmissibility from the base")
    a = resp.sweeps[0].base_amplitude_m
    level = (f"base amplitude {a[0] * 1e3:g} mm" if np.all(a == a[0])
             else "base amplitude of the sine spec")
    ax.set_title(level, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return ax


def plot_coupled_period(ss, ax=None):
    """Displacement of each output DOF over the steady period (mm)."""
    ax = new_axes(ax)
    for i, name in enumerate(ss.outputs):
        ax.plot(ss.t * 1e3, ss.output_q[:, i] * 1e3, lw=1.4, label=name)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("displacement (mm)")
    ax.set_title(f"{ss.frequency_hz:g} Hz, period {ss.period_multiple} T [{ss.status}]",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax
