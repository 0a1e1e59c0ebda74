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
(compiled because the numpy balance cost some ten calls and an ``nh x 3N x nh`` product
per evaluation, and the Python corrector one round per Newton iteration).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..model._law_kernels import ATAN, wedge_force_slip_kernel
from ..model.joint import J_CA, J_DC, J_EPS, J_HPS, J_KP, J_LEVER, J_MU, J_SA

_TINY = 1e-300  # floor of a cell's half-range (a velocity of exactly 0)
_POINT_CELL = 1e-3  # a cell whose velocity half-range is below this times eps: point value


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
    # F(v) = (2/pi) (v atan(v/eps) - eps/2 log(1 + (v/eps)^2)), the antiderivative of s(v),
    # at both ends of the cell, each atan taken once (it also gives s at the ends)
    rp, rm = vp / eps, vm / eps
    tp, tm = math.atan(rp), math.atan(rm)
    Fp = (2.0 / math.pi) * (vp * tp - 0.5 * eps * math.log1p(rp * rp))
    Fm = (2.0 / math.pi) * (vm * tm - 0.5 * eps * math.log1p(rm * rm))
    sp = (2.0 / math.pi) * tp
    sm = (2.0 / math.pi) * tm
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
            if mu == 0.0:  # f_v does not depend on the friction direction: skip it
                s, ds_dv, ds_da = 0.0, 0.0, 0.0
            else:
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

@numba.njit(cache=True, fastmath=True)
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


@numba.njit(cache=True, fastmath=True)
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
        # harmonic by harmonic over the samples (the tables' rows are contiguous); each
        # sample's sums are taken in the same order as a loop over j would
        for t in range(N):
            U[e, t] = Q[o]
            V[e, t] = 0.0
            A[e, t] = 0.0
        for j in range(1, H + 1):
            qc, qs = Q[o + 2 * j - 1], Q[o + 2 * j]
            cr, sr = cosp[j], sinp[j]
            for t in range(N):
                cj, sj = cr[t], sr[t]
                U[e, t] += qc * cj + qs * sj
                V[e, t] += j * (qs * cj - qc * sj)
                A[e, t] -= (j * j) * (qc * cj + qs * sj)
        for t in range(N):
            V[e, t] *= w
            A[e, t] *= w * w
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
            any_a = False  # dg/du'' is zero without friction (mu = 0): its block is zero
            for t in range(N):
                s[t] = (w * w) * DA[e, t]
                any_a = any_a or s[t] != 0.0
            if any_a:
                _fourier_pairs(s, cosp, sinp, al, be)
                _product_matrix(al, be, H, Ta)
            else:
                Ta[:, :] = 0.0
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


_GROUP_PIVOT = 1e-10  # a linear block's pivot below this times its size: the full solve
_SMALL_REDUCED = 32  # reduced systems up to this size are eliminated in place, larger by LAPACK


@numba.njit(cache=True)
def _small_solve(A, X, q, ncol):
    """``A[:q, :q] Y = X[:q, :ncol]`` in place (``X`` gets ``Y``), partial pivoting.

    Returns False where a pivot is below :data:`_GROUP_PIVOT` times the largest entry.
    """
    big = 0.0
    for i in range(q):
        for c in range(q):
            big = max(big, abs(A[i, c]))
    if not big > 0.0:
        return False
    for k in range(q):
        p = k
        for i in range(k + 1, q):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if not abs(A[p, k]) > _GROUP_PIVOT * big:
            return False
        if p != k:
            for c in range(q):
                A[k, c], A[p, c] = A[p, c], A[k, c]
            for c in range(ncol):
                X[k, c], X[p, c] = X[p, c], X[k, c]
        for i in range(k + 1, q):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for c in range(k + 1, q):
                    A[i, c] -= f * A[k, c]
                for c in range(ncol):
                    X[i, c] -= f * X[k, c]
    for k in range(q - 1, -1, -1):
        for c in range(ncol):
            v = X[k, c]
            for j in range(k + 1, q):
                v -= A[k, j] * X[j, c]
            X[k, c] = v / A[k, k]
    return True


@numba.njit(cache=True)
def structured_work(n, H, m):
    """Work arrays of :func:`structured_bordered_solve` for n DOFs, m of them joint DOFs."""
    nh = 2 * H + 1
    nr = m * nh + 1
    nl = n - m
    return (np.empty((nr, nr)), np.empty((nr, 1)), np.empty(nr, np.int64),
            np.empty((2 * nl, 2 * nl)), np.empty((H + 1, 2 * nl, 2 * m + 2)))


@numba.njit(cache=True)
def structured_bordered_solve(B, rhs, n, H, jd, lin, du, work):
    """``B du = rhs`` for the bordered HBM system, the linear DOFs eliminated per harmonic.

    ``B`` ((n nh + 1) square: the weighted Jacobian, ``dR/df`` and the border row) has,
    in the rows of the linear DOFs ``lin``, entries only at the same harmonic (the
    structure's operator ``K - (j w)^2 M + j w C D``; the elements act on the joint DOFs
    ``jd`` alone), besides the last column. Each harmonic's linear block is solved
    on its own (1 or 2 slots per DOF), and the joint DOFs' harmonics with the parameter
    make a dense system of ``m nh + 1`` unknowns: LAPACK's LU on that instead of on the
    whole. ``work``: :func:`structured_work`. Returns False (``du`` untouched) where a
    linear block is singular (an undamped structure at a fixed-interface resonance): the
    caller then solves ``B`` whole.
    """
    nh = 2 * H + 1
    nu = n * nh
    m = jd.shape[0]
    nl = lin.shape[0]
    nr = m * nh + 1
    R, rr, ridx, A, Y = work
    # the reduced system's rows and columns: joint DOFs' harmonics, then the parameter
    for e in range(m):
        for c in range(nh):
            ridx[e * nh + c] = jd[e] * nh + c
    ridx[nr - 1] = nu
    for i in range(nr):
        for c in range(nr):
            R[i, c] = B[ridx[i], ridx[c]]
        rr[i, 0] = rhs[ridx[i]]
    # Y[g]: per harmonic g, A_g^-1 [C_g, d_g, r_g] (A_g the linear block, C_g its coupling
    # to the joint DOFs, d_g the parameter column, r_g the right-hand side)
    for g in range(H + 1):
        ns = 1 if g == 0 else 2
        q, p = nl * ns, m * ns
        for a in range(nl):
            for s1 in range(ns):
                row = lin[a] * nh + (0 if g == 0 else 2 * g - 1 + s1)
                i = a * ns + s1
                for b in range(nl):
                    for s2 in range(ns):
                        A[i, b * ns + s2] = B[row, lin[b] * nh + (0 if g == 0 else
                                                                   2 * g - 1 + s2)]
                for e in range(m):
                    for s2 in range(ns):
                        Y[g, i, e * ns + s2] = B[row, jd[e] * nh + (0 if g == 0 else
                                                                    2 * g - 1 + s2)]
                Y[g, i, p] = B[row, nu]
                Y[g, i, p + 1] = rhs[row]
        if not _small_solve(A, Y[g], q, p + 2):
            return False
        # every reduced row sees this harmonic's linear unknowns through B[row, L_g]
        for i in range(nr):
            r0 = ridx[i]
            for a in range(nl):
                for s1 in range(ns):
                    bl = B[r0, lin[a] * nh + (0 if g == 0 else 2 * g - 1 + s1)]
                    if bl == 0.0:
                        continue
                    ia = a * ns + s1
                    for e in range(m):
                        for s2 in range(ns):
                            R[i, e * nh + (0 if g == 0 else 2 * g - 1 + s2)] -= \
                                bl * Y[g, ia, e * ns + s2]
                    R[i, nr - 1] -= bl * Y[g, ia, p]
                    rr[i, 0] -= bl * Y[g, ia, p + 1]
    for i in range(nr):
        for c in range(nr):
            if not math.isfinite(R[i, c]):
                return False
    # a small reduced system (m nh + 1 unknowns): elimination in place beats LAPACK's
    # per-call copies (measured 2x at 22 unknowns, the reverse at 42); a tiny pivot hands
    # over to the whole solve
    if nr <= _SMALL_REDUCED:
        if not _small_solve(R, rr, nr, 1):
            return False
        z = rr[:, 0]
    else:
        try:
            z = np.linalg.solve(R, rr[:, 0])
        except Exception:  # noqa: BLE001 - singular reduced system: the caller decides
            return False
    for i in range(nr):
        du[ridx[i]] = z[i]
    dl = z[nr - 1]
    for g in range(H + 1):
        ns = 1 if g == 0 else 2
        p = m * ns
        for a in range(nl):
            for s1 in range(ns):
                ia = a * ns + s1
                v = Y[g, ia, p + 1] - Y[g, ia, p] * dl
                for e in range(m):
                    for s2 in range(ns):
                        v -= Y[g, ia, e * ns + s2] * z[e * nh + (0 if g == 0 else
                                                               2 * g - 1 + s2)]
                du[lin[a] * nh + (0 if g == 0 else 2 * g - 1 + s1)] = v
    return True


@numba.njit(cache=True)
def bordered_newton_kernel(u_pred, tvec, max_iter, tol, step_tol, ys, ps, k, H, jd, lin, K, C,
                           M, F, Fv, Fa, rw, cosp, sinp, jp, mode, u, R, J, dRdf, G, DZ, DV, DA,
                           U, V, A, T3, AB, S, Q, B, rhs, du):
    """Pseudo-arclength corrector (Newton on the bordered system) of the HBM branch, compiled.

    The loop of :func:`clampband.analysis.continuation._corrector_raw` with the
    residual of :func:`hbm_residual_kernel` (frequency continuation, unknowns scaled by
    ``ys``, frequency by ``ps``, period multiple ``k``; ``lin`` the linear DOFs, whose
    harmonics :func:`structured_bordered_solve` eliminates; ``du`` work). Returns ``(status,
    iterations)``: 0 converged (``u``, ``J``, ``dRdf`` at the solution), 1 residual not
    finite, 2 singular bordered Jacobian, 3 no convergence.
    """
    nu = u_pred.shape[0] - 1
    for i in range(nu + 1):
        u[i] = u_pred[i]
    work = structured_work(K.shape[0], H, jd.shape[0])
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
            # the linear DOFs eliminated harmonic by harmonic (a few times cheaper than the
            # LU of the whole at Eq. (22)'s sizes); the whole where that cannot be done
            if lin.shape[0] == 0 or not structured_bordered_solve(B, rhs, K.shape[0], H, jd,
                                                                   lin, du, work):
                try:
                    du[:] = np.linalg.solve(B, rhs)
                except Exception:  # noqa: BLE001 - numba raises LinAlgError for singular B
                    return 2, it
        else:  # as numpy's solve: a non-finite step, caught at the next residual
            du[:] = np.nan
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


# --- the continuation's monitor ------------------------------------------------------------

@numba.njit(cache=True, fastmath=True)
def orbit_summary_kernel(Qm, jd, cos_tab, sin_tab, out):
    """Payload and joint extremes of an orbit from its coefficients, compiled.

    ``Qm`` (n, 2H+1) the coefficients of every DOF; ``cos_tab, sin_tab`` (n_s, H) the
    tables of ``cos/sin(j theta_i)``, ``theta_i = 2 pi i / n_s`` (a sample's row
    contiguous). Fills ``out`` with the half peak-to-peak and the sample mean of DOF 0
    (the payload), and the smallest and largest sample of the joint DOFs ``jd``: what
    :meth:`HarmonicBalance.waveform` gives on ``n_s`` samples, without the FFT's per-call
    cost.
    """
    ns = cos_tab.shape[0]
    H = cos_tab.shape[1]
    zmin, zmax, zsum = math.inf, -math.inf, 0.0
    umin, umax = math.inf, -math.inf
    for i in range(ns):
        z = Qm[0, 0]
        for j in range(1, H + 1):
            z += Qm[0, 2 * j - 1] * cos_tab[i, j - 1] + Qm[0, 2 * j] * sin_tab[i, j - 1]
        zmin = min(zmin, z)
        zmax = max(zmax, z)
        zsum += z
        for e in range(jd.shape[0]):
            d = jd[e]
            u = Qm[d, 0]
            for j in range(1, H + 1):
                u += Qm[d, 2 * j - 1] * cos_tab[i, j - 1] + Qm[d, 2 * j] * sin_tab[i, j - 1]
            umin = min(umin, u)
            umax = max(umax, u)
    out[0] = 0.5 * (zmax - zmin)
    out[1] = zsum / ns
    out[2] = umin
    out[3] = umax


@numba.njit(cache=True)
def bordered_tangent_kernel(J, dRdf, t_prev, out, n_dofs, H, jd, lin):
    """Unit tangent of ``R(y, lambda) = 0`` oriented like ``t_prev``, compiled.

    Solves ``[J, dRdf; t_prev^T] t = (0, ..., 0, 1)`` into ``out``, normalised, with
    ``t . t_prev >= 0`` (:func:`clampband.analysis.continuation.branch_tangent`), by
    :func:`structured_bordered_solve` (LAPACK on the whole where that cannot be done).
    Returns False where the system is not finite or singular.
    """
    n = J.shape[0]
    B = np.empty((n + 1, n + 1))
    b = np.zeros(n + 1)
    for i in range(n):
        for c in range(n):
            B[i, c] = J[i, c]
        B[i, n] = dRdf[i]
    for c in range(n + 1):
        B[n, c] = t_prev[c]
    b[n] = 1.0
    for i in range(n + 1):
        for c in range(n + 1):
            if not math.isfinite(B[i, c]):
                return False
    t = np.empty(n + 1)
    if lin.shape[0] == 0 or not structured_bordered_solve(B, b, n_dofs, H, jd, lin, t,
                                                           structured_work(n_dofs, H,
                                                                           jd.shape[0])):
        try:
            t[:] = np.linalg.solve(B, b)
        except Exception:  # noqa: BLE001 - numba raises LinAlgError for a singular B
            return False
    nrm = 0.0
    dot = 0.0
    for i in range(n + 1):
        nrm += t[i] * t[i]
        dot += t[i] * t_prev[i]
    nrm = math.sqrt(nrm)
    sg = -1.0 if dot < 0.0 else 1.0
    for i in range(n + 1):
        out[i] = sg * t[i] / nrm
    return math.isfinite(nrm) and nrm > 0.0
