"""The dynamic model of the clamp band joint system, Eq. (22), and Eq. (24).

State ``x = (z, z_r, dz/dt, dz_r/dt)``: payload displacement and flange
relative displacement at the shell mid-surface (m, m/s). Eq. (22):

    m z''   + c z'     + (k_s/2) z - k_s z_r                      = (k_s/2) z_H
    m_r z_r'' + c_r z_r' - (k_s r0/2) z + (k_r + k_p + k_s r0) z_r
                       = -(k_s r0/2) z_H - (R1 - R_f) f_v + (t_r - t_f/2) p_s/2

with ``k_p`` of Eq. (15), ``f_v`` of Eq. (18), ``c, c_r`` of Eq. (21)
(``c_r`` of the current contact state, ERRATA), ``R_f = R_f0`` and
``r_c = 0`` (Sec. 3.2), and base motion ``z_H = Z_H sin(2 pi f t)``.

The first equation is a force per unit length, the second a moment per unit
length; multiplying the first by ``r0/2`` makes mass, damping and stiffness
matrices symmetric (used for the energy invariant and modal analysis).

:class:`DynamicSystem` packs the coefficients into a float array ``P`` read
by the compiled kernels; the index names ``I_*`` are the contract between
this module and every solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .coefficients import derive
from .contact import ATAN, REGULARISATIONS
from .errors import InputError
from .parameters import JointParameters
from .solvers._contact_kernels import wedge_force_kernel

# --- layout of the packed coefficient array P ---------------------------------
I_M, I_C, I_KS, I_MR, I_R0, I_KR, I_KP, I_CRO, I_CRC, I_A, I_FW, I_HPS, I_CA, I_SA, \
    I_MU, I_EPS, I_ZH = range(17)
N_P = 17


@dataclass(frozen=True)
class DynamicSystem:
    """Coefficients of Eq. (22) for one parameter set (SI, per unit circumference)."""

    params: JointParameters
    P: np.ndarray  # packed coefficients, see the I_* indices
    rest: np.ndarray  # rest state with z_H = 0 (frictionless, as after preloading)

    @classmethod
    def from_params(cls, p: JointParameters, contact=None) -> DynamicSystem:
        """Pack Eq. (22) for ``p``.

        ``contact``: optional identified contact law (an object with
        ``effective() -> {"R_f", "r_c", "k_p"}``, e.g.
        :class:`clampband.fe.identified.IdentifiedContact`, or such a dict) used
        in place of the paper's ``R_f = R_f0``, ``r_c = 0`` and Eq. (14)'s ``k_p``.
        Deviation, stated: the identified ``R_f`` and ``r_c`` enter as constants
        (their means over the open range, where they are nearly constant, Sec. 3.2)
        so both solvers keep piecewise-constant coefficients; ``r_c`` shortens
        both levers of Eq. (13), ``R1 - R_f - r_c`` and ``r0 - r_c`` (the latter also
        in the ``k_s r0`` stiffness, which keeps the matrices symmetric).
        """
        c = derive(p)
        a = p.alpha_rad
        lever_fv = p.R1 - p.Rf0  # R1 - R_f with R_f = R_f0, r_c = 0 (Sec. 3.2)
        r0, kp, cr_closed = c.r0, c.k_p, c.c_r_closed
        if contact is not None:
            eff = contact.effective() if hasattr(contact, "effective") else dict(contact)
            lever_fv = p.R1 - eff["R_f"] - eff["r_c"]
            r0 = c.r0 - eff["r_c"]
            kp = eff["k_p"]
            cr_closed = 2.0 * p.xi * math.sqrt((c.k_r + kp + c.k_s * r0) * c.m_r)
            if not (lever_fv > 0 and r0 > 0 and kp > 0):
                raise InputError(f"identified contact gives non-physical levers or k_p "
                                 f"(R1 - R_f - r_c = {lever_fv:g} m, r0 - r_c = {r0:g} m, "
                                 f"k_p = {kp:g} N/m; each must be > 0)")
        P = np.empty(N_P)
        P[I_M] = c.m
        P[I_C] = c.c
        P[I_KS] = c.k_s
        P[I_MR] = c.m_r
        P[I_R0] = r0
        P[I_KR] = c.k_r
        P[I_KP] = kp
        P[I_CRO] = c.c_r_open
        P[I_CRC] = cr_closed
        P[I_A] = lever_fv
        P[I_FW] = (c.t_r - c.t_f / 2.0) * c.p_s / 2.0
        P[I_HPS] = c.p_s / 2.0
        P[I_CA] = math.cos(a)
        P[I_SA] = math.sin(a)
        P[I_MU] = p.mu
        P[I_EPS] = p.eps
        P[I_ZH] = p.Z_H
        P.setflags(write=False)
        from .static import zero_load_state

        zr = zero_load_state(p, c) / 2.0
        rest = np.array([2.0 * zr, zr, 0.0, 0.0])
        rest.setflags(write=False)
        return cls(params=p, P=P, rest=rest)

    # --- linear pieces (one per contact state) --------------------------------
    def matrices(self, closed: bool, symmetric: bool = False):
        """Mass, damping, stiffness of Eq. (22) in one contact state, friction left out.

        With ``symmetric=True`` the payload row is weighted by ``r0/2``.
        """
        P = self.P
        w = P[I_R0] / 2.0 if symmetric else 1.0
        kp = P[I_KP] if closed else 0.0
        cr = P[I_CRC] if closed else P[I_CRO]
        M = np.diag([w * P[I_M], P[I_MR]])
        C = np.diag([w * P[I_C], cr])
        K = np.array([[w * P[I_KS] / 2.0, -w * P[I_KS]],
                      [-P[I_KS] * P[I_R0] / 2.0, P[I_KR] + kp + P[I_KS] * P[I_R0]]])
        return M, C, K

    def base_forcing(self) -> np.ndarray:
        """Right-hand side per unit ``z_H``: ``(k_s/2, -k_s r0/2)``."""
        P = self.P
        return np.array([P[I_KS] / 2.0, -P[I_KS] * P[I_R0] / 2.0])

    def constant_forcing(self, f_v: float) -> np.ndarray:
        """Constant right-hand side for a wedge force ``f_v``: ``(0, -(R1-R_f) f_v + F_w)``."""
        return np.array([0.0, -self.P[I_A] * f_v + self.P[I_FW]])

    def eigenfrequencies_hz(self, closed: bool) -> np.ndarray:
        """Undamped natural frequencies of the linear state (Hz), ascending."""
        from scipy.linalg import eigh

        M, _, K = self.matrices(closed, symmetric=True)
        return np.sqrt(eigh(K, M, eigvals_only=True)) / (2.0 * math.pi)

    def static_state(self) -> np.ndarray:
        """Rest state with ``z_H = 0`` (frictionless, as after preloading), a copy."""
        return self.rest.copy()


@numba.njit(cache=True)
def rhs_kernel(x, zh, zh_dot, P, closed, mode, out):
    """Eq. (22) as a first-order system, in contact state ``closed`` (compiled).

    ``zh`` is the base displacement now; ``zh_dot`` is unused by Eq. (22)
    (no base damping) and kept for the contract. Writes ``dx/dt`` into ``out``.
    """
    z, zr, v, vr = x[0], x[1], x[2], x[3]
    ks = P[I_KS]
    if closed:
        kp = P[I_KP]
        cr = P[I_CRC]
        fv = P[I_HPS] * P[I_CA] / P[I_SA]
    else:
        kp = 0.0
        cr = P[I_CRO]
        fv = wedge_force_kernel(1.0, vr, P[I_HPS], P[I_CA], P[I_SA], P[I_MU], P[I_EPS], mode)
    out[0] = v
    out[1] = vr
    out[2] = (0.5 * ks * (zh - z) + ks * zr - P[I_C] * v) / P[I_M]
    out[3] = (-cr * vr + 0.5 * ks * P[I_R0] * (z - zh)
              - (P[I_KR] + kp + ks * P[I_R0]) * zr - P[I_A] * fv + P[I_FW]) / P[I_MR]


@numba.njit(cache=True)
def jacobian_kernel(x, P, closed, mode, J):
    """``d(dx/dt)/dx`` of :func:`rhs_kernel` (compiled, analytic)."""
    ks = P[I_KS]
    for i in range(4):
        for k in range(4):
            J[i, k] = 0.0
    J[0, 2] = 1.0
    J[1, 3] = 1.0
    J[2, 0] = -0.5 * ks / P[I_M]
    J[2, 1] = ks / P[I_M]
    J[2, 2] = -P[I_C] / P[I_M]
    if closed:
        kp = P[I_KP]
        cr = P[I_CRC]
        dfv = 0.0
    else:
        kp = 0.0
        cr = P[I_CRO]
        dfv = 0.0
        if mode == ATAN:
            vr = x[3]
            eps = P[I_EPS]
            s = (2.0 / math.pi) * math.atan(vr / eps)
            ds = (2.0 / math.pi) / eps / (1.0 + (vr / eps) ** 2)
            ca, sa, mu = P[I_CA], P[I_SA], P[I_MU]
            den = sa - s * mu * ca
            # d/ds [(ca + s mu sa)/(sa - s mu ca)] = mu (sa^2 + ca^2) / den^2 = mu / den^2
            dfv = P[I_HPS] * mu / (den * den) * ds
    J[3, 0] = 0.5 * ks * P[I_R0] / P[I_MR]
    J[3, 1] = -(P[I_KR] + kp + ks * P[I_R0]) / P[I_MR]
    J[3, 3] = (-cr - P[I_A] * dfv) / P[I_MR]


def linear_reference_amplitude(p: JointParameters, freq_hz, shell_factor: float = 0.5):
    """Payload amplitude of the rings-fixed linear system, Eq. (24), in closed form (m).

    ``m z'' + c z' + (k_s/2) z = (k_s/2) z_H``: ``|z| = Z_H k / |k - m w^2 + i c w|``
    with ``k = shell_factor * k_s`` (0.5 as printed; 1.0 reproduces the paper's
    242 Hz, see ERRATA).
    """
    c = derive(p)
    w = 2.0 * math.pi * np.asarray(freq_hz, dtype=float)
    k = shell_factor * c.k_s
    return p.Z_H * k / np.abs(k - c.m * w**2 + 1j * c.c * w)


def regularisation_mode(name: str) -> int:
    """Kernel code of a friction regularisation name (``atan`` or ``sign``)."""
    try:
        return REGULARISATIONS[name]
    except KeyError:
        raise InputError(f"regularisation = '{name}' is not known; allowed: "
                         f"{', '.join(REGULARISATIONS)}") from None
