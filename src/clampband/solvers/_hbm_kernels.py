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

Around that kernel: :func:`hbm_residual_kernel`, the whole uncondensed balance (linear
operator, synthesis, kernel, analysis, Jacobian blocks) in one call, and
:func:`bordered_newton_kernel`, the continuation's pseudo-arclength corrector around it
(issue 17: the numpy balance cost some ten calls and an ``nh x 3N x nh`` product per
evaluation, the Python corrector one round per Newton iteration).
"""

from __future__ import annotations

import math

import numba
import numpy as np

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


# --- the whole residual in one compiled call (the uncondensed balance) ------------------

@numba.njit(cache=True)
def _fourier_pairs(c, cosp, sinp, alpha, beta):
    """``alpha_p = mean(c cos p theta)``, ``beta_p = mean(c sin p theta)``, ``p = 0..P``."""
    N = c.shape[0]
    for p in range(cosp.shape[0]):
        sa = 0.0
        sb = 0.0
        for n in range(N):
            sa += c[n] * cosp[p, n]
            sb += c[n] * sinp[p, n]
        alpha[p] = sa / N
        beta[p] = sb / N


@numba.njit(cache=True)
def _product_matrix(alpha, beta, H, T):
    """``T = F diag(c) E`` (nh x nh) from the Fourier sums of ``c`` up to ``2 H``.

    Exact (pointwise product identities of cos/sin at the samples): the AFT Jacobian
    block of a sampled slope ``c`` without the ``nh x N x nh`` product.
    """
    T[0, 0] = alpha[0]
    for j in range(1, H + 1):
        T[0, 2 * j - 1] = alpha[j]
        T[0, 2 * j] = beta[j]
        T[2 * j - 1, 0] = 2.0 * alpha[j]
        T[2 * j, 0] = 2.0 * beta[j]
    for i in range(1, H + 1):
        for j in range(1, H + 1):
            d = i - j
            ad = alpha[d] if d >= 0 else alpha[-d]
            bji = -beta[d] if d >= 0 else beta[-d]  # beta_{j-i}
            T[2 * i - 1, 2 * j - 1] = ad + alpha[i + j]
            T[2 * i - 1, 2 * j] = beta[i + j] + bji
            T[2 * i, 2 * j - 1] = beta[i + j] - bji
            T[2 * i, 2 * j] = ad - alpha[i + j]


@numba.njit(cache=True)
def _analyse_into(s, cosp, sinp, H, out, o0):
    """Add the real Fourier coefficients of samples ``s`` to ``out[o0:o0 + 2H + 1]``."""
    N = s.shape[0]
    a = 0.0
    for n in range(N):
        a += s[n]
    out[o0] += a / N
    for j in range(1, H + 1):
        sa = 0.0
        sb = 0.0
        for n in range(N):
            sa += s[n] * cosp[j, n]
            sb += s[n] * sinp[j, n]
        out[o0 + 2 * j - 1] += 2.0 * sa / N
        out[o0 + 2 * j] += 2.0 * sb / N


@numba.njit(cache=True)
def hbm_residual_kernel(Q, w, H, jd, K, C, M, F, Fv, Fa, rw, dscale, cosp, sinp, jp, mode,
                        jacobian, R, J, dRdf, G, DZ, DV, DA, U, V, A, T3, AB, S):
    """Weighted HBM residual ``R`` (and ``J = dR/dQ``, ``dRdf``) of all DOFs, compiled.

    The same balance as :meth:`HarmonicBalance._full_residual` (linear operator
    ``K - w^2 M j^2 + w C D`` harmonic by harmonic, the elements' ``g`` by AFT), in
    one call: ``Q`` (n nh), ``w`` the base angular frequency, ``jd`` the elements'
    DOFs, ``F, Fv, Fa`` the forcing pieces, ``rw`` the row weights, ``dscale`` =
    ``2 pi / k`` (``dw/df``), ``cosp, sinp`` (2H+1, N) the tables of ``cos/sin(p
    theta_n)``. Fills ``G, DZ, DV, DA`` (m, N) as the kernel does and ``U, V, A``
    (m, N) with the elements' ``u, u', u''``. Scratch: ``T3`` (3, nh, nh), ``AB``
    (2, 2H+1), ``S`` (N,).
    """
    n = K.shape[0]
    nh = 2 * H + 1
    m = jd.shape[0]
    N = cosp.shape[1]
    # --- the linear operator: R = L Q - F(w), J = L, dRdf = dL/dw Q - dF/dw
    for a in range(n):
        for c in range(nh):
            R[a * nh + c] = 0.0
            dRdf[a * nh + c] = 0.0
    if jacobian:
        for r in range(n * nh):
            for c in range(n * nh):
                J[r, c] = 0.0
    for a in range(n):
        for b in range(n):
            kab, cab, mab = K[a, b], C[a, b], M[a, b]
            if kab == 0.0 and cab == 0.0 and mab == 0.0:
                continue
            R[a * nh] += kab * Q[b * nh]
            if jacobian:
                J[a * nh, b * nh] = kab
            for j in range(1, H + 1):
                ca, sb_ = a * nh + 2 * j - 1, a * nh + 2 * j
                cb, sbb = b * nh + 2 * j - 1, b * nh + 2 * j
                diag = kab - w * w * mab * (j * j)
                R[ca] += diag * Q[cb] + w * cab * j * Q[sbb]
                R[sb_] += diag * Q[sbb] - w * cab * j * Q[cb]
                dd = -2.0 * w * mab * (j * j)
                dRdf[ca] += dd * Q[cb] + cab * j * Q[sbb]
                dRdf[sb_] += dd * Q[sbb] - cab * j * Q[cb]
                if jacobian:
                    J[ca, cb] = diag
                    J[sb_, sbb] = diag
                    J[ca, sbb] = w * cab * j
                    J[sb_, cb] = -w * cab * j
    for r in range(n * nh):
        R[r] -= F[r] + w * Fv[r] + (w * w) * Fa[r]
        dRdf[r] -= Fv[r] + (2.0 * w) * Fa[r]
    # --- the elements: samples, kernel, analysis
    for e in range(m):
        o = jd[e] * nh
        for t in range(N):
            u = Q[o]
            v = 0.0
            acc = 0.0
            for j in range(1, H + 1):
                qc, qs = Q[o + 2 * j - 1], Q[o + 2 * j]
                cj, sj = cosp[j, t], sinp[j, t]
                u += qc * cj + qs * sj
                v += j * (qs * cj - qc * sj)
                acc -= (j * j) * (qc * cj + qs * sj)
            U[e, t] = u
            V[e, t] = w * v
            A[e, t] = (w * w) * acc
    dt = 2.0 * math.pi / w / N
    element_force_kernel(U, V, A, dt, jp, mode, G, DZ, DV, DA)
    s = S
    for e in range(m):
        o = jd[e] * nh
        _analyse_into(G[e], cosp, sinp, H, R, o)
        for t in range(N):
            s[t] = (DV[e, t] * V[e, t] + 2.0 * DA[e, t] * A[e, t]) / w
        _analyse_into(s, cosp, sinp, H, dRdf, o)
        if jacobian:
            Tz, Tv, Ta = T3[0], T3[1], T3[2]
            al, be = AB[0], AB[1]
            _fourier_pairs(DZ[e], cosp, sinp, al, be)
            _product_matrix(al, be, H, Tz)
            for t in range(N):
                s[t] = w * DV[e, t]
            _fourier_pairs(s, cosp, sinp, al, be)
            _product_matrix(al, be, H, Tv)
            for t in range(N):
                s[t] = (w * w) * DA[e, t]
            _fourier_pairs(s, cosp, sinp, al, be)
            _product_matrix(al, be, H, Ta)
            # block = Tz + Tv D + Ta D^2 (D: d/dtheta on the coefficients)
            for r in range(nh):
                J[o + r, o] += Tz[r, 0]
                for j in range(1, H + 1):
                    J[o + r, o + 2 * j - 1] += (Tz[r, 2 * j - 1] - j * Tv[r, 2 * j]
                                                - (j * j) * Ta[r, 2 * j - 1])
                    J[o + r, o + 2 * j] += (Tz[r, 2 * j] + j * Tv[r, 2 * j - 1]
                                            - (j * j) * Ta[r, 2 * j])
    for r in range(n * nh):
        R[r] *= rw[r]
        dRdf[r] *= rw[r] * dscale
    if jacobian:
        for r in range(n * nh):
            for c in range(n * nh):
                J[r, c] *= rw[r]


# --- the continuation's corrector in one compiled call ------------------------------------

@numba.njit(cache=True)
def _bordered_eval(u, nu, ys, ps, k, H, jd, K, C, M, F, Fv, Fa, rw, cosp, sinp, jp, mode,
                   R, J, dRdf, G, DZ, DV, DA, U, V, A, T3, AB, S, Q):
    """The continuation problem's ``R(y, lambda)``, ``ys J`` and ``ps dR/df`` at ``u``."""
    for i in range(nu):
        Q[i] = u[i] * ys
    w = 2.0 * math.pi * (u[nu] * ps) / k
    hbm_residual_kernel(Q, w, H, jd, K, C, M, F, Fv, Fa, rw, 2.0 * math.pi / k, cosp, sinp, jp,
                        mode, True, R, J, dRdf, G, DZ, DV, DA, U, V, A, T3, AB, S)
    for i in range(nu):
        dRdf[i] *= ps
        for c in range(nu):
            J[i, c] *= ys


@numba.njit(cache=True)
def bordered_newton_kernel(u_pred, tvec, max_iter, tol, step_tol, ys, ps, k, H, jd, K, C, M,
                           F, Fv, Fa, rw, cosp, sinp, jp, mode, u, R, J, dRdf, G, DZ, DV, DA,
                           U, V, A, T3, AB, S, Q, B, rhs):
    """Pseudo-arclength corrector (Newton on the bordered system) of the HBM branch, compiled.

    The loop of :func:`clampband.analysis.continuation._corrector_raw` with the
    residual of :func:`hbm_residual_kernel` (frequency continuation, unknowns scaled by
    ``ys``, frequency by ``ps``, period multiple ``k``). Returns ``(status,
    iterations)``: 0 converged (``u``, ``J``, ``dRdf`` at the solution), 1 residual not
    finite, 2 singular bordered Jacobian, 3 no convergence.
    """
    nu = u_pred.shape[0] - 1
    for i in range(nu + 1):
        u[i] = u_pred[i]
    for it in range(1, max_iter + 1):
        _bordered_eval(u, nu, ys, ps, k, H, jd, K, C, M, F, Fv, Fa, rw, cosp, sinp, jp, mode,
                       R, J, dRdf, G, DZ, DV, DA, U, V, A, T3, AB, S, Q)
        rmax = 0.0
        for i in range(nu):
            if not math.isfinite(R[i]):
                return 1, it
            rmax = max(rmax, abs(R[i]))
        tu = 0.0
        for i in range(nu + 1):
            tu += tvec[i] * (u[i] - u_pred[i])
        for i in range(nu):
            for c in range(nu):
                B[i, c] = J[i, c]
            B[i, nu] = dRdf[i]
            rhs[i] = -R[i]
        for c in range(nu + 1):
            B[nu, c] = tvec[c]
        rhs[nu] = -tu
        finite = True
        for i in range(nu + 1):
            for c in range(nu + 1):
                if not math.isfinite(B[i, c]):
                    finite = False
        if finite:
            try:
                du = np.linalg.solve(B, rhs)
            except Exception:  # noqa: BLE001 - numba raises LinAlgError for a singular B
                return 2, it
        else:  # as numpy's solve: a non-finite step, caught at the next residual
            du = np.full(nu + 1, np.nan)
        dmax = 0.0
        for i in range(nu + 1):
            u[i] += du[i]
            dmax = max(dmax, abs(du[i])) if math.isfinite(du[i]) else math.inf
        if (dmax < step_tol and rmax < max(tol, 1e-3)) or (rmax < tol and dmax < 1e2 * step_tol):
            _bordered_eval(u, nu, ys, ps, k, H, jd, K, C, M, F, Fv, Fa, rw, cosp, sinp, jp,
                           mode, R, J, dRdf, G, DZ, DV, DA, U, V, A, T3, AB, S, Q)
            rmax = 0.0
            for i in range(nu):
                rmax = max(rmax, abs(R[i])) if math.isfinite(R[i]) else math.inf
            if rmax < tol:
                return 0, it
    return 3, max_iter
