"""Helpers that keep the report's comparisons honest: distinct matches, counted points."""

from __future__ import annotations

import itertools
import math

import numpy as np


def match_distinct(targets, candidates) -> list[float | None]:
    """Match each target to a distinct candidate, keeping the order, least total distance.

    Parameters
    ----------
    targets : sequence of float
        The paper's numbers (e.g. its jump frequencies), any order.
    candidates : sequence of float
        The model's features (e.g. our jump frequencies).

    Returns
    -------
    list
        For each target, in the order given, its candidate or None. Two targets
        never share a candidate; with fewer candidates than targets, the targets
        left over get None. Sorted targets are matched to sorted candidates in
        the same order (the lower paper jump to the lower model jump).
    """
    t = [float(v) for v in targets]
    c = sorted(float(v) for v in candidates if math.isfinite(float(v)))
    order = sorted(range(len(t)), key=lambda i: t[i])
    n = min(len(t), len(c))
    out: list[float | None] = [None] * len(t)
    if n == 0:
        return out
    best, best_cost = None, math.inf
    for tsub in itertools.combinations(order, n):  # which targets get a match
        for csub in itertools.combinations(c, n):  # ordered: order-preserving
            cost = sum(abs(t[i] - v) for i, v in zip(tsub, csub))
            if cost < best_cost:
                best, best_cost = (tsub, csub), cost
    for i, v in zip(*best):
        out[i] = v
    return out


def converged_note(frf) -> str:
    """'all N converged' or 'K of N points did not converge and are left out'."""
    n = frf.n_points
    bad = len(frf.failed_points())
    if bad == 0:
        return f"all {n} steady states converged"
    return (f"{bad} of {n} steady states did not converge and are left out of every number "
            f"and curve here")


def change_text(before: float, after: float, step: float, unit: str = "Hz") -> str:
    """'moves it from 100.0 to 105.0 Hz', or 'leaves it unchanged within the grid step (5 Hz...'."""
    if not (math.isfinite(before) and math.isfinite(after)):
        return "not computed (no converged point)"
    if abs(after - before) < step:
        return f"leaves it unchanged within the grid step ({step:g} {unit}; {before:g} {unit})"
    digits = max(0, -int(np.floor(np.log10(step)))) if step < 1 else 0
    return f"moves it from {before:.{digits + 1}f} to {after:.{digits + 1}f} {unit}"
