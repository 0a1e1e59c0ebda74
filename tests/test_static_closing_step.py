"""The static law's step where a sliding joint closes: Eq. (16)'s, in closed form.

While the joint slides shut the wedge force is the closing slip value f_v(-1); in full
contact friction vanishes and f_v is the frictionless f_v(0). So where the sliding joint
reaches Z_R = 0, Z_R steps down by 2 (R1 - R_f0) (f_v(0) - f_v(-1)) / (k_r + k_p).
"""

from __future__ import annotations

import pytest

from clampband.coefficients import derive
from clampband.parameters import JointParameters
from clampband.static import _Joint, equilibrium


@pytest.mark.parametrize("S", [25e3, 10e3, 40e3])
def test_the_step_at_closing_is_eq16s(S):
    p = JointParameters(S=S)
    j = _Joint.of(p, derive(p))
    step = j.two_a * (j.fv_closed - j.fv_close) / j.k_closed
    assert step > 0
    # the load at which the closing slip reaches Z_R = 0: numerator(T0, f_v(-1)) = 0
    T0 = (j.two_a * j.fv_close - j.wedge) * j.circumference / j.two_r0
    Z_open = 1e-4  # an open joint, sliding shut as the load falls
    above = equilibrium(j, T0 * (1 + 1e-9) + 1e-9, Z_open)
    below = equilibrium(j, T0 * (1 - 1e-9) - 1e-9, Z_open)
    assert above[1] == "slip-closing" and above[0] == pytest.approx(0.0, abs=1e-12)
    assert below[1] == "closed" and below[2] == j.fv_closed
    assert below[0] == pytest.approx(-step, rel=1e-6)
    if S == 25e3:
        assert step == pytest.approx(1.263e-7, rel=1e-3)  # the number docs/errata.md gives
