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


def plot_bending_sine(stepped, swept=None, title: str | None = None):
    """Sine test of the sector model: two panels over frequency.

    Top: the payload's rocking amplitude (deg), the stepped sine per direction (lines)
    and the swept sine's per-cycle envelope (thin); bottom: the largest tension line
    load of any sector (N/m) with the sector's gap-onset and slip-onset levels.

    Parameters
    ----------
    stepped : clampband.analysis.bending.BendingResponse, optional
    swept : clampband.sine.swept.BendingSweptSine, optional (one of the two is needed)
    title : figure title
    """
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7.0, 6.4), sharex=True, layout="constrained")
    for i, sw in enumerate(stepped.sweeps if stepped is not None else ()):
        order = np.argsort(sw.freqs)
        ok = sw.converged[order]
        f = sw.freqs[order]
        ls = "-" if sw.direction == "up" else "--"
        ax.plot(f, np.where(ok, sw.rocking_deg[order], np.nan), ls, color=f"C{i}", lw=1.6,
                label=f"stepped {sw.direction}")
        bx.plot(f, np.where(ok, sw.line_load_max[order].max(axis=1), np.nan) / 1e3, ls,
                color=f"C{i}", lw=1.6)
        if (~ok).any():
            ax.plot(f[~ok], np.zeros(int((~ok).sum())), "x", color="red", ms=5,
                    label="failed point" if i == 0 else None)
    for j, sw in enumerate(swept.sweeps if swept is not None else ()):
        rate = sw.attrs.get("rate_oct_per_min", float("nan"))
        c = f"C{2 + j}"
        ax.plot(sw.freqs, sw.rocking_deg, color=c, lw=0.7, alpha=0.9,
                label=f"swept {sw.direction} {rate:g} oct/min (per cycle)")
        bx.plot(sw.freqs, sw.line_load_max.max(axis=1) / 1e3, color=c, lw=0.7, alpha=0.9)
    first = stepped if stepped is not None else swept
    lv = first.levels
    bx.axhline(lv["gap_onset"] / 1e3, color="k", ls=":", lw=1.0, label="gap onset")
    bx.axhline(lv["slip_onset"] / 1e3, color="0.4", ls="-.", lw=1.0, label="slip onset")
    ax.set_ylabel("payload rocking amplitude (deg)")
    bx.set_ylabel("largest line load (kN/m)")
    bx.set_xlabel("frequency (Hz)")
    ax.set_xscale("log")
    from matplotlib.ticker import ScalarFormatter

    bx.xaxis.set_major_formatter(ScalarFormatter())
    bx.xaxis.set_minor_formatter(ScalarFormatter())
    for a in (ax, bx):
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    ax.set_title(title or f"{first.input_axes} base input, {first.sectors} sectors",
                 fontsize=9)
    return fig


def plot_sector_attractors(res, model):
    """The coexisting steady states of the sector model at one frequency.

    Top: each attractor's rocking angle (deg; the payload's axial displacement in mm
    without a rocking DOF) over its response period; bottom: its largest tension line
    load per sector over the angle, with the sector's gap-onset level when given.

    Parameters
    ----------
    res : clampband.attractors.search.AttractorSet (of a SectorModel)
    model : clampband.attractors.sectors.SectorModel
    """
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7.0, 6.4), layout="constrained")
    rock = model._rock
    th = np.degrees(model.bending.theta)
    order = np.argsort(th)
    for i, a in enumerate(res.attractors):
        ss = a.steady_state
        t = np.asarray(ss.t) * res.frequency_hz
        y = np.degrees(ss.x[:, rock]) if rock is not None else ss.x[:, 0] * 1e3
        d = a.describe
        lab = (f"#{i}: k = {a.period_multiple}, rocking {d['rocking_deg']:.3g} deg, "
               f"p_max {d['line_load_max_N_per_m'] / 1e3:.3g} kN/m, basin "
               f"{100 * a.basin_fraction:.0f} %" + ("  (from rest)" if i == res.from_rest
                                                    else ""))
        ax.plot(t, y, lw=1.4, color=f"C{i}", label=lab)
        n = model.system.n_dofs
        zh = np.zeros(len(ss.x))
        if model.input_axes != "lateral":
            zh = model.amplitude(res.frequency_hz) * np.sin(2 * np.pi * t)
        p = model.bending.line_loads(ss.x[:, :n], zh)
        bx.plot(th[order], p.max(axis=0)[order] / 1e3, "o-", ms=3, color=f"C{i}")
    lv = model.levels()
    bx.axhline(lv["gap_onset"] / 1e3, color="k", ls=":", lw=1.0, label="gap onset")
    bx.axhline(lv["slip_onset"] / 1e3, color="0.4", ls="-.", lw=1.0, label="slip onset")
    bx.legend(fontsize=7)
    ax.set_xlabel("time (excitation periods)")
    ax.set_ylabel("payload rocking angle (deg)" if rock is not None
                  else "payload axial displacement (mm)")
    bx.set_xlabel("angle theta (deg)")
    bx.set_ylabel("largest line load in the period (kN/m)")
    ax.set_title(f"{res.frequency_hz:g} Hz, {model.input_axes} input, {model.sectors} "
                 f"sectors: {len(res.attractors)} stable steady state(s)", fontsize=9)
    ax.legend(fontsize=7)
    for a in (ax, bx):
        a.grid(alpha=0.3)
    return fig


def plot_sector_diagram(diagram, model, ax=None):
    """Every attractor of the sector model per grid frequency (rocking amplitude, deg),
    sized by basin share and coloured by period multiple; continued branches on top
    (stable solid, unstable dashed)."""
    ax = new_axes(ax)
    to_deg = model._rock is not None and model.response == model._rock
    conv = np.degrees if to_deg else (lambda v: np.asarray(v) * 1e3)
    for b in diagram.branches:
        if not len(b.value):
            continue
        amp = conv(b.amplitude)
        st = np.asarray(b.stable, bool)
        ax.plot(b.value, np.where(st, amp, np.nan), "-", color="0.3", lw=1.0)
        ax.plot(b.value, np.where(~st, amp, np.nan), "--", color="0.5", lw=0.8)
    seen = set()
    for f, s in zip(diagram.frequencies_hz, diagram.sets):
        for a in s.attractors:
            k = a.period_multiple
            ax.plot(f, conv(a.amplitude), "o", color=f"C{(k - 1) % 10}",
                    ms=3 + 6 * np.sqrt(a.basin_fraction),
                    label=f"k = {k}" if k not in seen else None)
            seen.add(k)
    ax.set_xlabel("excitation frequency (Hz)")
    ax.set_ylabel("rocking amplitude (deg)" if to_deg else "payload axial amplitude (mm)")
    ax.set_title(f"{model.input_axes} input, {model.sectors} sectors: attractors (dots, "
                 "size: basin share)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax
