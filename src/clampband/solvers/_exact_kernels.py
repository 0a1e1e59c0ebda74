"""Compiled core of the exact piecewise-linear solver (private).

Eq. (22) with the exact (set-valued) Coulomb law of Eqs. (16) and (18) is
linear inside each of four contact states (codes below)::

    C  closed              z_r <= 0          k_p, c_r closed, f_v = (p_s/2) cot(alpha)
    U  open, slip opening  z_r > 0, z_r' > 0  f_v = f_vu (Eq. (18), sgn = +1), c_r open
    D  open, slip closing  z_r > 0, z_r' < 0  f_v = f_vd (Eq. (18), sgn = -1), c_r open
    S  open, stick         z_r > 0, z_r' = 0  z_r frozen, payload 1-DOF

Inside a state ``x' = A x + b + B z_H(t)`` with ``z_H = Z_H sin(w t)``, so

    x(t) = x_c + Im(X_h e^{i w t}) + Re(V e^{Lambda (t - t_e)} q),
    q = V^{-1} (x(t_e) - x_c - Im(X_h e^{i w t_e}))

with ``A = V Lambda V^{-1}`` (frequency independent, computed once per
system), ``x_c = -A^{-1} b`` and ``X_h = (i w - A)^{-1} B Z_H`` (per
frequency). In S, ``A`` has a double zero eigenvalue whose modes carry the
frozen ``z_r`` and the payload offset ``2 z_r``; there ``x_c = 0``.

Every switching function is a linear functional of the state plus a
harmonic term, hence ``g(tau) = G0 + Im(H e^{i w t}) + sum_i Re(a_i e^{lambda_i tau})``.
Its second derivative is bounded on ``[tau, inf)`` by
``L2 = |H| w^2 + sum_i |a_i| |lambda_i|^2 e^{Re(lambda_i) tau}`` (all
``Re(lambda_i) <= 0``) and its first by ``L1`` likewise, so ``g`` cannot reach
zero before ``tau + s`` with ``s = max(d / L1, s2)``, ``d = |g|`` and ``s2`` the
positive root of ``d - p s - L2 s^2 / 2 = 0`` (``p`` the approach rate).
Stepping by ``s`` never jumps over a crossing; near a transversal crossing
``s`` tends to the Newton step, so convergence to the switching time is
quadratic. Where the steps would shrink below ``h_floor`` (tangency, i.e.
grazing), a probe step of ``h_floor`` is taken and checked for a sign change;
an unseen double crossing there penetrates at most ``L2 h_floor^2 / 8``
(reported as grazing).
"""

from __future__ import annotations

import cmath
import math

import numba
import numpy as np

from ..dynamics import (
    I_A,
    I_CA,
    I_FW,
    I_HPS,
    I_KR,
    I_KS,
    I_MU,
    I_R0,
    I_SA,
    I_ZH,
    DynamicSystem,
)

ST_C, ST_U, ST_D, ST_S = 0, 1, 2, 3
STATE_NAMES = ("closed", "open-opening", "open-closing", "stick")

# error codes of the kernels
OK = 0
ERR_SWITCHES = 1
ERR_STEPS = 2
ERR_NONFINITE = 3

# stats slots
S_SWITCHES, S_STICKS, S_GRAZE, S_STEPS, S_MINTRANS, S_NEARMISS = range(6)
S_STATE_STEPS = 6  # 6..9: bounded steps taken in each contact state
N_STATS = 10
# a crossing with |g'| below this fraction of its bound L1 is called grazing
GRAZE_TRANS = 1e-6


# --- system data (Python, once per system) ------------------------------------

def _slip_force(P, s):
    return P[I_HPS] * (P[I_CA] + s * P[I_MU] * P[I_SA]) / (P[I_SA] - s * P[I_MU] * P[I_CA])


