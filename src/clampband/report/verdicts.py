"""What the report compares with the paper about coexisting responses.

Pure functions (testable on made-up input): the largest-against-from-rest
ratios, the match of the paper's jumps to ends of stable branch parts, and
the verdicts on hysteresis (Fig. 14) and on the 1/2 subharmonic (Fig. 12b).
"""

from __future__ import annotations

import numpy as np

from ..plotting.branches import branch_name as _name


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


KIND_TEXT = {"fold": "fold", "period_doubling": "period doubling",
             "neimark_sacker": "Neimark-Sacker point"}


def jump_verdicts(targets, ends, tol: float = 0.05) -> list[dict]:
    """Match each paper jump to a distinct end of a stable part of any branch.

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
    from .compare import match_distinct

    out = []
    freqs = [e["frequency_hz"] for e in ends]
    for t, f in zip(targets, match_distinct(targets, freqs)):
        if f is None:
            out.append({"target": t, "end": None, "rel": None, "verdict": "differs",
                        "text": f"no branch of any k has a stable part that ends near {t:g} Hz "
                                f"({len(ends)} ends in all, each matched once)"})
            continue
        e = next(e for e in ends if e["frequency_hz"] == f)
        rel = (f - t) / t
        verdict = "agrees" if abs(rel) <= tol else ("close" if abs(rel) <= 3 * tol
                                                     else "differs")
        way = "going up" if e["direction"] == "up" else "going down"
        out.append({"target": t, "end": e, "rel": rel, "verdict": verdict,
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
