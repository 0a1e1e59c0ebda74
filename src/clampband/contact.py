"""Contact and friction laws of the joint, Eqs. (15)-(18).

The compiled scalar kernels (``*_kernel``) are the single home of each law;
the solvers call them, and the Python functions below wrap them for arrays
and parameter sets.

Friction regularisation (Sec. 3.3, "smoothed using arc-tangent type
function"): ``sgn(v)`` is replaced by ``(2/pi) arctan(v / eps)``
(``ATAN``, the default). ``SIGN`` is the exact set-valued Coulomb law: at
``v = 0`` the friction direction may take any value in ``[-1, 1]``; the
exact solver resolves it from the force balance (stick), and these
functions return the frictionless value there.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .parameters import JointParameters

ATAN = 0
SIGN = 1
REGULARISATIONS = {"atan": ATAN, "sign": SIGN}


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


# --- parameter-level wrappers ------------------------------------------------

def _wedge_constants(p: JointParameters):
    a = p.alpha_rad
    return p.S / p.Rb / 2.0, math.cos(a), math.sin(a)


def wedge_force_closed(p: JointParameters) -> float:
    """``f_v = (p_s / 2) cot(alpha)`` for ``z_r <= 0`` (N/m), Eq. (18)."""
    half_ps, ca, sa = _wedge_constants(p)
    return half_ps * ca / sa


def wedge_force_slip(p: JointParameters, direction: float) -> float:
    """Eq. (18), open branch, for friction direction ``direction`` in ``[-1, 1]`` (N/m).

    ``+1``: the flange slides open (friction resists opening, largest force);
    ``-1``: it slides closed.
    """
    half_ps, ca, sa = _wedge_constants(p)
    return wedge_force_slip_kernel(float(direction), half_ps, ca, sa, p.mu)


def contact_stiffness(z_r, p: JointParameters):
    """Eq. (15) for an array of ``z_r`` (N/m)."""
    from .coefficients import contact_stiffness_k_p

    z_r = np.asarray(z_r, dtype=float)
    return np.where(z_r <= 0.0, contact_stiffness_k_p(p), 0.0)


def wedge_force(z_r, v, p: JointParameters, regularisation: str = "atan"):
    """Eq. (18) for arrays of ``z_r`` (m) and ``dz_r/dt`` (m/s) (N/m)."""
    mode = _mode(regularisation)
    half_ps, ca, sa = _wedge_constants(p)
    z_r, v = np.broadcast_arrays(np.asarray(z_r, float), np.asarray(v, float))
    out = np.empty(z_r.shape)
    for i in np.ndindex(z_r.shape):
        out[i] = wedge_force_kernel(z_r[i], v[i], half_ps, ca, sa, p.mu, p.eps, mode)
    return out


def friction_force(z_r, v, p: JointParameters, regularisation: str = "atan"):
    """Eq. (16): ``f_f = sgn(dz_r/dt) mu f_n`` when open, 0 when closed (N/m).

    ``f_n`` follows from the radial balance of Eq. (17) with the belt load.
    """
    return normal_and_friction(z_r, v, p, regularisation)[1]


def normal_and_friction(z_r, v, p: JointParameters, regularisation: str = "atan"):
    """``(f_n, f_f)`` from Eqs. (16)-(17) (N/m).

    Radial balance ``2 (f_n sin a - f_f cos a) = p_s`` with ``f_f = s mu f_n``
    gives ``f_n = (p_s/2) / (sin a - s mu cos a)``.
    """
    mode = _mode(regularisation)
    half_ps, ca, sa = _wedge_constants(p)
    z_r, v = np.broadcast_arrays(np.asarray(z_r, float), np.asarray(v, float))
    s = np.zeros(z_r.shape)
    for i in np.ndindex(z_r.shape):
        if z_r[i] > 0.0:
            s[i] = friction_direction_kernel(v[i], p.eps, mode)
    f_n = half_ps / (sa - s * p.mu * ca)
    return f_n, s * p.mu * f_n


def _mode(regularisation: str) -> int:
    try:
        return REGULARISATIONS[regularisation]
    except KeyError:
        raise ValueError(
            f"regularisation = '{regularisation}' is not known; allowed: "
            f"{', '.join(REGULARISATIONS)}"
        ) from None
