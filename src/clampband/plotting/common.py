"""What every figure shares: the ending of ``plot(ax=None, path=None)``, new axes."""

from __future__ import annotations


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


def new_axes(ax=None, figsize=(6.4, 4.4)):
    """``ax``, or the Axes of a new figure of ``figsize`` (inches) when it is None."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax
