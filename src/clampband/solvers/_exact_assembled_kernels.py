"""Compiled core of the exact piecewise-linear solver for any MechanicalSystem (private).

The algorithm of :mod:`clampband.solvers._exact_kernels` (Eq. (22), 4 states of
one element) for a structure of ``n`` DOFs with ``m`` clamp band elements. The
first-order state is ``x = (q, q')`` (``N = 2 n``); a *combined state* gives each
element one of its four states (closed, opening, closing, stick), and inside it
the system is linear::

    x' = A x + b + B z_H + B_v z_H' + B_a z_H'',     z_H = Z_H sin(w t)

A sticking element freezes its DOF ``d`` (``q_d' = 0``): the other DOFs move with
the reduced mass matrix ``M_FF`` of the free DOFs, and the frozen ``q_d`` is a
constant of the motion (a zero mode of ``A``). Each combined state's data (its
``A``, modal decomposition ``V, Lambda, V^-1``, constant particular solution and
switching functionals) are built once, by :mod:`clampband.solvers.exact_assembled`,
when the state is first met, into a table: a kernel that meets a state not yet in
the table returns :data:`ERR_NEED_STATE` with its key, Python builds it and calls
again (a kernel call is deterministic, so the repeated call gives the same result).

Switching functions (normalised to cross 0 upward), per element ``e`` on DOF ``d``:

    closed    g = q_d                       -> opening
    opening   g = -q_d'                     -> stick or closing (by the required force)
    closing   g = q_d'  (event 2e),         -> stick or opening
              g = -q_d  (event 2e + 1)      -> closed
    stick     g = f_req - f_v+ (event 2e)   -> opening
              g = f_v- - f_req (event 2e+1) -> closing

with ``f_req`` the wedge force that keeps the frozen flange at rest (Eq. (18)'s
set-valued reading), an affine functional of the state and the base motion in
the combined state. The bounded stepping, root location, saltation matrices and
the shooting pipeline are those of the Eq. (22) kernels, written for any ``N``.
"""

from __future__ import annotations

import cmath
import math
from collections import namedtuple

import numba
import numpy as np
from numba.core import types as _nbtypes
from numba.np.linalg import _LAPACK, _dummy_liveness_func, ensure_lapack

from ._exact_kernels import (  # the shared allocation helpers and constants
    APPROACH_REL,
    CREEP_REL,
    DECAYED_EXPONENT,
    E_CODE,
    E_TA,
    E_TB,
    E_TREACHED,
    ERR_BUDGET,
    ERR_NONFINITE,
    ERR_STEPS,
    ERR_SWITCHES,
    GRAZE_TRANS,
    K_RESIDUAL_FLOOR,
    MINIMAL_PERIOD_FACTOR,
    MINIMAL_PERIOD_FLOOR,
    NEWTON_LAST_STEP,
    NW_CONV,
    NW_FAIL,
    NW_UNVERIFIED,
    OK,
    PT_KERNEL_ERROR,
    PT_NO_CONVERGENCE,
    PT_NOT_PERIODIC,
    PT_PERIODIC,
    ROOT_ITERATIONS,
    S_BUDGET,
    S_GRAZE,
    S_MINTRANS,
    S_NEARMISS,
    S_STEPS,
    S_STICKS,
    S_SWITCHES,
    STABLE_BELOW,
    TRY_NEWTON,
    TRY_UNSTABLE,
    _cmat,
    _copy_mat,
    _copy_vec,
    _cvec,
    _filled,
    _ivec,
    _mat,
    _vec,
    new_stats,
)

__all__ = ["ERR_NEED_STATE", "PT_NEED_STATE", "SysData", "Table", "FreqData"]

CLOSED, OPENING, CLOSING, STICK = 0, 1, 2, 3
#: a kernel met a combined state that is not in the table (its key in ``need[0]``)
ERR_NEED_STATE = 5
#: outcome of :func:`steady_point` when a state must be built first
PT_NEED_STATE = 4
#: state dimension up to which the segment transition matrices are built by loops
#: (below it BLAS calls cost more than they save)
SMALL_N = 8

# LAPACK's real eigenvalue routine as numba's np.linalg binds it (scipy's cython_lapack)
ensure_lapack()
_RGEEV = _LAPACK().numba_ez_rgeev(_nbtypes.float64)
_KIND_D = ord("d")
_JOB_N = ord("N")
#: a segment with ``tau max|lambda|`` below this is stepped by its Taylor series (two
#: terms: the third is ``(tau |lambda|)^3 / 6``, below 2e-16)
TAYLOR_REL = 1e-5

_NO_EVENT = np.int64(-1)
_NONE = np.int64(0)
_ONE = np.int64(1)
_TRUE = np.bool_(True)
_FALSE = np.bool_(False)

#: the system's fixed data: sizes, the elements' DOFs and slip limits, the amplitude,
#: the scale floors of the state components (velocities: times omega), and the hash
#: of the combined-state table (``HK`` keys, ``HS`` slots; -1 empty)
SysData = namedtuple("SysData", ["n", "m", "jd", "FVU", "FVD", "ZH", "FLOOR", "HK", "HS"])
#: per-slot data of the combined states (filled by exact_assembled.build_state)
Table = namedtuple("Table", ["A", "BC", "BZ", "BZV", "BZA", "LAM", "LABS", "LABS2", "W", "V",
                             "VI", "VR", "VM", "VIR", "VIM", "RM", "XC", "EVL", "EVC", "EZB", "EZV",
                             "EZA", "NACT", "ACT", "LV", "G0c", "CODES"])
#: per-call (per-frequency) data: harmonic particular solutions, switching harmonics
FreqData = namedtuple("FreqData", ["omega", "XH", "HG", "HABS", "HZ"])


# --- the combined-state table ----------------------------------------------------

@numba.njit(cache=True)
def state_key(cs):
    """Key of a combined state: ``sum_e cs[e] 4^e``."""
    k = 0
    p = 1
    for e in range(cs.shape[0]):
        k += cs[e] * p
        p *= 4
    return k


@numba.njit(cache=True)
def hash_slot(key, size):
    """First probe of ``key`` in a hash table of ``size`` (a power of two) entries."""
    return ((key ^ (key >> 13)) * 0x5BD1E995) & (size - 1)


@numba.njit(cache=True)
def lookup(HK, HS, key, nslots):
    """Slot of ``key`` in the table, or -1 (linear probing).

    Only the first ``nslots`` slots count (those the call's per-frequency data
    cover: a slot added by another thread during the call is not used by it).
    """
    size = HK.shape[0]
    h = hash_slot(key, size)
    for _ in range(size):
        k = HK[h]
        if k == key:
            return HS[h] if HS[h] < nslots else -1
        if k < 0:
            return -1
        h = (h + 1) & (size - 1)
    return -1


# --- allocation helpers beyond those of _exact_kernels -----------------------------


@numba.njit(cache=True)
def _eye(n):
    a = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            a[i, j] = 1.0 if i == j else 0.0
    return a



# --- matrix products below OpenBLAS's threading thresholds ------------------------
# OpenBLAS runs dgemm on several threads above m n k = 4 * 65536 and dgemv above
# m n = 4 * 2304 (interface/gemm.c, gemv.c, GEMM_MULTITHREAD_THRESHOLD = 4). The
# products here (N = 2 n ~ 100) are just above: threaded, they gain little with free
# cores and lose badly when sweep threads already fill them (41 s instead of 11 s for
# the 50-DOF benchmark with two BLAS threads per sweep thread). Split into row blocks
# under the thresholds, each product runs on the calling thread.
GEMM_ONE_THREAD = 4 * 65536
GEMV_ONE_THREAD = 4 * 2304 - 1


