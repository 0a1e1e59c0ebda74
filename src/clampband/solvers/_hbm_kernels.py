"""Compiled time-domain kernels of the harmonic balance (AFT) of an assembled system.

Each clamp band element (:class:`~clampband.model.joint.ClampBandJoint`, parameter
row of the ``J_*`` layout) acts on one DOF ``u`` (its flange opening). Its force
on that DOF, Eqs. (15)-(21), is ``F_w - g(u, u')`` with the belt's constant
moment ``F_w`` (balanced with the constant load) and the state-dependent part

    g = k_p min(u, 0) + H(u) a f_v(u') + (1 - H(u)) [a f_vc + dc u'],

``k_p`` of Eq. (15), ``dc = c_r,closed - c_r,open`` of Eq. (21) (the structure
carries ``c_r`` open), the lever ``a = R1 - R_f``, ``f_v`` of Eq. (18) with the
arc-tangent friction direction ``s`` (``f_vc`` its closed value) and ``H`` the
open indicator. ``g`` jumps where the contact switches (``f_v`` and ``c_r``
change) and, with ``eps = 1e-4 m/s`` against velocities of m/s, practically
jumps where the flange reverses. Sampled point by point, such a ``g`` makes the
HBM residual a discontinuous function of the coefficients (a sample crossing
``u = 0`` changes it by ``~ 2 a df_v / N``), and Newton stalls at that floor.

Sub-cell integration removes the floor: each sample ``n`` stands for the cell
``|t - t_n| <= dt/2``, on which ``u`` and ``u'`` are taken linear with the
slopes that the Fourier series gives exactly (``u'`` and ``u''``). The open
indicator, ``min(u, 0)`` and the friction direction are then averaged over the
cell in closed form, so ``g_n`` is a continuous, piecewise smooth function of
``(u, u', u'')`` at the same sample; the Jacobian stays diagonal in time. The
quadrature is second order in ``dt`` at kinks and jumps (point sampling: first
order, discontinuous). The wedge law itself, Eq. (18), is
:func:`clampband.model._law_kernels.wedge_force_slip_kernel`.
"""

from __future__ import annotations

import math

import numba

from ..model._law_kernels import ATAN, wedge_force_slip_kernel
from ..model.joint import J_CA, J_DC, J_EPS, J_HPS, J_KP, J_LEVER, J_MU, J_SA

_TINY = 1e-300  # floor of a cell's half-range (a velocity of exactly 0)
_POINT_CELL = 1e-3  # a cell whose velocity half-range is below this times eps: point value


@numba.njit(cache=True, inline="always")
def _atan_antiderivative(v, eps):
    """``int (2/pi) atan(v/eps) dv``."""
    r = v / eps
    return (2.0 / math.pi) * (v * math.atan(r) - 0.5 * eps * math.log1p(r * r))


@numba.njit(cache=True)
def cell_direction(v, a, dt, eps, mode):
    """Cell average of the friction direction ``s(u')`` for ``u'`` linear in the cell.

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
    if h < _POINT_CELL * eps:  # the cell average is the point value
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
def element_force_kernel(U, V, A, dt, jp, mode, g, dg_dz, dg_dv, dg_da):
    """Cell-averaged ``g`` of every element and its derivatives at every sample (compiled).

    Parameters
    ----------
    U, V, A : float arrays (m, N)
        Each element's DOF ``u`` (m), ``u'`` (m/s) and ``u''`` (m/s^2) at the samples.
    dt : sample spacing (s).
    jp : (m, N_JP) the elements' parameter rows (:meth:`ClampBandJoint.kernel_row`).
    mode : friction regularisation code (``ATAN`` or ``SIGN``).
    g, dg_dz, dg_dv, dg_da : output arrays (m, N).
    """
    for e in range(U.shape[0]):
        half_ps, ca, sa = jp[e, J_HPS], jp[e, J_CA], jp[e, J_SA]
        mu, eps, lever = jp[e, J_MU], jp[e, J_EPS], jp[e, J_LEVER]
        kp, dcr = jp[e, J_KP], jp[e, J_DC]
        g_closed0 = lever * wedge_force_slip_kernel(0.0, half_ps, ca, sa, mu)
        for n in range(U.shape[1]):
            z = U[e, n]
            v = V[e, n]
            a = A[e, n]
            # u over the cell: z + v tau, |tau| <= dt/2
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
                # average of min(z + x, 0) for x uniform in [-h, h]
                mn = -(hh - z) ** 2 / (4.0 * hh)
                dmn_z = (hh - z) / (2.0 * hh)
                dmn_h = -(hh - z) / (2.0 * hh) + (hh - z) ** 2 / (4.0 * hh * hh)
                dmn_v = dmn_h * 0.5 * dt * sv
            s, ds_dv, ds_da = cell_direction(v, a, dt, eps, mode)
            den = sa - s * mu * ca
            fv = wedge_force_slip_kernel(s, half_ps, ca, sa, mu)
            dfv_ds = half_ps * mu / (den * den)  # d/ds of Eq. (18): mu (sa^2 + ca^2) / den^2
            g_open = lever * fv
            g_closed = g_closed0 + dcr * v
            g[e, n] = kp * mn + phi * g_open + (1.0 - phi) * g_closed
            dg_dz[e, n] = kp * dmn_z + dphi_z * (g_open - g_closed)
            dg_dv[e, n] = (kp * dmn_v + dphi_v * (g_open - g_closed)
                           + phi * lever * dfv_ds * ds_dv + (1.0 - phi) * dcr)
            dg_da[e, n] = phi * lever * dfv_ds * ds_da
