"""The 1:2.5 scale test specimen of Sec. 4.1.

"A test specimen, which is a 1:2.5 scale model of the finite element model
developed in Section 3.1, is constructed based on the dimension theory."
Lengths are the baseline's divided by 2.5; the wedge angle, material and
friction coefficient are unchanged; the payload mass scales with volume
(divided by 2.5^3, it plays no part in the static test). The preload is the
test's: 0.4 kN or 0.7 kN (Fig. 11).
"""

from __future__ import annotations

from ..parameters import JointParameters

SCALE = 2.5
LENGTHS = ("R1", "R0", "Rf0", "Rb", "l_s", "t_s", "R2", "R3", "t0")


def specimen(S: float = 400.0, base: JointParameters | None = None) -> JointParameters:
    """The scale specimen: lengths of ``base`` divided by 2.5, preload ``S`` (N)."""
    base = base or JointParameters()
    changes = {name: getattr(base, name) / SCALE for name in LENGTHS}
    changes["M"] = base.M / SCALE**3
    changes["S"] = S
    return base.replace(**changes)
