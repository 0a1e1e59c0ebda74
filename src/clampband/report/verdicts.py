"""Every verdict of the report, each computed by one function from the numbers shown.

Pure functions (testable on made-up input): a number against the paper's
(:func:`relative_verdict`), a trend over study cases some of which are partial
(:func:`trend_verdict`), a test load against the model's capacity
(:func:`load_verdict`), the largest-against-from-rest ratios, the match of the
paper's jumps to ends of stable branch parts, and the verdicts on hysteresis
(Fig. 14) and on the 1/2 subharmonic (Fig. 12b).
"""

from __future__ import annotations

import numpy as np

from ..plotting.branches import branch_name as _name

#: relative distance within which a number "agrees" with the paper's (3 x: "close")
AGREE_TOL = 0.05


def relative_verdict(rel, tol: float = AGREE_TOL) -> str:
    """``agrees`` within ``tol`` of the paper's number, ``close`` within 3 ``tol``, else
    ``differs`` (also when there is no number: ``rel`` None or NaN)."""
    if rel is None or not np.isfinite(rel):
        return "differs"
    return "agrees" if abs(rel) <= tol else "close" if abs(rel) <= 3 * tol else "differs"


def trend_verdict(holds: bool, statuses=()) -> tuple[str, str]:
    """A trend of the paper over study cases: ``(verdict, why)``.

    ``trend agrees`` when it holds and every case is complete; ``uncertain`` when it
    holds over the converged points but some cases are partial (their features come
    from fewer steady states); ``differs`` when it does not hold.
    """
    statuses = [str(s) for s in statuses]
    partial = [s for s in statuses if s != "ok"]
    if not holds:
        return "differs", (f"{len(partial)} of {len(statuses)} cases partial" if partial
                           else "")
    if partial:
        return "uncertain", (f"holds over the converged points, but {len(partial)} of "
                             f"{len(statuses)} cases are partial (some of their steady states "
                             f"did not converge and are left out)")
    return "trend agrees", ""


def load_verdict(test_load: float, capacity: float) -> tuple[str, str]:
    """The paper's test load against the model's capacity: ``(verdict, why)``, the why in
    the same relative difference the summary shows, ``(capacity - load) / load``."""
    rel = (capacity - test_load) / test_load
    if capacity < test_load:
        return "differs", (f"our T_max is {-rel:.1%} below the paper's test load: in the "
                           f"model the wedge slips out where the specimen held")
    return relative_verdict(rel), (f"our T_max is {rel:.1%} above the paper's test load: "
                                   f"the joint holds it")


def largest_ratios(diagram, n: int = 8) -> list[dict]:
    """The ``n`` grid frequencies where the largest stable response most exceeds the
    from-rest one: ``frequency_hz``, ``largest_m``, ``from_rest_m``, ``ratio``, ``k``."""
    big, rest = diagram.largest_amplitude(), diagram.from_rest_amplitude()
    rows = []
    for f, s, a, r in zip(diagram.frequencies_hz, diagram.sets, big, rest):
        if np.isfinite(a) and np.isfinite(r) and r > 0:
            rows.append({"frequency_hz": float(f), "largest_m": float(a), "from_rest_m": float(r),
                         "ratio": float(a / r), "k": int(s.attractors[0].period_multiple),
                         "k_rest": int(s.attractors[s.from_rest].period_multiple)})
    rows.sort(key=lambda x: -x["ratio"])
    return rows[:n]


def ratio_text(row: dict) -> str:
    """The reason beside a largest-against-from-rest ratio (a row of :func:`largest_ratios`),
    in digits that tell the two amplitudes apart."""
    if row["ratio"] < 1.0005:
        return (f"the from-rest response ({_name(row['k_rest'])}, "
                f"{row['from_rest_m'] * 1e3:.4g} mm) is the largest stable one")
    return (f"{_name(row['k'])} {row['largest_m'] * 1e3:.4g} mm against "
            f"{row['from_rest_m'] * 1e3:.4g} mm from rest ({_name(row['k_rest'])})")


KIND_TEXT = {"fold": "fold", "period_doubling": "period doubling",
             "neimark_sacker": "Neimark-Sacker point"}


