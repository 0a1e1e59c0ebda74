"""Exact piecewise-linear solver of Eq. (22) with set-valued Coulomb friction (``"exact"``).

With the exact sign law of Eq. (16) the joint model Eq. (22) is linear in
each of four contact states (see :mod:`clampband.solvers._exact_kernels`):

* **C** closed, ``z_r <= 0``: ``k_p`` of Eq. (15) active, ``c_r`` closed
  (Eq. (21)), ``f_v = (p_s/2) cot(alpha)`` (no friction, Eq. (16)).
* **U** open and opening, ``z_r > 0, z_r' > 0``: ``f_v = f_vu``, Eq. (18)
  with ``sgn = +1``; ``k_p = 0``; ``c_r`` open.
* **D** open and closing, ``z_r > 0, z_r' < 0``: ``f_v = f_vd`` (``sgn = -1``).
* **S** open and stuck, ``z_r > 0, z_r' = 0``: ``z_r`` frozen; the payload
  is 1-DOF, ``m z'' + c z' + k_s/2 z = k_s/2 z_H + k_s z_r``; the wedge force
  that holds the flange is
  ``f_req = [k_s r0/2 (z - z_H) - (k_r + k_s r0) z_r + F_w] / (R1 - R_f0)``
  and stick holds while ``f_vd <= f_req <= f_vu``.

Transitions: C -> U when ``z_r`` crosses 0 upward; D -> C when it crosses 0
downward; U or D -> S when ``z_r'`` reaches 0 with ``f_req`` inside
``[f_vd, f_vu]``, else to the opposite slip state; S -> U when
``f_req > f_vu``, S -> D when ``f_req < f_vd``. This is the Filippov solution
of the paper's law with the finite flange inertia ``m_r``, and the
``eps -> 0`` limit of the arctan-smoothed law of the time integrator.

The ERRATA's set-valued reading at ``z_r = 0`` (rings touching, friction
stuck, ``f_v`` between ``f_vc`` and ``f_vu``) appears here as a stick phase
at a tiny opening ``z_r = delta > 0``: when the closed flange reaches
``z_r = 0`` the wedge force jumps from ``f_vc`` to ``f_vu``, the light flange
(``m_r`` ~ 0.018 kg) stops within some 10 microseconds, and sticks with
``f_req`` between the slip limits. At baseline ``delta`` is of order
picometres to nanometres (measured in ``tests/test_exact_core.py`` and
reported in ``extra["stick_zr_min"]``).

Inside a state the solution is closed form (modal homogeneous part plus
constant and harmonic particular parts); switching times are found from the
closed form by steps that provably never skip a crossing (bounds on the
modal envelopes) and Newton refinement; grazing and chatter are detected
and reported. Periodic orbits are found by Newton shooting on the ``k T``
return map whose Jacobian, the monodromy matrix, is the product of the
state-transition matrices of the segments and the saltation matrices of
the switches; its eigenvalues are the Floquet multipliers.

Implementation: the per-point pipeline (settle, return-map guess of ``k``,
Newton with the monodromy matrix, Floquet multipliers, sampling, the lower
period check and the failure sampling) runs compiled in one call,
:func:`clampband.solvers._exact_kernels.steady_point`; this module checks the
input, and turns the kernel's outcome codes into a :class:`SteadyState` and its
messages. ``_map``, ``_newton``, ``_sample`` are thin wrappers of the same
kernels, for the steps outside the pipeline: the flip search, the shooting of a
given orbit (:meth:`ExactSolver.shoot`) and the naming of a response that is not
periodic.

Semantics of :func:`steady_state` are those of a stepped-sine test: from
``x0`` the exact trajectory is integrated for ``settle_periods`` periods, the
period multiple is guessed from the return map of that trajectory, and
Newton is started from the trajectory's last state; only a stable orbit is
accepted (an unstable one sends the trajectory on for ``retry_periods``
more periods before shooting again).

Settings (defaults in :data:`DEFAULTS`)
---------------------------------------
kmax : 4
    Largest period multiple tried.
newton_tol : 1e-9
    Convergence of shooting, in the scaled max-norm of ``P^k(x0) - x0``
    (each component scaled by its largest magnitude over the trajectory).
max_newton : 30
    Newton iterations per shooting attempt.
max_switches_per_period : 2000
    Bound on contact/friction switches per excitation period; more is treated
    as Zeno-like accumulation (chatter) and ends the point with
    :attr:`Status.TOO_MANY_SWITCHES`.
samples_per_period : 256
    Output samples per excitation period.
settle_periods : 2
    Periods of exact integration before the first shooting (>= 1).
detect_tol : 1e-2
    If no ``k`` returns within this scaled distance after ``settle_periods``,
    the trajectory is followed to ``2 kmax`` periods before the period
    multiple is guessed from the return map.
retry_periods : 30
    Further periods integrated after a failed or unstable shooting (>= 1).
max_retries : 3
    Number of such retries before the point is flagged.
t_tol : 1e-13
    Switching-time tolerance (s).
h_floor : 1e-9
    Smallest bounded step (s); below it a probe step is taken (grazing).
max_steps_per_period : 200000
    Bounded steps per excitation period (persistent grazing ends the point
    with :attr:`Status.NO_CONVERGENCE`).
max_steps : 2e7
    Budget of one call: bounded steps in all (a baseline point takes at most
    ~1e5); when it runs out the point ends with :attr:`Status.BUDGET_EXHAUSTED`.
    There is no wall-clock budget here: the compiled pipeline is bounded by the
    step budget, ``max_retries`` and ``max_newton``.
flip_search : True
    When no stable orbit is found, look for the stable period-2k orbit beside
    an unstable period-k orbit that lost stability by a flip (multiplier below
    -1, just past a period doubling), which the trajectory leaves too slowly to
    be settled; see :func:`_flip_orbit`.
classify : True
    When still no stable orbit is found, follow the trajectory further and name the
    response by its evidence (:mod:`clampband.solvers.nonperiodic`): quasi-periodic,
    or still transient, each a :class:`Status` that is not a failure.

Unknown keys and values out of range are refused (:class:`~clampband.errors.InputError`).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .. import validation as V
from ..dynamics import I_ZH, DynamicSystem
from . import _exact_kernels as K
from ._exact_shared import (  # noqa: F401  (KernelError and classified are used by others)
    _ERR_STATUS,
    FLIP_PUSHES,
    FLIP_STEP_BUDGET,
    KernelError,
    _err_message,
    _kernel_error,
    _point_args,
    classified,
    repeat_tolerance,
)
from .base import (
    InputError,
    Status,
    SteadyState,
    SteadyStateSolver,
    carried_state,
    check_settings,
    register,
    resolve_problem,
)
from .blas import OneBlasThread

#: total bounded steps of one call (a baseline sweep point takes at most ~1e5: measured
#: over 20-600 Hz; the per-period bound max_steps_per_period stays the grazing guard)
MAX_STEPS_DEFAULT = 20_000_000

DEFAULTS = dict(kmax=4, newton_tol=1e-9, max_newton=30, max_switches_per_period=2000,
                samples_per_period=256, settle_periods=2, detect_tol=1e-2, retry_periods=30,
                max_retries=3,
                t_tol=1e-13, h_floor=1e-9, max_steps_per_period=200_000,
                max_steps=MAX_STEPS_DEFAULT, flip_search=True, classify=True)

#: kinds and open ranges of the settings (checked by :func:`check_exact_settings`)
SETTINGS = dict(kmax=("int", 1, 64), newton_tol=("float", 0.0, 1.0),
                max_newton=("int", 1, 10**4), max_switches_per_period=("int", 1, 10**9),
                samples_per_period=("int", 2, 10**6), settle_periods=("int", 1, 10**6),
                detect_tol=("float", 0.0, None), retry_periods=("int", 1, 10**6),
                max_retries=("int", 0, 10**4), t_tol=("float", 0.0, 1.0),
                h_floor=("float", 0.0, 1.0), max_steps_per_period=("int", 1, 10**12),
                max_steps=("int", 1, 10**15), flip_search=("bool",), classify=("bool",))

__all__ = ["DEFAULTS", "ExactModel", "periodic_map", "simulate", "steady_state",
           "ExactSolver", "STATE_NAMES"]

STATE_NAMES = K.STATE_NAMES



def check_exact_settings(settings: dict | None) -> dict:
    """:data:`DEFAULTS` updated by ``settings``, each key known and each value in range.

    Raises :class:`~clampband.errors.InputError` (one line) on an unknown key
    (naming the valid ones, e.g. the time solver's ``rtol``) or a bad value.
    """
    if settings is None:
        return dict(DEFAULTS)
    return check_settings("exact solver", settings, SETTINGS, DEFAULTS)


class ExactModel:
    """Per-system data of the exact solver (modal decompositions, functionals).

    Built once per :class:`DynamicSystem` (cached on its coefficient array).
    ``D`` is the :class:`~clampband.solvers._exact_kernels.SysData` handed to
    the compiled kernels as one argument.
    """

    _cache: dict = {}

    def __init__(self, system: DynamicSystem):
        self.system = system
        self.sd = K.build_system_data(system)
        self.rest = np.asarray(system.static_state(), float)  # derive() is slow: once
        self.D = K.pack_system(self.sd, abs(float(self.rest[1])))

    @classmethod
    def of(cls, system: DynamicSystem) -> ExactModel:
        """The model of ``system``, from the cache when one of the same coefficients was
        built. The modal data do not depend on the base amplitude ``Z_H`` (it enters the
        forcing, and the scales, by ``ZH`` alone): a model of another amplitude is the
        cached one with its ``ZH`` replaced (a stepped sine at constant acceleration has
        a new ``Z_H`` at every frequency)."""
        P0 = system.P.copy()
        P0[I_ZH] = 0.0
        key = P0.tobytes()
        m = cls._cache.get(key)
        if m is None:
            if len(cls._cache) > 64:
                cls._cache.clear()
            m = cls._cache[key] = cls(system)
        return m if m.sd["ZH"] == system.P[I_ZH] else m._at_amplitude(system)

    def _at_amplitude(self, system: DynamicSystem) -> ExactModel:
        """This model for ``system``, which differs from its own only in ``Z_H``."""
        m = object.__new__(type(self))
        zh = float(system.P[I_ZH])
        m.system = system
        m.sd = {**self.sd, "ZH": zh, "P": system.P}
        m.rest = self.rest
        m.D = self.D._replace(ZH=zh)
        return m

    def freq(self, f_hz: float):
        """:class:`~clampband.solvers._exact_kernels.FreqData` (``fd[0]`` is omega)."""
        return K.freq_data(self.D, 2.0 * math.pi * f_hz)

    def classify(self, x, t, omega):
        sd = self.sd
        return int(K.classify(np.asarray(x, float), t, omega, sd["ZH"], sd["lf"], sd["FR"]))

    def advance(self, st, x, t, t_stop, fd, want_phi, phi, ts, xs, codes, stats, s,
                n_periods, dt_s=0.0):
        """One call of the compiled integrator (``x``, ``phi``, ``stats`` updated in place).

        ``dt_s > 0``: the samples ``ts`` are uniformly spaced by ``dt_s``
        (evaluated by recurrence inside a segment).
        """
        n = max(n_periods, 1)
        st, j, err, t_reached = K.advance(
            self.D, fd, st, x, t, t_stop, want_phi, phi, ts, 0, float(dt_s), xs, codes, stats,
            int(s["max_switches_per_period"] * n), float(s["t_tol"]), float(s["h_floor"]),
            int(stats[K.S_STEPS] + s["max_steps_per_period"] * n))
        if err != K.OK:
            raise KernelError(_err_message(err, s, t, t_stop, t_reached), _ERR_STATUS[err])
        self.t_reached = t_reached
        return st, j

    def periods(self, st, x, n, T, fd, stats, s, t0=0.0):
        """Advance ``n`` periods from phase 0; return (state, starts[n+1, 4])."""
        starts = np.empty((n + 1, 4))
        st, done, err = K.advance_periods(
            self.D, fd, st, x, t0, n, T, starts, stats, int(s["max_switches_per_period"]),
            float(s["t_tol"]), float(s["h_floor"]),
            int(stats[K.S_STEPS] + s["max_steps_per_period"] * max(n, 1)))
        if err != K.OK:
            raise KernelError(_err_message(err, s, t0 + done * T, t0 + (done + 1) * T),
                              _ERR_STATUS[err])
        return int(st), starts


def _limits(s):
    """Integration limits of the settings, typed for the kernels."""
    return (int(s["max_switches_per_period"]), float(s["t_tol"]), float(s["h_floor"]),
            int(s["max_steps_per_period"]))


def _map(model: ExactModel, x0, k, fd, T, s, stats=None):
    """``(P^k(x0), monodromy)`` of the compiled ``map_k``."""
    if stats is None:
        stats = _new_stats()
    xe = np.empty(4)
    phi = np.empty((4, 4))
    err = np.full(4, np.nan)
    code = K.map_k(model.D, fd, np.array(x0, dtype=float), int(k), float(T), stats,
                   *_limits(s), xe, phi, err)
    if code != K.OK:
        raise _kernel_error(err, s)
    return xe, phi


def _new_stats(max_steps=None):
    st = np.zeros(K.N_STATS)
    st[K.S_MINTRANS] = np.inf
    st[K.S_BUDGET] = np.inf if max_steps is None else float(max_steps)
    return st


def periodic_map(system: DynamicSystem, frequency_hz: float, x0: np.ndarray, k: int,
                 settings: dict | None = None):
    """The exact ``k T`` return map from phase 0 and its Jacobian.

    Parameters
    ----------
    system : DynamicSystem
        Eq. (22) coefficients.
    frequency_hz : float
        Excitation frequency ``f``; ``T = 1/f``; ``z_H = Z_H sin(2 pi f t)``.
    x0 : array (4,)
        State ``(z, z_r, z', z_r')`` at phase 0 (``t = 0``). Its contact state
        is classified by the rule of this module (``z_r' = 0`` with
        ``z_r > 0`` and ``f_req`` inside the slip limits is stick).
    k : int
        Number of excitation periods.
    settings : dict, optional
        Solver settings (see module docstring); ``t_tol``, ``h_floor``,
        ``max_switches_per_period`` are used.

    Returns
    -------
    x_end : ndarray (4,)
        State at ``t = k T``.
    monodromy : ndarray (4, 4)
        ``d x_end / d x0``: product of the segments' state-transition
        matrices ``Re(V e^{Lambda tau} V^-1)`` and the saltation matrices
        ``I + (f+ - f-) n^T / (n . f-)`` of every switch. Entering stick
        zeroes the ``z_r'`` perturbation (rank drop: multipliers 0).

    Raises
    ------
    KernelError
        With a :class:`Status` (too many switches, non-finite state).

    Examples
    --------
    >>> from clampband import JointParameters
    >>> from clampband.dynamics import DynamicSystem
    >>> sys_ = DynamicSystem.from_params(JointParameters(), excitation=1e-9)
    >>> x, M = periodic_map(sys_, 100.0, sys_.static_state(), 1)
    >>> M.shape
    (4, 4)
    """
    s = check_exact_settings(settings)
    model = ExactModel.of(system)
    fd = model.freq(float(frequency_hz))
    return _map(model, x0, int(k), fd, 1.0 / float(frequency_hz), s)


def simulate(system: DynamicSystem, frequency_hz, x0: np.ndarray | None, t_end: float,
             samples_per_period: int = 256, settings: dict | None = None):
    """Exact time history of Eq. (22) on a uniform grid.

    Parameters
    ----------
    system : DynamicSystem
    frequency_hz : float or sequence of (t_start, f_hz)
        A constant frequency, or a schedule of frequency steps (stepped sine,
        as in the jump test of Fig. 14): each pair starts a new frequency at
        ``t_start`` (the first must be 0); the excitation phase is kept
        continuous across a step.
    x0 : array (4,) or None
        Initial state at t = 0 (None: :meth:`DynamicSystem.static_state`).
    t_end : float
        End time (s).
    samples_per_period : int
        Output samples per period of the (first) excitation frequency.

    Returns
    -------
    t : ndarray (n,)
    x : ndarray (n, 4)
    state_codes : ndarray (n,) of int
        0 closed, 1 open-opening, 2 open-closing, 3 stick (:data:`STATE_NAMES`).
    """
    s = check_exact_settings(settings)
    model = ExactModel.of(system)
    if np.ndim(frequency_hz) == 0:
        schedule = [(0.0, float(frequency_hz))]
    else:
        schedule = [(float(a), float(b)) for a, b in frequency_hz]
        if not schedule or schedule[0][0] != 0.0:
            start = f"t = {schedule[0][0]:g} s" if schedule else "empty"
            raise InputError(f"frequency_hz schedule: {start}; allowed: (t, f) pairs from t = 0")
    f0 = schedule[0][1]
    dt = 1.0 / f0 / int(samples_per_period)
    n = int(math.floor(t_end / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    xs = np.empty((n, 4))
    codes = np.empty(n, np.int64)
    x = _check_x0(x0, model)
    stats = _new_stats(s["max_steps"])
    phi = np.eye(4)
    phase = 0.0
    j = 0
    for i, (ta, f) in enumerate(schedule):
        tb = schedule[i + 1][0] if i + 1 < len(schedule) else t_end
        tb = min(tb, t_end)
        if tb <= ta:
            continue
        # local time u with the excitation sin(w u): u0 continues the phase
        omega = 2.0 * math.pi * f
        u0 = phase / omega
        fd = model.freq(f)
        st = model.classify(x, u0, omega)
        sel = (t >= ta) & ((t < tb) if i + 1 < len(schedule) else (t <= tb))
        idx = np.nonzero(sel)[0]
        ts = t[idx] - ta + u0
        xo = np.empty((len(idx), 4))
        co = np.empty(len(idx), np.int64)
        nper = max(1, int(math.ceil((tb - ta) * f)))
        st, jj = model.advance(st, x, u0, u0 + (tb - ta), fd, False, phi, ts, xo, co, stats,
                               s, nper)
        xs[idx[:jj]] = xo[:jj]
        codes[idx[:jj]] = co[:jj]
        j += jj
        phase = (phase + omega * (tb - ta)) % (2.0 * math.pi)
    return t[:j], xs[:j], codes[:j]


def _scales(starts, model, omega):
    """Scale of each state component: its largest magnitude over ``starts``, floored."""
    return K.scales(model.D, np.ascontiguousarray(starts, dtype=float), float(omega))


def _newton(model, x, k, fd, T, s, scale, stats):
    """Newton shooting on ``P^k(x) - x`` (compiled: :func:`_exact_kernels.newton`).

    Returns ``(x, M, converged, iterations, residual)``. The return map is
    only piecewise smooth (a switch can appear or vanish under a
    correction), so a full step that raises the residual is halved up to
    four times. Once the residual is below ``sqrt(newton_tol)`` the last
    (quadratically convergent) step is taken without evaluating the map:
    the caller's sampling pass evaluates it, with the monodromy matrix, and
    checks the closure (``converged`` is then ``None``: to be verified).
    """
    xo = np.empty(4)
    M = np.empty((4, 4))
    err = np.full(4, np.nan)
    nw, its, res, code = K.newton(model.D, fd, np.array(x, dtype=float), int(k), float(T),
                                  np.asarray(scale, float), stats, float(s["newton_tol"]),
                                  int(s["max_newton"]), *_limits(s), xo, M, err)
    if code != K.OK:
        raise _kernel_error(err, s)
    conv = None if nw == K.NW_UNVERIFIED else bool(nw == K.NW_CONV)
    return xo, M, conv, int(its), float(res)


def _sample(model, x0, k, fd, T, s, stats, want_phi=False):
    """Uniform samples of ``k`` periods from phase 0: (t, x, codes, x_end, monodromy)."""
    err = np.full(4, np.nan)
    ts, xs, codes, x, phi, code = K.sample(model.D, fd, np.array(x0, dtype=float), int(k),
                                           float(T), int(s["samples_per_period"]), stats,
                                           bool(want_phi), *_limits(s), err)
    if code != K.OK:
        raise _kernel_error(err, s)
    return ts, xs, codes, x, phi


def _orbit_extra(mult, st0, xs, codes, k) -> dict:
    """Diagnostics of a converged orbit from its sampling pass's statistics ``st0``."""
    stick = codes == K.ST_S
    mintrans = float(st0[K.S_MINTRANS])
    return dict(
        multipliers=mult.tolist(),
        switches_per_period=float(st0[K.S_SWITCHES] / k),
        stick_phases=int(st0[K.S_STICKS]),
        grazing=bool(st0[K.S_GRAZE] > 0 or st0[K.S_NEARMISS] > 0),
        grazing_events=int(st0[K.S_GRAZE]),
        grazing_near_misses=int(st0[K.S_NEARMISS]),
        min_transversality=mintrans if math.isfinite(mintrans) else None,
        stick_zr_min=float(xs[stick, 1].min()) if stick.any() else None,
        state_codes=codes,
    )


def _flip_orbit(model, x, f, s, periods, deltas=FLIP_PUSHES):
    """The stable period-2k orbit beside an unstable period-k orbit that lost stability by a flip.

    Past a period doubling the stepped-sine trajectory leaves the unstable
    period-k orbit along the eigenvector of its multiplier below -1, but only
    by that multiplier's modulus per k periods (barely above 1 near the
    doubling), so settling and shooting from the trajectory fall back onto the
    unstable orbit. Here the period-k orbit is converged, the trajectory is
    pushed off it along that eigenvector (a few sizes, both signs), and Newton
    on the 2k map is started there; the first stable orbit found that is not
    the period-k one is returned as the steady state (``extra["found_by"]``
    says so). None if there is none. Its cost is bounded by
    :data:`FLIP_STEP_BUDGET` bounded steps in all.
    """
    fd = model.freq(f)
    T = 1.0 / f
    kmax = int(s["kmax"])
    tol = float(s["newton_tol"])
    stats = _new_stats(min(int(s["max_steps"]), FLIP_STEP_BUDGET))  # shared: one budget
    for k in range(1, kmax // 2 + 1):
        try:
            xe, _ = _map(model, x, k, fd, T, s, stats)
            scale = _scales(np.vstack([x, xe]), model, fd[0])
            x1, _M, conv, _its, _res = _newton(model, x, k, fd, T, s, scale, stats)
            _, _, _, xend, phi = _sample(model, x1, k, fd, T, s, stats, True)
        except KernelError:
            continue
        if conv is False or np.max(np.abs(xend - x1) / scale) > 1e3 * tol:
            continue
        mult, vecs = np.linalg.eig(phi)
        i = int(np.argmin(mult.real))
        if abs(mult[i].imag) > 1e-9 or mult[i].real >= -1.0:
            continue  # not a flip instability
        v = np.real(vecs[:, i])
        v = v / np.max(np.abs(v) / scale)
        for delta in deltas:
            for sign in (1.0, -1.0):
                ss = _shoot_stable(model, x1 + sign * delta * v, 2 * k, f, s, scale, x1,
                                   periods, stats)
                if ss is not None:
                    return ss
                if stats[K.S_STEPS] >= stats[K.S_BUDGET]:
                    return None
    return None


def _shoot_stable(model, y, k, f, s, scale, avoid, periods, stats):
    """A stable period-``k`` orbit by Newton from ``y`` that is not ``avoid``, or None.

    ``stats`` carries the step budget shared by the whole search.
    """
    fd = model.freq(f)
    T = 1.0 / f
    tol = float(s["newton_tol"])
    try:
        xk, _M, conv, its, res = _newton(model, y, k, fd, T, s, scale, stats)
        if conv is False:
            return None
        # the sampling pass alone gives the orbit's statistics, within what is left
        st0 = _new_stats(max(stats[K.S_BUDGET] - stats[K.S_STEPS], 1.0))
        ts, xs, codes, xend, phi = _sample(model, xk, k, fd, T, s, st0, True)
        stats[K.S_STEPS] += st0[K.S_STEPS]
    except KernelError:
        return None
    closure = float(np.max(np.abs(xend - xk) / scale))
    if conv is False or closure > 1e3 * tol:
        return None
    if np.max(np.abs(xk - avoid) / scale) < 1e3 * tol:
        return None  # fell back onto the unstable orbit
    mult = np.linalg.eigvals(phi)
    mabs = float(np.max(np.abs(mult)))
    if not mabs < K.STABLE_BELOW:
        return None
    # the orbit's own period: it may close after a divisor of k
    for kd in range(1, k):
        if k % kd == 0:
            n = len(ts) * kd // k
            if np.max(np.abs(xs[n] - xk) / scale) < 1e3 * tol:
                return None  # a lower-period orbit: the kernel would have found it
    extra = dict(
        _orbit_extra(mult, st0, xs, codes, k),
        newton_iterations=int(its), newton_residual=float(res), closure=closure,
        k_residuals={}, steps=int(stats[K.S_STEPS]),
        found_by="period-doubling direction of the unstable lower-period orbit")
    return SteadyState(frequency_hz=f, period_multiple=k, t=ts, x=xs, x0=xk,
                       status=Status.PERIODIC, transient_time=periods * T,
                       periods_used=periods + k, stable=True, floquet_max_abs=mabs,
                       extra=extra)




def _check_x0(x0, model) -> np.ndarray:
    if x0 is None:
        return np.array(model.rest, dtype=float)
    try:
        x = None if isinstance(x0, str | bytes) else np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        x = None
    if x is None or x.shape != (4,) or not np.all(np.isfinite(x)):
        raise V.InputError(f"x0 = {x0!r}: expected 4 finite numbers (z, z_r, dz/dt, dz_r/dt) "
                           "or None (rest)")
    return x


def _light_state(x0, k, frequency_hz) -> SteadyState:
    """A periodic point of the compiled stepping loop as :meth:`ExactSolver.solve_after`
    reads its predecessors (its frequency, period and state at phase 0; no samples)."""
    return SteadyState(frequency_hz=float(frequency_hz), period_multiple=int(k),
                       t=np.empty(0), x=np.empty((0, 4)), x0=np.array(x0, float),
                       status=Status.PERIODIC)


def steady_state(system: DynamicSystem, frequency_hz: float, x0: np.ndarray | None = None,
                 settings: dict | None = None) -> SteadyState:
    """``ExactSolver(system, **settings).solve(frequency_hz, x0)``: see :class:`ExactSolver`."""
    return ExactSolver(system, **(settings or {})).solve(frequency_hz, x0)


@register
class ExactSolver(SteadyStateSolver):
    """Stable periodic response of Eq. (22) at one frequency, exact piecewise-linear solution.

    Stepped-sine semantics: the exact trajectory from ``x0`` (phase 0) is
    followed; shooting (Newton on the ``k T`` return map, ``k = 1..kmax``)
    starts from it, and only a stable orbit (all Floquet multipliers inside
    the unit circle) is accepted. See the module docstring for the contact
    states, the switching rules and the ``settings`` keys. The whole
    pipeline runs compiled in one call (:func:`_exact_kernels.steady_point`).

    ``system`` is a :class:`DynamicSystem` (Eq. (22): these 4-state kernels) or any
    :class:`~clampband.model.system.MechanicalSystem` with an ``excitation`` (the
    general path, :mod:`clampband.solvers.exact_assembled`: combined states of its
    elements, states of ``2 n`` numbers, ``state_codes`` one column per element when
    there are several).

    Options: :data:`DEFAULTS` (kinds and ranges in :data:`SETTINGS`). :meth:`solve`
    takes ``x0``, the state at phase 0 (default :meth:`DynamicSystem.static_state`),
    and returns a :class:`SteadyState`: ``t`` has ``samples_per_period * k`` uniform
    samples over ``k/f``; ``stable``/``floquet_max_abs`` are filled; ``extra`` holds
    ``multipliers`` (complex list), ``switches_per_period``,
    ``stick_phases`` (per response period), ``grazing`` (bool),
    ``grazing_events``, ``newton_iterations``, ``newton_residual``,
    ``min_transversality``, ``stick_zr_min`` (smallest ``z_r`` of a stick
    phase, m), ``state_codes`` (contact state of each sample), ``k_residuals``.
    On failure ``status``/``message`` give the reason, ``period_multiple`` is 0,
    ``stable``/``floquet_max_abs`` None, ``x0`` the trajectory's last state at
    phase 0 (empty if not finite), and ``t``/``x`` hold
    the last excitation period of the trajectory (flagged, never NaN).
    """

    name = "exact"
    label = "exact solver"
    OPTIONS = SETTINGS
    DEFAULTS = DEFAULTS
    # one steady state of an assembled system: 0.28, 2.9, 6.8 s at 100, 200, 300 DOFs
    # (benchmarks/size_scaling.py, a chain payload at 120 Hz)
    SECONDS_AT_300 = 7.7
    SECONDS_EXPONENT = 2.94
    computes_stability = True
    finds_period_multiple = True
    releases_gil = True  # the per-point pipeline runs in one nogil compiled call
    resolves_contact_states = True
    smooths_friction = False
    shoots_orbits = True
    simulates = True
    takes_assemblies = True
    # the modal data of each contact state (complex 2n x 2n eigenvectors, their inverse,
    # the kernels' work arrays): 1660-1700 n^2 bytes measured at n = 300, 600, 1000
    # (peak RSS less that of n = 50, one frequency of a spring-mass chain payload)
    BYTES_PER_DOF_SQUARED = 1800.0

    def __init__(self, system, excitation=None, **options):
        super().__init__(system, excitation, **options)
        self._args = _point_args(self.options)
        if isinstance(self.system, DynamicSystem):
            self._general = None
            self._model = ExactModel.of(self.system)
        else:
            # any MechanicalSystem: the general path (combined states of m elements)
            from .exact_assembled import AssembledExact

            self._general = AssembledExact(self.system, self.excitation, self.options)
            self._model = None

    def at_excitation(self, excitation) -> ExactSolver:
        """This solver under another excitation (see the base); Eq. (22)'s modal data do
        not depend on the amplitude, so the new solver shares them (no new set-up)."""
        if self._general is not None:
            return super().at_excitation(excitation)
        new = copy.copy(self)
        new.system, new.excitation = resolve_problem(type(self), self.system, excitation)
        new._model = self._model._at_amplitude(new.system)
        return new

    def payload_lines(self, freqs, amplitudes_m, x0=None):
        """A stepped sine over ``freqs`` (Hz, in the stepping order) at the base amplitudes
        ``amplitudes_m`` (m, one per frequency), from ``x0`` (default rest): the payload
        acceleration's complex line at each excitation frequency (m/s^2,
        :func:`clampband.sine.stepped.payload_line`; NaN where no periodic steady state)
        and the period multiple (0 there).

        The points are those :func:`clampband.analysis.stepping.stepped_sine` gives with
        :meth:`solve_after`, stepped in compiled code for Eq. (22): one call runs the
        points until one is not periodic, which :meth:`solve_after` then solves (with
        its flip search and classification), and the next call goes on from there. An
        identification evaluates this tens of thousands of times; the compiled loop holds
        no GIL, so threads share the work.
        """
        if self._general is not None:
            raise InputError("payload_lines takes Eq. (22) (a DynamicSystem, whose payload "
                             "is z); for an assembled system step it with stepped_sine")
        freqs = np.ascontiguousarray(freqs, dtype=float)
        zhs = np.ascontiguousarray(np.broadcast_to(np.asarray(amplitudes_m, float),
                                                   freqs.shape))
        n = freqs.size
        w2 = (2.0 * np.pi * freqs) ** 2
        lines = np.full(n, complex(math.nan, math.nan))
        ks = np.zeros(n, np.int64)
        orbits = np.zeros((n, 4))
        previous = earlier = None
        x = x0
        i = 0
        while i < n:
            start = i
            i = self._compiled_lines(freqs, zhs, i, x, previous, earlier, lines, ks, orbits)
            lines[start:i] *= -w2[start:i]
            if i > start:
                before = previous
                previous = _light_state(orbits[i - 1], ks[i - 1], freqs[i - 1])
                earlier = (_light_state(orbits[i - 2], ks[i - 2], freqs[i - 2])
                           if i - start >= 2 else before)
                x = orbits[i - 1].copy()
            if i >= n:
                break
            # a point that is not periodic: the full treatment, then on from there
            solver = self.at_excitation(float(zhs[i]))
            f = float(freqs[i])
            ss = (solver.solve(f, x) if previous is None
                  else solver.solve_after(f, previous, earlier))
            if ss.ok:
                ks[i] = ss.period_multiple
                lines[i] = -w2[i] * K._line(np.ascontiguousarray(ss.x, float),
                                            int(ss.period_multiple))
            earlier, previous = previous, ss
            x = carried_state(ss)
            i += 1
        return lines, ks

    def _compiled_lines(self, freqs, zhs, start, x, previous, earlier, lines, ks, orbits):
        """:func:`_exact_kernels.stepped_lines` from point ``start``; returns where it
        stopped."""
        hist_x = np.zeros((2, 4))
        hist_k = np.zeros(2, np.int64)
        hist_f = np.zeros(2)
        for j, ss in enumerate((previous, earlier)):
            if ss is not None and ss.ok:
                hist_x[j], hist_k[j] = ss.x0, ss.period_multiple
            if ss is not None:
                hist_f[j] = ss.frequency_hz
        xs = np.array(self._model.rest if x is None else x, float)
        with OneBlasThread():
            return int(K.stepped_lines(self._model.D, freqs, zhs, start, xs, hist_x, hist_k,
                                       hist_f, lines, ks, orbits, *self._args))

    def simulate(self, schedule, x0=None, samples_per_period: int = 64):
        """Exact time history under ``(frequency_hz, duration_s)`` steps (see the base)."""
        if self._general is not None:
            return self._general.simulate(schedule, x0, samples_per_period)
        starts = np.cumsum([0.0] + [float(d) for _, d in schedule[:-1]])
        steps = [(float(s0), float(fr)) for s0, (fr, _) in zip(starts, schedule)]
        t_end = float(sum(float(d) for _, d in schedule))
        t, x, codes = simulate(self.system, steps, x0, t_end, samples_per_period, self.options)
        f = np.empty(len(t))
        for s0, fq in steps:
            f[t >= s0 - 1e-15] = fq
        return t, x, f, codes

    def shoot(self, frequency_hz: float, x, k: int):
        """The period-``k`` orbit at ``frequency_hz`` by Newton shooting from the guess ``x``.

        No settling: the orbit found is the one through the guess's neighbourhood,
        stable or not (what continuing a branch needs). Returns
        ``(converged, x0, multipliers, amplitude)``: the orbit's state at phase 0,
        its Floquet multipliers and the payload amplitude (m); on failure
        ``(False, x, None, None)``.
        """
        if self._general is not None:
            return self._general.shoot(frequency_hz, x, k)
        s = self.options
        model = self._model
        fd = model.freq(frequency_hz)
        T = 1.0 / frequency_hz
        try:
            st = _new_stats()
            xe, _M = _map(model, x, k, fd, T, s, st)
            scale = _scales(np.vstack([x, xe]), model, fd[0])
            xk, _M, conv, _its, _res = _newton(model, np.array(x, float), k, fd, T, s, scale,
                                               st)
            sample = _sample(model, xk, k, fd, T, s, _new_stats(), True)
            res = float(np.max(np.abs(sample[3] - xk) / scale))
            if conv is None or conv:
                conv = res < 1e3 * float(s["newton_tol"])
        except KernelError:
            return False, x, None, None
        if not conv or K._minimal_period(sample[1], int(s["samples_per_period"]), int(k),
                                         scale, repeat_tolerance(s)) < k:
            return False, x, None, None
        z = sample[1][:, 0]
        return True, xk, np.linalg.eigvals(sample[4]), 0.5 * float(z.max() - z.min())

    def solve(self, frequency_hz: float, x0: np.ndarray | None = None) -> SteadyState:
        """The stable steady state at ``frequency_hz`` from ``x0`` (phase 0; default rest)."""
        if self._general is not None:
            return self._general.solve(frequency_hz, x0)
        return self._solve(frequency_hz, x0)

    def solve_after(self, frequency_hz: float, previous: SteadyState,
                    earlier: SteadyState | None = None) -> SteadyState:
        """The next point of a stepped sine (see the base): Newton on the previous
        orbit's period starts from that orbit first (extrapolated through ``earlier``,
        the point before it, when both are orbits of that period), and a stable orbit
        it reaches is the point (the response stays on its branch, as the settled
        trajectory would); else the settled path from the previous state, as
        :meth:`solve`."""
        x = carried_state(previous)
        k = int(previous.period_multiple) if previous.ok and x is not None else 0
        xp = x
        if k:
            same = (earlier is not None and earlier.ok
                    and np.shape(earlier.x0) == np.shape(x))
            xp = np.empty_like(x)
            K.predictor(x, np.asarray(earlier.x0, float) if same else x, np.int64(k),
                        np.int64(earlier.period_multiple if same else 0),
                        float(previous.frequency_hz),
                        float(earlier.frequency_hz) if same else 0.0, float(frequency_hz), xp)
        if self._general is not None:
            return self._general.solve(frequency_hz, x, k, xp)
        return self._solve(frequency_hz, x, k, xp)

    def _solve(self, frequency_hz: float, x0, k_hint: int = 0, xp=None) -> SteadyState:
        s = self.options
        model = self._model
        f = V.frequency("frequency_hz", frequency_hz)
        T = 1.0 / f
        omega = 2.0 * math.pi * f
        x = _check_x0(x0, model)
        xp = x if xp is None else np.asarray(xp, float)
        (outcome, k, xk, mult, kres, nk, tried, ntried, periods, newton_its, res, closure, _scale,
         stats, st0, err, ts, xs, codes) = K.steady_point(model.D, omega, T, x, xp, int(k_hint),
                                                          *self._args)
        k = int(k)
        periods = int(periods)
        if outcome == K.PT_PERIODIC:
            mabs = float(np.abs(mult).max())
            extra = dict(
                _orbit_extra(mult, st0, xs, codes, k),
                newton_iterations=int(newton_its),
                newton_residual=float(res),
                closure=float(closure),
                k_residuals={i + 1: float(kres[i]) for i in range(nk)},
                steps=int(stats[K.S_STEPS] + st0[K.S_STEPS]),
            )
            return SteadyState(frequency_hz=f, period_multiple=k, t=ts, x=xs, x0=xk,
                               status=Status.PERIODIC, transient_time=periods * T,
                               periods_used=periods + k, stable=True, floquet_max_abs=mabs,
                               extra=extra)
        if outcome == K.PT_KERNEL_ERROR:
            exc = _kernel_error(err, s, f)
            status, message = exc.status, str(exc)
        else:
            status = (Status.NOT_PERIODIC if outcome == K.PT_NOT_PERIODIC
                      else Status.NO_CONVERGENCE)
            kmax = int(s["kmax"])
            msgs = []
            for kind, kk, val, its in tried[:ntried]:
                if kind == K.TRY_NEWTON:
                    msgs.append(f"k={int(kk)}: Newton residual {val:.2g} after {int(its)} "
                                "iterations")
                else:
                    msgs.append(f"k={int(kk)}: unstable orbit, max |multiplier| = {val:.4g}")
            message = ("no stable periodic orbit with k <= "
                       f"{kmax} after {periods} periods: " + "; ".join(msgs[-kmax:]))
        if outcome != K.PT_KERNEL_ERROR and s["flip_search"]:
            found = _flip_orbit(model, np.asarray(xk, float), f, s, periods)
            if found is not None:
                return found
        # flagged failure (SteadyState contract): period 0, no stability; t/x one period of
        # the trajectory from its last state, a diagnostic time history, not a steady state
        xk = np.asarray(xk, float)
        extra = dict(state_codes=codes, steps=int(stats[K.S_STEPS]), diagnostic_samples=True)
        if outcome != K.PT_KERNEL_ERROR and s["classify"] and np.all(np.isfinite(xk)):
            fd = model.freq(f)
            st = _new_stats(s["max_steps"])
            status, message = classified(lambda y: _map(model, y, 1, fd, T, s, st),
                                         lambda starts: _scales(starts, model, fd[0]), xk, T,
                                         status, message, extra)
        return SteadyState(frequency_hz=f, period_multiple=0, t=ts, x=xs,
                           x0=xk.copy() if np.all(np.isfinite(xk)) else np.empty(0),
                           status=status, message=message, transient_time=periods * T,
                           periods_used=periods, stable=None, floquet_max_abs=None,
                           extra=extra)
