"""Compiled scalar kernels of the contact and friction laws, Eqs. (15)-(18).

The single home of each law for the compiled solvers (the clamp band element's
law, :mod:`clampband.model.joint`, in scalar compiled form); :mod:`clampband.contact`
re-exports them (imported lazily there, so that ``import clampband.contact`` does not import
numba) and its array functions follow the same formulas.
"""

from __future__ import annotations

import math

import numba

ATAN = 0  # the codes of clampband.contact.REGULARISATIONS (kept equal by a test)
SIGN = 1


@numba.njit(cache=True, inline="always")
def friction_direction_kernel(v: float, eps: float, mode: int) -> float:
    """Regularised ``sgn(dz_r/dt)`` of Eqs. (16) and (18)."""
    if mode == ATAN:
        return (2.0 / math.pi) * math.atan(v / eps)
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@numba.njit(cache=True, inline="always")
def wedge_force_slip_kernel(s: float, half_ps: float, ca: float, sa: float, mu: float) -> float:
    """Open branch of Eq. (18): ``f_v = (cos a + s mu sin a) / (2 (sin a - s mu cos a)) p_s``.

    ``s`` is the friction direction in ``[-1, 1]``; ``half_ps = p_s / 2``.
    """
    return half_ps * (ca + s * mu * sa) / (sa - s * mu * ca)


@numba.njit(cache=True, inline="always")
def wedge_force_kernel(zr: float, v: float, half_ps: float, ca: float, sa: float, mu: float,
                       eps: float, mode: int) -> float:
    """Eq. (18): axial wedge force ``f_v(z_r, dz_r/dt)`` (N/m).

    Open (``z_r > 0``): the slip branch with the regularised friction
    direction; closed (``z_r <= 0``): ``(p_s/2) cot(alpha)`` (no friction, Eq. (16)).
    """
    if zr > 0.0:
        s = friction_direction_kernel(v, eps, mode)
        return wedge_force_slip_kernel(s, half_ps, ca, sa, mu)
    return half_ps * ca / sa


@numba.njit(cache=True, inline="always")
def contact_stiffness_kernel(zr: float, kp: float) -> float:
    """Eq. (15): ``k_p`` when the rings are in full contact (``z_r <= 0``), else 0."""
    return kp if zr <= 0.0 else 0.0