def jump_verdicts(targets, ends, tol: float = AGREE_TOL) -> list[dict]:
    """Match each paper jump to a distinct end of a stable part of any branch.

    The nearest (target, end) pairs are matched first, within 3 ``tol`` ("close"), so a
    far target never takes the end another target agrees with; a target left over gets
    the nearest end still free (its verdict then "differs"), or none.

    Parameters
    ----------
    targets : the paper's jump frequencies (Hz)
    ends : dicts of :func:`clampband.studies.calibration.stable_ends` (``frequency_hz``,
        ``kind``, ``period_multiple``, ``direction``)
    tol : relative distance within which a match "agrees" (3 ``tol``: "close")

    Returns
    -------
    list of dict
        Per target: ``target``, ``end`` (the matched end or None), ``rel`` (relative
        difference or None), ``verdict`` and ``text`` (what the match is, in words).
    """
    targets = [float(t) for t in targets]
    pairs = sorted((abs(e["frequency_hz"] - t) / t, i, j) for i, t in enumerate(targets)
                   for j, e in enumerate(ends))
    match: dict[int, int] = {}
    for d, i, j in pairs:  # nearest first, inside the close window
        if d <= 3 * tol and i not in match and j not in match.values():
            match[i] = j
    for _d, i, j in pairs:  # the rest: the nearest end still free
        if i not in match and j not in match.values():
            match[i] = j
    out = []
    for i, t in enumerate(targets):
        if i not in match:
            why = ("the branches have no end of a stable part (no fold, period doubling or "
                   "Neimark-Sacker point where the stability changes)" if not ends else
                   f"each of the {len(ends)} ends of a stable part is nearer another of the "
                   f"paper's jumps")
            out.append({"target": t, "end": None, "rel": None, "verdict": "differs",
                        "text": f"no branch of any k has a stable part that ends near "
                                f"{t:g} Hz: {why}"})
            continue
        e = ends[match[i]]
        f = e["frequency_hz"]
        rel = (f - t) / t
        way = "going up" if e["direction"] == "up" else "going down"
        out.append({"target": t, "end": e, "rel": rel, "verdict": relative_verdict(rel, tol),
                    "text": f"{KIND_TEXT.get(e['kind'], e['kind'])} of the stable "
                            f"{_name(e['period_multiple'])} branch at {f:.2f} Hz "
                            f"({rel:+.1%}): a stepped sine on it leaves it there {way}"})
    return out


def hysteresis_verdict(steps) -> tuple[bool, str]:
    """Fig. 14 in the model: did the response stay on the branch it jumped to?

    ``steps`` are three ``(frequency_hz, k, amplitude_m)`` (``k`` 0 or amplitude NaN: no
    stable orbit reached) of a stepped sine f1 -> f2 -> f1 started on a branch.
    Hysteresis: it jumped at f2 (another k, or the amplitude changed by more than
    5 %) and back at f1 it is still on the f2 response's branch (same k, amplitude
    closer to the f2 one than to the first f1 one), i.e. two stable responses
    coexist at f1.
    """
    (f1, k1, a1), (f2, k2, a2), (_, k3, a3) = steps
    if not all(k > 0 and np.isfinite(a) for k, a in ((k1, a1), (k2, a2), (k3, a3))):
        return False, "a step reached no stable orbit"
    jumped = k2 != k1 or abs(a2 - a1) > 0.05 * max(a1, a2)
    if not jumped:
        return False, (f"no jump between {f1:.2f} and {f2:.2f} Hz (k = {k1}, "
                       f"{a1 * 1e3:.3g} -> {a2 * 1e3:.3g} mm)")
    stayed = k3 == k2 and abs(a3 - a2) < abs(a3 - a1)
    if not stayed:
        return False, (f"jumped at {f2:.2f} Hz (k = {k1} -> {k2}) but returned to the first "
                       f"response at {f1:.2f} Hz: no hysteresis")
    lower = "lower" if a2 < a1 else "upper"
    return True, (f"{f1:.2f} -> {f2:.2f} -> {f1:.2f} Hz: {_name(k1)} {a1 * 1e3:.3g} mm, "
                  f"jumps to {_name(k2)} {a2 * 1e3:.3g} mm and stays on that {lower} branch "
                  f"({a3 * 1e3:.3g} mm)")


def subharmonic_verdict(attractors, frequency_hz: float, k: int = 2,
                        elsewhere=None) -> tuple[str, str]:
    """Fig. 12b in the model: is a stable 1/k subharmonic among the attractors at a frequency?

    ``attractors``: those found there (each with ``period_multiple``, ``amplitude``,
    ``basin_fraction``); ``elsewhere``: grid frequencies (Hz) where a stable period-k
    attractor was found. Returns ``(verdict, text)``.
    """
    found = ", ".join(f"k = {a.period_multiple} ({a.amplitude * 1e3:.3g} mm, basin "
                      f"{100 * a.basin_fraction:.0f} %)" for a in attractors) or "none"
    if any(a.period_multiple == k for a in attractors):
        return "agrees", f"stable responses at {frequency_hz:g} Hz: {found}"
    near = ""
    if elsewhere:
        g = min(elsewhere, key=lambda f: abs(f - frequency_hz))
        near = (f"; the nearest grid frequency with a stable {_name(k)} is {g:g} Hz "
                f"(found at {min(elsewhere):g}..{max(elsewhere):g} Hz)")
    else:
        near = f"; no stable {_name(k)} at any grid frequency"
    return "differs", f"stable responses at {frequency_hz:g} Hz: {found}{near}"