def build_system_data(system: DynamicSystem) -> dict:
    """Per-state matrices, modal decompositions and switching functionals.

    Built from :meth:`DynamicSystem.matrices`, :meth:`~DynamicSystem.base_forcing`
    and :meth:`~DynamicSystem.constant_forcing` so that the closed forms agree
    with Eq. (22) as coded in :func:`clampband.dynamics.rhs_kernel`.
    """
    P = system.P
    fvc = P[I_HPS] * P[I_CA] / P[I_SA]
    fvu = _slip_force(P, 1.0)
    fvd = _slip_force(P, -1.0)
    A = np.zeros((4, 4, 4))
    b = np.zeros((4, 4))
    B = np.zeros((4, 4))
    for st, closed, fv in ((ST_C, True, fvc), (ST_U, False, fvu), (ST_D, False, fvd)):
        M, C, K = system.matrices(closed)
        Mi = np.linalg.inv(M)
        A[st, :2, 2:] = np.eye(2)
        A[st, 2:, :2] = -Mi @ K
        A[st, 2:, 2:] = -Mi @ C
        b[st, 2:] = Mi @ system.constant_forcing(fv)
        B[st, 2:] = Mi @ system.base_forcing()
    # S: flange frozen (z_r' = 0, z_r'' = 0), payload row of the open state
    A[ST_S, 0, 2] = 1.0
    A[ST_S, 2, :] = A[ST_U, 2, :]
    B[ST_S, 2] = B[ST_U, 2]
    LAM = np.zeros((4, 4), complex)
    V = np.zeros((4, 4, 4), complex)
    VI = np.zeros((4, 4, 4), complex)
    XC = np.zeros((4, 4))
    W = np.ones((4, 4))
    for st in range(4):
        lam, vec = np.linalg.eig(A[st])
        if st == ST_S:
            # exact zeros for the frozen-flange modes (eig returns ~1e-17)
            lam[np.abs(lam) < 1e-9 * np.abs(lam).max()] = 0.0
        # order modes as conjugate pairs (i, i+1): a real state makes their
        # contributions conjugate, so the switching functions need only the first
        order = np.argsort(-np.abs(lam) * 1e3 - np.sign(lam.imag) - 0.5 * np.sign(lam.real))
        lam, vec = lam[order], vec[:, order]
        for i in (0, 2):
            if lam[i].imag > 0.0 and abs(lam[i + 1] - np.conj(lam[i])) <= 1e-12 * abs(lam[i]):
                lam[i + 1] = np.conj(lam[i])
                vec[:, i + 1] = np.conj(vec[:, i])
                W[st, i], W[st, i + 1] = 2.0, 0.0
        LAM[st] = lam
        V[st] = vec
        VI[st] = np.linalg.inv(vec)
        if st != ST_S:
            XC[st] = -np.linalg.solve(A[st], b[st])
    if np.any(LAM.real > 1e-9 * np.abs(LAM).max()):
        raise ValueError("a contact state of Eq. (22) has an unstable mode; the exact "
                         "solver's crossing bounds assume Re(lambda) <= 0")
    # f_req = lf . x + lf0 + lfz z_H: wedge force that holds the flange (stick)
    a = P[I_A]
    ks, r0 = P[I_KS], P[I_R0]
    lf = np.array([ks * r0 / 2.0 / a, -(P[I_KR] + ks * r0) / a, 0.0, 0.0])
    lf0 = P[I_FW] / a
    lfz = -ks * r0 / 2.0 / a
    # switching functions, normalised so that the switch is g crossing 0 upward
    EVL = np.zeros((4, 2, 4))
    EVC = np.zeros((4, 2))
    EVZ = np.zeros((4, 2))
    NEV = np.zeros(4, np.int64)
    e2 = np.array([0.0, 1.0, 0.0, 0.0])
    e4 = np.array([0.0, 0.0, 0.0, 1.0])
    EVL[ST_C, 0] = e2                   # C -> U: z_r up through 0
    NEV[ST_C] = 1
    EVL[ST_U, 0] = -e4                  # U -> S/D: z_r' down through 0
    NEV[ST_U] = 1
    EVL[ST_D, 0] = e4                   # D -> S/U: z_r' up through 0
    EVL[ST_D, 1] = -e2                  # D -> C: z_r down through 0
    NEV[ST_D] = 2
    EVL[ST_S, 0] = lf                   # S -> U: f_req above f_vu
    EVC[ST_S, 0] = lf0 - fvu
    EVZ[ST_S, 0] = lfz
    EVL[ST_S, 1] = -lf                  # S -> D: f_req below f_vd
    EVC[ST_S, 1] = -(lf0 - fvd)
    EVZ[ST_S, 1] = -lfz
    NEV[ST_S] = 2
    LV = np.einsum("sej,sji->sei", EVL.astype(complex), V)
    G0c = np.einsum("sej,sj->se", EVL, XC) + EVC
    # characteristic magnitudes (for tolerances and scaled norms)
    zh = P[I_ZH]
    return dict(A=A, b=b, B=B, LAM=LAM, W=W, V=V, VI=VI, XC=XC, EVL=EVL, EVC=EVC, EVZ=EVZ,
                NEV=NEV, LV=LV, G0c=G0c, lf=lf, FR=np.array([lf0, lfz, fvu, fvd, fvc]),
                ZH=zh, P=P)


