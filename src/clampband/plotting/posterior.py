"""Figures of posterior samples: the corner plot and the walkers' traces.

The functions take the sample arrays (a chain's ``samples`` or ``flat()``) and the
parameters' names and units, not a chain object. matplotlib and corner are imported
inside them.
"""

from __future__ import annotations

import numpy as np

from .common import finish


def axis_labels(names, units=None) -> list[str]:
    """``"name [unit]"`` per parameter (the name alone where the unit is empty)."""
    units = [""] * len(names) if units is None else list(units)
    if len(units) != len(names):
        raise TypeError(f"{len(units)} units for {len(names)} names")
    return [f"{n} [{u}]" if u else str(n) for n, u in zip(names, units)]


def _flat(samples, ndim: int) -> np.ndarray:
    x = np.asarray(samples, dtype=float)
    if x.ndim == 3:
        x = x.reshape(-1, x.shape[2])
    elif x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[1] != ndim:
        raise TypeError(f"samples of shape {np.shape(samples)}: expected (n, {ndim}) or "
                         f"(steps, walkers, {ndim})")
    return x


def corner_plot(samples, names, units=None, truths=None, quantiles=(0.05, 0.5, 0.95),
                ax=None, path=None):
    """The corner plot of posterior samples: 1-D histograms with the ``quantiles``
    dashed on the diagonal, 2-D densities below it.

    Parameters
    ----------
    samples : array (n, ndim) or (steps, walkers, ndim)
    names : sequence of str
    units : sequence of str, optional
        Axis labels are ``"name [unit]"``.
    truths : sequence of float, optional
        A point to mark (e.g. the least-squares estimate); None entries are not drawn.
    quantiles : sequence of float
        Drawn on the 1-D histograms; the titles give the median and the interval of
        the outermost two.
    ax : matplotlib Figure or Axes, optional
        Draw on this figure (an Axes: its figure), which must have no axes or
        ``ndim * ndim`` of them (corner's rule); default a new figure.
    path : str or Path, optional
        Save the figure there (:func:`.common.finish`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import corner
    import matplotlib.pyplot as plt

    x = _flat(samples, len(names))
    ndim = x.shape[1]
    fig = getattr(ax, "figure", ax) if ax is not None else None
    if fig is None:
        size = max(3.0, 2.0 * ndim)
        fig = plt.figure(figsize=(size, size))
    marks = [None] * ndim if truths is None else list(truths)
    labels = axis_labels(names, units)
    span = [_span(x[:, i], marks[i]) for i in range(ndim)]
    fig = corner.corner(x, labels=labels, truths=truths, quantiles=list(quantiles),
                        label_kwargs={"fontsize": 9}, range=span, fig=fig)
    diagonal = np.asarray(fig.axes).reshape(ndim, ndim).diagonal()
    for a, label, col in zip(diagonal, labels, x.T):
        a.set_title(_interval_title(label, col, quantiles), fontsize=8)
    return finish(fig, path)


def _span(x: np.ndarray, truth=None) -> tuple[float, float]:
    """The range of a histogram axis: the samples' and the marked point's, widened where
    it is empty (corner refuses a parameter without a range)."""
    lo, hi = float(np.min(x)), float(np.max(x))
    if truth is not None and np.isfinite(truth):
        lo, hi = min(lo, float(truth)), max(hi, float(truth))
    if hi > lo:
        return (lo, hi)
    pad = 1e-6 * max(abs(lo), 1.0)
    return (lo - pad, hi + pad)


def _interval_title(label: str, x: np.ndarray, quantiles) -> str:
    """``label = median [low, high]`` of the outer ``quantiles`` (just the median when
    fewer than two are given)."""
    q = sorted(float(v) for v in quantiles)
    med = np.quantile(x, 0.5)
    if len(q) < 2:
        return f"{label} = {med:.3g}"
    lo, hi = np.quantile(x, [q[0], q[-1]])
    return f"{label} = {med:.3g} [{lo:.3g}, {hi:.3g}]"


def trace_plot(samples, names, path=None, *, units=None, log_prob=None):
    """The walkers' traces: one panel per parameter, every walker a thin line, the
    median over the walkers thick; a last panel of ``log_prob`` when given.

    Parameters
    ----------
    samples : array (steps, walkers, ndim)
    names : sequence of str
    path : str or Path, optional
        Save the figure there (:func:`.common.finish`).
    units : sequence of str, optional
        Axis labels are ``"name [unit]"``.
    log_prob : array (steps, walkers), optional
        The log posterior of the samples.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    x = np.asarray(samples, dtype=float)
    if x.ndim != 3 or x.shape[2] != len(names):
        raise TypeError(f"samples of shape {x.shape}: expected (steps, walkers, "
                         f"{len(names)})")
    rows = x.shape[2] + (log_prob is not None)
    fig, axes = plt.subplots(rows, 1, figsize=(7.4, 1.6 + 1.5 * rows), sharex=True,
                             squeeze=False, layout="constrained")
    steps = np.arange(x.shape[0])
    series = [x[:, :, i] for i in range(x.shape[2])]
    labels = axis_labels(names, units)
    if log_prob is not None:
        series.append(np.asarray(log_prob, dtype=float))
        labels.append("log posterior")
    for a, y, label in zip(axes[:, 0], series, labels):
        a.plot(steps, y, color="C0", lw=0.4, alpha=0.3)
        a.plot(steps, np.median(y, axis=1), color="k", lw=1.2)
        a.set_ylabel(label, fontsize=9)
        a.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("step")
    axes[0, 0].set_title(f"{x.shape[1]} walkers, {x.shape[0]} steps (black: median over "
                         f"the walkers)", fontsize=9)
    return finish(fig, path)