@numba.njit(cache=True)
def _mm(a, b):
    """``a @ b`` in row blocks of ``a``, each below OpenBLAS's threading threshold."""
    m, k = a.shape
    n = b.shape[1]
    out = np.empty((m, n))
    rows = max(1, GEMM_ONE_THREAD // max(k * n, 1))
    for r0 in range(0, m, rows):
        r1 = min(r0 + rows, m)
        blk = np.dot(a[r0:r1], b)
        for r in range(r1 - r0):
            for c in range(n):
                out[r0 + r, c] = blk[r, c]
    return out


@numba.njit(cache=True)
def _mv(a, x):
    """``a @ x`` in row blocks of ``a``, each below OpenBLAS's threading threshold."""
    m, k = a.shape
    out = np.empty(m)
    rows = max(1, GEMV_ONE_THREAD // max(k, 1))
    for r0 in range(0, m, rows):
        r1 = min(r0 + rows, m)
        blk = np.dot(a[r0:r1], x)
        for r in range(r1 - r0):
            out[r0 + r] = blk[r]
    return out


@numba.njit(cache=True)
def _all_finite(x):
    for r in range(x.shape[0]):
        if not math.isfinite(x[r]):
            return False
    return True


# --- per-frequency data ------------------------------------------------------------

@numba.njit(cache=True)
def freq_data(D, T, nslots, omega):
    """:class:`FreqData` of the first ``nslots`` slots at ``omega`` (rad/s).

    ``X_h = V diag(1/(i w - lambda)) V^-1 (B + i w B_v - w^2 B_a) Z_H``: ``z_H = Im(Z_H
    e^{i w t})``, ``z_H' = Im(i w Z_H e^{i w t})``, ``z_H'' = Im(-w^2 Z_H e^{i w t})``.
    """
    N = T.A.shape[1]
    NE = T.EVL.shape[1]
    ZH = D.ZH
    XH = _cmat(nslots, N)
    HG = _cmat(nslots, NE)
    HZ = _cmat(nslots, NE)
    HABS = _mat(nslots, NE)
    bc = _cvec(N)
    y = _cvec(N)
    iw = 1j * omega
    w2 = omega * omega
    for s in range(nslots):
        for j in range(N):
            bc[j] = (T.BZ[s, j] + iw * T.BZV[s, j] - w2 * T.BZA[s, j]) * ZH
        for i in range(N):
            acc = 0.0j
            for j in range(N):
                acc += T.VI[s, i, j] * bc[j]
            y[i] = acc / (iw - T.LAM[s, i])
        for r in range(N):
            acc = 0.0j
            for i in range(N):
                acc += T.V[s, r, i] * y[i]
            XH[s, r] = acc
        for e in range(NE):
            hz = (T.EZB[s, e] + iw * T.EZV[s, e] - w2 * T.EZA[s, e]) * ZH
            acc = hz
            for j in range(N):
                acc += T.EVL[s, e, j] * XH[s, j]
            HZ[s, e] = hz
            HG[s, e] = acc
            HABS[s, e] = abs(acc)
    return FreqData(omega, XH, HG, HABS, HZ)


# --- closed forms, switching functions -------------------------------------------------
# (not inline="always" as in the Eq. (22) kernels: the same speed here, measured, and a
# third less cold compile time)

@numba.njit(cache=True)
def _modal_coords(s, x, t, omega, VI, VIR, VIM, XC, XH, q, y):
    N = x.shape[0]
    ew = cmath.exp(1j * omega * t)
    for r in range(N):
        y[r] = x[r] - XC[s, r] - (XH[s, r] * ew).imag
    if N > SMALL_N:
        # two real matrix-vector products (BLAS)
        qr = _mv(VIR[s], y)
        qi = _mv(VIM[s], y)
        for i in range(N):
            q[i] = complex(qr[i], qi[i])
        return
    for i in range(N):
        acc = 0.0j
        for j in range(N):
            acc += VI[s, i, j] * y[j]
        q[i] = acc


@numba.njit(cache=True)
def _eval_state(s, q, te, t, omega, LAM, W, V, VR, VM, XC, XH, E, out):
    """The closed form at ``t``; a conjugate pair is evaluated as twice its first mode."""
    N = out.shape[0]
    ew = cmath.exp(1j * omega * t)
    tau = t - te
    for i in range(N):
        w = W[s, i]
        E[i] = 0.0 if w == 0.0 else w * q[i] * cmath.exp(LAM[s, i] * tau)
    if N > SMALL_N:
        er = np.empty(N)
        ei = np.empty(N)
        for i in range(N):
            er[i] = E[i].real
            ei[i] = E[i].imag
        acc = _mv(VR[s], er) - _mv(VM[s], ei)
        for r in range(N):
            out[r] = XC[s, r] + (XH[s, r] * ew).imag + acc[r]
        return
    for r in range(N):
        acc = 0.0
        for i in range(N):
            e = E[i]
            if e == 0.0:
                continue
            v = V[s, r, i]
            acc += v.real * e.real - v.imag * e.imag
        out[r] = XC[s, r] + (XH[s, r] * ew).imag + acc


@numba.njit(cache=True)
def _modal_exp(s, tau, LAM, W, E, Em):
    """``E_i = W_i exp(lambda_i tau)``, ``Em_i = |E_i|`` (decayed modes: 0, no exp)."""
    N = E.shape[0]
    if tau == 0.0:
        for i in range(N):
            w = W[s, i]
            E[i] = w
            Em[i] = w
        return
    for i in range(N):
        lam = LAM[s, i]
        w = W[s, i]
        r = lam.real * tau
        if w == 0.0 or r < DECAYED_EXPONENT:
            E[i] = 0.0
            Em[i] = 0.0
        else:
            mm = w * math.exp(r)
            a = lam.imag * tau
            if a == 0.0:
                E[i] = mm
            else:
                E[i] = complex(mm * math.cos(a), mm * math.sin(a))
            Em[i] = mm


@numba.njit(cache=True)
def _g_from(s, ev, ia, aco, acoabs, E, Em, c, sn, omega, LAM, LABS, LABS2, G0c, HG, HABS, tau,
            off):
    """Switching function ``ev`` (row ``ia`` of ``aco``), its rate and bounds on |g'|, |g''|.

    ``off[ia] = (g0, g1)``: the modal form's error in ``g`` and ``g'`` at the segment's
    start (its rounding, against the values from the state itself), taken off as
    ``g0 + g1 tau``: a tangential start stays tangential whatever the conditioning of
    the modes.
    """
    w = omega
    H = HG[s, ev]
    g = G0c[s, ev] + H.real * sn + H.imag * c - off[ia, 0] - off[ia, 1] * tau
    gp = w * (H.real * c - H.imag * sn) - off[ia, 1]
    L1 = HABS[s, ev] * w + abs(off[ia, 1])
    L2 = HABS[s, ev] * w * w
    for i in range(E.shape[0]):
        mm = Em[i]
        if mm == 0.0:
            continue
        lam = LAM[s, i]
        Z = aco[ia, i] * E[i]
        g += Z.real
        gp += Z.real * lam.real - Z.imag * lam.imag
        ae = acoabs[ia, i] * mm
        L1 += ae * LABS[s, i]
        L2 += ae * LABS2[s, i]
    return g, gp, L1, L2


@numba.njit(cache=True)
def _g_eval(s, ev, ia, aco, acoabs, tau, t, omega, LAM, W, LABS, LABS2, G0c, HG, HABS, E, Em,
            off):
    _modal_exp(s, tau, LAM, W, E, Em)
    return _g_from(s, ev, ia, aco, acoabs, E, Em, math.cos(omega * t), math.sin(omega * t),
                   omega, LAM, LABS, LABS2, G0c, HG, HABS, tau, off)


@numba.njit(cache=True)
def _safe_step(d, p, L1, L2):
    """Largest step over which ``g`` (distance ``d >= 0``, approach rate ``p``) cannot reach 0."""
    s1 = d / L1 if L1 > 0.0 else 1e300
    if L2 <= 0.0:
        if p > 0.0:
            s2 = d / p
        else:
            s2 = 1e300
    else:
        disc = math.sqrt(p * p + 2.0 * L2 * d)
        if p > 0.0:
            s2 = 2.0 * d / (p + disc)
        else:
            s2 = (disc - p) / L2
    return max(s1, s2)


@numba.njit(cache=True)
def _locate(s, ev, ia, aco, acoabs, ta, tb, te, t_tol, omega, LAM, W, LABS, LABS2, G0c, HG,
            HABS, E, Em, off):
    """Root of g in [ta, tb] with g(tb) >= 0 (Newton kept inside the bracket).

    A bracket that closes to ``t_tol`` ends with a Newton step inside it: near a tangency
    (a contact closing at a speed 1e-5 of its scale) the bracket's end is up to ``t_tol``
    from the root, and the state after the switch would carry that timing's error, which
    changes from one call to the next with the iterations (noise in the period map that
    held Newton at 1e-7 of the scale on 8 sectors).
    """
    lo, hi = ta, tb
    t = 0.5 * (lo + hi)
    for _ in range(ROOT_ITERATIONS):
        g, gp, _l1, _l2 = _g_eval(s, ev, ia, aco, acoabs, t - te, t, omega, LAM, W, LABS, LABS2,
                                  G0c, HG, HABS, E, Em, off)
        if g < 0.0:
            lo = t
        else:
            hi = t
        if gp != 0.0 and abs(g) <= 0.5 * abs(gp) * t_tol:
            return min(t + abs(g / gp), hi) if g < 0.0 else max(t - g / gp, lo)
        if hi - lo <= t_tol:
            if gp != 0.0:
                return min(max(t - g / gp, lo), hi)
            return hi
        tn = t - g / gp if gp != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        t = tn
    return hi


@numba.njit(cache=True)
def _g_exact(s, ev, x, t, omega, EVL, EVC, HZ):
    """Switching function ``ev`` of slot ``s`` from the state itself (no modal form)."""
    H = HZ[s, ev]
    g = EVC[s, ev] + H.real * math.sin(omega * t) + H.imag * math.cos(omega * t)
    for c in range(x.shape[0]):
        g += EVL[s, ev, c] * x[c]
    return g


@numba.njit(cache=True)
def _field(s, x, t, omega, ZH, T, out):
    """The vector field of slot ``s`` at ``(x, t)``, all base inputs included."""
    N = x.shape[0]
    sn = math.sin(omega * t)
    zh = ZH * sn
    zhd = ZH * omega * math.cos(omega * t)
    zhdd = -ZH * omega * omega * sn
    if N > SMALL_N:
        ax = _mv(T.A[s], x)
        for r in range(N):
            out[r] = (T.BC[s, r] + T.BZ[s, r] * zh + T.BZV[s, r] * zhd + T.BZA[s, r] * zhdd
                      + ax[r])
        return
    for r in range(N):
        acc = T.BC[s, r] + T.BZ[s, r] * zh + T.BZV[s, r] * zhd + T.BZA[s, r] * zhdd
        for c in range(N):
            acc += T.A[s, r, c] * x[c]
        out[r] = acc


@numba.njit(cache=True)
def _field_rate(s, fx, t, omega, ZH, T, out):
    """The vector field's time derivative along the motion at ``t``, ``A f + b'``, from
    the field ``fx`` there."""
    N = fx.shape[0]
    sn = math.sin(omega * t)
    cn = math.cos(omega * t)
    w = omega
    zhd = ZH * w * cn
    zhdd = -ZH * w * w * sn
    zhddd = -ZH * w * w * w * cn
    for r in range(N):
        acc = T.BZ[s, r] * zhd + T.BZV[s, r] * zhdd + T.BZA[s, r] * zhddd
        for c in range(N):
            acc += T.A[s, r, c] * fx[c]
        out[r] = acc


@numba.njit(cache=True)
def _segment_phi(s, tau, LAM, W, V, VI, VR, VM, VIR, VIM, RM, phi):
    """phi <- Re(V e^{Lambda tau} V^-1) phi (the segment's state-transition matrix)."""
    N = phi.shape[0]
    if N <= SMALL_N:
        tmp = np.zeros((N, N))
        for i in range(N):
            if W[s, i] == 0.0:
                continue
            e = W[s, i] * cmath.exp(LAM[s, i] * tau)
            for r in range(N):
                ve = V[s, r, i] * e
                for c in range(N):
                    p = VI[s, i, c]
                    tmp[r, c] += ve.real * p.real - ve.imag * p.imag
        new = np.zeros((N, N))
        for r in range(N):
            for k in range(N):
                a = tmp[r, k]
                if a != 0.0:
                    for c in range(N):
                        new[r, c] += a * phi[k, c]
        _copy_mat(phi, new)
        return
    # Re(V D V^-1) = (Re V D) Re V^-1 - (Im V D) Im V^-1 over the modes that count (BLAS):
    # a conjugate pair once (weight 2), a decayed mode not at all, a real mode (real
    # eigenvector, ``RM``) without its imaginary product
    nc = 0
    nr = 0
    for i in range(N):
        if W[s, i] != 0.0 and LAM[s, i].real * tau >= DECAYED_EXPONENT:
            if RM[s, i]:
                nr += 1
            else:
                nc += 1
    na = nc + nr
    dr = np.empty((N, na))
    di = np.empty((N, nc))
    vir = np.empty((na, N))
    vim = np.empty((nc, N))
    ic = 0
    ir = nc
    for i in range(N):
        w = W[s, i]
        if w == 0.0 or LAM[s, i].real * tau < DECAYED_EXPONENT:
            continue
        e = w * cmath.exp(LAM[s, i] * tau)
        er, ei = e.real, e.imag
        if RM[s, i]:
            for r in range(N):
                dr[r, ir] = VR[s, r, i] * er
                vir[ir, r] = VIR[s, i, r]
            ir += 1
        else:
            for r in range(N):
                a, b = VR[s, r, i], VM[s, r, i]
                dr[r, ic] = a * er - b * ei
                di[r, ic] = a * ei + b * er
                vir[ic, r] = VIR[s, i, r]
                vim[ic, r] = VIM[s, i, r]
            ic += 1
    if na == 0:
        for r in range(N):
            for c in range(N):
                phi[r, c] = 0.0
        return
    E = _mm(dr, vir)
    if nc > 0:
        E -= _mm(di, vim)
    _copy_mat(phi, _mm(E, phi))


@numba.njit(cache=True)
def _saltation(s_old, s_new, ev, x, t, omega, ZH, T, phi, fm, fp, nphi):
    """phi <- S phi, ``S = I + (f+ - f-) n^T / (n . f-)`` (``n``: the event's gradient).

    Stick exits (``f_req`` reaching a slip limit) have ``f+ = f-``: ``S = I``.
    """
    N = x.shape[0]
    _field(s_old, x, t, omega, ZH, T, fm)
    _field(s_new, x, t, omega, ZH, T, fp)
    den = 0.0
    for j in range(N):
        den += T.EVL[s_old, ev, j] * fm[j]
    if den == 0.0:
        return  # exact tangency: the saltation is unbounded; keep the smooth part
    for c in range(N):
        nphi[c] = 0.0
    for j in range(N):
        nj = T.EVL[s_old, ev, j]
        if nj != 0.0:
            for c in range(N):
                nphi[c] += nj * phi[j, c]
    for r in range(N):
        df = (fp[r] - fm[r]) / den
        if df != 0.0:
            for c in range(N):
                phi[r, c] += df * nphi[c]


@numba.njit(cache=True)
def _samples_blas(s, j, ns, ts, t_ev, N, m, zq, dz, ew, dw, XC, XH, VR, VM, cs, xs, codes):
    """The segment's uniform samples from ``j`` as two real matrix products (BLAS).

    The modal amplitudes of sample ``i`` are ``zq dz^i`` (and the harmonic ``ew dw^i``);
    the states are ``Re(Z V^T) = Re Z (Re V)^T - Im Z (Im V)^T``. Returns the next index.
    """
    j1 = j
    while j1 < ns and ts[j1] < t_ev:
        j1 += 1
    nseg = j1 - j
    zr = np.empty((nseg, N))
    zi = np.empty((nseg, N))
    hr = np.empty(nseg)
    hi = np.empty(nseg)
    for r in range(nseg):
        for i in range(N):
            z = zq[i]
            zr[r, i] = z.real
            zi[r, i] = z.imag
            zq[i] = z * dz[i]
        hr[r] = ew.real
        hi[r] = ew.imag
        ew *= dw
    out = _mm(zr, VR[s].T) - _mm(zi, VM[s].T)
    for r in range(nseg):
        for c in range(N):
            h = XH[s, c]
            xs[j + r, c] = XC[s, c] + (h.real * hi[r] + h.imag * hr[r]) + out[r, c]
        for e in range(m):
            codes[j + r, e] = cs[e]
    return j1


# --- contact state logic ------------------------------------------------------------

@numba.njit(cache=True)
def _settle_sticks(D, T, F, cs, x, t, need):
    """Release the sticking elements whose required force lies outside the slip limits.

    In the combined state ``cs`` (updated in place) every sticking element's
    ``f_req`` must lie in ``[f_v-, f_v+]``; one that does not slips (opening above,
    closing below), which changes the others' ``f_req``: repeated until consistent.
    Returns the slot of the result, or -1 with the missing key in ``need[0]``.
    """
    m = cs.shape[0]
    for _ in range(m + 1):
        key = state_key(cs)
        s = lookup(D.HK, D.HS, key, F.XH.shape[0])
        if s < 0:
            need[0] = key
            return -1
        changed = False
        for e in range(m):
            if cs[e] != STICK:
                continue
            if _g_exact(s, 2 * e, x, t, F.omega, T.EVL, T.EVC, F.HZ) > 0.0:
                cs[e] = OPENING
                changed = True
                break
            if _g_exact(s, 2 * e + 1, x, t, F.omega, T.EVL, T.EVC, F.HZ) > 0.0:
                cs[e] = CLOSING
                changed = True
                break
        if not changed:
            return s
    return lookup(D.HK, D.HS, state_key(cs), F.XH.shape[0])


@numba.njit(cache=True)
def classify(D, T, F, x, t, cs, need):
    """Combined state of ``x`` at ``t`` into ``cs`` (the Filippov rule at ``q_d' = 0``).

    Returns the slot, or -1 (a state to build: its key in ``need[0]``).
    """
    n = D.n
    for e in range(D.m):
        d = D.jd[e]
        u, v = x[d], x[n + d]
        if u < 0.0 or (u == 0.0 and v <= 0.0):
            cs[e] = CLOSED
        elif v > 0.0:
            cs[e] = OPENING
        elif v < 0.0:
            cs[e] = CLOSING
        else:
            cs[e] = STICK  # provisional: kept if f_req is within the slip limits
    return _settle_sticks(D, T, F, cs, x, t, need)


@numba.njit(cache=True)
def _transition(D, T, F, cs, e, jev, x, t, need):
    """Element ``e``'s event ``jev`` (0/1) at ``(x, t)``: ``cs`` and ``x`` updated.

    Returns the new slot, or -1 (a state to build; ``need[0]``).
    """
    n = D.n
    d = D.jd[e]
    st = cs[e]
    if st == CLOSED:
        x[d] = 0.0
        cs[e] = OPENING
    elif st == OPENING or (st == CLOSING and jev == 0):
        x[n + d] = 0.0
        cs[e] = STICK
        s = lookup(D.HK, D.HS, state_key(cs), F.XH.shape[0])
        if s < 0:
            need[0] = state_key(cs)
            return -1
        if st == OPENING:
            if _g_exact(s, 2 * e + 1, x, t, F.omega, T.EVL, T.EVC, F.HZ) > 0.0:
                cs[e] = CLOSING  # f_req below f_v-: slip reverses
        elif _g_exact(s, 2 * e, x, t, F.omega, T.EVL, T.EVC, F.HZ) > 0.0:
            cs[e] = OPENING  # f_req above f_v+
    elif st == CLOSING:
        x[d] = 0.0
        cs[e] = CLOSED
    else:
        x[n + d] = 0.0
        cs[e] = OPENING if jev == 0 else CLOSING
    return _settle_sticks(D, T, F, cs, x, t, need)


@numba.njit(cache=True)
def _count_sticks(cs):
    k = 0
    for e in range(cs.shape[0]):
        if cs[e] == STICK:
            k += 1
    return k


# --- the integrator -------------------------------------------------------------------

@numba.njit(cache=True)
def advance(D, T, F, cs, x, t, t_stop, want_phi, phi, ts, j, dt_s, xs, codes, stats,
            max_switches, t_tol, h_floor, max_steps, need):
    """Exact solution from ``(cs, x, t)`` to ``t_stop`` (see ``_exact_kernels.advance``).

    ``cs`` (the elements' states) and ``x`` (and ``phi`` when ``want_phi``) are
    updated in place; samples at ``ts[j:]`` go to ``xs`` and ``codes`` (one row of
    element states per sample). Returns ``(next sample index, error code, time
    reached)``; :data:`ERR_NEED_STATE` asks for the state ``need[0]``.
    """
    omega = F.omega
    ZH = D.ZH
    N = x.shape[0]
    m = cs.shape[0]
    LAM, W, V, VI, XC = T.LAM, T.W, T.V, T.VI, T.XC
    LABS, LABS2, G0c, LV = T.LABS, T.LABS2, T.G0c, T.LV
    EVL, EVC, NACT, ACT = T.EVL, T.EVC, T.NACT, T.ACT
    XH, HG, HABS, HZ = F.XH, F.HG, F.HABS, F.HZ
    NE = EVL.shape[1]
    q = _cvec(N)
    Ev = _cvec(N)
    Em = _vec(N)
    Ep = _cvec(N)
    Epm = _vec(N)
    Es = _cvec(N)
    zq = _cvec(N)
    dz = _cvec(N)
    aco = _cmat(NE, N)
    acoabs = _mat(NE, N)
    off = _mat(NE, 2)
    xe = _vec(N)
    y = _vec(N)
    fm = _vec(N)
    fp = _vec(N)
    fx = _vec(N)
    nphi = _vec(N)
    ns = ts.shape[0]
    nsw = 0
    # per active event: the half-width of the band a slip's return waits out (0: armed)
    thr = _vec(NE)
    s = lookup(D.HK, D.HS, state_key(cs), F.XH.shape[0])
    if s < 0:
        need[0] = state_key(cs)
        return j, ERR_NEED_STATE, t
    while True:
        te = t
        _modal_coords(s, x, te, omega, VI, T.VIR, T.VIM, XC, XH, q, y)
        nev = NACT[s]
        for ia in range(nev):
            ev = ACT[s, ia]
            for i in range(N):
                a = LV[s, ev, i] * q[i]
                aco[ia, i] = a
                acoabs[ia, i] = abs(a)
        # the modal form's rounding at the start, against the state and its field
        _field(s, x, te, omega, ZH, T, fx)
        lmax = 0.0
        for i in range(N):
            if LABS[s, i] > lmax:
                lmax = LABS[s, i]
        _modal_exp(s, 0.0, LAM, W, Ev, Em)
        cw = math.cos(omega * te)
        sw = math.sin(omega * te)
        for ia in range(nev):
            off[ia, 0] = 0.0
            off[ia, 1] = 0.0
        for ia in range(nev):
            ev = ACT[s, ia]
            g, gp, L1, L2 = _g_from(s, ev, ia, aco, acoabs, Ev, Em, cw, sw, omega, LAM, LABS,
                                    LABS2, G0c, HG, HABS, 0.0, off)
            H = HZ[s, ev]
            g0 = EVC[s, ev] + H.real * sw + H.imag * cw
            g1 = omega * (H.real * cw - H.imag * sw)
            for c in range(N):
                g0 += EVL[s, ev, c] * x[c]
                g1 += EVL[s, ev, c] * fx[c]
            off[ia, 0] = g - g0
            off[ia, 1] = gp - g1
            # a slip that starts with its speed inside the rounding band starts from rest
            # (see _exact_kernels.CREEP_REL): its return to q_d' = 0 waits out the band
            thr[ia] = 0.0
            e = ev // 2
            if ev % 2 == 0 and (cs[e] == OPENING or cs[e] == CLOSING):
                band = HABS[s, ev]
                for i in range(N):
                    band += acoabs[ia, i]
                band *= CREEP_REL
                if abs(g0) < band:
                    thr[ia] = band
                    off[ia, 0] += band
        tau = 0.0
        iev = _NO_EVENT
        t_ev = t_stop
        first = True
        while True:
            stats[S_STEPS] += 1
            if stats[S_STEPS] > max_steps:
                return j, ERR_STEPS, t
            if stats[S_STEPS] > stats[S_BUDGET]:
                return j, ERR_BUDGET, t
            tc = te + tau
            hmin = 1e300
            s_gp = 0.0
            s_L1 = 0.0
            iev = _NO_EVENT
            best_t = 1e300
            _modal_exp(s, tau, LAM, W, Ev, Em)
            cw = math.cos(omega * tc)
            sw = math.sin(omega * tc)
            for ia in range(nev):
                ev = ACT[s, ia]
                g, gp, L1, L2 = _g_from(s, ev, ia, aco, acoabs, Ev, Em, cw, sw, omega, LAM,
                                        LABS, LABS2, G0c, HG, HABS, tau, off)
                crossed = False
                if first:
                    # exact value from the state, so the switch just made reads 0
                    H = HZ[s, ev]
                    g = EVC[s, ev] + H.real * sw + H.imag * cw
                    for c in range(N):
                        g += EVL[s, ev, c] * x[c]
                    crossed = g == 0.0
                    g -= thr[ia]
                if thr[ia] > 0.0 and g < -2.0 * thr[ia]:
                    # the slip speed is out of the band: the return event is armed
                    off[ia, 0] -= thr[ia]
                    g += thr[ia]
                    thr[ia] = 0.0
                d = -g
                if d < 0.0:
                    d = 0.0
                # the surface just crossed is left to the bounded steps (see
                # _exact_kernels: no zero-time return onto it)
                if not crossed and gp > APPROACH_REL * L1 and d <= gp * t_tol:
                    tr = d / gp
                    trans = gp / L1 if L1 > 0.0 else 1.0
                    if trans < stats[S_MINTRANS]:
                        stats[S_MINTRANS] = trans
                    # events within t_tol of each other are one instant: the lowest
                    # element goes first (the elements of a symmetric pair of sectors
                    # switch together, in an order rounding would otherwise pick)
                    if tc + tr < best_t - t_tol:
                        best_t = tc + tr
                        iev = ia
                    continue
                st_ = _safe_step(d, gp, L1, L2)
                if st_ < hmin:
                    hmin = st_
                    s_gp = abs(gp)
                    s_L1 = L1
            first = False
            if iev >= 0 and best_t <= t_stop:
                t_ev = best_t
                break
            iev = _NO_EVENT
            if tc + hmin >= t_stop:
                t_ev = t_stop
                break
            if hmin >= h_floor:
                tau += hmin
                continue
            # tangency (grazing) or a crossing inside a tiny step: probe
            tp = min(tc + h_floor, t_stop)
            best_t = 1e300
            for ia in range(nev):
                ev = ACT[s, ia]
                g, gp, L1, L2 = _g_eval(s, ev, ia, aco, acoabs, tp - te, tp, omega, LAM, W,
                                        LABS, LABS2, G0c, HG, HABS, Ep, Epm, off)
                if g >= 0.0:
                    tr = _locate(s, ev, ia, aco, acoabs, tc, tp, te, t_tol, omega, LAM, W,
                                 LABS, LABS2, G0c, HG, HABS, Ep, Epm, off)
                    if tr < best_t - t_tol:  # the lowest element of one instant first
                        best_t = tr
                        iev = ia
            if iev >= 0:
                t_ev = best_t
                g, gp, L1, L2 = _g_eval(s, ACT[s, iev], iev, aco, acoabs, t_ev - te, t_ev,
                                        omega, LAM, W, LABS, LABS2, G0c, HG, HABS, Ep, Epm, off)
                trans = gp / L1 if L1 > 0.0 else 1.0
                if trans < stats[S_MINTRANS]:
                    stats[S_MINTRANS] = trans
                if trans < GRAZE_TRANS:
                    stats[S_GRAZE] += 1
                break
            if tp >= t_stop:
                t_ev = t_stop
                break
            if s_gp < GRAZE_TRANS * s_L1:
                stats[S_NEARMISS] += 1
            tau = tp - te
        # samples of this segment
        if j < ns and ts[j] < t_ev:
            if dt_s > 0.0:
                tau0 = ts[j] - te
                for i in range(N):
                    w = W[s, i]
                    if w == 0.0:
                        zq[i] = 0.0
                        dz[i] = 0.0
                    else:
                        lam = LAM[s, i]
                        zq[i] = w * q[i] * cmath.exp(lam * tau0)
                        dz[i] = cmath.exp(lam * dt_s)
                ew = cmath.exp(1j * omega * ts[j])
                dw = cmath.exp(1j * omega * dt_s)
                if N > SMALL_N:
                    j = _samples_blas(s, j, ns, ts, t_ev, N, m, zq, dz, ew, dw, XC, XH,
                                      T.VR, T.VM, cs, xs, codes)
                while j < ns and ts[j] < t_ev:
                    for r in range(N):
                        acc = XC[s, r] + (XH[s, r] * ew).imag
                        for i in range(N):
                            z = zq[i]
                            if z == 0.0:
                                continue
                            v = V[s, r, i]
                            acc += v.real * z.real - v.imag * z.imag
                        xs[j, r] = acc
                    for e in range(m):
                        codes[j, e] = cs[e]
                    j += 1
                    for i in range(N):
                        zq[i] *= dz[i]
                    ew *= dw
            else:
                while j < ns and ts[j] < t_ev:
                    _eval_state(s, q, te, ts[j], omega, LAM, W, V, T.VR, T.VM, XC, XH, Es,
                                xe)
                    for r in range(N):
                        xs[j, r] = xe[r]
                    for e in range(m):
                        codes[j, e] = cs[e]
                    j += 1
        tau = t_ev - te
        if tau * lmax < TAYLOR_REL:
            # a segment far shorter than the state's fastest mode (one between the
            # switches of a symmetric pair of sectors, some 1e-13 s): its Taylor series
            # from the state, exact to rounding, instead of the modal sums, whose
            # rounding with ill-conditioned modes (8 and 16 sectors) is that of the
            # largest modal coordinates: an element's velocity just set to 0 read -7e-12
            # m/s after such a segment, and two elements switched back and forth
            # thousands of times; elsewhere the noise it left, amplified by near-tangent
            # closings, held Newton at 1e-7 of the scale
            _field_rate(s, fx, te, omega, ZH, T, xe)
            for r in range(N):
                x[r] += tau * (fx[r] + 0.5 * tau * xe[r])
        else:
            _eval_state(s, q, te, t_ev, omega, LAM, W, V, T.VR, T.VM, XC, XH, Es, xe)
            for r in range(N):
                x[r] = xe[r]
        if want_phi:
            _segment_phi(s, t_ev - te, LAM, W, V, VI, T.VR, T.VM, T.VIR, T.VIM, T.RM, phi)
        t = t_ev
        if not _all_finite(x):
            return j, ERR_NONFINITE, t
        if iev < 0:
            if j < ns and ts[j] <= t_stop:
                for r in range(N):
                    xs[j, r] = x[r]
                for e in range(m):
                    codes[j, e] = cs[e]
                j += 1
            return j, OK, t
        ev = ACT[s, iev]
        sticks = _count_sticks(cs)
        s_new = _transition(D, T, F, cs, ev // 2, ev % 2, x, t, need)
        if s_new < 0:
            return j, ERR_NEED_STATE, t
        if want_phi and T.CODES[s, ev // 2] != STICK:
            _saltation(s, s_new, ev, x, t, omega, ZH, T, phi, fm, fp, nphi)
        if _count_sticks(cs) > sticks:
            stats[S_STICKS] += 1
        s = s_new
        nsw += 1
        stats[S_SWITCHES] += 1
        if nsw > max_switches:
            return j, ERR_SWITCHES, t


@numba.njit(cache=True, nogil=True)
def advance_periods(D, T, F, cs, x, t0, n, Tp, starts, stats, max_sw_per_period, t_tol, h_floor,
                    max_steps, need):
    """Advance ``n`` excitation periods, the state at each period start into ``starts``.

    Returns ``(periods done, error code)``.
    """
    N = x.shape[0]
    phi = _eye(_ONE)
    ts = _vec(_NONE)
    xs = _mat(_NONE, N)
    codes = np.empty((0, cs.shape[0]), np.int64)
    for r in range(N):
        starts[0, r] = x[r]
    err = OK
    for i in range(n):
        _jj, err, _t = advance(D, T, F, cs, x, t0 + i * Tp, t0 + (i + 1) * Tp, _FALSE, phi, ts,
                               _NONE, 0.0, xs, codes, stats, max_sw_per_period, t_tol, h_floor,
                               max_steps, need)
        if err != OK:
            return i, err
        for r in range(N):
            starts[i + 1, r] = x[r]
    return n, err


# --- the per-point pipeline -------------------------------------------------------------

@numba.njit(cache=True)
def _scaled_max(a, b, scale):
    m = -np.inf
    for r in range(a.shape[0]):
        v = abs(a[r] - b[r]) / scale[r]
        if v != v:
            return v
        if v > m:
            m = v
    return m


@numba.njit(cache=True)
def scales(D, starts, omega):
    """Scales of the state components: largest magnitude over ``starts``, floored."""
    n = D.n
    out = _vec(2 * n)
    for i in range(n):
        out[i] = D.FLOOR[i]
        out[n + i] = D.FLOOR[i] * omega
    for r in range(2 * n):
        mm = 0.0
        for i in range(starts.shape[0]):
            v = abs(starts[i, r])
            if v > mm:
                mm = v
        if mm > out[r]:
            out[r] = mm
    return out


@numba.njit(cache=True)
def _k_order(starts, kmax, scale, order, kres):
    """Return-map guess of the period multiple (see ``_exact_kernels._k_order``)."""
    n = starts.shape[0] - 1
    nk = min(kmax, n)
    rmin = np.inf
    for k in range(1, nk + 1):
        kres[k - 1] = _scaled_max(starts[n], starts[n - k], scale)
        if kres[k - 1] < rmin:
            rmin = kres[k - 1]
    lim = max(10.0 * rmin, K_RESIDUAL_FLOOR)
    first = 0
    for k in range(1, nk + 1):
        if kres[k - 1] <= lim:
            first = k
            break
    order[0] = first
    mm = 1
    for k in range(1, nk + 1):
        if k == first:
            continue
        p = mm
        while p > 1 and kres[order[p - 1] - 1] > kres[k - 1]:
            order[p] = order[p - 1]
            p -= 1
        order[p] = k
        mm += 1
    for k in range(nk + 1, kmax + 1):
        order[mm] = k
        mm += 1
    return nk


@numba.njit(cache=True, nogil=True)
def map_k(D, T, F, x0, k, Tp, stats, max_sw_per_period, t_tol, h_floor, max_steps_per_period,
          xout, phi, err, need):
    """The ``k T`` return map from phase 0 with its Jacobian (into ``xout``, ``phi``)."""
    N = x0.shape[0]
    _copy_vec(xout, x0)
    cs = _ivec(D.m)
    for r in range(N):
        for c in range(N):
            phi[r, c] = 1.0 if r == c else 0.0
    s = classify(D, T, F, xout, 0.0, cs, need)
    if s < 0:
        err[E_CODE] = ERR_NEED_STATE
        return ERR_NEED_STATE
    n = max(k, 1)
    _j, code, t_reached = advance(
        D, T, F, cs, xout, 0.0, k * Tp, _TRUE, phi, _vec(_NONE), _NONE, 0.0, _mat(_NONE, N),
        np.empty((0, D.m), np.int64), stats, max_sw_per_period * n, t_tol, h_floor,
        int(stats[S_STEPS] + max_steps_per_period * n), need)
    if code != OK:
        err[E_CODE] = code
        err[E_TA] = 0.0
        err[E_TB] = k * Tp
        err[E_TREACHED] = t_reached
    return code


@numba.njit(cache=True)
def map_x(D, T, F, x0, k, Tp, stats, max_sw_per_period, t_tol, h_floor, max_steps_per_period,
          xout, err, need):
    """The ``k T`` return map from phase 0 without its Jacobian (into ``xout``)."""
    N = x0.shape[0]
    _copy_vec(xout, x0)
    cs = _ivec(D.m)
    s = classify(D, T, F, xout, 0.0, cs, need)
    if s < 0:
        err[E_CODE] = ERR_NEED_STATE
        return ERR_NEED_STATE
    n = max(k, 1)
    _j, code, t_reached = advance(
        D, T, F, cs, xout, 0.0, k * Tp, _FALSE, _eye(_ONE), _vec(_NONE), _NONE, 0.0,
        _mat(_NONE, N), np.empty((0, D.m), np.int64), stats, max_sw_per_period * n, t_tol,
        h_floor, int(stats[S_STEPS] + max_steps_per_period * n), need)
    if code != OK:
        err[E_CODE] = code
        err[E_TA] = 0.0
        err[E_TB] = k * Tp
        err[E_TREACHED] = t_reached
    return code


@numba.njit(cache=True, nogil=True)
def sample(D, T, F, x0, k, Tp, spp, stats, want_phi, max_sw_per_period, t_tol, h_floor,
           max_steps_per_period, err, need):
    """Uniform samples of ``k`` periods from phase 0: (t, x, codes, x_end, monodromy, error)."""
    N = x0.shape[0]
    n = spp * k
    dt = Tp / spp
    ts = _vec(n)
    for i in range(n):
        ts[i] = i * dt
    xs = _mat(n, N)
    codes = np.empty((n, D.m), np.int64)
    x = _vec(N)
    _copy_vec(x, x0)
    cs = _ivec(D.m)
    phi = _eye(N)
    s = classify(D, T, F, x, 0.0, cs, need)
    if s < 0:
        err[E_CODE] = ERR_NEED_STATE
        return ts, xs, codes, x, phi, ERR_NEED_STATE
    nn = max(k, 1)
    _j, code, t_reached = advance(
        D, T, F, cs, x, 0.0, k * Tp, want_phi, phi, ts, _NONE, dt, xs, codes, stats,
        max_sw_per_period * nn, t_tol, h_floor, int(stats[S_STEPS] + max_steps_per_period * nn),
        need)
    if code != OK:
        err[E_CODE] = code
        err[E_TA] = 0.0
        err[E_TB] = k * Tp
        err[E_TREACHED] = t_reached
    return ts, xs, codes, x, phi, code


@numba.njit(cache=True)
def solve_shifted(Mt, Fv, dx):
    """``dx = (M - I)^-1 F`` by Gaussian elimination with partial pivoting (False: singular)."""
    N = Fv.shape[0]
    a = _mat(N, N + 1)
    for r in range(N):
        for c in range(N):
            a[r, c] = Mt[r, c] - (1.0 if r == c else 0.0)
        a[r, N] = Fv[r]
    for c in range(N):
        p = c
        big = abs(a[c, c])
        for r in range(c + 1, N):
            v = abs(a[r, c])
            if v > big:
                big = v
                p = r
        if a[p, c] == 0.0:
            return False
        if p != c:
            for cc in range(N + 1):
                tmpv = a[c, cc]
                a[c, cc] = a[p, cc]
                a[p, cc] = tmpv
        piv = a[c, c]
        for r in range(c + 1, N):
            f = a[r, c] / piv
            if f != 0.0:
                for cc in range(c + 1, N + 1):
                    a[r, cc] -= f * a[c, cc]
    for r in range(N - 1, -1, -1):
        acc = a[r, N]
        for cc in range(r + 1, N):
            acc -= a[r, cc] * dx[cc]
        dx[r] = acc / a[r, r]
    return True


@numba.njit(cache=True, nogil=True)
def newton(D, T, F, x, k, Tp, scale, stats, newton_tol, max_newton, max_sw_per_period, t_tol,
           h_floor, max_steps_per_period, xout, Mout, err, need):
    """Newton shooting on ``P^k(x) - x`` (see ``_exact_kernels.newton``).

    For ``N > SMALL_N`` (where a map with its monodromy matrix costs several maps
    without) the trial maps of the step halving are plain trajectories, the accepted
    one is repeated with its matrix, except before the last, unverified step: that
    step takes the Broyden update of the last matrix instead (the caller's sampling
    pass then gives the exact matrix and checks the closure). Up to ``SMALL_N``,
    Newton as the Eq. (22) kernels do it (the same iterates, to rounding).
    """
    N = x.shape[0]
    lazy = N > SMALL_N
    sv = _vec(N)
    xc = _vec(N)
    _copy_vec(xc, x)
    xe = _vec(N)
    M = _mat(N, N)
    Fv = _vec(N)
    dx = _vec(N)
    xn = _vec(N)
    Mn = _mat(N, N)
    code = map_k(D, T, F, xc, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                 max_steps_per_period, xe, M, err, need)
    if code != OK:
        return NW_FAIL, 0, np.nan, code
    for r in range(N):
        Fv[r] = xe[r] - xc[r]
    zero = _filled(N, 0.0)
    res = _scaled_max(Fv, zero, scale)
    sq = math.sqrt(newton_tol) * NEWTON_LAST_STEP
    approx = False  # M is a Broyden update, not the exact monodromy matrix
    for it in range(max_newton):
        if res < newton_tol:
            if approx:
                code = map_k(D, T, F, xc, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                             max_steps_per_period, xe, M, err, need)
                if code != OK:
                    return NW_FAIL, it, res, code
            _copy_vec(xout, xc)
            _copy_mat(Mout, M)
            return NW_CONV, it, res, OK
        ok = solve_shifted(M, Fv, dx)
        if not ok or not _all_finite(dx):
            _copy_vec(xout, xc)
            _copy_mat(Mout, M)
            return NW_FAIL, it, res, OK
        if res < sq:
            for r in range(N):
                xout[r] = xc[r] - dx[r]
            _copy_mat(Mout, M)
            return NW_UNVERIFIED, it + 1, res, OK
        lam = 1.0
        rn = np.nan
        for half in range(5):
            for r in range(N):
                xn[r] = xc[r] - lam * dx[r]
            if lazy:
                code = map_x(D, T, F, xn, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                             max_steps_per_period, xe, err, need)
            else:
                code = map_k(D, T, F, xn, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                             max_steps_per_period, xe, Mn, err, need)
            if code != OK:
                return NW_FAIL, it, res, code
            rn = -np.inf
            for r in range(N):
                v = abs(xe[r] - xn[r]) / scale[r]
                if v != v:
                    rn = v
                    break
                if v > rn:
                    rn = v
            if rn < res or half == 4:
                break
            lam *= 0.5
        if lazy:
            approx = rn < sq
            if approx:
                # the next step is the last, unverified one: the monodromy at xn by the
                # good Broyden update of the last (secant along the step), scaled
                ss = 0.0
                for r in range(N):
                    sv[r] = xn[r] - xc[r]
                    ss += (sv[r] / scale[r]) ** 2
                for r in range(N):
                    acc = (xe[r] - xn[r]) - Fv[r] + sv[r]
                    for c in range(N):
                        acc -= M[r, c] * sv[c]
                    if ss > 0.0 and acc != 0.0:
                        f = acc / ss
                        for c in range(N):
                            Mn[r, c] = M[r, c] + f * sv[c] / (scale[c] * scale[c])
                    else:
                        for c in range(N):
                            Mn[r, c] = M[r, c]
            else:
                code = map_k(D, T, F, xn, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                             max_steps_per_period, xe, Mn, err, need)
                if code != OK:
                    return NW_FAIL, it, res, code
        for r in range(N):
            Fv[r] = xe[r] - xn[r]
            xc[r] = xn[r]
        _copy_mat(M, Mn)
        res = rn
    if res < newton_tol and approx:
        code = map_k(D, T, F, xc, k, Tp, stats, max_sw_per_period, t_tol, h_floor,
                     max_steps_per_period, xe, M, err, need)
        if code != OK:
            return NW_FAIL, max_newton, res, code
    _copy_vec(xout, xc)
    _copy_mat(Mout, M)
    return (NW_CONV if res < newton_tol else NW_FAIL), max_newton, res, OK


@numba.njit(cache=True)
def multipliers(M):
    """Floquet multipliers: eigenvalues of the monodromy matrix (LAPACK dgeev).

    The real routine (a third of zgeev's time at N = 100), called as numba's own
    ``np.linalg.eigvals`` calls it (which refuses complex results for a real
    matrix). The eigenvalues of ``M^T`` are those of ``M``: the C-ordered copy is
    passed as it is. NaN multipliers when LAPACK does not converge.
    """
    n = M.shape[0]
    a = np.empty((n, n))
    _copy_mat(a, M)
    wr = np.empty(n)
    wi = np.empty(n)
    vl = np.empty(1)
    vr = np.empty(1)
    r = _RGEEV(_KIND_D, _JOB_N, _JOB_N, n, a.ctypes, n, wr.ctypes, wi.ctypes, vl.ctypes, 1,
               vr.ctypes, 1)
    w = np.empty(n, np.complex128)
    for i in range(n):
        w[i] = complex(wr[i], wi[i]) if r == 0 else complex(np.nan, np.nan)
    # keep the arrays alive past the call (``.ctypes`` does not)
    _dummy_liveness_func([a.size, vl.size, vr.size, wr.size, wi.size])
    return w


@numba.njit(cache=True)
def _max_abs(mult):
    """Largest modulus (inf if any is NaN: never taken for stable)."""
    mabs = 0.0
    for i in range(mult.shape[0]):
        v = abs(mult[i])
        if v != v:
            return np.inf
        mabs = max(mabs, v)
    return mabs


@numba.njit(cache=True)
def _minimal_period(xs, spp, k, scale, tol):
    for d in range(1, k):
        if k % d == 0:
            mm = -np.inf
            for r in range(xs.shape[1]):
                v = abs(xs[d * spp, r] - xs[0, r]) / scale[r]
                if v > mm:
                    mm = v
            if mm < tol:
                return d
    return k


@numba.njit(cache=True)
def _predicted(D, T, F, x, k, Tp, omega, newton_tol, max_newton, max_sw_per_period, spp,
               t_tol, h_floor, max_steps_per_period, stats, xk, M, scale, need):
    """Newton on the ``k Tp`` map from the predictor ``x``, no settling (see
    ``_exact_kernels._predicted``). Returns ``(found, residual, iterations, periods,
    multipliers, monodromy, have_sample, ts, xs, codes, x_end, sample_stats, code)``;
    ``code`` is OK or :data:`ERR_NEED_STATE` (any other kernel error is not found)."""
    N = x.shape[0]
    starts = _mat(_ONE, N)
    for r in range(N):
        starts[0, r] = x[r]
    sc = scales(D, starts, omega)
    _copy_vec(scale, sc)
    err = _filled(4, np.nan)
    mult = _cvec(N)
    ts = _vec(_NONE)
    xs = _mat(_NONE, N)
    codes = np.empty((0, D.m), np.int64)
    xend = _vec(N)
    st0 = new_stats()
    _copy_vec(xk, x)
    nw, its, res, code = newton(D, T, F, xk, k, Tp, scale, stats, newton_tol, max_newton,
                                max_sw_per_period, t_tol, h_floor, max_steps_per_period, xk, M,
                                err, need)
    periods = k * (its + 1)
    if code != OK or nw == NW_FAIL:
        return (False, res, its, periods, mult, M, False, ts, xs, codes, xend, st0,
                ERR_NEED_STATE if code == ERR_NEED_STATE else OK)
    have_sample = False
    if nw == NW_UNVERIFIED:
        ts, xs, codes, xend, M, code = sample(D, T, F, xk, k, Tp, spp, st0, _TRUE,
                                              max_sw_per_period, t_tol, h_floor,
                                              max_steps_per_period, err, need)
        if code != OK:
            return (False, res, its, periods, mult, M, False, ts, xs, codes, xend, st0,
                    ERR_NEED_STATE if code == ERR_NEED_STATE else OK)
        have_sample = True
        res = _scaled_max(xend, xk, scale)
        if not res < newton_tol:
            return (False, res, its, periods, mult, M, False, ts, xs, codes, xend, st0, OK)
    mult = multipliers(M)
    found = _max_abs(mult) < STABLE_BELOW
    return found, res, its, periods, mult, M, found and have_sample, ts, xs, codes, xend, st0, OK


@numba.njit(cache=True, nogil=True)
def steady_point(D, T, nslots, omega, Tp, x0, xp, k_hint, kmax, newton_tol, max_newton,
                 max_sw_per_period, spp, settle_periods, detect_tol, retry_periods, max_retries,
                 t_tol, h_floor, max_steps_per_period, max_steps, need):
    """The stepped-sine steady state of one frequency (see ``_exact_kernels.steady_point``,
    the predictor ``xp`` of period ``k_hint`` included).

    Same outputs; ``codes`` has one row of element states per sample. Outcome
    :data:`PT_NEED_STATE`: the state ``need[0]`` must be built, then call again.
    """
    F = freq_data(D, T, nslots, omega)
    N = x0.shape[0]
    x = _vec(N)
    _copy_vec(x, x0)
    stats = new_stats()
    stats[S_BUDGET] = max_steps
    st0 = new_stats()
    err = _filled(4, np.nan)
    err[E_CODE] = 0.0
    periods = 0
    cs = _ivec(D.m)
    newton_its = 0
    ntmax = (max_retries + 1) * kmax
    tried = np.zeros((ntmax, 4))
    ntried = 0
    order = _ivec(kmax)
    for i in range(kmax):
        order[i] = 0
    kres = _filled(kmax, 0.0)
    nk = 0
    scale = _filled(N, 1.0)
    mult = _cvec(N)
    for i in range(N):
        mult[i] = 0.0
    xk = _vec(N)
    M = _eye(N)
    res = np.nan
    outcome = PT_NO_CONVERGENCE
    code = OK
    found = False
    have_sample = False
    ts = _vec(_NONE)
    xs = _mat(_NONE, N)
    codes = np.empty((0, D.m), np.int64)
    xend = _vec(N)
    k = 1
    s = classify(D, T, F, x, 0.0, cs, need)
    if s < 0:
        return (PT_NEED_STATE, k, x, mult, kres, nk, tried, ntried, periods, newton_its, res,
                np.nan, scale, stats, st0, err, ts, xs, codes)
    n_settle = settle_periods
    if k_hint > 0 and k_hint <= kmax:
        (found, res, newton_its, periods, mult, M, have_sample, ts, xs, codes, xend, st0,
         code) = _predicted(D, T, F, xp, k_hint, Tp, omega, newton_tol, max_newton,
                            max_sw_per_period, spp, t_tol, h_floor, max_steps_per_period,
                            stats, xk, M, scale, need)
        if code == ERR_NEED_STATE:
            return (PT_NEED_STATE, k, x, mult, kres, nk, tried, ntried, periods, newton_its,
                    res, np.nan, scale, stats, st0, err, ts, xs, codes)
        if found:
            k = k_hint
        else:  # (the work counters keep the predictor's periods and iterations)
            res = np.nan
            for i in range(N):
                mult[i] = 0.0
    for _attempt in range(max_retries + 1 if not found else 0):
        starts = _mat(n_settle + 1, N)
        done, code = advance_periods(
            D, T, F, cs, x, 0.0, n_settle, Tp, starts, stats, max_sw_per_period, t_tol, h_floor,
            int(stats[S_STEPS] + max_steps_per_period * max(n_settle, 1)), need)
        if code != OK:
            err[E_CODE] = code
            err[E_TA] = done * Tp
            err[E_TB] = (done + 1) * Tp
            break
        periods += n_settle
        _copy_vec(x, starts[n_settle])
        scale = scales(D, starts, omega)
        nk = _k_order(starts, kmax, scale, order, kres)
        kr_min = np.inf
        for i in range(nk):
            kr_min = min(kr_min, kres[i])
        if kr_min > detect_tol and n_settle < 2 * kmax:
            extra_n = 2 * kmax - n_settle
            more = _mat(extra_n + 1, N)
            done, code = advance_periods(
                D, T, F, cs, x, 0.0, extra_n, Tp, more, stats, max_sw_per_period, t_tol,
                h_floor, int(stats[S_STEPS] + max_steps_per_period * max(extra_n, 1)), need)
            if code != OK:
                err[E_CODE] = code
                err[E_TA] = done * Tp
                err[E_TB] = (done + 1) * Tp
                break
            periods += extra_n
            all_starts = _mat(n_settle + extra_n + 1, N)
            for i in range(n_settle + 1):
                for r in range(N):
                    all_starts[i, r] = starts[i, r]
            for i in range(1, extra_n + 1):
                for r in range(N):
                    all_starts[n_settle + i, r] = more[i, r]
            starts = all_starts
            _copy_vec(x, starts[starts.shape[0] - 1])
            scale = scales(D, starts, omega)
            nk = _k_order(starts, kmax, scale, order, kres)
        for oi in range(kmax):
            k = order[oi]
            _copy_vec(xk, x)
            conv = False
            its = 0
            for _verify in range(3):
                nw, its, res, code = newton(D, T, F, xk, k, Tp, scale, stats, newton_tol,
                                            max_newton, max_sw_per_period, t_tol, h_floor,
                                            max_steps_per_period, xk, M, err, need)
                if code != OK:
                    break
                newton_its += its
                periods += k * (its + 1)
                have_sample = False
                conv = nw == NW_CONV
                if nw == NW_UNVERIFIED:
                    st0 = new_stats()
                    ts, xs, codes, xend, M, code = sample(
                        D, T, F, xk, k, Tp, spp, st0, _TRUE, max_sw_per_period, t_tol, h_floor,
                        max_steps_per_period, err, need)
                    if code != OK:
                        break
                    have_sample = True
                    res = _scaled_max(xend, xk, scale)
                    conv = res < newton_tol
                    if not conv:
                        continue
                break
            if code != OK:
                break
            if not conv:
                tried[ntried, 0] = TRY_NEWTON
                tried[ntried, 1] = k
                tried[ntried, 2] = res
                tried[ntried, 3] = its
                ntried += 1
                continue
            mult = multipliers(M)
            mabs = _max_abs(mult)
            if mabs >= STABLE_BELOW:
                tried[ntried, 0] = TRY_UNSTABLE
                tried[ntried, 1] = k
                tried[ntried, 2] = mabs
                ntried += 1
                continue
            found = True
            break
        if found or code != OK:
            break
        n_settle = retry_periods
    if code == ERR_NEED_STATE:
        return (PT_NEED_STATE, k, x, mult, kres, nk, tried, ntried, periods, newton_its, res,
                np.nan, scale, stats, st0, err, ts, xs, codes)
    if found:
        if not have_sample:
            st0 = new_stats()
            ts, xs, codes, xend, _M, code = sample(
                D, T, F, xk, k, Tp, spp, st0, _FALSE, max_sw_per_period, t_tol, h_floor,
                max_steps_per_period, err, need)
        if code == OK:
            kmin = _minimal_period(xs, spp, k, scale, max(MINIMAL_PERIOD_FACTOR * newton_tol,
                                                          MINIMAL_PERIOD_FLOOR))
            if kmin != k:
                xe = _vec(N)
                code = map_k(D, T, F, xk, kmin, Tp, new_stats(), max_sw_per_period, t_tol,
                             h_floor, max_steps_per_period, xe, M, err, need)
                if code == OK:
                    mult = multipliers(M)
                    k = kmin
                    st0 = new_stats()
                    ts, xs, codes, xend, _M, code = sample(
                        D, T, F, xk, k, Tp, spp, st0, _FALSE, max_sw_per_period, t_tol,
                        h_floor, max_steps_per_period, err, need)
        if code == ERR_NEED_STATE:
            return (PT_NEED_STATE, k, x, mult, kres, nk, tried, ntried, periods, newton_its,
                    res, np.nan, scale, stats, st0, err, ts, xs, codes)
        if code == OK:
            closure = _scaled_max(xend, xk, scale)
            return (PT_PERIODIC, k, xk, mult, kres, nk, tried, ntried, periods, newton_its, res,
                    closure, scale, stats, st0, err, ts, xs, codes)
    if code != OK:
        outcome = PT_KERNEL_ERROR
    else:
        n_unst = 0
        n_newt = 0
        for i in range(ntried):
            if tried[i, 0] == TRY_UNSTABLE:
                n_unst += 1
            else:
                n_newt += 1
        outcome = PT_NOT_PERIODIC if (n_unst > 0 and n_newt == 0) else PT_NO_CONVERGENCE
    # flagged failure: one period of the trajectory from the current state
    ferr = _filled(4, 0.0)
    ts, xs, codes, _xe, _M, fcode = sample(D, T, F, x, _ONE, Tp, spp, new_stats(), _FALSE,
                                           max_sw_per_period, t_tol, h_floor,
                                           max_steps_per_period, ferr, need)
    if fcode == ERR_NEED_STATE:
        return (PT_NEED_STATE, k, x, mult, kres, nk, tried, ntried, periods, newton_its, res,
                np.nan, scale, stats, st0, err, ts, xs, codes)
    if fcode != OK:
        ts = _vec(spp)
        for i in range(spp):
            ts[i] = i * (Tp / spp)
        xs = _mat(spp, N)
        for i in range(spp):
            for r in range(N):
                xs[i, r] = x[r]
        codes = np.empty((spp, D.m), np.int64)
        for i in range(spp):
            for e in range(D.m):
                codes[i, e] = -1
    return (outcome, 1, x, mult, kres, nk, tried, ntried, periods, newton_its, res, np.nan,
            scale, stats, st0, err, ts, xs, codes)


@numba.njit(cache=True)
def run_schedule(D, T, nslots, steps_t, steps_f, t_end, x, ts, max_sw_per_period, t_tol,
                 h_floor, max_steps_per_period, max_steps, need):
    """Exact time history under frequency steps ``(steps_t[i], steps_f[i])`` (phase continuous).

    Samples at the times ``ts`` (ascending, from 0). Returns ``(xs, codes, samples
    done, error code, time reached)``; ``x`` is updated in place.
    """
    N = x.shape[0]
    ns = ts.shape[0]
    xs = _mat(ns, N)
    codes = np.empty((ns, D.m), np.int64)
    stats = new_stats()
    stats[S_BUDGET] = max_steps
    phi = _eye(_ONE)
    cs = _ivec(D.m)
    phase = 0.0
    j = 0
    nsteps = steps_t.shape[0]
    for i in range(nsteps):
        ta = steps_t[i]
        tb = steps_t[i + 1] if i + 1 < nsteps else t_end
        tb = min(tb, t_end)
        if tb <= ta:
            continue
        f = steps_f[i]
        omega = 2.0 * math.pi * f
        F = freq_data(D, T, nslots, omega)
        u0 = phase / omega
        s = classify(D, T, F, x, u0, cs, need)
        if s < 0:
            return xs, codes, j, ERR_NEED_STATE, ta
        # the samples of this step, in local time
        j1 = j
        while j1 < ns and (ts[j1] < tb or (i + 1 == nsteps and ts[j1] <= tb)):
            j1 += 1
        tl = _vec(j1 - j)
        for r in range(j1 - j):
            tl[r] = ts[j + r] - ta + u0
        xo = _mat(j1 - j, N)
        co = np.empty((j1 - j, D.m), np.int64)
        nper = max(1, int(math.ceil((tb - ta) * f)))
        jj, code, t_reached = advance(
            D, T, F, cs, x, u0, u0 + (tb - ta), _FALSE, phi, tl, _NONE, 0.0, xo, co, stats,
            max_sw_per_period * nper, t_tol, h_floor,
            int(stats[S_STEPS] + max_steps_per_period * nper), need)
        for r in range(jj):
            for c in range(N):
                xs[j + r, c] = xo[r, c]
            for e in range(D.m):
                codes[j + r, e] = co[r, e]
        j += jj
        if code != OK:
            return xs, codes, j, code, t_reached - u0 + ta
        phase = (phase + omega * (tb - ta)) % (2.0 * math.pi)
    return xs, codes, j, OK, t_end