def frequency_data(sd: dict, omega: float):
    """Harmonic particular solutions ``X_h`` and switching-function harmonics (per frequency)."""
    return _frequency_data(omega, sd["ZH"], sd["LAM"], sd["V"], sd["VI"], sd["B"], sd["EVL"],
                           sd["EVZ"])


@numba.njit(cache=True)
def _frequency_data(omega, ZH, LAM, V, VI, B, EVL, EVZ):
    XH = np.zeros((4, 4), np.complex128)
    HG = np.zeros((4, 2), np.complex128)
    for st in range(4):
        # X_h = V diag(1/(i w - lambda)) V^-1 B Z_H
        y = np.zeros(4, np.complex128)
        for i in range(4):
            acc = 0.0j
            for j in range(4):
                acc += VI[st, i, j] * B[st, j]
            y[i] = acc * ZH / (1j * omega - LAM[st, i])
        for r in range(4):
            acc = 0.0j
            for i in range(4):
                acc += V[st, r, i] * y[i]
            XH[st, r] = acc
        for e in range(2):
            acc = EVZ[st, e] * ZH + 0.0j
            for j in range(4):
                acc += EVL[st, e, j] * XH[st, j]
            HG[st, e] = acc
    return XH, HG


# --- compiled kernels -------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def _zh(t, omega, ZH):
    return ZH * math.sin(omega * t)


@numba.njit(cache=True)
def f_required(x, t, omega, ZH, lf, FR):
    """Wedge force that keeps the open flange at rest (stick), N/m."""
    return lf[0] * x[0] + lf[1] * x[1] + FR[0] + FR[1] * _zh(t, omega, ZH)


@numba.njit(cache=True)
def classify(x, t, omega, ZH, lf, FR):
    """Contact state of a state vector at time ``t`` (the Filippov rule at z_r' = 0)."""
    zr, vr = x[1], x[3]
    if zr < 0.0 or (zr == 0.0 and vr <= 0.0):
        return ST_C
    if vr > 0.0:
        return ST_U
    if vr < 0.0:
        return ST_D
    fr = f_required(x, t, omega, ZH, lf, FR)
    if fr > FR[2]:
        return ST_U
    if fr < FR[3]:
        return ST_D
    return ST_S


@numba.njit(cache=True)
def _field(st, x, t, omega, ZH, A, b, B, out):
    zh = _zh(t, omega, ZH)
    for r in range(4):
        acc = b[st, r] + B[st, r] * zh
        for c in range(4):
            acc += A[st, r, c] * x[c]
        out[r] = acc


@numba.njit(cache=True)
def _modal_coords(st, x, t, omega, VI, XC, XH, q):
    ew = cmath.exp(1j * omega * t)
    y = np.empty(4)
    for r in range(4):
        y[r] = x[r] - XC[st, r] - (XH[st, r] * ew).imag
    for i in range(4):
        acc = 0.0j
        for j in range(4):
            acc += VI[st, i, j] * y[j]
        q[i] = acc


@numba.njit(cache=True)
def _eval_state(st, q, te, t, omega, LAM, V, XC, XH, out):
    ew = cmath.exp(1j * omega * t)
    tau = t - te
    E = np.empty(4, np.complex128)
    for i in range(4):
        E[i] = q[i] * cmath.exp(LAM[st, i] * tau)
    for r in range(4):
        acc = 0.0j
        for i in range(4):
            acc += V[st, r, i] * E[i]
        out[r] = XC[st, r] + (XH[st, r] * ew).imag + acc.real


@numba.njit(cache=True, inline="always")
def _modal_exp(st, tau, LAM, W, E):
    """E_i = W_i exp(lambda_i tau) for the switching functions.

    ``W`` is 2 on the first mode of a conjugate pair and 0 on its partner
    (its contribution is the conjugate), 1 on a real mode; decayed modes
    (below e^-60) are set to 0 without calling exp.
    """
    for i in range(4):
        lam = LAM[st, i]
        r = lam.real * tau
        if W[st, i] == 0.0 or r < -60.0:
            E[i] = 0.0
        else:
            E[i] = W[st, i] * cmath.exp(lam * tau)


@numba.njit(cache=True, inline="always")
def _g_from(st, e, aco, E, c, s, omega, LAM, G0c, HG):
    """Switching function, its rate, and bounds on |g'| and |g''| on [tau, inf).

    ``E`` from :func:`_modal_exp`, ``c, s`` are ``cos, sin(w t)``.
    """
    w = omega
    H = HG[st, e]
    g = G0c[st, e] + H.real * s + H.imag * c
    gp = w * (H.real * c - H.imag * s)
    habs = abs(H)
    L1 = habs * w
    L2 = habs * w * w
    for i in range(4):
        Ei = E[i]
        if Ei == 0.0:
            continue
        lam = LAM[st, i]
        Z = aco[e, i] * Ei
        g += Z.real
        gp += (Z * lam).real
        ae = abs(Z)
        al = abs(lam)
        L1 += ae * al
        L2 += ae * al * al
    return g, gp, L1, L2


@numba.njit(cache=True)
def _g_eval(st, e, aco, tau, t, omega, LAM, W, G0c, HG):
    """:func:`_g_from` at one time (exponentials computed here)."""
    E = np.empty(4, np.complex128)
    _modal_exp(st, tau, LAM, W, E)
    return _g_from(st, e, aco, E, math.cos(omega * t), math.sin(omega * t), omega, LAM, G0c,
                   HG)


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
def _locate(st, e, aco, ta, tb, te, omega, LAM, W, G0c, HG, t_tol):
    """Root of g in [ta, tb] with g(tb) >= 0: Newton kept inside the bracket (absolute times).

    Returns a time at or just after the crossing.
    """
    lo, hi = ta, tb
    t = 0.5 * (lo + hi)
    for _ in range(200):
        g, gp, _l1, _l2 = _g_eval(st, e, aco, t - te, t, omega, LAM, W, G0c, HG)
        if g < 0.0:
            lo = t
        else:
            hi = t
        if hi - lo <= t_tol or (gp != 0.0 and abs(g) <= 0.5 * abs(gp) * t_tol):
            return max(t, lo) if g >= 0.0 else min(t + abs(g / gp), hi) if gp != 0.0 else hi
        tn = t - g / gp if gp != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        t = tn
    return hi


@numba.njit(cache=True)
def _segment_phi(st, tau, LAM, V, VI, phi, tmp):
    """phi <- Re(V e^{Lambda tau} V^-1) phi (state-transition matrix of the segment)."""
    E = np.empty(4, np.complex128)
    for i in range(4):
        E[i] = cmath.exp(LAM[st, i] * tau)
    for r in range(4):
        for c in range(4):
            acc = 0.0j
            for i in range(4):
                acc += V[st, r, i] * E[i] * VI[st, i, c]
            tmp[r, c] = acc.real
    out = tmp @ phi
    for r in range(4):
        for c in range(4):
            phi[r, c] = out[r, c]


