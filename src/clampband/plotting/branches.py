"""Figure of continued branches (Fig. 13 by continuation): stable solid, unstable dashed."""

from __future__ import annotations

import numpy as np


def _runs(mask):
    """Index runs of equal ``mask`` values, overlapping by one point so lines join."""
    runs, start = [], 0
    for i in range(1, len(mask) + 1):
        if i == len(mask) or mask[i] != mask[start]:
            runs.append((start, min(i + 1, len(mask)), bool(mask[start])))
            start = i
    return runs


COLOURS = {1: "C0", 2: "C3", 3: "C2", 4: "C4", 5: "C1", 6: "C6"}


def branch_name(k: int) -> str:
    return "period-1" if k == 1 else f"1/{k} subharmonic"


def draw_branch(ax, b, labelled: set) -> None:
    """One continued branch: stable solid, unstable dashed, in the colour of its period
    multiple (labelled once per kind in ``labelled``); folds (o) and period doublings,
    Neimark-Sacker points and corners (s) marked."""
    if len(b.value) == 0:
        return
    c = COLOURS.get(b.period_multiple, "C5")
    for i0, i1, st in _runs(np.asarray(b.stable, bool)):
        key = (b.period_multiple, st)
        lab = None
        if key not in labelled:
            labelled.add(key)
            lab = f"{branch_name(b.period_multiple)}, {'stable' if st else 'unstable'}"
        ax.plot(b.value[i0:i1], b.amplitude[i0:i1] * 1e3, color=c, ls="-" if st else "--",
                lw=1.4 if st else 1.0, label=lab)
    for p in b.special:
        if p.kind in ("fold", "period_doubling", "neimark_sacker") and p.confirmed:
            j = int(np.clip(p.index, 0, len(b.value) - 1))
            ax.plot(p.value, b.amplitude[j] * 1e3, "o" if p.kind == "fold" else "s",
                    mfc="none", color="k", ms=6)


def plot_branches(branch_set, ax=None, sweep=None, log: bool = True):
    """Draw the branches of a :class:`~clampband.analysis.branches.BranchSet`.

    Stable parts solid, unstable parts dashed (as the dashed lines of
    Fig. 13); one colour per period multiple; folds (o) and period doublings
    (s) marked; the stepped-sine sweep points of ``sweep`` (a
    :class:`~clampband.analysis.frf.FrequencyResponse`) on top.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.6))
    labelled: set = set()
    for b in branch_set.branches:
        draw_branch(ax, b, labelled)
    if sweep is not None:
        for d, mk in (("up", "^"), ("down", "v")):
            if getattr(sweep, d, None) is not None:
                ax.plot(sweep.frequency_hz, sweep.ascending(d, "amplitude") * 1e3, mk,
                        ms=2.5, color="0.35", alpha=0.7, ls="none", label=f"sweep {d}")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("excitation frequency f (Hz)")
    ax.set_ylabel("payload amplitude (mm)")
    h = f", H = {branch_set.harmonics}" if branch_set.harmonics else ""
    ax.set_title(f"branches by continuation ({branch_set.method}{h}); "
                 "dashed: unstable", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax
