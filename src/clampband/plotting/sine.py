"""Plots of sine-vibration results (matplotlib imported inside the functions)."""

from __future__ import annotations

import numpy as np

_COLORS = {("stepped", "up"): "C0", ("stepped", "down"): "C1",
           ("swept", "up"): "C2", ("swept", "down"): "C3"}


def _label(r):
    if r.kind == "swept":
        return f"swept {r.direction} {r.attrs.get('rate_oct_per_min', 0):g} oct/min"
    return f"stepped {r.direction}"


def swept_minus_stepped(swept, stepped, name: str = "payload_g") -> tuple[np.ndarray, np.ndarray]:
    """Relative difference ``swept / stepped - 1`` of ``name`` on the stepped grid.

    The swept per-cycle envelope is interpolated (log frequency) at the stepped
    frequencies inside the swept range.
    """
    f = stepped.frequency_hz
    inside = (f >= swept.frequency_hz[0]) & (f <= swept.frequency_hz[-1])
    fs = f[inside]
    sw = np.interp(np.log(fs), np.log(swept.frequency_hz), swept.data[name])
    return fs, sw / stepped.data[name][inside] - 1.0


def plot_sine(stepped, swept=(), notch=None, limits=None, title: str | None = None):
    """Six panels: input, payload g, amplification, interface force, joint opening, swept-stepped.

    Parameters
    ----------
    stepped : list of SineResponse (stepped, un-notched)
    swept : list of SineResponse (swept; the notched input's when ``notch`` is given)
    notch : NotchResult, optional (the notched input and its stepped response)
    limits : Limits, optional (drawn as dashed lines)
    title : figure title

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(12, 11), sharex=True)
    ax_in, ax_pay, ax_amp, ax_T, ax_zr, ax_diff = axes.ravel()
    caps = stepped[0].capacities
    for r in list(stepped) + list(swept):
        c = _COLORS.get((r.kind, r.direction), "k")
        ls = "-" if r.kind == "stepped" else "-"
        lw = 1.6 if r.kind == "stepped" else 0.9
        f = r.frequency_hz
        kw = dict(color=c, lw=lw, ls=ls, label=_label(r), alpha=0.9)
        ax_pay.plot(f, r.data["payload_g"], **kw)
        ax_amp.plot(f, r.data["amplification"], **kw)
        ax_T.plot(f, r.data["interface_force_N"] / 1e3, **kw)
        ax_zr.plot(f, r.data["zr_max_m"] * 1e3, **kw)
    s0 = stepped[0]
    ax_in.plot(s0.frequency_hz, s0.data["input_g"], "k-", lw=1.6, label="spec")
    if notch is not None:
        ax_in.plot(notch.frequency_hz, notch.notched_input_g, "m-", lw=1.6, label="notched input")
        nr = notch.notched
        kw = dict(color="m", lw=1.4, ls="--", label="stepped, notched input")
        ax_pay.plot(nr.frequency_hz, nr.data["payload_g"], **kw)
        ax_amp.plot(nr.frequency_hz, nr.data["amplification"], **kw)
        ax_T.plot(nr.frequency_hz, nr.data["interface_force_N"] / 1e3, **kw)
        ax_zr.plot(nr.frequency_hz, nr.data["zr_max_m"] * 1e3, **kw)
        for n in notch.notches:
            for ax in (ax_in, ax_pay):
                ax.axvspan(n.f_start_hz, n.f_end_hz, color="m", alpha=0.08)
    ax_T.axhline(caps.slip_capacity_N / 1e3, color="r", ls=":", lw=1.2,
                 label=f"slip capacity T_max {caps.slip_capacity_N / 1e3:.0f} kN")
    ax_T.axhline(caps.gap_onset_N / 1e3, color="orange", ls=":", lw=1.2,
                 label=f"gap-onset tension {caps.gap_onset_N / 1e3:.0f} kN")
    if limits is not None:
        act = limits.active()
        if "payload_g" in act:
            ax_pay.axhline(act["payload_g"], color="k", ls="--", lw=1, label="limit")
        if "interface_force_N" in act:
            ax_T.axhline(act["interface_force_N"] / 1e3, color="k", ls="--", lw=1, label="limit")
        if "zr_max_m" in act:
            ax_zr.axhline(act["zr_max_m"] * 1e3, color="k", ls="--", lw=1, label="limit")
    ax_zr.axhline(0.0, color="grey", lw=0.6)
    # swept vs stepped: same direction, same input
    base = {r.direction: r for r in ([notch.notched] if notch is not None else stepped)}
    for r in swept:
        ref = base.get(r.direction) or next(iter(base.values()))
        fs, d = swept_minus_stepped(r, ref)
        ax_diff.plot(fs, 100 * d, color=_COLORS.get((r.kind, r.direction), "k"), lw=1.2,
                     label=f"{_label(r)} vs {_label(ref)}")
    ax_diff.axhline(0.0, color="grey", lw=0.6)
    if not swept:
        ax_diff.text(0.5, 0.5, "no swept simulation (--stepped)", transform=ax_diff.transAxes,
                     ha="center", va="center", color="grey")
    ax_in.set_ylabel("base acceleration (g, 0-pk)")
    ax_pay.set_ylabel("payload acceleration |z''| peak (g)")
    ax_amp.set_ylabel("amplification payload g / input g")
    ax_T.set_ylabel("interface axial load |T| peak (kN)")
    ax_zr.set_ylabel("joint opening max z_r (mm)")
    ax_diff.set_ylabel("payload g: swept / stepped - 1 (%)")
    for ax in axes.ravel():
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("frequency (Hz)")
    fig.suptitle(title or "sine vibration response")
    fig.tight_layout()
    return fig


def plot_sine_payload(r, ax=None):
    """Payload acceleration (g) of one SineResponse against frequency, into ``ax``.

    Returns the Axes (a new figure's without ``ax``).
    """
    from .common import new_axes

    ax = new_axes(ax)
    ax.plot(r.frequency_hz, r.data["payload_g"], label=f"{r.kind} {r.direction}")
    ax.set_xscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("payload acceleration (g)")
    ax.legend(fontsize=8)
    return ax


def plot_notch(res, ax=None):
    """The spec input and the notched input (g) of a NotchResult, notches shaded.

    Returns the Axes (a new figure's without ``ax``).
    """
    from .common import new_axes

    ax = new_axes(ax)
    f = res.frequency_hz
    ax.plot(f, res.spec.acceleration_g(f), "k-", lw=1.6, label="spec")
    ax.plot(f, res.notched_input_g, "m-", lw=1.4, label="notched input")
    for n in res.notches:
        ax.axvspan(n.f_start_hz, n.f_end_hz, color="m", alpha=0.08)
    ax.set_xscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("base acceleration (g, 0-pk)")
    ax.set_title(f"notching: {len(res.notches)} notch(es); limits: {res.limits.describe()}",
                 fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax
