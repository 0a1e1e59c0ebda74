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
from collections import namedtuple

import numba
import numpy as np

from ..dynamics import (
    I_A,
    I_CA,
    I_CBR,
    I_CRP,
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
from ..errors import SolverError

ST_C, ST_U, ST_D, ST_S = 0, 1, 2, 3
STATE_NAMES = ("closed", "open-opening", "open-closing", "stick")

# error codes of the kernels
OK = 0
ERR_SWITCHES = 1
ERR_STEPS = 2
ERR_NONFINITE = 3
ERR_BUDGET = 4  # the call's total step budget (stats[S_BUDGET]) ran out

# Arguments of kernel-to-kernel calls: typed values, not literals. numba compiles a
# separate specialisation of the callee for each literal argument (advance() once for
# want_phi=True and once for False, sample() three times), which doubled the cold
# compile time; these globals are frozen as typed (non-literal) constants.
_TRUE = np.bool_(True)
_FALSE = np.bool_(False)
_ONE = np.int64(1)
_NO_EVENT = np.int64(-1)
_NONE = np.int64(0)  # first sample index; length of the unused sample arrays
_ZERO = np.int64(0)  # event 0 (the slip states' return to z_r' = 0)
# array sizes for the allocation helpers (a literal 4 would be a separate specialisation)
_N2, _N4, _N5 = np.int64(2), np.int64(4), np.int64(5)

# stats slots
S_SWITCHES, S_STICKS, S_GRAZE, S_STEPS, S_MINTRANS, S_NEARMISS = range(6)
S_STATE_STEPS = 6  # 6..9: bounded steps taken in each contact state
S_BUDGET = 10  # total bounded-step budget of the call (inf: none), compared with S_STEPS
N_STATS = 11
_NSTATS = np.int64(N_STATS)
# a crossing with |g'| below this fraction of its bound L1 is called grazing
GRAZE_TRANS = 1e-6

# --- the other numerical constants (relative unless a unit is given) ---------------
ZERO_EIG_REL = 1e-9  # |lambda| below this times the largest: an exact zero (stick modes)
PAIR_REL = 1e-12  # two eigenvalues within this of conjugate are made a conjugate pair
UNSTABLE_REL = 1e-9  # Re(lambda) above this times max |lambda|: an unstable contact state
#: an orbit is stable (an attractor) when its largest multiplier's modulus is below this:
#: one within rounding of the unit circle is neutral, not stable (an undamped joint's orbit,
#: |m| = 1 - 7.5e-15 at 250 Hz, is not what a stepped sine settles on)
STABLE_BELOW = 1.0 - 1e-12
MODE_ORDER_WEIGHT = 1e3  # mode ordering: by |lambda| first, then the sign of Im, of Re
DECAYED_EXPONENT = -60.0  # a mode decayed below e^-60 is dropped without calling exp
ROOT_ITERATIONS = 200  # safeguarded Newton-bisection iterations locating a switch
APPROACH_REL = 1e-9  # an approach rate above this times L1 is transversal (Newton stop)
# after a stick ends, the slip speed grows like t^2 from 0: below this times the scale of
# its modal sum it is rounding, so the return to stick waits for |v| to clear the band
CREEP_REL = 1e-10
SCALE_DISPLACEMENT = 1e-3  # payload scale floor, times Z_H (velocities: times w)
SCALE_OPENING = 1e-6  # flange-opening scale floor, times Z_H (or |z_r| at rest)
K_RESIDUAL_FLOOR = 1e-6  # period-k candidates within 10 x the best or below this
NEWTON_LAST_STEP = 1e-1  # the last Newton step is unverified below sqrt(tol) times this
MINIMAL_PERIOD_FACTOR = 1e3  # a period-k orbit repeats within this times newton_tol ...
MINIMAL_PERIOD_FLOOR = 1e-6  # ... or this: its minimal period is a divisor of k


# --- system data (Python, once per system) ------------------------------------

def _slip_force(P, s):
    return P[I_HPS] * (P[I_CA] + s * P[I_MU] * P[I_SA]) / (P[I_SA] - s * P[I_MU] * P[I_CA])


def build_system_data(system: DynamicSystem) -> dict:
    """Per-state matrices, modal decompositions and switching functionals.

    Built from :meth:`DynamicSystem.matrices`, :meth:`~DynamicSystem.base_forcing`
    and :meth:`~DynamicSystem.constant_forcing` so that the closed forms agree
    with Eq. (22) as the time solver integrates it
    (:func:`clampband.solvers.time_integration.state_derivative`).
    """
    P = system.P
    fvc = P[I_HPS] * P[I_CA] / P[I_SA]
    fvu = _slip_force(P, 1.0)
    fvd = _slip_force(P, -1.0)
    A = np.zeros((4, 4, 4))
    b = np.zeros((4, 4))
    B = np.zeros((4, 4))
    BV = np.zeros((4, 4))  # forcing per unit base velocity (damping models relative, modal)
    for st, closed, fv in ((ST_C, True, fvc), (ST_U, False, fvu), (ST_D, False, fvd)):
        M, C, K = system.matrices(closed)
        Mi = np.linalg.inv(M)
        A[st, :2, 2:] = np.eye(2)
        A[st, 2:, :2] = -Mi @ K
        A[st, 2:, 2:] = -Mi @ C
        b[st, 2:] = Mi @ system.constant_forcing(fv)
        B[st, 2:] = Mi @ system.base_forcing()
        BV[st, 2:] = Mi @ system.base_velocity_forcing()
    # S: flange frozen (z_r' = 0, z_r'' = 0), payload row of the open state
    A[ST_S, 0, 2] = 1.0
    A[ST_S, 2, :] = A[ST_U, 2, :]
    B[ST_S, 2] = B[ST_U, 2]
    BV[ST_S, 2] = BV[ST_U, 2]
    LAM = np.zeros((4, 4), complex)
    V = np.zeros((4, 4, 4), complex)
    VI = np.zeros((4, 4, 4), complex)
    XC = np.zeros((4, 4))
    W = np.ones((4, 4))
    for st in range(4):
        lam, vec = np.linalg.eig(A[st])
        if st == ST_S:
            # exact zeros for the frozen-flange modes (eig returns ~1e-17)
            lam[np.abs(lam) < ZERO_EIG_REL * np.abs(lam).max()] = 0.0
        # order modes as conjugate pairs (i, i+1): a real state makes their
        # contributions conjugate, so the switching functions need only the first
        order = np.argsort(-np.abs(lam) * MODE_ORDER_WEIGHT - np.sign(lam.imag)
                           - 0.5 * np.sign(lam.real))
        lam, vec = lam[order], vec[:, order]
        for i in (0, 2):
            if lam[i].imag > 0.0 and abs(lam[i + 1] - np.conj(lam[i])) <= PAIR_REL * abs(lam[i]):
                lam[i + 1] = np.conj(lam[i])
                vec[:, i + 1] = np.conj(vec[:, i])
                W[st, i], W[st, i + 1] = 2.0, 0.0
        LAM[st] = lam
        V[st] = vec
        VI[st] = np.linalg.inv(vec)
        if st != ST_S:
            XC[st] = -np.linalg.solve(A[st], b[st])
    if np.any(LAM.real > UNSTABLE_REL * np.abs(LAM).max()):
        # the system, not the caller's syntax, is at fault: a numerical limit of this solver
        raise SolverError(f"a contact state of Eq. (22) has an unstable mode (max Re(lambda) = "
                          f"{LAM.real.max():.3g} 1/s); the exact solver's crossing bounds "
                          f"assume Re(lambda) <= 0")
    # f_req = lf . x + lf0 + lfz z_H + lfv z_H': wedge force that holds the flange (stick)
    a = P[I_A]
    ks, r0 = P[I_KS], P[I_R0]
    # (the flange row's damping on z' and on z_H' enter with the modal damping model only)
    lf = np.array([ks * r0 / 2.0 / a, -(P[I_KR] + ks * r0) / a, -P[I_CRP] / a, 0.0])
    lf0 = P[I_FW] / a
    lfz = -ks * r0 / 2.0 / a
    lfv = P[I_CBR] / a
    # switching functions, normalised so that the switch is g crossing 0 upward
    EVL = np.zeros((4, 2, 4))
    EVC = np.zeros((4, 2))
    EVZ = np.zeros((4, 2))
    EVZV = np.zeros((4, 2))  # the switching functions' coefficients of z_H'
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
    EVZV[ST_S, 0] = lfv
    EVL[ST_S, 1] = -lf                  # S -> D: f_req below f_vd
    EVC[ST_S, 1] = -(lf0 - fvd)
    EVZ[ST_S, 1] = -lfz
    EVZV[ST_S, 1] = -lfv
    NEV[ST_S] = 2
    LV = np.einsum("sej,sji->sei", EVL.astype(complex), V)
    G0c = np.einsum("sej,sj->se", EVL, XC) + EVC
    # characteristic magnitudes (for tolerances and scaled norms)
    zh = P[I_ZH]
    return dict(A=A, b=b, B=B, BV=BV, LAM=LAM, W=W, V=V, VI=VI, XC=XC, EVL=EVL, EVC=EVC, EVZ=EVZ,
                EVZV=EVZV, NEV=NEV, LV=LV, G0c=G0c, lf=lf,
                FR=np.array([lf0, lfz, fvu, fvd, fvc, lfv]),
                ZH=zh, P=P)


#: everything the compiled kernels need of a system, as one argument (a
#: namedtuple: attribute access in nopython mode, one dispatch argument)
SysData = namedtuple("SysData", ["ZH", "zr0", "A", "b", "B", "BV", "LAM", "LABS", "LABS2", "W", "V",
                                 "VI", "XC", "EVL", "EVC", "EVZ", "EVZV", "NEV", "LV", "G0c", "lf",
                                 "FR", "PM"])
#: per-frequency data: harmonic particular solutions and switching-function harmonics
FreqData = namedtuple("FreqData", ["omega", "XH", "HG", "HABS"])


def pack_system(sd: dict, zr0: float) -> SysData:
    """:class:`SysData` of :func:`build_system_data` (``zr0``: ``|z_r|`` at rest, for scales)."""
    c = np.ascontiguousarray
    # weighted modal projectors W_i V[:, i] VI[i, :]: the transition matrix of a
    # segment is Re(sum_i PM_i e^{lambda_i tau}), one term per conjugate pair
    PM = np.einsum("si,sri,sic->sirc", sd["W"], sd["V"], sd["VI"])
    return SysData(float(sd["ZH"]), float(zr0), c(sd["A"]), c(sd["b"]), c(sd["B"]),
                   c(sd["BV"]),
                   c(sd["LAM"]), c(np.abs(sd["LAM"])), c(np.abs(sd["LAM"]) ** 2), c(sd["W"]),
                   c(sd["V"]), c(sd["VI"]), c(sd["XC"]), c(sd["EVL"]), c(sd["EVC"]),
                   c(sd["EVZ"]), c(sd["EVZV"]), c(sd["NEV"]), c(sd["LV"]), c(sd["G0c"]),
                   c(sd["lf"]), c(sd["FR"]), c(PM))


# --- allocation helpers -------------------------------------------------------------
# Every np.empty / np.zeros call with another argument type compiles numba's
# implementation again, in every kernel that has it (some 30 compilations, ~2.5 s
# of the cold start); these few kernels are compiled once and shared.

@numba.njit(cache=True)
def _vec(n):
    return np.empty(n)


@numba.njit(cache=True)
def _cvec(n):
    return np.empty(n, np.complex128)


@numba.njit(cache=True)
def _ivec(n):
    return np.empty(n, np.int64)


@numba.njit(cache=True)
def _mat(n, m):
    return np.empty((n, m))


@numba.njit(cache=True)
def _cmat(n, m):
    return np.empty((n, m), np.complex128)


@numba.njit(cache=True)
def _filled(n, v):
    """``np.full(n, v)`` (float)."""
    a = np.empty(n)
    for i in range(n):
        a[i] = v
    return a


@numba.njit(cache=True)
def _zeros_mat(n, m):
    a = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            a[i, j] = 0.0
    return a


@numba.njit(cache=True)
def _eye4():
    a = _zeros_mat(_N4, _N4)
    for i in range(4):
        a[i, i] = 1.0
    return a


# --- copies as explicit loops ------------------------------------------------------
# (a slice assignment ``a[:] = b`` compiles numba's broadcasting with its error
# message formatting: some 10 s of the cold compile for a handful of 4-vectors)

@numba.njit(cache=True)
def _copy_vec(dst, src):
    for r in range(dst.shape[0]):
        dst[r] = src[r]


@numba.njit(cache=True)
def _copy_row(dst, src, i):
    """``dst[:] = src[i]`` for a 2-D ``src``."""
    for r in range(dst.shape[0]):
        dst[r] = src[i, r]


@numba.njit(cache=True)
def _copy_mat(dst, src):
    for r in range(dst.shape[0]):
        for c in range(dst.shape[1]):
            dst[r, c] = src[r, c]


@numba.njit(cache=True)
def freq_data(D, omega):
    """:class:`FreqData` at ``omega`` (rad/s)."""
    XH, HG = _frequency_data(omega, D.ZH, D.LAM, D.V, D.VI, D.B, D.BV, D.EVL, D.EVZ, D.EVZV)
    HABS = _mat(_N4, _N2)
    for st in range(4):
        for e in range(2):
            HABS[st, e] = abs(HG[st, e])
    return FreqData(omega, XH, HG, HABS)


@numba.njit(cache=True)
def _frequency_data(omega, ZH, LAM, V, VI, B, BV, EVL, EVZ, EVZV):
    XH = _cmat(_N4, _N4)
    HG = _cmat(_N4, _N2)
    for st in range(4):
        # X_h = V diag(1/(i w - lambda)) V^-1 (B + i w B_v) Z_H: z_H = Im(Z_H e^{i w t}),
        # z_H' = Im(i w Z_H e^{i w t})
        y = _cvec(_N4)
        for i in range(4):
            acc = 0.0j
            for j in range(4):
                acc += VI[st, i, j] * (B[st, j] + 1j * omega * BV[st, j])
            y[i] = acc * ZH / (1j * omega - LAM[st, i])
        for r in range(4):
            acc = 0.0j
            for i in range(4):
                acc += V[st, r, i] * y[i]
            XH[st, r] = acc
        for e in range(2):
            acc = (EVZ[st, e] + 1j * omega * EVZV[st, e]) * ZH
            for j in range(4):
                acc += EVL[st, e, j] * XH[st, j]
            HG[st, e] = acc
    return XH, HG


# --- compiled kernels -------------------------------------------------------------

@numba.njit(cache=True)
def _zh(t, omega, ZH):
    return ZH * math.sin(omega * t)


@numba.njit(cache=True)
def _zhd(t, omega, ZH):
    return ZH * omega * math.cos(omega * t)


@numba.njit(cache=True)
def f_required(x, t, omega, ZH, lf, FR):
    """Wedge force that keeps the open flange at rest (stick), N/m."""
    return (lf[0] * x[0] + lf[1] * x[1] + FR[0] + FR[1] * _zh(t, omega, ZH)
            + lf[2] * x[2] + FR[5] * _zhd(t, omega, ZH))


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
def _field(st, x, t, omega, ZH, A, b, B, BV, out):
    """The vector field of state ``st`` at ``(x, t)`` (for saltations)."""
    zh = _zh(t, omega, ZH)
    zhd = _zhd(t, omega, ZH)
    for r in range(4):
        acc = b[st, r] + B[st, r] * zh + BV[st, r] * zhd
        for c in range(4):
            acc += A[st, r, c] * x[c]
        out[r] = acc


@numba.njit(cache=True)
def _modal_coords(st, x, t, omega, VI, XC, XH, q, y):
    ew = cmath.exp(1j * omega * t)
    for r in range(4):
        y[r] = x[r] - XC[st, r] - (XH[st, r] * ew).imag
    for i in range(4):
        acc = 0.0j
        for j in range(4):
            acc += VI[st, i, j] * y[j]
        q[i] = acc


@numba.njit(cache=True)
def _eval_state(st, q, te, t, omega, LAM, W, V, XC, XH, E, out):
    """The closed form at ``t``; a conjugate pair is evaluated as twice its first mode."""
    ew = cmath.exp(1j * omega * t)
    tau = t - te
    for i in range(4):
        w = W[st, i]
        E[i] = 0.0 if w == 0.0 else w * q[i] * cmath.exp(LAM[st, i] * tau)
    for r in range(4):
        acc = 0.0
        for i in range(4):
            v = V[st, r, i]
            e = E[i]
            acc += v.real * e.real - v.imag * e.imag
        out[r] = XC[st, r] + (XH[st, r] * ew).imag + acc


@numba.njit(cache=True, inline="always")
def _modal_exp(st, tau, LAM, W, E, Em):
    """E_i = W_i exp(lambda_i tau) and Em_i = |E_i| for the switching functions.

    ``W`` is 2 on the first mode of a conjugate pair and 0 on its partner
    (its contribution is the conjugate), 1 on a real mode; decayed modes
    (below e^-60) are set to 0 without calling exp.
    """
    if tau == 0.0:
        for i in range(4):
            w = W[st, i]
            E[i] = w
            Em[i] = w
        return
    for i in range(4):
        lam = LAM[st, i]
        w = W[st, i]
        r = lam.real * tau
        if w == 0.0 or r < DECAYED_EXPONENT:
            E[i] = 0.0
            Em[i] = 0.0
        else:
            m = w * math.exp(r)
            a = lam.imag * tau
            if a == 0.0:
                E[i] = m
            else:
                E[i] = complex(m * math.cos(a), m * math.sin(a))
            Em[i] = m


@numba.njit(cache=True, inline="always")
def _g_from(st, e, aco, acoabs, E, Em, c, s, omega, LAM, LABS, LABS2, G0c, HG, HABS):
    """Switching function, its rate, and bounds on |g'| and |g''| on [tau, inf).

    ``E``, ``Em`` from :func:`_modal_exp`, ``c, s`` are ``cos, sin(w t)``;
    ``acoabs = |aco|``, ``LABS = |lambda|``, ``LABS2 = |lambda|^2``,
    ``HABS = |HG|`` are precomputed, so no modulus is taken per step.
    """
    w = omega
    H = HG[st, e]
    g = G0c[st, e] + H.real * s + H.imag * c
    gp = w * (H.real * c - H.imag * s)
    L1 = HABS[st, e] * w
    L2 = L1 * w
    for i in range(4):
        m = Em[i]
        if m == 0.0:
            continue
        lam = LAM[st, i]
        Z = aco[e, i] * E[i]
        g += Z.real
        gp += Z.real * lam.real - Z.imag * lam.imag
        ae = acoabs[e, i] * m
        L1 += ae * LABS[st, i]
        L2 += ae * LABS2[st, i]
    return g, gp, L1, L2


@numba.njit(cache=True)
def _g_eval(st, e, aco, acoabs, tau, t, omega, LAM, W, LABS, LABS2, G0c, HG, HABS):
    """:func:`_g_from` at one time (exponentials computed here).

    (Explicit arrays, not the :class:`SysData` tuple: a tuple argument of a
    call inside :func:`advance`'s loop keeps all its members live there,
    which slowed the whole step loop down by some 40 %.)
    """
    E = _cvec(_N4)
    Em = _vec(_N4)
    _modal_exp(st, tau, LAM, W, E, Em)
    return _g_from(st, e, aco, acoabs, E, Em, math.cos(omega * t), math.sin(omega * t),
                   omega, LAM, LABS, LABS2, G0c, HG, HABS)


@numba.njit(cache=True, inline="always")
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
def _locate(st, e, aco, acoabs, ta, tb, te, t_tol, omega, LAM, W, LABS, LABS2, G0c, HG,
            HABS):
    """Root of g in [ta, tb] with g(tb) >= 0: Newton kept inside the bracket (absolute times).

    Returns a time at or just after the crossing.
    """
    lo, hi = ta, tb
    t = 0.5 * (lo + hi)
    for _ in range(ROOT_ITERATIONS):
        g, gp, _l1, _l2 = _g_eval(st, e, aco, acoabs, t - te, t, omega, LAM, W, LABS, LABS2, G0c,
                                  HG, HABS)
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
def _segment_phi(st, tau, LAM, W, PM, phi, tmp):
    """phi <- Re(V e^{Lambda tau} V^-1) phi (state-transition matrix of the segment).

    ``Re(V e^{Lambda tau} V^-1) = Re(sum_i PM_i e^{lambda_i tau})`` with the
    weighted projectors ``PM`` (the partner of a conjugate pair has weight 0).
    """
    for r in range(4):
        for c in range(4):
            tmp[r, c] = 0.0
    for i in range(4):
        if W[st, i] == 0.0:
            continue
        e = cmath.exp(LAM[st, i] * tau)
        er, ei = e.real, e.imag
        for r in range(4):
            for c in range(4):
                p = PM[st, i, r, c]
                tmp[r, c] += p.real * er - p.imag * ei
    for c in range(4):
        p0, p1, p2, p3 = phi[0, c], phi[1, c], phi[2, c], phi[3, c]
        for r in range(4):
            phi[r, c] = tmp[r, 0] * p0 + tmp[r, 1] * p1 + tmp[r, 2] * p2 + tmp[r, 3] * p3


@numba.njit(cache=True)
def _saltation(st_old, st_new, x, t, omega, ZH, A, b, B, BV, EVL, e, phi, fm, fp, nphi):
    """phi <- S phi with the saltation matrix S = I + (f+ - f-) n^T / (n . f-).

    ``n`` is the gradient of the switching function; the S exits (where
    f_req reaches a slip limit) have f+ = f- and S = I, so only the z_r and
    z_r' switches contribute, and those have no explicit time dependence.
    """
    if st_old == ST_S:
        return
    _field(st_old, x, t, omega, ZH, A, b, B, BV, fm)
    _field(st_new, x, t, omega, ZH, A, b, B, BV, fp)
    den = 0.0
    for j in range(4):
        den += EVL[st_old, e, j] * fm[j]
    if den == 0.0:
        return  # exact tangency: the saltation is unbounded; keep the smooth part
    # row vector n^T phi
    for c in range(4):
        nphi[c] = 0.0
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
def advance(D, F, st, x, t, t_stop, want_phi, phi, ts, j, dt_s, xs, codes, stats,
            max_switches, t_tol, h_floor, max_steps):
    """Exact solution of Eq. (22) from ``(st, x, t)`` to ``t_stop``.

    ``D`` is the :class:`SysData`, ``F`` the :class:`FreqData`. Updates ``x``
    in place (and ``phi`` when ``want_phi``: the monodromy product of segment
    transition and saltation matrices), samples the closed form at ``ts[j:]``
    up to ``t_stop`` into ``xs``/``codes``, and returns ``(state, next sample
    index, error code, time reached)``. With ``dt_s > 0`` the samples are
    taken to be spaced by ``dt_s``: inside a segment the first is evaluated
    in closed form and the rest by the exact recurrence ``e^{Lambda dt_s}``,
    ``e^{i w dt_s}`` (a few complex products per sample instead of
    exponentials).
    """
    omega = F.omega
    ZH = D.ZH
    A, b, B, BV = D.A, D.b, D.B, D.BV
    LAM, W, V, VI, XC = D.LAM, D.W, D.V, D.VI, D.XC
    EVL, EVC, EVZ, EVZV, NEV, LV = D.EVL, D.EVC, D.EVZ, D.EVZV, D.NEV, D.LV
    LABS, LABS2, G0c0 = D.LABS, D.LABS2, D.G0c
    lf, FR, PM = D.lf, D.FR, D.PM
    XH, HG, HABS = F.XH, F.HG, F.HABS
    # the switching functions' constants, with the creep band of a just-ended stick
    G0c = _mat(_N4, _N2)
    _copy_mat(G0c, G0c0)
    creep = _NO_EVENT  # the slip's return event while it is disarmed (see CREEP_REL)
    thr = 0.0
    q = _cvec(_N4)
    Ev = _cvec(_N4)
    Em = _vec(_N4)
    Es = _cvec(_N4)
    zq = _cvec(_N4)
    dz = _cvec(_N4)
    aco = _cmat(_N2, _N4)
    acoabs = _mat(_N2, _N4)
    xe = _vec(_N4)
    y = _vec(_N4)
    tmp = _mat(_N4, _N4)
    fm = _vec(_N4)
    fp = _vec(_N4)
    nphi = _vec(_N4)
    ns = ts.shape[0]
    nsw = 0
    while True:
        te = t
        _modal_coords(st, x, te, omega, VI, XC, XH, q, y)
        nev = NEV[st]
        for e in range(nev):
            for i in range(4):
                a = LV[st, e, i] * q[i]
                aco[e, i] = a
                acoabs[e, i] = abs(a)
        creep = _NO_EVENT
        if st == ST_U or st == ST_D:
            # a slip that starts with its speed inside the rounding band (+- thr) starts
            # from rest (a stick's end, z_r' = 0 met beyond the slip limit, or a call
            # made there): its return to z_r' = 0 waits for the speed to leave the band
            thr = HABS[st, 0]
            for i in range(4):
                thr += acoabs[0, i]
            thr *= CREEP_REL
            if abs(x[3]) < thr:
                creep = _ZERO
                G0c[st, 0] = G0c0[st, 0] - thr
        tau = 0.0
        ev = _NO_EVENT
        t_ev = t_stop
        first = True
        while True:
            stats[S_STEPS] += 1
            stats[S_STATE_STEPS + st] += 1
            if stats[S_STEPS] > max_steps:
                return st, j, ERR_STEPS, t
            if stats[S_STEPS] > stats[S_BUDGET]:
                return st, j, ERR_BUDGET, t
            tc = te + tau
            hmin = 1e300
            s_gp = 0.0
            s_L1 = 0.0
            ev = _NO_EVENT
            best_t = 1e300
            _modal_exp(st, tau, LAM, W, Ev, Em)
            cw = math.cos(omega * tc)
            sw = math.sin(omega * tc)
            for e in range(nev):
                g, gp, L1, L2 = _g_from(st, e, aco, acoabs, Ev, Em, cw, sw, omega, LAM, LABS,
                                        LABS2, G0c, HG, HABS)
                crossed = False
                if first:
                    # exact value from the state, so the switch just made reads 0
                    g = EVC[st, e] + EVZ[st, e] * ZH * sw + EVZV[st, e] * ZH * omega * cw
                    for c in range(4):
                        g += EVL[st, e, c] * x[c]
                    crossed = g == 0.0
                    if e == creep:
                        g -= thr
                if e == creep and g < -2.0 * thr:
                    # the slip speed is out of the band: the return event is armed
                    G0c[st, e] = G0c0[st, e]
                    g += thr
                    creep = _NO_EVENT
                d = -g
                if d < 0.0:
                    d = 0.0
                # accept a transversal crossing only: at a just-made switch a rate
                # of rounding size (|g'| << L1) must not trigger a zero-time switch;
                # nor may the surface just crossed: the new state was chosen by the
                # Filippov rule, so a return there is the root location's error
                if not crossed and gp > APPROACH_REL * L1 and d <= gp * t_tol:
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
            ev = _NO_EVENT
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
                g, gp, L1, L2 = _g_eval(st, e, aco, acoabs, tp - te, tp, omega, LAM, W, LABS,
                                        LABS2, G0c, HG, HABS)
                if g >= 0.0:
                    tr = _locate(st, e, aco, acoabs, tc, tp, te, t_tol, omega, LAM, W, LABS,
                                 LABS2, G0c, HG, HABS)
                    if tr < best_t:
                        best_t = tr
                        ev = e
            if ev >= 0:
                t_ev = best_t
                g, gp, L1, L2 = _g_eval(st, ev, aco, acoabs, t_ev - te, t_ev, omega, LAM, W,
                                        LABS, LABS2, G0c, HG, HABS)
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
        if j < ns and ts[j] < t_ev:
            if dt_s > 0.0:
                # closed form at the first sample, exact recurrence for the others
                tau0 = ts[j] - te
                for i in range(4):
                    w = W[st, i]
                    if w == 0.0:
                        zq[i] = 0.0
                        dz[i] = 0.0
                    else:
                        lam = LAM[st, i]
                        zq[i] = w * q[i] * cmath.exp(lam * tau0)
                        dz[i] = cmath.exp(lam * dt_s)
                ew = cmath.exp(1j * omega * ts[j])
                dw = cmath.exp(1j * omega * dt_s)
                while j < ns and ts[j] < t_ev:
                    for r in range(4):
                        acc = XC[st, r] + (XH[st, r] * ew).imag
                        for i in range(4):
                            v = V[st, r, i]
                            z = zq[i]
                            acc += v.real * z.real - v.imag * z.imag
                        xs[j, r] = acc
                    codes[j] = st
                    j += 1
                    for i in range(4):
                        zq[i] *= dz[i]
                    ew *= dw
            else:
                while j < ns and ts[j] < t_ev:
                    _eval_state(st, q, te, ts[j], omega, LAM, W, V, XC, XH, Es, xe)
                    for r in range(4):
                        xs[j, r] = xe[r]
                    codes[j] = st
                    j += 1
        _eval_state(st, q, te, t_ev, omega, LAM, W, V, XC, XH, Es, xe)
        for r in range(4):
            x[r] = xe[r]
        if want_phi:
            _segment_phi(st, t_ev - te, LAM, W, PM, phi, tmp)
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
            _saltation(st, st_new, x, t, omega, ZH, A, b, B, BV, EVL, ev, phi, fm, fp, nphi)
        if st_new == ST_S:
            stats[S_STICKS] += 1
        if creep >= 0:
            G0c[st, creep] = G0c0[st, creep]
        st = st_new
        nsw += 1
        stats[S_SWITCHES] += 1
        if nsw > max_switches:
            return st, j, ERR_SWITCHES, t


@numba.njit(cache=True, nogil=True)  # attractor samples run in threads
def advance_periods(D, F, st, x, t0, n, T, starts, stats, max_sw_per_period, t_tol, h_floor,
                    max_steps):
    """Advance ``n`` excitation periods, storing the state at each period start in ``starts``.

    Returns ``(state, periods done, error code)``.
    """
    phi = _eye4()
    ts = _vec(_NONE)
    xs = _mat(_NONE, _N4)
    codes = _ivec(_NONE)
    for r in range(4):
        starts[0, r] = x[r]
    err = OK
    for i in range(n):
        st, _jj, err, _t = advance(D, F, st, x, t0 + i * T, t0 + (i + 1) * T, _FALSE, phi, ts,
                                   _NONE, 0.0, xs, codes, stats, max_sw_per_period, t_tol,
                                   h_floor, max_steps)
        if err != OK:
            return st, i, err
        for r in range(4):
            starts[i + 1, r] = x[r]
    return st, n, err


# --- the per-point pipeline (steady state of a stepped sine) ----------------------
# Everything from here down is a compiled transcription of the shooting
# pipeline that exact.py ran in Python before (settle, return-map guess of k,
# Newton with the monodromy matrix, Floquet multipliers, sampling, lower
# period check, failure sampling); the order of operations and the
# accounting of periods and statistics are the same.

#: outcome codes of :func:`steady_point`
PT_PERIODIC, PT_NOT_PERIODIC, PT_NO_CONVERGENCE, PT_KERNEL_ERROR = 0, 1, 2, 3
#: kinds of a rejected candidate in the ``tried`` record
TRY_NEWTON, TRY_UNSTABLE = 0, 1
#: error record slots: code, start, stop, time reached (NaN: not known)
E_CODE, E_TA, E_TB, E_TREACHED = 0, 1, 2, 3
#: Newton outcomes
NW_FAIL, NW_CONV, NW_UNVERIFIED = 0, 1, 2


@numba.njit(cache=True)
def new_stats():
    st = _filled(_NSTATS, 0.0)
    st[S_MINTRANS] = np.inf
    st[S_BUDGET] = np.inf
    return st


@numba.njit(cache=True)
def _scaled_max(a, b, scale):
    """``max(|a - b| / scale)`` (NaN if any term is NaN, as ``np.max``)."""
    m = -np.inf
    for r in range(4):
        v = abs(a[r] - b[r]) / scale[r]
        if v != v:
            return v
        if v > m:
            m = v
    return m


@numba.njit(cache=True)
def scales(D, starts, omega):
    """Scales of the state components: largest magnitude over ``starts``, floored."""
    zr0 = D.zr0
    zh = D.ZH
    zf = max(zr0, SCALE_OPENING * zh)
    out = _vec(_N4)
    out[0] = SCALE_DISPLACEMENT * zh
    out[1] = zf
    out[2] = SCALE_DISPLACEMENT * zh * omega
    out[3] = zf * omega
    for r in range(4):
        m = 0.0
        for i in range(starts.shape[0]):
            v = abs(starts[i, r])
            if v > m:
                m = v
        if m > out[r]:
            out[r] = m
    return out


@numba.njit(cache=True)
def _k_order(starts, kmax, scale, order, kres):
    """Return-map guess of the period multiple: fills ``order`` (kmax) and ``kres``.

    Returns the number of residuals ``nk = min(kmax, n)``; ``kres[k-1]`` is the
    scaled distance of the last period start from the one ``k`` periods earlier.
    The first candidate is the smallest ``k`` whose residual is within 10x of
    the best (or below 1e-6), then the others by residual, then those not
    testable yet.
    """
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
    m = 1
    for k in range(1, nk + 1):
        if k == first:
            continue
        # stable insertion by residual
        p = m
        while p > 1 and kres[order[p - 1] - 1] > kres[k - 1]:
            order[p] = order[p - 1]
            p -= 1
        order[p] = k
        m += 1
    for k in range(nk + 1, kmax + 1):
        order[m] = k
        m += 1
    return nk


@numba.njit(cache=True)
def map_k(D, F, x0, k, T, stats, max_sw_per_period, t_tol, h_floor, max_steps_per_period,
          xout, phi, err):
    """The ``k T`` return map from phase 0 with its Jacobian (into ``xout``, ``phi``).

    Returns the error code; on error ``err`` holds (code, 0, k T, time reached).
    """
    for r in range(4):
        xout[r] = x0[r]
    st = classify(xout, 0.0, F.omega, D.ZH, D.lf, D.FR)
    for r in range(4):
        for c in range(4):
            phi[r, c] = 1.0 if r == c else 0.0
    n = max(k, 1)
    _st, _j, code, t_reached = advance(
        D, F, st, xout, 0.0, k * T, _TRUE, phi, _vec(_NONE), _NONE, 0.0, _mat(_NONE, _N4),
        _ivec(_NONE), stats,
        max_sw_per_period * n, t_tol, h_floor, int(stats[S_STEPS] + max_steps_per_period * n))
    if code != OK:
        err[E_CODE] = code
        err[E_TA] = 0.0
        err[E_TB] = k * T
        err[E_TREACHED] = t_reached
    return code


@numba.njit(cache=True)
def sample(D, F, x0, k, T, spp, stats, want_phi, max_sw_per_period, t_tol, h_floor,
           max_steps_per_period, err):
    """Uniform samples of ``k`` periods from phase 0: (t, x, codes, x_end, monodromy, error)."""
    n = spp * k
    dt = T / spp
    ts = _vec(n)
    for i in range(n):
        ts[i] = i * dt
    xs = _mat(n, _N4)
    codes = _ivec(n)
    x = _vec(_N4)
    _copy_vec(x, x0)
    st = classify(x, 0.0, F.omega, D.ZH, D.lf, D.FR)
    phi = _eye4()
    nn = max(k, 1)
    _st, _j, code, t_reached = advance(
        D, F, st, x, 0.0, k * T, want_phi, phi, ts, _NONE, dt, xs, codes, stats,
        max_sw_per_period * nn, t_tol, h_floor, int(stats[S_STEPS] + max_steps_per_period * nn))
    if code != OK:
        err[E_CODE] = code
        err[E_TA] = 0.0
        err[E_TB] = k * T
        err[E_TREACHED] = t_reached
    return ts, xs, codes, x, phi, code


@numba.njit(cache=True)
def solve4(M, F, dx):
    """``dx = (M - I)^-1 F`` by Gaussian elimination with partial pivoting.

    Returns False when a pivot is exactly zero (singular, as LAPACK's getrf).
    """
    a = _mat(_N4, _N5)
    for r in range(4):
        for c in range(4):
            a[r, c] = M[r, c] - (1.0 if r == c else 0.0)
        a[r, 4] = F[r]
    for c in range(4):
        p = c
        big = abs(a[c, c])
        for r in range(c + 1, 4):
            v = abs(a[r, c])
            if v > big:
                big = v
                p = r
        if a[p, c] == 0.0:
            return False
        if p != c:
            for cc in range(5):
                tmpv = a[c, cc]
                a[c, cc] = a[p, cc]
                a[p, cc] = tmpv
        piv = a[c, c]
        for r in range(c + 1, 4):
            f = a[r, c] / piv
            if f != 0.0:
                for cc in range(c + 1, 5):
                    a[r, cc] -= f * a[c, cc]
    for r in range(3, -1, -1):
        acc = a[r, 4]
        for cc in range(r + 1, 4):
            acc -= a[r, cc] * dx[cc]
        dx[r] = acc / a[r, r]
    return True


@numba.njit(cache=True)
def newton(D, F, x, k, T, scale, stats, newton_tol, max_newton, max_sw_per_period, t_tol,
           h_floor, max_steps_per_period, xout, Mout, err):
    """Newton shooting on ``P^k(x) - x``; see ``exact._newton``.

    Writes the iterate into ``xout`` and its monodromy into ``Mout``; returns
    ``(outcome, iterations, residual, error code)`` with outcome
    :data:`NW_CONV`, :data:`NW_FAIL` or :data:`NW_UNVERIFIED` (the last
    quadratically convergent step taken without evaluating the map).
    """
    xc = _vec(_N4)
    _copy_vec(xc, x)
    xe = _vec(_N4)
    M = _mat(_N4, _N4)
    Fv = _vec(_N4)
    dx = _vec(_N4)
    xn = _vec(_N4)
    Mn = _mat(_N4, _N4)
    code = map_k(D, F, xc, k, T, stats, max_sw_per_period, t_tol, h_floor,
                 max_steps_per_period, xe, M, err)
    if code != OK:
        return NW_FAIL, 0, np.nan, code
    for r in range(4):
        Fv[r] = xe[r] - xc[r]
    zero = _filled(_N4, 0.0)
    res = _scaled_max(Fv, zero, scale)
    sq = math.sqrt(newton_tol) * NEWTON_LAST_STEP
    for it in range(max_newton):
        if res < newton_tol:
            _copy_vec(xout, xc)
            _copy_mat(Mout, M)
            return NW_CONV, it, res, OK
        ok = solve4(M, Fv, dx)
        if not ok or not (math.isfinite(dx[0]) and math.isfinite(dx[1])
                          and math.isfinite(dx[2]) and math.isfinite(dx[3])):
            _copy_vec(xout, xc)
            _copy_mat(Mout, M)
            return NW_FAIL, it, res, OK
        if res < sq:
            for r in range(4):
                xout[r] = xc[r] - dx[r]
            _copy_mat(Mout, M)
            return NW_UNVERIFIED, it + 1, res, OK
        lam = 1.0
        rn = np.nan
        for half in range(5):
            for r in range(4):
                xn[r] = xc[r] - lam * dx[r]
            code = map_k(D, F, xn, k, T, stats, max_sw_per_period, t_tol, h_floor,
                         max_steps_per_period, xe, Mn, err)
            if code != OK:
                return NW_FAIL, it, res, code
            rn = -np.inf
            for r in range(4):
                v = abs(xe[r] - xn[r]) / scale[r]
                if v != v:
                    rn = v
                    break
                if v > rn:
                    rn = v
            if rn < res or half == 4:
                break
            lam *= 0.5
        for r in range(4):
            Fv[r] = xe[r] - xn[r]
            xc[r] = xn[r]
        _copy_mat(M, Mn)
        res = rn
    _copy_vec(xout, xc)
    _copy_mat(Mout, M)
    return (NW_CONV if res < newton_tol else NW_FAIL), max_newton, res, OK


@numba.njit(cache=True)
def multipliers(M):
    """Floquet multipliers: eigenvalues of the monodromy matrix (LAPACK zgeev)."""
    return np.linalg.eigvals(M.astype(np.complex128))


@numba.njit(cache=True)
def _minimal_period(xs, spp, k, scale, tol):
    for d in range(1, k):
        if k % d == 0:
            m = -np.inf
            for r in range(4):
                v = abs(xs[d * spp, r] - xs[0, r]) / scale[r]
                if v > m:
                    m = v
            if m < tol:
                return d
    return k


@numba.njit(cache=True)
def _predicted(D, F, x, k, T, omega, newton_tol, max_newton, max_sw_per_period, spp, t_tol,
               h_floor, max_steps_per_period, stats, xk, M, scale):
    """Newton on the ``k T`` map from ``x`` (the previous frequency's orbit), no settling.

    Returns ``(found, k, residual, iterations, periods, multipliers, have_sample, ts, xs,
    codes, x_end, sample_stats)``; ``found`` only for a converged, stable orbit. Fills
    ``xk``, ``M`` and ``scale`` (from ``x``); a kernel error is not found (its record is
    dropped: the settled path starts again from ``x``).
    """
    starts = _mat(_ONE, _N4)
    for r in range(4):
        starts[0, r] = x[r]
    sc = scales(D, starts, omega)
    _copy_vec(scale, sc)
    err = _filled(_N4, np.nan)
    mult = _cvec(_N4)
    ts = _vec(_NONE)
    xs = _mat(_NONE, _N4)
    codes = _ivec(_NONE)
    xend = _vec(_N4)
    st0 = new_stats()
    nw, its, res, code = newton(D, F, x, k, T, scale, stats, newton_tol, max_newton,
                                max_sw_per_period, t_tol, h_floor, max_steps_per_period, xk, M,
                                err)
    periods = k * (its + 1)
    if code != OK or nw == NW_FAIL:
        return False, k, res, its, periods, mult, False, ts, xs, codes, xend, st0
    have_sample = False
    if nw == NW_UNVERIFIED:
        ts, xs, codes, xend, M2, code = sample(D, F, xk, k, T, spp, st0, _TRUE,
                                               max_sw_per_period, t_tol, h_floor,
                                               max_steps_per_period, err)
        if code != OK:
            return False, k, res, its, periods, mult, False, ts, xs, codes, xend, st0
        _copy_mat(M, M2)
        have_sample = True
        res = _scaled_max(xend, xk, scale)
        if not res < newton_tol:
            return False, k, res, its, periods, mult, False, ts, xs, codes, xend, st0
    mult = multipliers(M)
    for i in range(4):
        if abs(mult[i]) >= STABLE_BELOW:
            return False, k, res, its, periods, mult, False, ts, xs, codes, xend, st0
    return True, k, res, its, periods, mult, have_sample, ts, xs, codes, xend, st0


@numba.njit(cache=True, nogil=True)
def steady_point(D, omega, T, x0, xp, k_hint, kmax, newton_tol, max_newton, max_sw_per_period,
                 spp, settle_periods, detect_tol, retry_periods, max_retries, t_tol, h_floor,
                 max_steps_per_period, max_steps):
    """The whole stepped-sine steady state of one frequency (see ``exact.steady_state``).

    ``k_hint > 0``: ``x0`` is the previous frequency's period-``k_hint`` orbit and ``xp``
    its predicted state here (a stepped sine's predictor). Newton on the ``k_hint T`` map
    starts from ``xp`` first, and a stable orbit it reaches is taken without settling;
    anything else (no convergence, an unstable orbit, a kernel error) falls back to the
    settled path from ``x0``.

    Returns a tuple ``(outcome, k, x0, mult, kres, nk, tried, ntried, periods,
    newton_its, res, closure, scale, stats, st0, err, ts, xs, codes)``:
    ``outcome`` one of the ``PT_*`` codes; ``x0`` the orbit's (or, on failure,
    the trajectory's last) state at phase 0; ``tried[i] = (kind, k, value,
    iterations)`` the rejected candidates (value: residual or max multiplier
    modulus); ``stats`` the cumulative statistics, ``st0`` those of the
    sampling pass; ``err`` the kernel error record; ``ts, xs, codes`` the
    samples (on failure one period from ``x0``; codes -1 if even that failed).
    """
    F = freq_data(D, omega)
    x = _vec(_N4)
    _copy_vec(x, x0)
    stats = new_stats()
    stats[S_BUDGET] = max_steps
    st0 = new_stats()
    err = _filled(_N4, np.nan)
    err[E_CODE] = 0.0
    periods = 0
    st = classify(x, 0.0, omega, D.ZH, D.lf, D.FR)
    newton_its = 0
    ntmax = (max_retries + 1) * kmax
    tried = _zeros_mat(ntmax, _N4)
    ntried = 0
    order = _ivec(kmax)
    for i in range(kmax):
        order[i] = 0
    kres = _filled(kmax, 0.0)
    nk = 0
    scale = _filled(_N4, 1.0)
    mult = _cvec(_N4)
    for i in range(4):
        mult[i] = 0.0
    xk = _vec(_N4)
    M = _eye4()
    res = np.nan
    outcome = PT_NO_CONVERGENCE
    code = OK
    found = False
    have_sample = False
    ts = _vec(_NONE)
    xs = _mat(_NONE, _N4)
    codes = _ivec(_NONE)
    xend = _vec(_N4)
    k = 1
    n_settle = settle_periods
    if k_hint > 0 and k_hint <= kmax:
        found, k, res, newton_its, periods, mult, have_sample, ts, xs, codes, xend, st0 = \
            _predicted(D, F, xp, k_hint, T, omega, newton_tol, max_newton, max_sw_per_period,
                       spp, t_tol, h_floor, max_steps_per_period, stats, xk, M, scale)
        if not found:
            k = 1  # (the work counters keep the predictor's periods and iterations)
            res = np.nan
            for i in range(4):
                mult[i] = 0.0
    for _attempt in range(max_retries + 1 if not found else 0):
        starts = _mat(n_settle + 1, _N4)
        st, done, code = advance_periods(
            D, F, st, x, 0.0, n_settle, T, starts, stats, max_sw_per_period, t_tol, h_floor,
            int(stats[S_STEPS] + max_steps_per_period * max(n_settle, 1)))
        if code != OK:
            err[E_CODE] = code
            err[E_TA] = done * T
            err[E_TB] = (done + 1) * T
            break
        periods += n_settle
        _copy_row(x, starts, n_settle)
        scale = scales(D, starts, omega)
        nk = _k_order(starts, kmax, scale, order, kres)
        kr_min = np.inf
        for i in range(nk):
            kr_min = min(kr_min, kres[i])
        if kr_min > detect_tol and n_settle < 2 * kmax:
            # no period visible yet: follow the trajectory until k <= kmax can be seen
            extra_n = 2 * kmax - n_settle
            more = _mat(extra_n + 1, _N4)
            st, done, code = advance_periods(
                D, F, st, x, 0.0, extra_n, T, more, stats, max_sw_per_period, t_tol, h_floor,
                int(stats[S_STEPS] + max_steps_per_period * max(extra_n, 1)))
            if code != OK:
                err[E_CODE] = code
                err[E_TA] = done * T
                err[E_TB] = (done + 1) * T
                break
            periods += extra_n
            all_starts = _mat(n_settle + extra_n + 1, _N4)
            for i in range(n_settle + 1):
                for r in range(4):
                    all_starts[i, r] = starts[i, r]
            for i in range(1, extra_n + 1):
                for r in range(4):
                    all_starts[n_settle + i, r] = more[i, r]
            starts = all_starts
            _copy_row(x, starts, starts.shape[0] - 1)
            scale = scales(D, starts, omega)
            nk = _k_order(starts, kmax, scale, order, kres)
        for oi in range(kmax):
            k = order[oi]
            _copy_vec(xk, x)
            conv = False
            its = 0
            for _verify in range(3):
                nw, its, res, code = newton(D, F, xk, k, T, scale, stats, newton_tol,
                                            max_newton, max_sw_per_period, t_tol, h_floor,
                                            max_steps_per_period, xk, M, err)
                if code != OK:
                    break
                newton_its += its
                periods += k * (its + 1)
                have_sample = False
                conv = nw == NW_CONV
                if nw == NW_UNVERIFIED:
                    # verify the unevaluated last step on the sampling pass
                    st0 = new_stats()
                    ts, xs, codes, xend, M, code = sample(
                        D, F, xk, k, T, spp, st0, _TRUE, max_sw_per_period, t_tol, h_floor,
                        max_steps_per_period, err)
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
            mabs = 0.0
            for i in range(4):
                mabs = max(mabs, abs(mult[i]))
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
    if found:
        # the accepted orbit: samples, lower-period check (was exact._fill)
        if not have_sample:
            st0 = new_stats()
            ts, xs, codes, xend, _M, code = sample(
                D, F, xk, k, T, spp, st0, _FALSE, max_sw_per_period, t_tol, h_floor,
                max_steps_per_period, err)
        if code == OK:
            kmin = _minimal_period(xs, spp, k, scale, max(MINIMAL_PERIOD_FACTOR * newton_tol,
                                                          MINIMAL_PERIOD_FLOOR))
            if kmin != k:
                # a lower-period orbit found as a fixed point of P^k: report it at its own period
                xe = _vec(_N4)
                code = map_k(D, F, xk, kmin, T, new_stats(), max_sw_per_period, t_tol,
                             h_floor, max_steps_per_period, xe, M, err)
                if code == OK:
                    mult = multipliers(M)
                    k = kmin
                    st0 = new_stats()
                    ts, xs, codes, xend, _M, code = sample(
                        D, F, xk, k, T, spp, st0, _FALSE, max_sw_per_period, t_tol, h_floor,
                        max_steps_per_period, err)
        if code == OK:
            closure = _scaled_max(xend, xk, scale)
            return (PT_PERIODIC, k, xk, mult, kres, nk, tried, ntried, periods, newton_its, res,
                    closure, scale, stats, st0, err, ts, xs, codes)
    if code != OK:
        outcome = PT_KERNEL_ERROR
    else:
        # rejected candidates only unstable (none failed to converge): not periodic
        n_unst = 0
        n_newt = 0
        for i in range(ntried):
            if tried[i, 0] == TRY_UNSTABLE:
                n_unst += 1
            else:
                n_newt += 1
        outcome = PT_NOT_PERIODIC if (n_unst > 0 and n_newt == 0) else PT_NO_CONVERGENCE
    # flagged failure: one period of the trajectory from the current state
    ferr = _filled(_N4, 0.0)
    ts, xs, codes, _xe, _M, fcode = sample(D, F, x, _ONE, T, spp, new_stats(), _FALSE,
                                           max_sw_per_period, t_tol, h_floor,
                                           max_steps_per_period, ferr)
    if fcode != OK:
        ts = _vec(spp)
        for i in range(spp):
            ts[i] = i * (T / spp)
        xs = _mat(spp, _N4)
        for i in range(spp):
            for r in range(4):
                xs[i, r] = x[r]
        codes = _ivec(spp)
        for i in range(spp):
            codes[i] = -1
    return (outcome, 1, x, mult, kres, nk, tried, ntried, periods, newton_its, res, np.nan,
            scale, stats, st0, err, ts, xs, codes)


@numba.njit(cache=True)
def predictor(x, x_before, k, k_before, f_prev, f_before, f, out):
    """The stepped sine's start at ``f`` (into ``out``): the previous orbit ``x`` (period
    ``k``, at ``f_prev``) extrapolated linearly through the one before it (``x_before``,
    ``k_before``, ``f_before``) when both have the same period ``k > 0``; else ``x``.
    One home for both paths: ``ExactSolver.solve_after`` and :func:`stepped_lines`."""
    n = x.shape[0]
    for r in range(n):
        out[r] = x[r]
    if k > 0 and k_before == k and f_before != f_prev:
        s = (f - f_prev) / (f_prev - f_before)
        for r in range(n):
            out[r] = x[r] + s * (x[r] - x_before[r])


@numba.njit(cache=True)
def _at_zh(D, zh):
    """``D`` at the base amplitude ``zh`` (the modal data do not depend on it)."""
    return SysData(zh, D.zr0, D.A, D.b, D.B, D.BV, D.LAM, D.LABS, D.LABS2, D.W, D.V, D.VI,
                   D.XC, D.EVL, D.EVC, D.EVZ, D.EVZV, D.NEV, D.LV, D.G0c, D.lf, D.FR, D.PM)


@numba.njit(cache=True)
def _line(xs, k):
    """``2/n`` times the DFT line ``k`` of the payload displacement ``xs[:, 0]`` (the
    FFT line of :func:`clampband.analysis.harmonics.fundamental`)."""
    n = xs.shape[0]
    acc = 0j
    for j in range(n):
        a = -2.0 * math.pi * k * j / n
        acc += xs[j, 0] * complex(math.cos(a), math.sin(a))
    return 2.0 * acc / n


@numba.njit(cache=True, nogil=True)
def stepped_lines(D, freqs, zhs, start, x, hist_x, hist_k, hist_f, lines, ks, orbits, kmax,
                  newton_tol, max_newton, max_sw_per_period, spp, settle_periods, detect_tol,
                  retry_periods, max_retries, t_tol, h_floor, max_steps_per_period, max_steps):
    """A stepped sine in one call: the points ``start, start + 1, ...`` of ``freqs`` (Hz,
    in the stepping order) at the base amplitudes ``zhs`` (m), each by
    :func:`steady_point` from the last one's orbit with its predictor, as
    ``ExactSolver.solve_after`` makes it.

    ``x`` is the state the first point starts from; ``hist_x[0]``, ``hist_k[0]``,
    ``hist_f[0]`` the previous point's orbit, period and frequency (``k = 0``: none), and
    ``[1]`` the one before it (updated in place). Fills ``lines[i]`` (the payload
    displacement's line at the excitation frequency), ``ks[i]`` and ``orbits[i]`` (the
    orbit's state at phase 0) of each periodic point, and returns the index of the first
    point that is not periodic (for the caller's full treatment: flip search,
    classification), or ``freqs.size``.
    """
    n = freqs.shape[0]
    xp = _vec(_N4)
    for i in range(start, n):
        f = freqs[i]
        k = hist_k[0]
        predictor(x, hist_x[1], k, hist_k[1], hist_f[0], hist_f[1], f, xp)
        omega = 2.0 * math.pi * f
        out = steady_point(_at_zh(D, zhs[i]), omega, 1.0 / f, x, xp, k, kmax, newton_tol,
                           max_newton, max_sw_per_period, spp, settle_periods, detect_tol,
                           retry_periods, max_retries, t_tol, h_floor, max_steps_per_period,
                           max_steps)
        if out[0] != PT_PERIODIC:
            return i
        kk = out[1]
        xk = out[2]
        lines[i] = _line(out[17], kk)
        ks[i] = kk
        for r in range(4):
            orbits[i, r] = xk[r]
            hist_x[1, r] = hist_x[0, r]
            hist_x[0, r] = xk[r]
            x[r] = xk[r]
        hist_k[1] = hist_k[0]
        hist_k[0] = kk
        hist_f[1] = hist_f[0]
        hist_f[0] = f
    return n
