"""Folds and period doublings of a frequency sweep, located by shooting on the branch.

A stepped-sine sweep (the exact solver, point by
point) follows a stable branch until it ends, then jumps. Between two
neighbouring points of a sweep this module recognises

* a **fold** (saddle-node, a Floquet multiplier crossing +1, where the jumps
  of Fig. 13 happen): the period multiple stays, the amplitude jumps, or the
  period multiple changes by other than a factor 2;
* a **period doubling** (a multiplier crossing -1, where the 1/2 subharmonic
  is born or dies): the period multiple doubles or halves, and the ending branch
  flips (its multiplier near -1) or, a period-2 branch, merges into its half-period
  orbit at that orbit's flip (a period-2 branch that ends at +1 elsewhere folds);

and refines each by bisection in frequency: at the midpoint the orbit of
the branch that ends is continued by Newton shooting on the exact ``k T``
return map from the nearest branch point (no settling, so the solver stays
on the branch); the branch "continues" where the orbit converges, stays
close to the branch and is stable (all multipliers inside the unit circle).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def _amp(ss):
    z = ss.x[:, 0]
    return 0.5 * (z.max() - z.min())


def _runs(freqs):
    """Split indices into runs of monotonic frequency (an up+down sweep gives two)."""
    runs, cur = [], [0]
    for i in range(1, len(freqs)):
        if len(cur) >= 2 and np.sign(freqs[i] - freqs[cur[-1]]) != np.sign(
                freqs[cur[-1]] - freqs[cur[-2]]):
            runs.append(cur)
            cur = [cur[-1]]
        cur.append(i)
    runs.append(cur)
    return runs


def _march(solver, fa, fb, x, k, amp_ref, tol_hz, jump_rel, max_step):
    """Follow the stable period-``k`` orbit from ``fa`` (state ``x``) towards ``fb``.

    Steps of at most ``max_step`` Hz; a step whose orbit fails to converge, is
    unstable or moves the amplitude by more than ``jump_rel`` is halved, down
    to ``tol_hz``. Returns ``(f_reached, x, amp, reached, last)``: the end (half the
    last failed step past the last frequency where the branch was still found), the
    branch's orbit there, whether that is ``fb``, and ``(f, multipliers)`` of the last
    orbit shot (None if none was).
    """
    sign = 1.0 if fb > fa else -1.0
    f, h = fa, min(max_step, abs(fb - fa))
    last = None
    while abs(fb - f) > 1e-12:
        h = min(h, abs(fb - f))
        fm = f + sign * h
        ok, xm, mult, amp = solver.shoot(fm, x, k)
        if ok and float(np.max(np.abs(mult))) < 1.0 \
                and abs(amp - amp_ref) <= jump_rel * max(amp, amp_ref):
            f, x, amp_ref, last = fm, xm, amp, (fm, mult)
            h = min(2.0 * h, max_step)
            continue
        if h <= tol_hz:
            return f + sign * 0.5 * h, x, amp_ref, False, last
        h *= 0.5
    return f, x, amp_ref, True, last


def _kind(solver, x_end, last, ka, kb):
    """Fold or period doubling where the period-``ka`` branch ends (the next point has
    period ``kb``), from the ending orbit's critical multiplier.

    Near -1 the branch flips: a doubling. Near +1 (``mu2``) it is a fold, unless it is
    a period-2 branch merging into its half-period orbit, the doubling seen from the
    period-2 side. Then, by the flip's normal form, the half-period orbit's multiplier
    ``m1`` is as near -1 as ``|1 - |m1|| ~ (1 - mu2) / 4``; beside a fold of the period-2
    branch (past a subcritical doubling) the half-period orbit is stable and farther
    from its flip. The test: merging when ``|1 - |m1|| <= 1 - mu2``.
    """
    if ka != 2 * kb and kb != 2 * ka:
        return "fold"
    if last is None:
        return "period_doubling"  # not one step along the branch: read from the k change
    f, mult = last
    crit = mult[int(np.argmax(np.abs(mult)))]
    if crit.real < 0.0:
        return "period_doubling"
    if ka == 2 * kb:
        # both multipliers at the branch's last orbit (its frequency, from its state)
        ok, _x, m1, _amp = solver.shoot(f, x_end, kb)
        if ok and abs(1.0 - float(np.max(np.abs(m1)))) <= 1.0 - abs(crit):
            return "period_doubling"
    return "fold"


def locate_bifurcations(system, freqs_hz, steady_states, tol_hz: float = 0.01,
                        settings: dict | None = None, jump_rel: float = 0.15,
                        max_step_hz: float = 0.5) -> dict:
    """Folds and period doublings of a sweep, each located to ``tol_hz``.

    Between two neighbouring converged points of a sweep whose period
    multiple changes, or whose amplitude changes by more than ``jump_rel``,
    the stable orbit of the first point is followed by shooting towards the
    second in steps of at most ``max_step_hz``. If it reaches the second
    point's frequency the sweep only stepped along a steep part of one
    branch (or over a basin boundary, on a coarse grid) and nothing is
    reported; otherwise the branch ends where the shooting stops, located to
    ``tol_hz``, and that is the fold (the period multiple stays, or changes
    by other than a factor 2) or the period doubling (it doubles or halves).
    The result therefore does not depend on the sweep's grid, provided the
    grid resolves the branches.

    Parameters
    ----------
    system : DynamicSystem or SteadyStateSolver
        The system (shot with the exact solver and ``settings``), or a solver
        instance that shoots orbits (``shoots_orbits``).
    freqs_hz : sequence of float
        Sweep frequencies in sweep order (an up sweep, a down sweep, or both
        concatenated; monotonic runs are treated separately).
    steady_states : sequence of SteadyState
        The sweep's results (from the exact solver: ``x0``, ``period_multiple``,
        ``floquet_max_abs`` are used). Points that did not converge are skipped.
    tol_hz : float
        Location accuracy (Hz).
    settings : dict, optional
        Exact-solver settings for the shooting.
    jump_rel : float
        Relative amplitude change between neighbours that marks a candidate.
    max_step_hz : float
        Largest continuation step between two sweep points (Hz).

    Returns
    -------
    dict
        ``folds_hz`` and ``period_doublings_hz`` (sorted lists of floats, one per
        bifurcation: an up and a down detection of one point are merged), and
        ``events`` (one dict per detection: kind, bracket, k, direction).
    """
    from ..solvers.base import SteadyStateSolver, get_solver

    solver = system if isinstance(system, SteadyStateSolver) else \
        get_solver("exact")(system, **(settings or {}))
    if not solver.shoots_orbits:
        raise InputError(f"solver = '{solver.name}' cannot shoot orbits; allowed: a solver "
                         "with shooting (exact)")
    freqs = np.asarray(freqs_hz, float)
    if len(freqs) != len(steady_states):
        raise InputError(f"freqs_hz has {len(freqs)} values and steady_states "
                         f"{len(steady_states)}; allowed: the same length")
    folds, pds, events = [], [], []
    for run in _runs(freqs):
        good = [i for i in run if steady_states[i].ok]
        for ia, ib in zip(good[:-1], good[1:]):
            a, b = steady_states[ia], steady_states[ib]
            ka, kb = a.period_multiple, b.period_multiple
            amp_a, amp_b = _amp(a), _amp(b)
            if ka == kb and abs(amp_b - amp_a) <= jump_rel * max(amp_a, amp_b):
                continue
            fa, fb = freqs[ia], freqs[ib]
            f_end, x_end, _amp_end, reached, last = _march(solver, fa, fb, a.x0.copy(), ka,
                                                           amp_a, tol_hz, jump_rel,
                                                           max_step_hz)
            if reached:
                continue  # the branch of a goes on to fb: no bifurcation in between
            kind = _kind(solver, x_end, last, ka, kb)
            (pds if kind == "period_doubling" else folds).append(float(f_end))
            events.append(dict(kind=kind, frequency_hz=float(f_end), bracket_hz=(float(fa),
                               float(fb)), k=(int(ka), int(kb)),
                               direction="up" if fb > fa else "down"))
    return dict(folds_hz=merged_bifurcations(folds, tol_hz),
                period_doublings_hz=merged_bifurcations(pds, tol_hz), events=events)


def merged_bifurcations(located, tol_hz: float = 0.01) -> list[float]:
    """One frequency per bifurcation: detections within ``2 tol_hz`` of each other (the up
    and the down sweep each locate a doubling or fold they both cross, each to
    ``tol_hz``, from its own side) are one point, at their mean. Sorted."""
    out, group = [], []
    for f in sorted(located):
        if group and f - group[-1] > 2.0 * tol_hz:
            out.append(float(np.mean(group)))
            group = []
        group.append(f)
    if group:
        out.append(float(np.mean(group)))
    return out


__all__ = ["locate_bifurcations", "merged_bifurcations"]