@numba.njit(cache=True)
def _saltation(st_old, st_new, x, t, omega, ZH, A, b, B, EVL, e, phi):
    """phi <- S phi with the saltation matrix S = I + (f+ - f-) n^T / (n . f-).

    ``n`` is the gradient of the switching function; the S exits (where
    f_req reaches a slip limit) have f+ = f- and S = I, so only the z_r and
    z_r' switches contribute, and those have no explicit time dependence.
    """
    if st_old == ST_S:
        return
    fm = np.empty(4)
    fp = np.empty(4)
    _field(st_old, x, t, omega, ZH, A, b, B, fm)
    _field(st_new, x, t, omega, ZH, A, b, B, fp)
    den = 0.0
    for j in range(4):
        den += EVL[st_old, e, j] * fm[j]
    if den == 0.0:
        return  # exact tangency: the saltation is unbounded; keep the smooth part
    # row vector n^T phi
    nphi = np.zeros(4)
    for j in range(4):
        nj = EVL[st_old, e, j]
        if nj != 0.0:
            for c in range(4):
                nphi[c] += nj * phi[j, c]
    for r in range(4):
        df = (fp[r] - fm[r]) / den
        if df != 0.0:
            for c in range(4):
                phi[r, c] += df * nphi[c]


@numba.njit(cache=True)
def _transition(st, e, x, t, omega, ZH, lf, FR):
    if st == ST_C:
        x[1] = 0.0
        return ST_U
    if st == ST_U:
        x[3] = 0.0
        fr = f_required(x, t, omega, ZH, lf, FR)
        if fr < FR[3]:
            return ST_D
        return ST_S
    if st == ST_D:
        if e == 1:
            x[1] = 0.0
            return ST_C
        x[3] = 0.0
        fr = f_required(x, t, omega, ZH, lf, FR)
        if fr > FR[2]:
            return ST_U
        return ST_S
    # stick ends: slip opening (e = 0) or closing (e = 1)
    x[3] = 0.0
    return ST_U if e == 0 else ST_D


@numba.njit(cache=True)
def advance(st, x, t, t_stop, omega, ZH, A, b, B, LAM, W, V, VI, XC, EVL, EVC, EVZ, NEV, LV,
            G0c, XH, HG, lf, FR, want_phi, phi, ts, j, xs, codes, stats, max_switches,
            t_tol, h_floor, max_steps):
    """Exact solution of Eq. (22) from ``(st, x, t)`` to ``t_stop``.

    Updates ``x`` in place (and ``phi`` when ``want_phi``: the monodromy
    product of segment transition and saltation matrices), samples the
    closed form at ``ts[j:]`` up to ``t_stop`` into ``xs``/``codes``, and
    returns ``(state, next sample index, error code, time reached)``.
    """
    q = np.empty(4, np.complex128)
    Ev = np.empty(4, np.complex128)
    aco = np.empty((2, 4), np.complex128)
    xe = np.empty(4)
    tmp = np.empty((4, 4))
    ns = ts.shape[0]
    nsw = 0
    while True:
        te = t
        _modal_coords(st, x, te, omega, VI, XC, XH, q)
        nev = NEV[st]
        for e in range(nev):
            for i in range(4):
                aco[e, i] = LV[st, e, i] * q[i]
        tau = 0.0
        ev = -1
        t_ev = t_stop
        first = True
        while True:
            stats[S_STEPS] += 1
            stats[S_STATE_STEPS + st] += 1
            if stats[S_STEPS] > max_steps:
                return st, j, ERR_STEPS, t
            tc = te + tau
            hmin = 1e300
            s_gp = 0.0
            s_L1 = 0.0
            ev = -1
            best_t = 1e300
            _modal_exp(st, tau, LAM, W, Ev)
            cw = math.cos(omega * tc)
            sw = math.sin(omega * tc)
            for e in range(nev):
                g, gp, L1, L2 = _g_from(st, e, aco, Ev, cw, sw, omega, LAM, G0c, HG)
                if first:
                    # exact value from the state, so the switch just made reads 0
                    g = EVC[st, e] + EVZ[st, e] * ZH * sw
                    for c in range(4):
                        g += EVL[st, e, c] * x[c]
                d = -g
                if d < 0.0:
                    d = 0.0
                # accept a transversal crossing only: at a just-made switch a rate
                # of rounding size (|g'| << L1) must not trigger a zero-time switch
                if gp > 1e-9 * L1 and d <= gp * t_tol:
                    tr = d / gp
                    trans = gp / L1 if L1 > 0.0 else 1.0
                    if trans < stats[S_MINTRANS]:
                        stats[S_MINTRANS] = trans
                    if tc + tr < best_t:
                        best_t = tc + tr
                        ev = e
                    continue
                s = _safe_step(d, gp, L1, L2)
                if s < hmin:
                    hmin = s
                    s_gp = abs(gp)
                    s_L1 = L1
            first = False
            if ev >= 0 and best_t <= t_stop:
                t_ev = best_t
                break
            ev = -1
            if tc + hmin >= t_stop:
                t_ev = t_stop
                break
            if hmin >= h_floor:
                tau += hmin
                continue
            # tangency (grazing) or a crossing inside a tiny step: probe
            tp = min(tc + h_floor, t_stop)
            best_t = 1e300
            for e in range(nev):
                g, gp, L1, L2 = _g_eval(st, e, aco, tp - te, tp, omega, LAM, W, G0c, HG)
                if g >= 0.0:
                    tr = _locate(st, e, aco, tc, tp, te, omega, LAM, W, G0c, HG, t_tol)
                    if tr < best_t:
                        best_t = tr
                        ev = e
            if ev >= 0:
                t_ev = best_t
                g, gp, L1, L2 = _g_eval(st, ev, aco, t_ev - te, t_ev, omega, LAM, W, G0c, HG)
                trans = gp / L1 if L1 > 0.0 else 1.0
                if trans < stats[S_MINTRANS]:
                    stats[S_MINTRANS] = trans
                if trans < GRAZE_TRANS:
                    stats[S_GRAZE] += 1  # a tangential (grazing) crossing
                break
            if tp >= t_stop:
                t_ev = t_stop
                break
            if s_gp < GRAZE_TRANS * s_L1:
                stats[S_NEARMISS] += 1  # tangency without crossing (grazing, near miss)
            tau = tp - te
        # samples of this segment
        while j < ns and ts[j] < t_ev:
            _eval_state(st, q, te, ts[j], omega, LAM, V, XC, XH, xe)
            for r in range(4):
                xs[j, r] = xe[r]
            codes[j] = st
            j += 1
        _eval_state(st, q, te, t_ev, omega, LAM, V, XC, XH, xe)
        for r in range(4):
            x[r] = xe[r]
        if want_phi:
            _segment_phi(st, t_ev - te, LAM, V, VI, phi, tmp)
        t = t_ev
        if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2])
                and math.isfinite(x[3])):
            return st, j, ERR_NONFINITE, t
        if ev < 0:
            if j < ns and ts[j] <= t_stop:
                # a sample exactly at t_stop
                for r in range(4):
                    xs[j, r] = x[r]
                codes[j] = st
                j += 1
            return st, j, OK, t
        st_new = _transition(st, ev, x, t, omega, ZH, lf, FR)
        if want_phi:
            _saltation(st, st_new, x, t, omega, ZH, A, b, B, EVL, ev, phi)
        if st_new == ST_S:
            stats[S_STICKS] += 1
        st = st_new
        nsw += 1
        stats[S_SWITCHES] += 1
        if nsw > max_switches:
            return st, j, ERR_SWITCHES, t


@numba.njit(cache=True)
def advance_periods(st, x, t0, n, T, omega, ZH, A, b, B, LAM, W, V, VI, XC, EVL, EVC, EVZ,
                    NEV, LV, G0c, XH, HG, lf, FR, starts, stats, max_sw_per_period, t_tol, h_floor,
                    max_steps):
    """Advance ``n`` excitation periods, storing the state at each period start in ``starts``."""
    phi = np.eye(4)
    ts = np.empty(0)
    xs = np.empty((0, 4))
    codes = np.empty(0, np.int64)
    for r in range(4):
        starts[0, r] = x[r]
    err = OK
    for i in range(n):
        st, _jj, err, _t = advance(st, x, t0 + i * T, t0 + (i + 1) * T, omega, ZH, A, b, B, LAM,
                                   W, V, VI, XC, EVL, EVC, EVZ, NEV, LV, G0c, XH, HG, lf, FR,
                                   False, phi, ts, 0, xs, codes, stats, max_sw_per_period, t_tol,
                                   h_floor, max_steps)
        if err != OK:
            return st, i, err
        for r in range(4):
            starts[i + 1, r] = x[r]
    return st, n, err
