"""An identification: the measured transmissibility and the model's predictive band."""

from __future__ import annotations

import numpy as np

from .common import finish, new_axes


def plot_identified(curves, ax=None, path=None):
    """The transmissibility modulus against frequency: measured points (markers), the model's
    median (line) and 90 % band (shaded), one colour per input level.

    ``curves``: dicts with ``frequency_hz``, ``level`` (text), ``direction``, ``measured``
    (None for a predicted level) and ``band`` (3 x n: 5, 50, 95 % quantiles).
    """
    import matplotlib.pyplot as plt

    ax = new_axes(ax)
    levels = list(dict.fromkeys(c["level"] for c in curves))
    colours = dict(zip(levels, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 4))
    for c in curves:
        col = colours[c["level"]]
        f, band = np.asarray(c["frequency_hz"]), np.asarray(c["band"])
        ls = "-" if c["direction"] != "down" else "--"
        tag = "" if c["measured"] is not None else " (predicted)"
        # where given: matplotlib 3.6.0 fails on a scalar mask of unmasked inputs
        ax.fill_between(f, band[0], band[2], where=np.isfinite(band[0] + band[2]),
                        color=col, alpha=0.18, lw=0)
        ax.plot(f, band[1], ls, color=col, lw=1.2,
                label=f"model {c['level']} {c['direction']}{tag}")
        if c["measured"] is not None:
            ax.plot(f, c["measured"], "o" if c["direction"] != "down" else "s", ms=2.5,
                    mfc="none", color=col, label=f"test {c['level']} {c['direction']}")
    ax.set_yscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|transmissibility| (payload / base acceleration)")
    ax.set_title("measured and identified model (90 % predictive band)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3, which="both")
    return finish(ax, path)
