"""Compiled adaptive time integration of Eq. (22), with located contact switches.

Method: the L-stable second-order Rosenbrock method of Shampine and Reichelt
(1997, the ``ode23s`` scheme) with its embedded third-order error estimate
and its dense output, on the smoothed friction law of Eq. (18). Why
Rosenbrock: the flange equation is stiff (its closed mode is tens of kHz,
and the arc-tangent smoothing adds a damping of order
``(R1 - R_f) (f_v+ - f_v-) / (pi eps)`` on the tiny ``m_r``, ERRATA), so an
explicit method would need steps of ~1e-8 s; a linearly implicit method
needs one 4x4 LU per step and takes steps set by accuracy alone.

Contact switching (Eq. (15), ``z_r = 0``) is located, not stepped over: a
step whose end lies across ``z_r = 0`` is shortened to the crossing by the
Illinois method on the step length, and the contact state (``k_p``,
``c_r``, ``f_v``) changes only there, so the right-hand side is smooth
inside every step.

Steady state: the state sampled once per excitation period (return map)
must repeat after ``k`` periods, ``k = 1..kmax``, with the distance to the
fixed point estimated from the map's contraction, below ``tol``.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from .. import validation as V
from ..contact import ATAN, SIGN
from ..dynamics import I_KS, I_M, I_MR, I_R0, DynamicSystem, jacobian_kernel, rhs_kernel
from .base import (
    SolverError,
    Status,
    SteadyState,
    SteadyStateSolver,
    check_settings,
    register,
)

# status codes of the compiled integrator
OK, DIVERGED, MAX_STEPS, MAX_SWITCHES, STEP_UNDERFLOW = 0, 1, 2, 3, 4
_STATUS = {DIVERGED: Status.DIVERGED, MAX_STEPS: Status.NO_CONVERGENCE,
           MAX_SWITCHES: Status.TOO_MANY_SWITCHES, STEP_UNDERFLOW: Status.NO_CONVERGENCE}
_MESSAGES = {DIVERGED: "state not finite or beyond 1e3 Z_H", MAX_STEPS: "step limit reached",
             MAX_SWITCHES: "contact switch limit reached (chatter?)",
             STEP_UNDERFLOW: "step size underflow"}

# excitation descriptor E: [kind, amplitude, omega, phase, f0, rate]
EXC_HARMONIC, EXC_LOGSWEEP = 0.0, 1.0
# log sweep whose amplitude follows a band table (clampband.sine.spec):
# E = [kind, max |z_H| (m), 0, phase, f0, rate, n, f_lo[n], f_hi[n], level[n], slope[n],
#      is_accel[n]]; in band i, level(f) = level_i (f / f_lo_i)^slope_i, an acceleration
# (m/s^2, displacement = level / w^2) if is_accel_i else a displacement (m)
EXC_SPEC_SWEEP = 2.0

#: total integrator steps of one call (a baseline point takes at most ~2e6, eps = 1e-9 ~1e5
#: per period) and its wall-clock time (s; a baseline point takes at most ~1 s)
MAX_STEPS_DEFAULT = 50_000_000
MAX_WALL_S_DEFAULT = 300.0
DEFAULTS = dict(rtol=3e-5, atol=3e-5, tol=1e-5, kmax=4, max_periods=4000, min_periods=4,
                samples_per_period=256, max_switches_per_period=200, chunk=8, mode=0,
                max_steps=MAX_STEPS_DEFAULT, max_wall_s=MAX_WALL_S_DEFAULT)

#: kinds and open ranges of the settings (checked by :func:`check_time_settings`)
SETTINGS = dict(rtol=("float", 0.0, 0.1), atol=("float", 0.0, 0.1), tol=("float", 0.0, 1.0),
                kmax=("int", 1, 64), max_periods=("int", 1, 10**8), min_periods=("int", 1, 10**8),
                samples_per_period=("int", 2, 10**6), max_switches_per_period=("int", 1, 10**9),
                chunk=("int", 1, 10**6), mode=("choice", (ATAN, SIGN)),
                max_steps=("int", 1, 10**15), max_wall_s=("float", 0.0, 1e9))

_D = 1.0 / (2.0 + math.sqrt(2.0))
_E32 = 6.0 + math.sqrt(2.0)


@numba.njit(cache=True)
def excitation(t, E):
    """Base displacement ``z_H(t)`` and ``dz_H/dt``.

    Harmonic: ``Z sin(w t + phi)``. Log sweep: phase ``phi + 2 pi f0 (exp(r t) - 1) / r``.
    Spec sweep: the log sweep with the amplitude ``Z(f(t))`` of a band table (see
    ``EXC_SPEC_SWEEP``); ``dz_H/dt`` includes the term of ``dZ/dt``.
    """
    A = E[1]
    if E[0] == EXC_HARMONIC:
        w = E[2]
        ph = w * t + E[3]
        return A * math.sin(ph), A * w * math.cos(ph)
    f0, r = E[4], E[5]
    ph = E[3] + 2.0 * math.pi * f0 * (math.exp(r * t) - 1.0) / r
    w = 2.0 * math.pi * f0 * math.exp(r * t)
    if E[0] == EXC_SPEC_SWEEP:
        n = int(E[6])
        f = w / (2.0 * math.pi)
        lo, hi = 0, n - 1  # band: the first whose f_hi >= f (edge bands extend outwards)
        while lo < hi:
            mid = (lo + hi) // 2
            if E[7 + n + mid] < f:
                lo = mid + 1
            else:
                hi = mid
        s = E[7 + 3 * n + lo]
        A = E[7 + 2 * n + lo] * (f / E[7 + lo]) ** s
        if E[7 + 4 * n + lo] != 0.0:
            A /= w * w
            s -= 2.0
        # d/dt [A sin(ph)] with dA/dt = A s r (A ~ f^s, d ln f / dt = r)
        return A * math.sin(ph), A * (w * math.cos(ph) + s * r * math.sin(ph))
    return A * math.sin(ph), A * w * math.cos(ph)


@numba.njit(cache=True)
def _lu4(W, piv):
    n = 4
    for k in range(n):
        p = k
        m = abs(W[k, k])
        for i in range(k + 1, n):
            if abs(W[i, k]) > m:
                m = abs(W[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = W[k, j]
                W[k, j] = W[p, j]
                W[p, j] = tmp
        inv = 1.0 / W[k, k]
        for i in range(k + 1, n):
            W[i, k] *= inv
            for j in range(k + 1, n):
                W[i, j] -= W[i, k] * W[k, j]


@numba.njit(cache=True)
def _solve4(W, piv, b):
    n = 4
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        for j in range(i):
            b[i] -= W[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= W[i, j] * b[j]
        b[i] /= W[i, i]


@numba.njit(cache=True)
def _f(t, y, P, closed, mode, E, out):
    zh, zhd = excitation(t, E)
    rhs_kernel(y, zh, zhd, P, closed, mode, out)


@numba.njit(cache=True)
def _rosenbrock_step(t, y, h, F0, J, P, closed, mode, E, k1, k2, k3, ynew, F1, F2, W, piv,
                     Tv, tmp):
    """One ode23s step from ``(t, y)``; fills k1, k2, ynew, F2; returns the error vector in k3."""
    # dF/dt through the base motion only: d/dz_H of Eq. (22)'s right-hand side
    zh, zhd = excitation(t, E)
    Tv[0] = 0.0
    Tv[1] = 0.0
    Tv[2] = 0.5 * P[I_KS] / P[I_M] * zhd
    Tv[3] = -0.5 * P[I_KS] * P[I_R0] / P[I_MR] * zhd
    hd = h * _D
    for i in range(4):
        for j in range(4):
            W[i, j] = -hd * J[i, j]
        W[i, i] += 1.0
    _lu4(W, piv)
    for i in range(4):
        k1[i] = F0[i] + hd * Tv[i]
    _solve4(W, piv, k1)
    for i in range(4):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _f(t + 0.5 * h, tmp, P, closed, mode, E, F1)
    for i in range(4):
        k2[i] = F1[i] - k1[i]
    _solve4(W, piv, k2)
    for i in range(4):
        k2[i] += k1[i]
        ynew[i] = y[i] + h * k2[i]
    _f(t + h, ynew, P, closed, mode, E, F2)
    for i in range(4):
        k3[i] = F2[i] - _E32 * (k2[i] - F1[i]) - 2.0 * (k1[i] - F0[i]) + hd * Tv[i]
    _solve4(W, piv, k3)
    for i in range(4):
        k3[i] = h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i])


@numba.njit(cache=True)
def _dense(y, h, k1, k2, theta, out):
    """ode23s dense output at ``t + theta h``."""
    a = theta * (1.0 - theta) / (1.0 - 2.0 * _D)
    b = theta * (theta - 2.0 * _D) / (1.0 - 2.0 * _D)
    for i in range(4):
        out[i] = y[i] + h * (a * k1[i] + b * k2[i])


@numba.njit(cache=True)
def integrate(P, mode, E, t0, y0, closed0, t_end, period, rtol, atol, h0, sample_t0,
              sample_dt, samples, poincare, max_steps, max_switches):
    """Integrate Eq. (22) from ``t0`` to ``t_end`` (compiled core).

    Step ends land on every ``t0 + j period`` (the states there go to
    ``poincare``) and on every contact switch. ``samples`` (n, 4) receives the
    state at ``sample_t0 + i sample_dt`` by dense output (``sample_dt <= 0``: none).

    Returns ``(status, t, y, closed, h, steps, switches, n_poincare)``.
    """
    y = y0.copy()
    t = t0
    closed = closed0
    h = h0
    F0 = np.empty(4)
    F1 = np.empty(4)
    F2 = np.empty(4)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    ynew = np.empty(4)
    tmp = np.empty(4)
    Tv = np.empty(4)
    W = np.empty((4, 4))
    J = np.empty((4, 4))
    piv = np.empty(4, np.int64)
    sc = np.empty(4)
    ns = samples.shape[0]
    isamp = 0
    if sample_dt > 0.0:
        while isamp < ns and sample_t0 + isamp * sample_dt < t0 - 1e-12 * period:
            isamp += 1
    else:
        isamp = ns
    npc = 0
    jb = 1
    steps = 0
    switches = 0
    # divergence: displacements beyond 1e3 times the excitation (or the initial state)
    big = 1e3 * max(E[1], abs(y0[0]), abs(y0[1]), 1e-9)
    hmin = 1e-14 * period
    _f(t, y, P, closed, mode, E, F0)
    jacobian_kernel(y, P, closed, mode, J)
    while t < t_end - 1e-13 * period:
        if steps >= max_steps:
            return MAX_STEPS, t, y, closed, h, steps, switches, npc
        t_b = t0 + jb * period
        if t_b > t_end:
            t_b = t_end
        hit = False
        if t + h >= t_b - 1e-12 * period:
            h = t_b - t
            hit = True
        _rosenbrock_step(t, y, h, F0, J, P, closed, mode, E, k1, k2, k3, ynew, F1, F2, W,
                         piv, Tv, tmp)
        steps += 1
        for i in range(4):
            sc[i] = atol * (1.0 if i < 2 else 1.0 / period) + rtol * max(abs(y[i]),
                                                                         abs(ynew[i]))
        err = 0.0
        for i in range(4):
            e = abs(k3[i]) / sc[i]
            if e > err:
                err = e
        if not (err == err):  # NaN
            err = 1e10
        if err > 1.0:
            h = h * max(0.2, 0.8 * err ** (-1.0 / 3.0))
            if h < hmin:
                return STEP_UNDERFLOW, t, y, closed, h, steps, switches, npc
            continue
        # contact switch inside the step? (closed: z_r <= 0; open: z_r > 0)
        cross = (closed and ynew[1] > 0.0) or ((not closed) and ynew[1] < 0.0)
        hs = h
        if cross:
            # Illinois on the step length for z_r(t + hs) = 0
            ha, ga = 0.0, y[1]
            hb, gb = h, ynew[1]
            side = 0
            for _it in range(60):
                hs = hb - gb * (hb - ha) / (gb - ga)
                if hs <= ha or hs >= hb:
                    hs = 0.5 * (ha + hb)
                _rosenbrock_step(t, y, hs, F0, J, P, closed, mode, E, k1, k2, k3, ynew, F1,
                                 F2, W, piv, Tv, tmp)
                g = ynew[1]
                if abs(g) <= 1e-15 * max(E[1], 1e-12) or (hb - ha) < 1e-13 * period:
                    break
                if (g > 0.0) == (gb > 0.0):
                    hb, gb = hs, g
                    if side == -1:
                        ga *= 0.5
                    side = -1
                else:
                    ha, ga = hs, g
                    if side == 1:
                        gb *= 0.5
                    side = 1
            hit = False
        # samples inside (t, t + hs]
        while isamp < ns and sample_t0 + isamp * sample_dt <= t + hs + 1e-12 * period:
            theta = (sample_t0 + isamp * sample_dt - t) / hs
            if theta < 0.0:
                theta = 0.0
            _dense(y, hs, k1, k2, theta, tmp)
            for i in range(4):
                samples[isamp, i] = tmp[i]
            isamp += 1
        t = t + hs
        for i in range(4):
            y[i] = ynew[i]
        if not (abs(y[0]) < big and abs(y[1]) < big):
            return DIVERGED, t, y, closed, h, steps, switches, npc
        if cross:
            y[1] = 0.0
            closed = not closed
            switches += 1
            if switches > max_switches:
                return MAX_SWITCHES, t, y, closed, h, steps, switches, npc
            _f(t, y, P, closed, mode, E, F0)
        else:
            for i in range(4):
                F0[i] = F2[i]
        if hit:
            t = t_b
            if npc < poincare.shape[0] and t_b <= t0 + jb * period + 1e-9 * period:
                for i in range(4):
                    poincare[npc, i] = y[i]
                npc += 1
            jb += 1
        jacobian_kernel(y, P, closed, mode, J)
        if not cross:
            h = hs * min(5.0, max(0.2, 0.8 * max(err, 1e-12) ** (-1.0 / 3.0)))
        if h < hmin:
            h = hmin
    return OK, t, y, closed, h, steps, switches, npc


# --- Python-level drivers --------------------------------------------------------

def harmonic_excitation(Z_H: float, frequency_hz: float, phase: float = 0.0) -> np.ndarray:
    """Excitation descriptor of ``z_H = Z_H sin(2 pi f t + phase)``."""
    return np.array([EXC_HARMONIC, Z_H, 2.0 * math.pi * frequency_hz, phase, 0.0, 0.0])


def warm_up(system: DynamicSystem, frequency_hz: float) -> None:
    """Compile the integrator (one period from rest), e.g. before forking worker processes.

    Forked workers inherit the compiled code; without this each of them compiles it
    again on a cold cache, at the same time.
    """
    Integrator(system, frequency_hz, system.static_state(), dict(DEFAULTS)).run(1)


class Integrator:
    """Stateful wrapper: integrate Eq. (22) period by period at one frequency."""

    def __init__(self, system: DynamicSystem, frequency_hz: float, x0, settings: dict,
                 mode: int = 0):
        self.system = system
        self.f = float(frequency_hz)
        self.period = 1.0 / self.f
        self.E = harmonic_excitation(system.params.Z_H, self.f)
        self.s = settings
        self.mode = mode
        self.y = np.array(x0, dtype=float)
        self.closed = bool(self.y[1] <= 0.0)
        self.t = 0.0
        self.h = self.period / 200.0
        self.steps = 0
        self.switches = 0
        self.periods = 0

    def run(self, n_periods: int, samples: np.ndarray | None = None,
            max_steps: int | None = None):
        """Integrate ``n_periods``; return the status and the period-end states, shape (n, 4).

        ``max_steps`` caps the steps of this call below the per-period bound
        (a budget); the status is then ``MAX_STEPS`` when it runs out.
        """
        poincare = np.empty((n_periods, 4))
        smp = samples if samples is not None else np.empty((0, 4))
        dt = self.period / self.s["samples_per_period"] if samples is not None else 0.0
        cap = 200_000 * n_periods
        if max_steps is not None:
            cap = max(min(cap, int(max_steps)), 0)
        st, t, y, closed, h, steps, sw, npc = integrate(
            self.system.P, self.mode, self.E, self.t, self.y, self.closed,
            self.t + n_periods * self.period, self.period, self.s["rtol"],
            self.s["atol"] * self.system.params.Z_H, self.h, self.t, dt, smp, poincare,
            cap, self.s["max_switches_per_period"] * n_periods)
        self.t, self.y, self.closed, self.h = t, y, closed, h
        self.steps += steps
        self.switches += sw
        self.periods += npc
        return st, poincare[:npc]


def check_time_settings(settings: dict | None) -> dict:
    """:data:`DEFAULTS` updated by ``settings``, each key known and each value in range.

    Raises :class:`~clampband.errors.InputError` (one line) on an unknown key
    (naming the valid ones) or a bad value.
    """
    if settings is None:
        return dict(DEFAULTS)
    return check_settings("time solver", settings, SETTINGS, DEFAULTS)


def _check_x0(x0, system) -> np.ndarray:
    if x0 is None:
        return system.static_state()
    try:
        x = None if isinstance(x0, str | bytes) else np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        x = None
    if x is None or x.shape != (4,):
        raise V.InputError(f"x0 = {x0!r}: expected 4 numbers (z, z_r, dz/dt, dz_r/dt) "
                           "or None (rest)")
    return x  # not finite: integrated, and reported as DIVERGED (a carried failed state)


_TRY = "try --method exact, a larger eps, or raise"


def budget_message(frequency_hz: float, what: str, s: dict, steps: int, periods: int,
                   elapsed: float) -> str:
    """One line: where the budget ran out, what ran out (with the numbers), what to try."""
    if what == "steps":
        used = (f"step budget of {s['max_steps']} integrator steps (setting max_steps) used up "
                f"in {elapsed:.3g} s")
        hint = f"{_TRY} max_steps"
    else:
        used = (f"wall-clock budget of {s['max_wall_s']:g} s (setting max_wall_s, --budget) "
                f"used up after {elapsed:.3g} s and {steps} steps")
        hint = f"{_TRY} --budget (max_wall_s)"
    return (f"computation budget exhausted at {frequency_hz:g} Hz: {used}, {periods} "
            f"excitation periods simulated; {hint}")


def _last_state(y) -> np.ndarray:
    y = np.asarray(y, float)
    return y.copy() if np.all(np.isfinite(y)) else np.empty(0)


def _return_map_period(history: np.ndarray, scale: np.ndarray, kmax: int, tol: float):
    """Smallest ``k`` whose ``k``-period return map has converged, else 0.

    The distance to the fixed point of the ``k``-map is estimated from
    successive differences ``d_n = |x_n - x_{n-k}|`` and their contraction
    ``rho = d_n / d_{n-k}``: ``err ~ d_n rho / (1 - rho)``. A slowly rotating
    transient can make ``x_n - x_{n-k}`` small for some ``k > 1`` before the
    period-1 differences are; so once some ``k`` passes, a divisor ``k'`` of it
    whose differences are within ``20 tol`` is preferred (a genuine
    subharmonic has ``|x_n - x_{n-k'}|`` of the order of its amplitude).
    """
    n = len(history) - 1

    def diff(k, m):
        return np.max(np.abs(history[m] - history[m - k]) / scale)

    for k in range(1, kmax + 1):
        if n < 2 * k:
            break
        d1 = max(diff(k, n - j) for j in range(k))
        if d1 > tol:
            continue
        d0 = diff(k, n - k)
        rho = diff(k, n) / d0 if d0 > 0 else 0.0
        err = d1 * rho / (1.0 - rho) if rho < 0.95 else d1 * 20.0
        if err <= tol:
            for kd in range(1, k):
                if k % kd == 0 and diff(kd, n) <= 20.0 * tol:
                    return kd
            return k
    return 0


def steady_state(system: DynamicSystem, frequency_hz: float, x0=None,
                 settings: dict | None = None) -> SteadyState:
    """``TimeIntegrationSolver(system, **settings).solve(frequency_hz, x0)``."""
    return TimeIntegrationSolver(system, **(settings or {})).solve(frequency_hz, x0)


@register
class TimeIntegrationSolver(SteadyStateSolver):
    """Steady state of Eq. (22) by time integration of the smoothed law and the return map.

    Options (:data:`DEFAULTS`, kinds and ranges in :data:`SETTINGS`): ``rtol``
    and ``atol`` (relative to ``Z_H``; velocities to ``Z_H f``) of the integrator;
    ``tol`` of the return map (relative to ``Z_H``, and ``Z_H w`` for
    velocities); ``kmax``; ``min_periods``, ``max_periods``; ``chunk`` (periods
    between return-map checks); ``samples_per_period``;
    ``max_switches_per_period``; ``mode`` (friction law: 0 arc tangent, 1 sign);
    the budget of one :meth:`solve`: ``max_steps`` (integrator steps in all) and
    ``max_wall_s`` (wall-clock seconds, checked between chunks; a first-run
    compilation of the kernels is not counted).

    :meth:`solve` returns a :class:`SteadyState`. Periodic: one response period.
    Not periodic within ``max_periods``: status NOT_PERIODIC, ``period_multiple``
    0, and ``t``/``x`` the last ``kmax`` periods of the trajectory as a diagnostic
    time history (not a steady state). Budget exhausted (status BUDGET_EXHAUSTED)
    or another failure: ``period_multiple`` 0, empty ``t``/``x``, ``x0`` the last
    finite state (or empty), the reason in ``message``.
    """

    name = "time"
    label = "time solver"
    OPTIONS = SETTINGS
    DEFAULTS = DEFAULTS
    finds_period_multiple = True
    simulates = True

    def solve(self, frequency_hz: float, x0=None) -> SteadyState:
        """The steady state at ``frequency_hz`` (Hz) from ``x0`` (phase 0; default rest)."""
        return _steady_state(self.system, frequency_hz, x0, self.options)

    def simulate(self, schedule, x0=None, samples_per_period: int = 64):
        """Time history under ``(frequency_hz, duration_s)`` steps (see the base)."""
        t, x, f = simulate(self.system, schedule, x0, samples_per_period, self.options)
        return t, x, f, None

    def warm_up(self, frequency_hz: float) -> None:
        """Compile the integrator (before forking workers: they inherit it)."""
        warm_up(self.system, frequency_hz)


def _steady_state(system: DynamicSystem, frequency_hz: float, x0, s: dict) -> SteadyState:
    """:meth:`TimeIntegrationSolver.solve` with the checked options ``s``."""
    frequency_hz = V.frequency("frequency_hz", frequency_hz)
    x0 = _check_x0(x0, system)
    t_start = time.perf_counter()
    integ = Integrator(system, frequency_hz, x0, s, s["mode"])
    ZH = system.params.Z_H
    w = 2.0 * math.pi * frequency_hz
    scale = np.array([ZH, ZH, ZH * w, ZH * w])
    history = [x0.copy()]
    k = 0
    status = OK
    budget = ""
    max_steps, max_wall = s["max_steps"], s["max_wall_s"]
    compiled = bool(integrate.signatures)  # else the first chunk compiles: not counted
    while integ.periods < s["max_periods"]:
        # budget checks between chunks (a chunk of 8 periods: ~0.1 s at baseline)
        if time.perf_counter() - t_start > max_wall:
            budget = "seconds"
            break
        st, pc = integ.run(s["chunk"], max_steps=max_steps - integ.steps)
        if not compiled:
            t_start, compiled = time.perf_counter(), True
        history.extend(pc)
        if st != OK:
            if st == MAX_STEPS and integ.steps >= max_steps:
                budget = "steps"
            status = st
            break
        if integ.periods >= s["min_periods"]:
            k = _return_map_period(np.array(history[-(2 * s["kmax"] + 1):]), scale, s["kmax"],
                                   s["tol"])
            if k:
                break
    transient = integ.t
    base = dict(frequency_hz=frequency_hz, transient_time=transient,
                extra={"steps": integ.steps, "switches": integ.switches})

    def failed(st_, start):
        if budget:
            elapsed = time.perf_counter() - t_start
            base["extra"]["wall_s"] = elapsed
            return SteadyState(period_multiple=0, t=np.empty(0), x=np.empty((0, 4)),
                               x0=_last_state(start), status=Status.BUDGET_EXHAUSTED,
                               message=budget_message(frequency_hz, budget, s, integ.steps,
                                                      integ.periods, elapsed),
                               periods_used=integ.periods, **base)
        return SteadyState(period_multiple=0, t=np.empty(0), x=np.empty((0, 4)),
                           x0=_last_state(start), status=_STATUS[st_],
                           message=_MESSAGES[st_], periods_used=integ.periods, **base)

    if status != OK or budget:
        return failed(status, integ.y)
    periodic = bool(k)
    if not periodic:
        # still sample kmax periods: a diagnostic time history, not a steady state
        k = s["kmax"]
    start = integ.y.copy()
    n = s["samples_per_period"] * k
    samples = np.empty((n, 4))
    st, _ = integ.run(k, samples, max_steps=max_steps - integ.steps)
    if st != OK:
        if st == MAX_STEPS and integ.steps >= max_steps:
            budget = "steps"
        return failed(st, start)
    t = np.arange(n) * (integ.period / s["samples_per_period"])
    base["extra"] = {"steps": integ.steps, "switches": integ.switches,
                     "switches_per_period": integ.switches / max(integ.periods, 1)}
    if not periodic:
        return SteadyState(period_multiple=0, t=t, x=samples, x0=start,
                           status=Status.NOT_PERIODIC,
                           message=f"no k <= {s['kmax']} within {integ.periods - k} periods "
                                   "(quasi-periodic or chaotic?); the samples are the last "
                                   f"{k} periods of the trajectory, not a steady state",
                           periods_used=integ.periods, **base)
    return SteadyState(period_multiple=k, t=t, x=samples, x0=start, periods_used=integ.periods,
                       **base)


#: periods integrated per compiled call of :func:`simulate` (wall budget checked between)
SIMULATE_CHUNK_PERIODS = 256


def simulate(system: DynamicSystem, schedule, x0=None, samples_per_period: int = 64,
             settings: dict | None = None, mode: int | None = None):
    """Time history under a piecewise-constant frequency schedule (phase continuous).

    ``schedule`` is a list of ``(frequency_hz, duration_s)``. Returns
    ``(t, x, f)``: sample times, states, and the excitation frequency at each sample.
    ``settings`` as for :func:`steady_state` (``rtol``, ``atol``,
    ``max_switches_per_period``, ``mode`` and the budget ``max_steps``,
    ``max_wall_s`` of the whole call are used); ``mode`` overrides ``settings["mode"]``.

    Raises
    ------
    SolverError
        On divergence, too many switches, or an exhausted budget (the message
        names the frequency, what ran out and what to try).
    """
    s = check_time_settings(settings)
    if mode is not None:
        s["mode"] = V.integer("mode", mode, 0, 1)
    spp = V.integer("samples_per_period", samples_per_period, 1, 10**6)
    y = _check_x0(x0, system)
    if isinstance(schedule, str | bytes) or not hasattr(schedule, "__iter__"):
        raise V.InputError(f"schedule = {schedule!r}: expected (frequency_hz, duration_s) pairs")
    schedule = list(schedule)
    if not schedule:
        raise V.InputError("schedule: the list of (frequency_hz, duration_s) pairs is empty")
    for entry in schedule:
        if len(entry) != 2 or not (V.is_number(entry[0]) and V.is_number(entry[1])
                                   and entry[0] > 0 and entry[1] > 0
                                   and math.isfinite(entry[0]) and math.isfinite(entry[1])):
            raise V.InputError(f"schedule entry {entry!r}: expected (f > 0 Hz, duration > 0 s)")
    t_start = time.perf_counter()
    compiled = bool(integrate.signatures)  # else the first call compiles: not counted
    closed = bool(y[1] <= 0.0)
    t0, phase, h = 0.0, 0.0, None
    steps = periods = 0
    ts, xs, fs = [], [], []
    for f, dur in schedule:
        f, dur = float(f), float(dur)
        period = 1.0 / f
        E = harmonic_excitation(system.params.Z_H, f, phase - 2 * math.pi * f * t0)
        dt = period / spp
        n = int(round(dur / dt))
        smp = np.empty((n, 4))
        t_seg_end = t0 + dur
        # whole chunks of periods, then the rest: the wall budget is checked between them
        ta = t0
        while True:
            if time.perf_counter() - t_start > s["max_wall_s"]:
                raise SolverError(budget_message(f, "seconds", s, steps, periods,
                                                 time.perf_counter() - t_start),
                                  Status.BUDGET_EXHAUSTED)
            tb = ta + SIMULATE_CHUNK_PERIODS * period
            last = tb >= t_seg_end - 1e-9 * period
            if last:
                tb = t_seg_end
            npc = int((tb - ta) * f) + 2
            cap = min(200_000 * npc, s["max_steps"] - steps)
            st, t, y, closed, h, nst, _sw, done = integrate(
                system.P, s["mode"], E, ta, y, closed, tb, period, s["rtol"],
                s["atol"] * system.params.Z_H, h or period / 200, t0, dt, smp,
                np.empty((npc, 4)), max(cap, 0), s["max_switches_per_period"] * npc)
            steps += nst
            periods += done
            if not compiled:
                t_start, compiled = time.perf_counter(), True
            if st == MAX_STEPS and steps >= s["max_steps"]:
                raise SolverError(budget_message(f, "steps", s, steps, periods,
                                                 time.perf_counter() - t_start),
                                  Status.BUDGET_EXHAUSTED)
            if st != OK:
                raise SolverError(f"at {f:g} Hz, t = {t:.4g} s: {_MESSAGES[st]}", _STATUS[st])
            if last:
                break
            ta = tb
        ts.append(t0 + np.arange(n) * dt)
        xs.append(smp)
        fs.append(np.full(n, f))
        phase += 2 * math.pi * f * dur
        t0 = t0 + dur
    return np.concatenate(ts), np.concatenate(xs), np.concatenate(fs)
