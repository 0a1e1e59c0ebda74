"""Contact and friction laws of the joint, Eqs. (15)-(18).

The compiled scalar kernels (``*_kernel``, in
:mod:`clampband.model._law_kernels`, re-exported here on first access so
that importing this module does not import numba) are what the solvers call;
the array functions below follow the same formulas for arrays and parameter
sets (checked against the kernels by ``tests/test_solver_settings.py``).

Friction regularisation (Sec. 3.3, "smoothed using arc-tangent type
function"): ``sgn(v)`` is replaced by ``(2/pi) arctan(v / eps)``
(``ATAN``, the default). ``SIGN`` is the exact set-valued Coulomb law: at
``v = 0`` the friction direction may take any value in ``[-1, 1]``; the
exact solver resolves it from the force balance (stick), and these
functions return the frictionless value there.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError
from .parameters import JointParameters

ATAN = 0
SIGN = 1
REGULARISATIONS = {"atan": ATAN, "sign": SIGN}


_KERNELS = ("friction_direction_kernel", "wedge_force_slip_kernel", "wedge_force_kernel",
            "contact_stiffness_kernel")


def __getattr__(name):
    # the compiled kernels live in model._law_kernels: imported on first use only
    if name in _KERNELS:
        from .model import _law_kernels

        return getattr(_law_kernels, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _friction_direction(v, eps: float, mode: int):
    """Regularised ``sgn(dz_r/dt)`` of Eqs. (16) and (18) for an array ``v``."""
    if mode == ATAN:
        return (2.0 / math.pi) * np.arctan(v / eps)
    return np.sign(v)


def _wedge_force_slip(s, half_ps: float, ca: float, sa: float, mu: float):
    """Open branch of Eq. (18) for friction direction(s) ``s`` (N/m)."""
    from .coefficients import wedge_ratio

    return wedge_ratio(s, half_ps, ca, sa, mu)


# --- parameter-level wrappers ------------------------------------------------

def _wedge_constants(p: JointParameters):
    a = p.alpha_rad
    return p.S / p.Rb / 2.0, math.cos(a), math.sin(a)


def wedge_force_closed(p: JointParameters) -> float:
    """``f_v = (p_s / 2) cot(alpha)`` for ``z_r <= 0`` (N/m), Eq. (18)."""
    from .coefficients import wedge_force_f_v

    return wedge_force_f_v(p, 0.0)


def wedge_force_slip(p: JointParameters, direction: float) -> float:
    """Eq. (18), open branch, for friction direction ``direction`` in ``[-1, 1]`` (N/m).

    ``+1``: the flange slides open (friction resists opening, largest force);
    ``-1``: it slides closed.
    """
    from .coefficients import wedge_force_f_v

    return wedge_force_f_v(p, direction)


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
    with np.errstate(invalid="ignore", divide="ignore"):
        open_ = _wedge_force_slip(_friction_direction(v, p.eps, mode), half_ps, ca, sa, p.mu)
    return np.where(z_r > 0.0, open_, half_ps * ca / sa)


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
    s = np.where(z_r > 0.0, _friction_direction(v, p.eps, mode), 0.0)
    f_n = half_ps / (sa - s * p.mu * ca)
    return f_n, s * p.mu * f_n


def law_is_exact(mu, mode: int) -> bool:
    """Whether the friction law under regularisation ``mode`` is the exact Coulomb law of
    the exact solver: the sign law itself, or no friction (``mu = 0``, for one element or
    an array of them: ``f_v`` of Eq. (18) then does not depend on the direction).

    The one place that decides it: where it holds, the exact solver's steady states and
    monodromy matrices are those of the harmonic balance's law too (its stability and
    its start).
    """
    return int(mode) == SIGN or bool(np.all(np.asarray(mu, dtype=float) == 0.0))


def _mode(regularisation: str) -> int:
    try:
        return REGULARISATIONS[regularisation]
    except KeyError:
        raise InputError(
            f"regularisation = '{regularisation}' is not known; allowed: "
            f"{', '.join(REGULARISATIONS)}"
        ) from None
