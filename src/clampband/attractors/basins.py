"""Basins of attraction on a 2-D slice of initial states at one frequency.

A grid over two state components (default: initial ``z`` against initial
``z_r``), the other components held at a base state (default: the box centre
with zero velocities). Each grid state is followed to the attractor it ends
on, as a sample of :func:`clampband.attractors.search.find_attractors` (the
attractors of a preliminary search seed the classification, and a grid state
that reaches none of them starts a discovery). Grid states run in threads:
the compiled kernels of the exact solver release the GIL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .. import validation as V
from ..errors import InputError
from .model import OrbitModel
from .search import (
    SEARCH_OPTIONS,
    AttractorSet,
    check_search_memory,
    find_attractors,
    margin_data_vars,
)

DEFAULT_GRID = (60, 60)


@dataclass
class BasinMap:
    """Attractor index of each grid state (-1: not settled), with the attractors."""

    frequency_hz: float
    axes: tuple[str, str]
    x: np.ndarray  # values of axes[0] (columns)
    y: np.ndarray  # values of axes[1] (rows)
    labels: np.ndarray  # (len(y), len(x))
    result: AttractorSet
    units: tuple[str, str] = ("", "")

    @property
    def attractors(self):
        return self.result.attractors

    def shares(self) -> list[float]:
        """Share of the slice's grid states that end on each attractor."""
        n = self.labels.size
        return [float(np.sum(self.labels == i)) / n for i in range(len(self.attractors))]

    def to_json(self, model: OrbitModel | None = None) -> dict:
        return {"frequency_hz": self.frequency_hz, "axes": list(self.axes),
                "units": list(self.units), "grid": [len(self.x), len(self.y)],
                "x": self.x.tolist(), "y": self.y.tolist(),
                "not_settled": int(np.sum(self.labels < 0)),
                "slice_shares": self.shares(),
                "attractors": [a.to_json(model) for a in self.attractors],
                "labels": self.labels.tolist(),
                "wall_time_s": self.result.wall_time_s}

    def to_xarray(self):
        """The attractor index of each grid state on (``y``, ``x``) named after the two state
        components, with the slice shares, the attractors' amplitudes and the joint's
        margins along ``attractor``."""
        import xarray as xr

        ax, ay = self.axes
        A = self.attractors
        ds = xr.Dataset(
            {"label": ((ay, ax), self.labels.astype(np.int32),
                       {"units": "1", "long_name": "attractor index of the initial state, "
                                                   "-1: not settled"}),
             "slice_share": ("attractor", np.array(self.shares(), float),
                             {"units": "1", "long_name": "share of the slice's grid states"}),
             "period_multiple": ("attractor", np.array([a.period_multiple for a in A], int),
                                 {"units": "1"}),
             "amplitude": ("attractor", np.array([a.amplitude for a in A], float),
                           {"units": "m", "long_name": "half peak-to-peak of the "
                                                          "response component"})},
            coords={ax: (ax, self.x, {"units": self.units[0] or "1"}),
                    ay: (ay, self.y, {"units": self.units[1] or "1"}),
                    "attractor": np.arange(len(A))},
            attrs={"frequency_hz": self.frequency_hz, "not_settled": int(np.sum(self.labels < 0)),
                   "wall_time_s": self.result.wall_time_s})
        m = self.result.margins()
        if m is not None:
            for k, v in margin_data_vars(m, ("attractor",)).items():
                ds[k] = v
            ds.attrs.update(self.result.limits.attrs())
        return ds

    def plot(self, ax=None, path=None):
        """The slice coloured by attractor with a legend (k, amplitude); grey: not settled.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given and
        returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.attractors import plot_basins
        from ..plotting.common import finish

        return finish(plot_basins(self, ax=ax), path)


def parse_grid(text, name: str = "basin grid", dim: int = 4) -> tuple[int, int]:
    """``"NxM"`` (or a pair of ints) as a grid of N columns and M rows, each 2..2000.

    ``name`` names the grid in messages (``--basin-grid``); a grid whose ``N M`` initial
    states of ``dim`` components would not fit in memory is refused (one line).
    """
    if isinstance(text, str):
        m = re.fullmatch(r"\s*(\d+)\s*[xX*]\s*(\d+)\s*", text)
        if not m:
            raise InputError(f"{name} '{text}': expected NxM, e.g. 60x60")
        n, k = int(m.group(1)), int(m.group(2))
    else:
        try:
            n, k = text
        except (TypeError, ValueError):
            raise InputError(f"{name} {text!r}: expected NxM, e.g. 60x60") from None
    n, k = V.integer(f"{name} columns", n, 2, 2000), V.integer(f"{name} rows", k, 2, 2000)
    check_search_memory(n * k, dim, what=f"{name} {n}x{k} ({n * k} initial states)",
                        unit="initial states")
    return n, k


def basin_map(model: OrbitModel, frequency_hz: float, axes=("z", "z_r"),
              grid=DEFAULT_GRID, ranges=None, base_state=None, kmax: int = 6,
              samples: int = 64, seed: int | None = 0, workers: int | None = None,
              **search) -> BasinMap:
    """Basins of attraction of every attractor on a 2-D slice of initial states.

    Parameters
    ----------
    model : OrbitModel
    frequency_hz : float
    axes : two names of ``model.state_names`` (columns, rows)
    grid : ``(columns, rows)`` or ``"NxM"``
    ranges : ``((x_lo, x_hi), (y_lo, y_hi))``; default: the search box of those components
    base_state : the other components (default: the box centre, velocities zero)
    kmax, samples, seed : of the preliminary search whose attractors seed the map
    workers : threads
    **search : further keywords of :func:`find_attractors`

    Returns
    -------
    BasinMap
    """
    f = model.check_frequency(frequency_hz)
    names = tuple(model.state_names)
    if isinstance(axes, str) or len(axes) != 2:
        raise InputError(f"basin axes {axes!r}: give two of {', '.join(names)}")
    for a in axes:
        if a not in names:
            raise InputError(f"basin axis '{a}' is not a state component; allowed: "
                             f"{', '.join(names)}")
    if axes[0] == axes[1]:
        raise InputError(f"basin axes '{axes[0]}' and '{axes[1]}': need two different "
                         "components")
    nx, ny = parse_grid(grid, dim=model.n)
    # the search's own keywords (the map sets the seeds, the box and the initial states)
    V.options("attractor search", search,
              [k for k in SEARCH_OPTIONS if k not in ("seed_states", "box", "initial_states")]
              + ["axes", "grid", "ranges", "base_state", "kmax", "samples", "seed"])
    progress = search.pop("progress", None)  # counts the grid's states, the long part
    pre = find_attractors(model, f, samples, kmax, seed, workers=workers, **search)
    centre, half = pre.box_centre, pre.box_half_width
    ix, iy = names.index(axes[0]), names.index(axes[1])
    if ranges is None:
        ranges = ((centre[ix] - half[ix], centre[ix] + half[ix]),
                  (centre[iy] - half[iy], centre[iy] + half[iy]))
    (x0, x1), (y0, y1) = ranges
    for nm, lo, hi in ((axes[0], x0, x1), (axes[1], y0, y1)):
        V.number(f"{nm} range start", lo)
        V.number(f"{nm} range end", hi, lo)
    if base_state is None:
        base = centre.copy()
        for i, nm in enumerate(names):
            if i not in (ix, iy) and nm.startswith("d"):
                base[i] = 0.0
    else:
        base = np.asarray(base_state, float)
        if base.shape != (model.n,) or not np.all(np.isfinite(base)):
            raise InputError(f"base_state: expected {model.n} finite numbers")
    xs = np.linspace(x0, x1, nx)
    ys = np.linspace(y0, y1, ny)
    X = np.tile(base, (nx * ny, 1))
    X[:, ix] = np.tile(xs, ny)
    X[:, iy] = np.repeat(ys, nx)
    seeds = np.array([a.points[0] for a in pre.attractors]) if pre.attractors else None
    res = find_attractors(model, f, kmax=kmax, seed=seed, seed_states=seeds,
                          box=(centre, half), workers=workers, initial_states=X,
                          progress=progress, **search)
    units = tuple(model.state_units[names.index(a)] if model.state_units else ""
                  for a in axes)
    return BasinMap(frequency_hz=f, axes=(axes[0], axes[1]), x=xs, y=ys,
                    labels=res.labels.reshape(ny, nx), result=res, units=units)
