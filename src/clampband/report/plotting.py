"""Figures in the paper's style. matplotlib is imported here only."""

from __future__ import annotations

import numpy as np


def finish(artist, path=None, dpi: int = 130):
    """The figure of ``artist`` (an Axes or a Figure), saved to ``path`` when given.

    Every result's ``plot(ax=None, path=None)`` ends here, so a script gets the
    figure back (``fig.show()``, ``plt.show()``) and a path writes the file
    (the format from its suffix: .png, .svg, .pdf).
    """
    fig = getattr(artist, "figure", artist)
    if path is not None:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return fig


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


def plot_frf(frf, ax=None, log: bool = True):
    """Payload amplitude against excitation frequency, with and without the joint (Fig. 13)."""
    ax = _axes(ax, figsize=(7.5, 4.6))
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


def plot_time_response(resp, fig=None, periods_shown: int | None = None):
    """Joint surface and payload responses over the steady period, with spectra (Fig. 12)."""
    import matplotlib.pyplot as plt

    ss, sm = resp.steady, resp.summary
    if fig is None:
        fig = plt.figure(figsize=(8.0, 5.2), layout="constrained")
    axs = fig.subplots(2, 2, width_ratios=[2.2, 1])
    # repeat the steady period to show a few excitation periods
    k = max(ss.period_multiple, 1)
    reps = max(1, (periods_shown or 4) // k)
    T = ss.t[-1] + (ss.t[1] - ss.t[0]) if len(ss.t) > 1 else 0.0
    t = np.concatenate([ss.t + i * T for i in range(reps)])
    z = np.tile(ss.x[:, 0], reps)
    zr = np.tile(ss.x[:, 1], reps)
    axs[0, 0].plot(t * 1e3, z * 1e3, color="tab:blue")
    axs[0, 0].axhline(sm.mean * 1e3, color="tab:blue", ls=":", lw=0.8)
    axs[0, 0].set_ylabel("payload z (mm)")
    axs[1, 0].plot(t * 1e3, zr * 1e3, color="tab:red")
    axs[1, 0].axhline(0.0, color="0.6", lw=0.6)
    axs[1, 0].set_ylabel("joint surface z_r (mm)")
    axs[1, 0].set_xlabel("time (ms)")
    for ax, lines, col in ((axs[0, 1], sm.harmonics_z, "tab:blue"),
                           (axs[1, 1], sm.harmonics_zr, "tab:red")):
        if lines:
            o = [float(ln.order) for ln in lines]
            a = [ln.amplitude * 1e3 for ln in lines]
            ax.bar(o, a, width=0.08, color=col)
            ax.set_yscale("log")
            for ln in sorted(lines, key=lambda ln: -ln.amplitude)[:3]:
                ax.annotate(ln.label, (float(ln.order), ln.amplitude * 1e3), fontsize=7,
                            ha="center", va="bottom")
        ax.set_xlim(0, 6)
        ax.set_ylabel("amplitude (mm)")
    axs[1, 1].set_xlabel("order (multiple of f)")
    fig.suptitle(f"f = {sm.frequency_hz:g} Hz: period {sm.period_multiple} T, "
                 f"amplitude {sm.amplitude * 1e3:.3g} mm, mean {sm.mean * 1e3:.3g} mm",
                 fontsize=9)
    for ax in axs.flat:
        ax.grid(alpha=0.3)
    return fig


def plot_time_trace(resp, ax):
    """Payload displacement over the steady period(s), into ``ax`` (one panel of Fig. 12)."""
    ss, sm = resp.steady, resp.summary
    ax.plot(ss.t * 1e3, ss.x[:, 0] * 1e3, color="tab:blue")
    ax.axhline(sm.mean * 1e3, color="tab:blue", ls=":", lw=0.8)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("payload z (mm)")
    ax.set_title(f"f = {sm.frequency_hz:g} Hz, period {sm.period_multiple} T", fontsize=9)
    ax.grid(alpha=0.3)
    return ax


def period_envelope(t, z, period_t, window: int = 4):
    """Largest and smallest ``z`` over ``window`` excitation periods from each ``period_t``.

    Returns ``(t_mid, z_max, z_min)``: a peak-hold envelope that shows the
    branches of a long trace which, drawn sample by sample, is a solid band.
    The window spans several excitation periods so that a subharmonic response
    (period 2T, 4T) gives a steady envelope, not one that alternates.
    """
    t, z, pt = np.asarray(t), np.asarray(z), np.asarray(period_t)
    start = np.searchsorted(t, pt)
    keep = np.concatenate([np.diff(start) > 0, [start[-1] < t.size]]) if start.size else start
    start, pt = start[keep], pt[keep]
    if start.size == 0:
        return np.empty(0), np.empty(0), np.empty(0)
    z_max = np.maximum.reduceat(z, start)
    z_min = np.minimum.reduceat(z, start)
    ends = np.append(t[start[1:] - 1], t[-1])
    mid = 0.5 * (t[start] + ends)
    w = max(1, min(int(window), z_max.size))
    if w > 1:  # running max/min over w periods, centred
        from numpy.lib.stride_tricks import sliding_window_view

        z_max = sliding_window_view(z_max, w).max(axis=1)
        z_min = sliding_window_view(z_min, w).min(axis=1)
        mid = sliding_window_view(mid, w).mean(axis=1)
    return mid, z_max, z_min


def plot_jump(sim, ax=None):
    """Payload displacement through a frequency step f1 -> f2 -> f1 (Fig. 14).

    The raw trace (hundreds of periods) is drawn faint; on top, the largest and
    smallest displacement of each excitation period (peak hold), so the branch
    the response is on, and the jump between branches, stay visible.
    """
    ax = _axes(ax, figsize=(8.0, 3.8))
    z = sim.x[:, 0] * 1e3
    ax.plot(sim.t, z, lw=0.3, color="tab:blue", alpha=0.35, rasterized=True,
            label="payload z (raw trace)")
    tm, zmax, zmin = period_envelope(sim.t, z, sim.period_t)
    ax.plot(tm, zmax, color="k", lw=1.1, label="largest / smallest z over 4 periods")
    ax.plot(tm, zmin, color="k", lw=1.1)
    t = 0.0
    for f, d in sim.schedule:
        ax.axvspan(t, t + d, color="0.93" if f == sim.schedule[0][0] else "0.83", zorder=-1)
        t += d
    top = ax.get_ylim()[1]
    t = 0.0
    for f, d in sim.schedule:
        ax.text(t + d / 2, top, f"{f:g} Hz", ha="center", va="top", fontsize=8)
        t += d
    ax.set_xlabel("time (s)")
    ax.set_ylabel("payload displacement (mm)")
    ax.legend(fontsize=8, loc="lower right")
    return ax
