"""Figures of parameter studies: Fig. 15 (wedge), Fig. 16 (preload), UQ, generic grids.

matplotlib is imported inside the functions only. Each returns a Figure.
"""

from __future__ import annotations

import numpy as np


def _fig(nrows=1, ncols=1, figsize=(6.4, 4.4)):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, layout="constrained",
                             squeeze=False)
    return fig, axes


def plot_wedge(ds):
    """Fig. 15: (a) primary resonance frequency and (b) its amplitude against alpha."""
    fig, ax = _fig(1, 2, (9.6, 3.8))
    a = ds["alpha"].values
    ax[0, 0].plot(a, ds["resonance_hz"].values, "o-", color="tab:blue")
    ax[0, 0].set_ylabel("primary resonance frequency (Hz)")
    ax[0, 1].plot(a, ds["resonance_amplitude_m"].values * 1e3, "s-", color="tab:red")
    ax[0, 1].set_ylabel("resonance amplitude (mm)")
    for i, lab in enumerate("ab"):
        ax[0, i].set_xlabel("wedge angle alpha (deg)")
        ax[0, i].grid(alpha=0.3)
        ax[0, i].set_title(f"({lab})", loc="left", fontsize=9)
    fig.suptitle(f"Fig. 15 analogue ({ds.attrs.get('method', '')} solver)", fontsize=10)
    return fig


def plot_preload(ds):
    """Fig. 16: payload amplitude against the preload, one line per frequency."""
    fig, ax = _fig()
    S = ds["S"].values / 1e3
    for f in ds["frequency"].values:
        ax[0, 0].plot(S, ds["amplitude_m"].sel(frequency=f).values * 1e3, "o-",
                      label=f"{f:g} Hz")
    ax[0, 0].set_xlabel("preload S (kN)")
    ax[0, 0].set_ylabel("payload amplitude (mm)")
    ax[0, 0].set_yscale("log")
    ax[0, 0].legend(fontsize=8)
    ax[0, 0].grid(alpha=0.3, which="both")
    ax[0, 0].set_title("Fig. 16 analogue", fontsize=10)
    return fig


def plot_uq(ds, summary):
    """One row per feature: its histogram, and its Sobol indices (when computed)."""
    feats = list(summary["features"])
    sobol = summary.get("sobol")
    fig, ax = _fig(len(feats), 2 if sobol else 1, (9.6 if sobol else 5.0, 2.4 * len(feats)))
    inputs = [d["symbol"] for d in summary["inputs"]]
    for i, name in enumerate(feats):
        y = np.asarray(ds[name].values, float)
        y = y[np.isfinite(y)]
        unit = ds[name].attrs.get("units", "")
        ax[i, 0].hist(y, bins=max(5, int(np.sqrt(max(y.size, 1)))), color="tab:blue",
                      alpha=0.8)
        ax[i, 0].set_xlabel(f"{name} ({unit})")
        ax[i, 0].set_ylabel("samples")
        if sobol:
            idx = sobol.get(name, {})
            if "ST" in idx:
                x = np.arange(len(inputs))
                ax[i, 1].bar(x - 0.2, idx["S1"], 0.4, yerr=idx["S1_conf"], label="S1")
                ax[i, 1].bar(x + 0.2, idx["ST"], 0.4, yerr=idx["ST_conf"], label="ST")
                ax[i, 1].set_xticks(x, inputs)
                ax[i, 1].set_ylim(-0.1, 1.1)
                ax[i, 1].legend(fontsize=7)
            else:
                ax[i, 1].text(0.5, 0.5, idx.get("skipped", "no indices"), ha="center",
                              va="center", transform=ax[i, 1].transAxes, fontsize=8)
            ax[i, 1].set_ylabel("Sobol index")
    return fig


def plot_grid(ds, ax=None):
    """The main feature of a generic grid study against its first parameter.

    Into ``ax`` when given (its figure is returned), else a new figure.
    """
    analysis = ds.attrs.get("analysis", "sweep")
    main = {"sweep": "resonance_hz", "static": "gap_max_m", "steady": "amplitude_m",
            "branch": "resonance_hz", "release": "srs_peak_interface_g"}[analysis]
    da = ds[main]
    x = da.dims[0]
    fig, ax = _fig() if ax is None else (ax.figure, np.array([[ax]]))
    flat = da.stack(_line=[d for d in da.dims if d != x]) if da.ndim > 1 else da
    if da.ndim > 1:
        for j in range(flat.sizes["_line"]):
            ax[0, 0].plot(ds[x].values, flat.isel(_line=j).values, "o-", lw=1)
    else:
        ax[0, 0].plot(ds[x].values, da.values, "o-")
    ax[0, 0].set_xlabel(f"{x} ({ds[x].attrs.get('units', '')})")
    ax[0, 0].set_ylabel(f"{main} ({da.attrs.get('units', '')})")
    ax[0, 0].grid(alpha=0.3)
    return fig


def plot_study(ds, ax=None, uq_features=()):
    """The figure of a study's Dataset: Fig. 15 (``wedge``), Fig. 16 (``preload``), the
    histograms of ``uq_features`` (``uq``), else :func:`plot_grid`.

    With ``ax``: the main feature against the first dimension, into that axes.
    Returns the Figure.
    """
    if ax is not None:
        return plot_grid(ds, ax=ax)
    name = ds.attrs.get("study", "")
    if name == "wedge" and "resonance_amplitude_m" in ds:
        return plot_wedge(ds)
    if name == "preload" and "frequency" in ds.dims:
        return plot_preload(ds)
    feats = [f for f in uq_features if f in ds]
    if name == "uq" and feats:
        return plot_uq(ds, {"features": feats, "sobol": None, "inputs": []})
    return plot_grid(ds)


def plot_calibration(res, ax=None):
    """Residual of each target of a calibration in units of its tolerance (``|r| <= 1``: met).

    Reads ``res.targets``, ``res.achieved``; returns the Axes.
    """
    from .common import new_axes

    ax = new_axes(ax)
    names = [t.name for t in res.targets]
    r = np.array([(res.achieved[t.name] - t.value) / (t.tol * t.value) for t in res.targets],
                 float)
    x = np.arange(len(names))
    colors = ["tab:green" if abs(v) <= 1 else "tab:red" for v in r]
    ax.bar(x, np.where(np.isfinite(r), r, 0.0), color=colors)
    for i in np.nonzero(~np.isfinite(r))[0]:
        ax.text(x[i], 0.0, "not shown", rotation=90, ha="center", va="bottom", fontsize=7)
    ax.axhspan(-1.0, 1.0, color="tab:green", alpha=0.1, label="within tolerance")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("(model - target) / (tol x target)")
    ax.set_title(f"calibration of {', '.join(res.unknowns)} ({res.evaluations} evaluations)",
                 fontsize=9)
    ax.legend(fontsize=8)
    return ax


def plot_damping_comparison(cmp, ax=None):
    """The primary resonance amplitude and the 5 Hz interface load under each damping model.

    ``cmp``: a :class:`~clampband.studies.damping.DampingComparison`. With ``ax`` the
    interface loads are drawn there alone; without it a figure with both panels.
    """
    models = list(cmp.models)
    x = np.arange(len(models))
    if ax is not None:
        axes = [None, ax]
        fig = ax.figure
    else:
        fig, a = _fig(1, 2, (9.6, 3.6))
        axes = [a[0, 0], a[0, 1]]
    if axes[0] is not None:
        axes[0].bar(x, np.asarray(cmp.primary_amplitude_m) * 1e3, color="tab:blue")
        for i, f in enumerate(cmp.primary_resonance_hz):
            axes[0].annotate(f"{f:.0f} Hz", (x[i], cmp.primary_amplitude_m[i] * 1e3),
                             ha="center", va="bottom", fontsize=8)
        axes[0].set_ylabel("primary resonance amplitude (mm)")
        axes[0].set_xticks(x, models)
        axes[0].set_title("(a) up sweep", loc="left", fontsize=9)
    w = 0.38
    axes[1].bar(x - w / 2, np.asarray(cmp.interface_force_5hz_N) * 1e-3, w,
                label="interface load", color="tab:red")
    axes[1].bar(x + w / 2, np.asarray(cmp.inertia_force_5hz_N) * 1e-3, w,
                label="payload inertia force", color="tab:gray")
    axes[1].set_ylabel("peak load at 5 Hz (kN)")
    axes[1].set_xticks(x, models)
    axes[1].legend(fontsize=8)
    axes[1].set_title("(b) 5 Hz", loc="left", fontsize=9)
    return fig
