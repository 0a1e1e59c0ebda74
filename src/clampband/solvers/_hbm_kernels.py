"""Compiled time-domain kernels of the harmonic balance (AFT) discretisation of Eq. (22).

The flange row of Eq. (22) is split into a linear part (open-state
stiffness ``k_r + k_s r0`` and damping ``c_r`` open) and the state-dependent
remainder

    g = k_p min(z_r, 0) + H(z_r) (R1 - R_f) f_v(z_r') + (1 - H(z_r)) [(R1 - R_f) f_vc + dc_r z_r'],

with ``k_p`` of Eq. (15), ``dc_r = c_r,closed - c_r,open`` of Eq. (21),
``f_v`` of Eq. (18) (arc-tangent friction direction ``s``, ``f_vc`` its
closed value) and ``H`` the open indicator. ``g`` jumps where the contact
switches (``f_v`` and ``c_r`` change) and, with ``eps = 1e-4 m/s`` against
velocities of m/s, practically jumps where the flange reverses. Sampled
point by point, such a ``g`` makes the HBM residual a discontinuous function
of the coefficients (a sample crossing ``z_r = 0`` changes it by
``~ 2 (R1 - R_f) df_v / N``), and Newton stalls at that floor.

Sub-cell integration removes the floor: each sample ``n`` stands for the
cell ``|t - t_n| <= dt/2``, on which ``z_r`` and ``z_r'`` are taken linear
with the slopes that the Fourier series gives exactly (``z_r'`` and
``z_r''``). The open indicator, ``min(z_r, 0)`` and the friction
direction are then averaged over the cell in closed form, so ``g_n`` is a
continuous, piecewise smooth function of ``(z_r, z_r', z_r'')`` at the same
sample; the Jacobian stays diagonal in time. The quadrature is second order
in ``dt`` at kinks and jumps (point sampling: first order, discontinuous).
"""

from __future__ import annotations

import math

import numba

from ..contact import ATAN
from ..dynamics import I_A, I_CA, I_CRC, I_CRO, I_EPS, I_HPS, I_KP, I_MU, I_SA

_TINY = 1e-300


@numba.njit(cache=True, inline="always")
def _atan_antiderivative(v, eps):
    """``int (2/pi) atan(v/eps) dv``."""
    r = v / eps
    return (2.0 / math.pi) * (v * math.atan(r) - 0.5 * eps * math.log1p(r * r))


@numba.njit(cache=True)
def cell_direction(v, a, dt, eps, mode):
    """Cell average of the friction direction ``s(z_r')`` for ``z_r'`` linear in the cell.

    Returns ``(s, ds/dv, ds/da)``.
    """
    h = 0.5 * abs(a) * dt  # half-range of the velocity over the cell
    if mode != ATAN:
        if h <= 0.0:
            return (1.0 if v > 0 else (-1.0 if v < 0 else 0.0)), 0.0, 0.0
        if v >= h:
            return 1.0, 0.0, 0.0
        if v <= -h:
            return -1.0, 0.0, 0.0
        return v / h, 1.0 / h, -v / (h * h) * 0.5 * dt * (1.0 if a > 0 else -1.0)
    if h < 1e-3 * eps:  # the cell average is the point value
        q = v / eps
        return (2.0 / math.pi) * math.atan(q), (2.0 / math.pi) / eps / (1.0 + q * q), 0.0
    vp, vm = v + h, v - h
    Fp, Fm = _atan_antiderivative(vp, eps), _atan_antiderivative(vm, eps)
    sp = (2.0 / math.pi) * math.atan(vp / eps)
    sm = (2.0 / math.pi) * math.atan(vm / eps)
    s = (Fp - Fm) / (2.0 * h)
    ds_dv = (sp - sm) / (2.0 * h)
    ds_dh = (sp + sm) / (2.0 * h) - s / h
    sg = 1.0 if a > 0 else -1.0
    return s, ds_dv, ds_dh * 0.5 * dt * sg


@numba.njit(cache=True)
def flange_force_kernel(zr, vr, ar, dt, P, mode, g, dg_dz, dg_dv, dg_da):
    """Cell-averaged ``g`` and its derivatives at every time sample (compiled).

    Parameters
    ----------
    zr, vr, ar : float arrays (N,)
        ``z_r`` (m), ``z_r'`` (m/s), ``z_r''`` (m/s^2) at the samples.
    dt : sample spacing (s).
    P : packed coefficients of :class:`clampband.dynamics.DynamicSystem`.
    mode : friction regularisation code (``ATAN`` or ``SIGN``).
    g, dg_dz, dg_dv, dg_da : output arrays (N,).
    """
    half_ps, ca, sa, mu, eps = P[I_HPS], P[I_CA], P[I_SA], P[I_MU], P[I_EPS]
    A = P[I_A]
    kp = P[I_KP]
    fvc = half_ps * ca / sa
    dcr = P[I_CRC] - P[I_CRO]
    for n in range(zr.shape[0]):
        z = zr[n]
        v = vr[n]
        a = ar[n]
        # z_r over the cell: z + v tau, |tau| <= dt/2
        h = 0.5 * abs(v) * dt
        sv = 1.0 if v > 0 else -1.0
        if z >= h:
            phi, dphi_z, dphi_v = 1.0, 0.0, 0.0
            mn, dmn_z, dmn_v = 0.0, 0.0, 0.0
        elif z <= -h:
            phi, dphi_z, dphi_v = 0.0, 0.0, 0.0
            mn, dmn_z, dmn_v = z, 1.0, 0.0
        else:
            hh = max(h, _TINY)
            phi = 0.5 + 0.5 * z / hh
            dphi_z = 0.5 / hh
            dphi_v = -0.5 * z / (hh * hh) * 0.5 * dt * sv
            # average of min(z + u, 0) for u uniform in [-h, h]
            mn = -(hh - z) ** 2 / (4.0 * hh)
            dmn_z = (hh - z) / (2.0 * hh)
            dmn_h = -(hh - z) / (2.0 * hh) + (hh - z) ** 2 / (4.0 * hh * hh)
            dmn_v = dmn_h * 0.5 * dt * sv
        s, ds_dv, ds_da = cell_direction(v, a, dt, eps, mode)
        den = sa - s * mu * ca
        fv = half_ps * (ca + s * mu * sa) / den
        dfv_ds = half_ps * mu / (den * den)
        g_open = A * fv
        g_closed = A * fvc + dcr * v
        g[n] = kp * mn + phi * g_open + (1.0 - phi) * g_closed
        dg_dz[n] = kp * dmn_z + dphi_z * (g_open - g_closed)
        dg_dv[n] = (kp * dmn_v + dphi_v * (g_open - g_closed) + phi * A * dfv_ds * ds_dv
                    + (1.0 - phi) * dcr)
        dg_da[n] = phi * A * dfv_ds * ds_da
