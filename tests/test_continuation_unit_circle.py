"""Special points of the continuation: the unit circle's tolerance, and their brackets.

A conservative branch (no damping, no friction) has its multipliers on the circle; their
moduli scatter by rounding around 1. The Neimark-Sacker count and the stability verdict
share one tolerance, so such a branch neither flips stability nor reports a point at
every step, while a true crossing (moduli 0.99 -> 1.01) is still found.
"""

from __future__ import annotations

import cmath

import pytest

from clampband.analysis import continuation as C
from clampband.analysis.continuation import UNIT_CIRCLE_TOL, _is_stable


def _pair(modulus, angle=0.7):
    m = modulus * cmath.exp(1j * angle)
    return [m, m.conjugate(), 0.3]


@pytest.mark.parametrize("noise", [1e-12, 1e-10, 0.5 * UNIT_CIRCLE_TOL])
def test_rounding_around_the_circle_is_no_crossing(noise):
    below = C.test_functions(_pair(1.0 - noise), 1.0)
    above = C.test_functions(_pair(1.0 + noise), 1.0)
    assert below["neimark_sacker"] == above["neimark_sacker"] == 0
    assert _is_stable(_pair(1.0 + noise))[0] and _is_stable(_pair(1.0 - noise))[0]


def test_a_true_crossing_is_counted():
    assert C.test_functions(_pair(0.99), 1.0)["neimark_sacker"] == 0
    assert C.test_functions(_pair(1.01), 1.0)["neimark_sacker"] == 2
    assert not _is_stable(_pair(1.01))[0]


def test_special_points_lie_in_their_own_brackets():
    """Each located point's frequency lies in the bracket it reports (corrected points)."""
    from clampband import api

    bs = api.branches("baseline", 180.0, 330.0, "shooting")
    special = [p for b in bs.branches for p in b.special]
    assert any(p.kind == "period_doubling" for p in special)
    for p in special:
        lo, hi = p.bracket
        assert lo <= p.value <= hi, (p.kind, p.value, p.bracket)
