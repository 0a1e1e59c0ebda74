"""Figures of coexisting responses: the bifurcation diagram and basins of attraction."""

from __future__ import annotations

import numpy as np

from .branches import COLOURS, draw_branch
from .branches import branch_name as _name


def response_axis(unit: str) -> tuple[float, str, str]:
    """Scale, unit shown and axis label of a response amplitude in ``unit`` (the attractor
    set's ``response_unit``): the payload's displacement in mm, the rocking angle in deg."""
    if unit == "rad":
        return 180.0 / np.pi, "deg", "rocking amplitude (deg)"
    return 1e3, "mm", "payload amplitude (mm)"


def _unit_of(sets) -> str:
    return next((getattr(s, "response_unit", "m") for s in sets), "m")


def plot_diagram(diagram, ax=None, sweep=None, log: bool = True):
    """Draw an :class:`~clampband.attractors.diagram.AttractorDiagram`.

    Continued branches: stable solid, unstable dashed, one colour per period
    multiple, folds (o) and period doublings (s) marked; the attractors found
    on the grid as dots whose size grows with their basin share; the from-rest
    stepped sine of ``sweep`` (a :class:`~clampband.analysis.frf.FrequencyResponse`)
    as grey triangles on top.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.4, 4.8))
    scale, _, ylabel = response_axis(_unit_of(diagram.sets))
    labelled: set = set()
    for b in diagram.branches:
        draw_branch(ax, b, labelled)
    seen = set()
    for f, s in zip(diagram.frequencies_hz, diagram.sets):
        for a in s.attractors:
            k = a.period_multiple
            lab = None if k in seen else f"attractor {_name(k)} (size: basin share)"
            seen.add(k)
            ax.plot(f, a.amplitude * scale, "o", color=COLOURS.get(k, "C5"),
                    ms=2.0 + 6.0 * np.sqrt(a.basin_fraction), alpha=0.8, ls="none",
                    label=lab)
    if sweep is not None:
        for d, mk in (("up", "^"), ("down", "v")):
            if getattr(sweep, d, None) is not None:
                ax.plot(sweep.frequency_hz, sweep.ascending(d, "amplitude") * scale, mk,
                        ms=2.5, color="0.3", alpha=0.6, ls="none", label=f"from rest, {d}")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel(ylabel)
    ax.set_title(f"every steady state: {diagram.samples} samples per frequency, "
                 f"k <= {diagram.kmax}; dashed: unstable", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_basins(basins, ax=None):
    """Draw a :class:`~clampband.attractors.basins.BasinMap`: one colour per attractor,
    grey where the trajectory reached none; legend with k, amplitude and slice share."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 4.8))
    n = len(basins.attractors)
    palette = ["0.75"] + [f"C{i % 10}" for i in range(n)]
    cmap = ListedColormap(palette)
    ext = [basins.x[0], basins.x[-1], basins.y[0], basins.y[-1]]
    ax.imshow(basins.labels + 1, origin="lower", extent=ext, aspect="auto", cmap=cmap,
              vmin=-0.5, vmax=n + 0.5, interpolation="nearest")
    shares = basins.shares()
    scale, shown, _ = response_axis(basins.result.response_unit)
    handles = [Patch(color=palette[i + 1],
                     label=f"#{i}: k = {a.period_multiple}, amplitude "
                           f"{a.amplitude * scale:.3g} {shown}, {100 * shares[i]:.0f} %")
               for i, a in enumerate(basins.attractors)]
    if np.any(basins.labels < 0):
        handles.append(Patch(color=palette[0], label="not settled"))
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    ux, uy = basins.units
    ax.set_xlabel(f"initial {basins.axes[0]}" + (f" ({ux})" if ux else ""))
    ax.set_ylabel(f"initial {basins.axes[1]}" + (f" ({uy})" if uy else ""))
    ax.set_title(f"basins of attraction at {basins.frequency_hz:g} Hz "
                 f"({len(basins.x)} x {len(basins.y)} initial states)", fontsize=9)
    return ax


def plot_largest_vs_rest(diagrams, ax=None):
    """Largest stable response per grid frequency (solid) against the from-rest one (dotted).

    ``diagrams`` maps a label (e.g. a preset name) to an
    :class:`~clampband.attractors.diagram.AttractorDiagram`; one colour each.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.4, 4.4))
    ylabel = "payload amplitude (mm)"
    for i, (name, d) in enumerate(diagrams.items()):
        c = f"C{i}"
        scale, _, ylabel = response_axis(_unit_of(d.sets))
        ax.semilogy(d.frequencies_hz, d.largest_amplitude() * scale, "-", color=c, lw=1.3,
                    label=f"{name}: largest stable response")
        ax.semilogy(d.frequencies_hz, d.from_rest_amplitude() * scale, ":", color=c, lw=1.3,
                    label=f"{name}: response from rest")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel(ylabel)
    ax.set_title("worst case (largest stable steady state) against the from-rest response",
                 fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_attractor_set(res, ax=None):
    """The orbits of an :class:`~clampband.attractors.search.AttractorSet` in the plane of
    the response and its velocity (components 0 and n/2), largest first."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 4.6))
    names = list(res.state_names) or ["x", "v"]
    iv = len(names) // 2
    for i, a in enumerate(res.attractors):
        x = a.steady_state.x
        ax.plot(x[:, 0], x[:, iv], lw=1.0, color=f"C{i % 10}",
                label=f"#{i}: k = {a.period_multiple}, amplitude {a.amplitude:.3g}, "
                      f"basin {100 * a.basin_fraction:.0f} %")
        ax.plot(a.points[:, 0], a.points[:, iv], "o", ms=4, color=f"C{i % 10}")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[iv])
    ax.set_title(f"stable steady states at {res.frequency_hz:g} Hz ({res.samples} samples, "
                 f"{res.not_settled} not settled); dots: phase 0", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    return ax


def plot_worst_case(wc, ax=None):
    """The largest stable response of a WorstCase per grid frequency (solid) against the
    response from rest (dotted), markers labelled where responses coexist."""
    from .common import new_axes

    ax = new_axes(ax)
    f = wc.frequency_hz
    ax.semilogy(f, wc.largest_amplitude_m * 1e3, "-o", ms=3, lw=1.3,
                label="largest stable response")
    ax.semilogy(f, wc.from_rest_amplitude_m * 1e3, ":", lw=1.3, label="response from rest")
    many = np.asarray(wc.n_attractors) > 1
    if np.any(many):
        ax.semilogy(f[many], wc.largest_amplitude_m[many] * 1e3, "s", mfc="none", ms=7,
                    color="tab:red", label="coexisting responses")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel("payload amplitude (mm)")
    ax.set_title(f"worst case over the band ({wc.samples} samples, k <= {wc.kmax})",
                 fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax
