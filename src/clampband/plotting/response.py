"""Time responses: the steady period with its spectra (Fig. 12) and a frequency step (Fig. 14)."""

from __future__ import annotations

import numpy as np

from .common import new_axes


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
    ax = new_axes(ax, figsize=(8.0, 3.8))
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


def plot_time_history(h, ax=None):
    """Payload displacement and flange opening (mm) of a TimeHistory against time."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 3.6))
    ax.plot(h.t, h.x[:, 0] * 1e3, lw=0.8, label="payload z")
    ax.plot(h.t, h.x[:, 1] * 1e3, lw=0.8, label="flange opening z_r")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("displacement (mm)")
    ax.set_title(f"time history ({h.method} solver)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return ax
