"""Figures of the FE identification: analogues of the paper's Figs. 7 and 8.

matplotlib is imported inside the functions only.
"""

from __future__ import annotations

import numpy as np


def plot_fe_fig7(result, axes=None):
    """Fig. 7 analogue: ``R_f`` (a) and ``r_c`` (b) against ``z_r`` for each load phase.

    Parameters
    ----------
    result : :class:`clampband.fe.identify.FEResult`.
    axes : two matplotlib axes (created if None).
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    p = result.params
    last = int(result.cycle.max())
    for ph in ("tension-loading", "tension-unloading", "compression-loading",
               "compression-unloading"):
        b = result.branch(ph, last)
        if b.size == 0:
            continue
        z = result.z_r[b] * 1e3
        axes[0].plot(z, result.R_f[b] * 1e3, "o-", ms=3, label=ph)
        axes[1].plot(z, result.r_c[b] * 1e3, "o-", ms=3, label=ph)
    axes[0].axhline(p.Rf0 * 1e3, color="k", ls="--", lw=0.8, label="$R_{f0}$")
    axes[0].set(xlabel="$z_r$ (mm)", ylabel="$R_f$ (mm)", title="(a) acting radius of $f_v$")
    axes[1].axhline(0.0, color="k", ls="--", lw=0.8)
    axes[1].set(xlabel="$z_r$ (mm)", ylabel="$r_c$ (mm)",
                title="(b) acting point of $f_c$ from $R_1$")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[0].figure.suptitle(f"FE (CalculiX), S = {p.S / 1e3:.3g} kN, "
                            f"T = {result.program.T_max / 1e3:.4g} kN, H = "
                            f"{result.mesh_size * 1e3:.3g} mm (Fig. 7 analogue)", fontsize=9)
    return axes


def plot_fe_fig8(result, axes=None):
    """Fig. 8 analogue: load, ``z_r``, ``f_n`` and ``f_f`` through the load cycles.

    The abscissa is the load-step time (preload 0..1, each load step one unit).
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    # step time: the step number minus one plus the fraction inside the step
    x = np.zeros(result.step.size)
    for s in np.unique(result.step):
        idx = np.nonzero(result.step == s)[0]
        x[idx] = (s - 1) + np.arange(1, idx.size + 1) / idx.size
    axes[0].plot(x, result.T / 1e3, "k.-")
    axes[0].set(ylabel="T (kN)")
    axes[1].plot(x, result.z_r * 1e3, "b.-")
    axes[1].set(ylabel="$z_r$ (mm)")
    axes[2].plot(x, result.f_n / 1e3, "r.-", label="$f_n$")
    axes[2].plot(x, result.f_f / 1e3, "g.-", label="$f_f$")
    axes[2].plot(x, result.params.mu * result.f_n / 1e3, "g:", lw=0.8, label=r"$\mu f_n$")
    axes[2].plot(x, -result.params.mu * result.f_n / 1e3, "g:", lw=0.8)
    axes[2].set(ylabel="force (kN/m)", xlabel="load step (1: preload)")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"FE load cycle, S = {result.params.S / 1e3:.3g} kN (Fig. 8 analogue)",
                      fontsize=9)
    return axes


def plot_fe_identification(result):
    """Both figures in one (a Figure; :meth:`clampband.fe.identify.FEResult.plot` saves it)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 9))
    gs = fig.add_gridspec(3, 2, height_ratios=[1, 1, 1])
    ax7 = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])]
    plot_fe_fig7(result, ax7)
    ax8 = [fig.add_subplot(gs[1, :])]
    ax8.append(fig.add_subplot(gs[2, 0]))
    ax8.append(fig.add_subplot(gs[2, 1]))
    # compact Fig. 8: z_r and forces over the cycle; load on a twin axis
    x = np.arange(result.step.size)
    ax8[0].plot(x, result.z_r * 1e3, "b.-", label="$z_r$")
    ax8[0].set(ylabel="$z_r$ (mm)", xlabel="converged increment")
    tw = ax8[0].twinx()
    tw.plot(x, result.T / 1e3, "k:", label="T")
    tw.set_ylabel("T (kN)")
    ax8[0].set_title("Fig. 8 analogue: load cycle", fontsize=9)
    ax8[1].plot(x, result.f_n / 1e3, "r.-", label="$f_n$")
    ax8[1].plot(x, result.f_f / 1e3, "g.-", label="$f_f$")
    ax8[1].set(xlabel="converged increment", ylabel="kN/m")
    ax8[1].legend(fontsize=8)
    plot_fe_load_displacement(result, ax8[2])
    for ax in ax8:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_fe_load_displacement(result, ax):
    """Applied load T (kN) against ``Z_R = 2 z_r`` (mm) of an FE run, into ``ax``."""
    ax.plot(2 * result.z_r * 1e3, result.T / 1e3, "b.-")
    ax.set(xlabel="$Z_R = 2 z_r$ (mm)", ylabel="T (kN)", title="load-displacement")
    return ax


def plot_identified_contact(law, ax=None):
    """The tabulated law of an IdentifiedContact: ``R_f`` and ``r_c`` (mm) against ``z_r``
    (mm), with the paper's constant ``R_f`` dotted."""
    from .common import new_axes

    ax = new_axes(ax)
    z = law.z_r * 1e3
    ax.plot(z, law.R_f * 1e3, "b.-", label="$R_f$ (acting radius of $f_v$)")
    ax.plot(z, law.r_c * 1e3, "r.-", label="$r_c$ (acting point of $f_c$ from $R_1$)")
    if np.isfinite(law.Rf0):
        ax.axhline(law.Rf0 * 1e3, color="b", ls=":", lw=1, label="paper's constant $R_f$")
    ax.set(xlabel="$z_r$ (mm)", ylabel="mm",
           title=f"identified contact law, $k_p$ = {law.k_p:.3g} N/m")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax
