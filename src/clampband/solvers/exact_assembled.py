"""The exact piecewise-linear solver for any MechanicalSystem (the exact solver's general path).

:class:`clampband.solvers.exact.ExactSolver` sends a
:class:`~clampband.model.system.MechanicalSystem` (n DOFs, m clamp band
elements) with a :class:`~clampband.model.excitation.HarmonicBase` here; a
:class:`~clampband.dynamics.DynamicSystem` keeps the specialised Eq. (22)
kernels. The method is the same (see :mod:`clampband.solvers.exact` and
:mod:`clampband.solvers._exact_assembled_kernels`): in each *combined state*
(one state per element: closed, open-opening, open-closing, stick) the system
is linear and solved in closed form (modes of the first-order system plus the
constant and harmonic particular solutions of all base inputs, ``b z_H + b_v
z_H' + b_a z_H''``); every element's events are located exactly; periodic orbits
are found by Newton shooting on the ``k T`` map with the monodromy matrix
(segment transition matrices and saltations), whose eigenvalues are the Floquet
multipliers.

A sticking element freezes its DOF: the other DOFs move with the reduced mass
matrix, and the wedge force that holds the frozen flange, ``f_req``, decides
when stick ends (outside ``[f_v-, f_v+]`` of Eq. (18)). When an element's switch
moves another sticking element's ``f_req`` out of its slip limits, that element
slips at once (the saltation of such a cascade is taken as that of the first
switch alone).

Combined states (4^m of them) are built when first met, into a table kept by
the :class:`AssembledModel` of the solver (at most ``m = 31`` elements: the
state key is an int64). The solver's options are those of the Eq. (22) path.
``extra["state_codes"]`` holds the element states of every sample: a vector for
one element (as for Eq. (22)), an array (samples, m) for several.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from .. import validation as V
from ..errors import InputError, SolverError
from ..model.joint import CLOSED, CLOSING, OPENING, STICK
from . import _exact_assembled_kernels as G
from . import _exact_kernels as K
from ._exact_shared import (
    FLIP_PUSHES,
    FLIP_STEP_BUDGET,
    KernelError,
    _err_message,
    _point_args,
    classified,
    repeat_tolerance,
)
from .base import Status, SteadyState
from .blas import OneBlasThread

#: the most elements a system may have (the combined state's key is 4^m in an int64)
MAX_ELEMENTS = 31
#: combined-state slots allocated at first (the table doubles when full)
INITIAL_SLOTS = 16
#: eigenvalues within this (relative) of conjugate are made an exact conjugate pair
PAIR_REL = 1e-12
#: eigenvalues within this (relative) are one repeated eigenvalue
CLUSTER_REL = 1e-10
#: a repeated eigenvalue whose eigenspace has a singular value above this (relative) is
#: defective
DEFECTIVE_REL = 1e-8

#: Newton's residual (scaled) below which a stalled Newton may be at the map's noise floor
NOISE_RESIDUAL_MAX = 1e-6
#: a residual at most this times the measured noise is the noise floor
NOISE_FACTOR = 10.0
#: perturbations, and their size (of the scale), that measure the map's noise
NOISE_PROBES = 4
NOISE_PROBE = 1e-12
#: Newton iterations from the settled state (the best is kept)
NOISE_NEWTON = 8

_ERR_STATUS = {K.ERR_SWITCHES: Status.TOO_MANY_SWITCHES, K.ERR_STEPS: Status.NO_CONVERGENCE,
               K.ERR_NONFINITE: Status.DIVERGED, K.ERR_BUDGET: Status.BUDGET_EXHAUSTED}


class AssembledModel:
    """Per-system data of the general exact path: system data and the combined-state table.

    Parameters
    ----------
    system : MechanicalSystem
    amplitude_m : base displacement amplitude ``Z_H`` (m)

    A state missing from the table is built by :meth:`build` (under a lock) when a
    kernel asks for it; :meth:`call` repeats the kernel call until none is missing.
    """

    #: system -> model: solvers made for the same system share its table, at any amplitude
    _cache = None
    _cache_lock = threading.Lock()

    @classmethod
    def of(cls, system, amplitude_m: float) -> AssembledModel | AtAmplitude:
        """The model of ``system`` at ``amplitude_m``, shared by the solvers made for it.

        The combined states' table does not depend on the amplitude (the kernels scale
        the base inputs' particular solutions by ``Z_H``): one table per system, seen at
        another amplitude through :class:`AtAmplitude`, so that a sweep at constant
        base acceleration (a new ``Z_H`` at every frequency) builds each state once.
        """
        import weakref

        with cls._cache_lock:
            if cls._cache is None:
                cls._cache = weakref.WeakKeyDictionary()
            model = cls._cache.get(system)
            if model is None:
                model = cls._cache[system] = cls(system, amplitude_m)
        return model if float(amplitude_m) == model.ZH else AtAmplitude(model, amplitude_m)

    def __init__(self, system, amplitude_m: float):
        m = system.n_joints
        if m > MAX_ELEMENTS:
            raise InputError(f"{system.name}: {m} joint elements; allowed for the exact solver: "
                             f"at most {MAX_ELEMENTS}")
        self.system = system
        self.ZH = float(amplitude_m)
        d = system.kernel_data()
        self.kd = d
        self.n = n = system.n_dofs
        self.m = m
        self.N = 2 * n
        self.jd = np.array(system.joint_dofs, np.int64)
        self.joints = system.joints
        self.fvu = np.array([j.wedge_force(1.0) for j in system.joints])
        self.fvd = np.array([j.wedge_force(-1.0) for j in system.joints])
        self.rest = np.asarray(system.rest_state(), float)
        self.floor = self.floor_at(self.ZH)
        self.lock = threading.Lock()
        self.slots: dict[int, int] = {}
        self._alloc(min(4 ** m, INITIAL_SLOTS))

    def floor_at(self, amplitude_m: float) -> np.ndarray:
        """The kernels' per-DOF scale floors at the base amplitude ``amplitude_m`` (m)."""
        floor = np.full(self.n, K.SCALE_DISPLACEMENT * amplitude_m)
        for e in range(self.m):
            dd = int(self.jd[e])
            floor[dd] = max(abs(float(self.rest[dd])), K.SCALE_OPENING * amplitude_m)
        return floor

    # --- the table -----------------------------------------------------------------
    def _alloc(self, cap: int) -> None:
        N, NE, m = self.N, 2 * self.m, self.m
        old = getattr(self, "T", None)
        f, c, i = np.float64, np.complex128, np.int64
        shapes = dict(A=((N, N), f), BC=((N,), f), BZ=((N,), f), BZV=((N,), f), BZA=((N,), f),
                      LAM=((N,), c), LABS=((N,), f), LABS2=((N,), f), W=((N,), f),
                      V=((N, N), c), VI=((N, N), c), VR=((N, N), f), VM=((N, N), f),
                      VIR=((N, N), f), VIM=((N, N), f), RM=((N,), np.bool_), XC=((N,), f),
                      EVL=((NE, N), f),
                      EVC=((NE,), f), EZB=((NE,), f), EZV=((NE,), f), EZA=((NE,), f),
                      NACT=((), i), ACT=((NE,), i), LV=((NE, N), c), G0c=((NE,), f),
                      CODES=((m,), i))
        arrays = {}
        for name, (shape, dt) in shapes.items():
            a = np.zeros((cap,) + shape, dt)
            if old is not None:
                a[:len(getattr(old, name))] = getattr(old, name)
            arrays[name] = a
        self.T = G.Table(**arrays)
        self.cap = cap
        size = 1
        while size < 4 * cap:
            size *= 2
        HK = np.full(size, -1, np.int64)
        HS = np.full(size, -1, np.int64)
        for key, slot in self.slots.items():
            h = int(G.hash_slot(key, size))
            while HK[h] >= 0:
                h = (h + 1) & (size - 1)
            HK[h], HS[h] = key, slot
        self.D = G.SysData(self.n, self.m, self.jd, self.fvu, self.fvd, self.ZH, self.floor,
                           HK, HS)

    def codes_of(self, key: int) -> np.ndarray:
        return np.array([(key >> (2 * e)) & 3 for e in range(self.m)], np.int64)

    def build(self, key: int) -> None:
        """Add the combined state ``key`` to the table (its matrices, modes, functionals)."""
        with self.lock:
            if key in self.slots:
                return
            data = self._state_data(self.codes_of(key))
            if len(self.slots) == self.cap:
                self._alloc(2 * self.cap)
            slot = len(self.slots)
            for name, value in data.items():
                getattr(self.T, name)[slot] = value
            size = self.D.HK.shape[0]
            h = int(G.hash_slot(key, size))
            while self.D.HK[h] >= 0:
                h = (h + 1) & (size - 1)
            self.D.HS[h] = slot  # the slot before the key: a concurrent lookup sees both
            self.D.HK[h] = key
            self.slots[key] = slot

    def _state_data(self, codes: np.ndarray) -> dict:
        """The linear system of a combined state and everything the kernels read of it."""
        n, N, m = self.n, self.N, self.m
        d = self.kd
        Mm, C, Kk = d["M"], d["C"].copy(), d["K"].copy()
        f0 = d["f0"].copy()
        stuck = []
        for e, (j, dof) in enumerate(zip(self.joints, self.jd)):
            if codes[e] == STICK:
                stuck.append(int(dof))
                continue
            k, c, fc = j.affine_force(int(codes[e]))
            Kk[dof, dof] += k
            C[dof, dof] += c
            f0[dof] += fc
        free = np.array([i for i in range(n) if i not in stuck], np.int64)
        nf = len(free)
        A = np.zeros((N, N))
        BC, BZ, BZV, BZA = (np.zeros(N) for _ in range(4))
        if nf:
            Mi = np.linalg.inv(Mm[np.ix_(free, free)])
            A[free, n + free] = 1.0
            A[n + free, :n] = -Mi @ Kk[free, :]
            A[np.ix_(n + free, n + free)] = -Mi @ C[np.ix_(free, free)]
            BC[n + free] = Mi @ f0[free]
            BZ[n + free] = Mi @ d["b"][free]
            BZV[n + free] = Mi @ d["bv"][free]
            BZA[n + free] = Mi @ d["ba"][free]
        idx = np.concatenate([free, n + free])
        AFF = A[np.ix_(idx, idx)]
        lam, vec, W2 = _modes(AFF) if nf else (np.zeros(0, complex),
                                              np.zeros((0, 0), complex), np.zeros(0))
        LAM = np.zeros(N, complex)
        V = np.zeros((N, N), complex)
        W = np.ones(N)
        nm = 2 * nf
        LAM[:nm] = lam
        V[np.ix_(idx, np.arange(nm))] = vec
        W[:nm] = W2
        # frozen DOFs: q_d a constant of the motion with its static deflection of the
        # free DOFs (a zero mode), q_d' = 0 (a zero mode)
        col = nm
        for dof in stuck:
            v = np.zeros(N, complex)
            v[dof] = 1.0
            if nf:
                v[idx] = -np.linalg.solve(AFF, A[idx, dof])
            V[:, col] = v
            V[n + dof, col + 1] = 1.0
            col += 2
        try:
            VI = np.linalg.inv(V)
            XC = np.zeros(N)
            if nf:
                XC[idx] = -np.linalg.solve(AFF, BC[idx])
        except np.linalg.LinAlgError:
            raise SolverError(f"{self.system.name}: the linear system of the joint state "
                              f"{self._names(codes)} is singular (a rigid-body mode?); the "
                              "exact solver needs a structure held to the base") from None
        if np.any(LAM.real > K.UNSTABLE_REL * max(np.abs(LAM).max(), 1e-300)):
            raise SolverError(f"{self.system.name}: the joint state {self._names(codes)} has "
                              f"an unstable mode (max Re(lambda) = {LAM.real.max():.3g} 1/s); "
                              "the exact solver's crossing bounds assume Re(lambda) <= 0")
        NE = 2 * m
        EVL = np.zeros((NE, N))
        EVC, EZB, EZV, EZA = (np.zeros(NE) for _ in range(4))
        act = []
        for e in range(m):
            dof = int(self.jd[e])
            st = int(codes[e])
            if st == CLOSED:
                EVL[2 * e, dof] = 1.0  # -> opening: q_d up through 0
                act.append(2 * e)
            elif st == OPENING:
                EVL[2 * e, n + dof] = -1.0  # -> stick/closing: q_d' down through 0
                act.append(2 * e)
            elif st == CLOSING:
                EVL[2 * e, n + dof] = 1.0  # -> stick/opening: q_d' up through 0
                EVL[2 * e + 1, dof] = -1.0  # -> closed: q_d down through 0
                act += [2 * e, 2 * e + 1]
            else:
                # f_req: the wedge force that keeps q_d at rest, from the flange row with
                # the free DOFs' accelerations of this state
                jt = self.joints[e]
                a = jt.lever
                mrow = Mm[dof, free]
                lf = np.zeros(N)
                lf[:n] = -d["K"][dof, :]
                lf[n + free] = -d["C"][dof, free]
                lf -= mrow @ A[n + free, :]
                lf0 = d["f0"][dof] + jt.preload_moment - mrow @ BC[n + free]
                lz = d["b"][dof] - mrow @ BZ[n + free]
                lzv = d["bv"][dof] - mrow @ BZV[n + free]
                lza = d["ba"][dof] - mrow @ BZA[n + free]
                EVL[2 * e], EVC[2 * e] = lf / a, lf0 / a - self.fvu[e]
                EZB[2 * e], EZV[2 * e], EZA[2 * e] = lz / a, lzv / a, lza / a
                EVL[2 * e + 1], EVC[2 * e + 1] = -lf / a, -(lf0 / a - self.fvd[e])
                EZB[2 * e + 1], EZV[2 * e + 1], EZA[2 * e + 1] = -lz / a, -lzv / a, -lza / a
                act += [2 * e, 2 * e + 1]
        ACT = np.zeros(NE, np.int64)
        ACT[:len(act)] = act
        return dict(A=A, BC=BC, BZ=BZ, BZV=BZV, BZA=BZA, LAM=LAM, LABS=np.abs(LAM),
                    LABS2=np.abs(LAM) ** 2, W=W, V=V, VI=VI, VR=V.real.copy(),
                    VM=V.imag.copy(), VIR=VI.real.copy(), VIM=VI.imag.copy(),
                    RM=(LAM.imag == 0.0) & np.all(V.imag == 0.0, axis=0), XC=XC,
                    EVL=EVL, EVC=EVC, EZB=EZB, EZV=EZV, EZA=EZA, NACT=len(act), ACT=ACT,
                    LV=EVL.astype(complex) @ V, G0c=EVL @ XC + EVC, CODES=codes)

    def _names(self, codes) -> str:
        return "(" + ", ".join(K.STATE_NAMES[int(c)] for c in codes) + ")"

    def call(self, fn, *args, at: AtAmplitude | None = None):
        """``fn(D, T, nslots, *args, need)`` repeated until it needs no new state.

        The arguments are copied for each call (the kernels update some in place); a
        kernel that meets a state not in the table ends at once with its key in
        ``need[0]`` (else ``need[0]`` stays -1). Returns ``fn``'s result. ``at``: the
        amplitude to call at (default the model's own).
        """
        need = np.full(1, -1, np.int64)
        while True:
            fresh = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
            need[0] = -1
            with self.lock:  # the table and its size as one (another thread may grow it)
                D, T, nslots = self.D, self.T, len(self.slots)
            if at is not None:
                D = D._replace(ZH=at.ZH, FLOOR=at.floor)
            with OneBlasThread():  # (nested in solve and shoot: counted)
                out = fn(D, T, nslots, *fresh, need)
            if need[0] < 0:
                return out
            key = int(need[0])
            with self.lock:
                if self.slots.get(key, nslots) < nslots:
                    raise SolverError(f"{self.system.name}: joint state {key} is in the table "
                                      "but not found (internal error)")
            self.build(key)  # at most 4^m times in the model's life

    def freq(self, omega: float):
        return G.freq_data(self.D, self.T, len(self.slots), float(omega))


class AtAmplitude:
    """An :class:`AssembledModel` (its table shared) at another base amplitude ``Z_H``."""

    def __init__(self, model: AssembledModel, amplitude_m: float):
        self.model = model
        self.ZH = float(amplitude_m)
        self.floor = model.floor_at(self.ZH)

    def __getattr__(self, name):
        return getattr(self.model, name)

    @property
    def D(self):
        """The system data at this amplitude (the table's current hash arrays)."""
        with self.model.lock:
            return self.model.D._replace(ZH=self.ZH, FLOOR=self.floor)

    def call(self, fn, *args):
        """:meth:`AssembledModel.call` at this amplitude."""
        return self.model.call(fn, *args, at=self)

    def freq(self, omega: float):
        return G.freq_data(self.D, self.T, len(self.slots), float(omega))


# --- kernel calls with the table -----------------------------------------------------
# (the kernels take the FreqData of the call's slots: wrappers that make it inside)

def _k_map(D, T, nslots, x0, k, Tp, stats, sw, t_tol, h_floor, steps, need):
    F = G.freq_data(D, T, nslots, 2.0 * math.pi / Tp)
    N = x0.shape[0]
    xe = np.empty(N)
    phi = np.empty((N, N))
    err = np.full(4, np.nan)
    code = G.map_k(D, T, F, x0, k, Tp, stats, sw, t_tol, h_floor, steps, xe, phi, err, need)
    return xe, phi, err, stats, code


def _k_newton(D, T, nslots, x, k, Tp, scale, stats, tol, max_newton, sw, t_tol, h_floor, steps,
              need):
    F = G.freq_data(D, T, nslots, 2.0 * math.pi / Tp)
    N = x.shape[0]
    xo = np.empty(N)
    Mo = np.empty((N, N))
    err = np.full(4, np.nan)
    nw, its, res, code = G.newton(D, T, F, x, k, Tp, scale, stats, tol, max_newton, sw, t_tol,
                                  h_floor, steps, xo, Mo, err, need)
    return xo, Mo, nw, its, res, err, stats, code


def _k_sample(D, T, nslots, x0, k, Tp, spp, stats, want_phi, sw, t_tol, h_floor, steps, need):
    F = G.freq_data(D, T, nslots, 2.0 * math.pi / Tp)
    err = np.full(4, np.nan)
    ts, xs, codes, x, phi, code = G.sample(D, T, F, x0, k, Tp, spp, stats, want_phi, sw, t_tol,
                                           h_floor, steps, err, need)
    return ts, xs, codes, x, phi, err, stats, code


class AssembledExact:
    """The exact solver's work on one MechanicalSystem (used by :class:`ExactSolver`).

    Parameters
    ----------
    system : MechanicalSystem
    excitation : HarmonicBase
    options : the checked options of the exact solver
    """

    def __init__(self, system, excitation, options: dict):
        self.system = system
        self.model = AssembledModel.of(system, excitation.amplitude_m)
        self.s = options
        self.N = self.model.N

    # --- helpers ---------------------------------------------------------------------
    def _limits(self):
        s = self.s
        return (int(s["max_switches_per_period"]), float(s["t_tol"]), float(s["h_floor"]),
                int(s["max_steps_per_period"]))

    def check_x0(self, x0) -> np.ndarray:
        """``x0`` as 2n finite numbers (None: the rest state)."""
        if x0 is None:
            return self.model.rest.copy()
        try:
            x = None if isinstance(x0, str | bytes) else np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            x = None
        if x is None or x.shape != (self.N,) or not np.all(np.isfinite(x)):
            names = list(self.system.dof_names)
            raise V.InputError(f"x0 = {x0!r}: expected {self.N} finite numbers "
                               f"({', '.join(names + ['d' + q + '/dt' for q in names])}) "
                               "or None (rest)")
        return x

    def _error(self, err, frequency_hz=None):
        code = int(err[K.E_CODE])
        tr = float(err[K.E_TREACHED])
        return KernelError(_err_message(code, self.s, float(err[K.E_TA]), float(err[K.E_TB]),
                                        None if math.isnan(tr) else tr, frequency_hz),
                           _ERR_STATUS[code])

    def map(self, x0, k, f, stats=None):
        """``(P^k(x0), monodromy)``; a :class:`KernelError` on failure."""
        if stats is None:
            stats = _new_stats()
        (xe, phi, err, st, code) = self.model.call(
            _k_map, np.asarray(x0, float), int(k), 1.0 / f, stats, *self._limits())
        stats[:] = st
        if code != K.OK:
            raise self._error(err)
        return xe, phi

    def newton(self, x, k, f, scale, stats):
        s = self.s
        (xo, Mo, nw, its, res, err, st, code) = self.model.call(
            _k_newton, np.asarray(x, float), int(k), 1.0 / f, np.asarray(scale, float), stats,
            float(s["newton_tol"]), int(s["max_newton"]), *self._limits())
        stats[:] = st
        if code != K.OK:
            raise self._error(err)
        conv = None if nw == K.NW_UNVERIFIED else bool(nw == K.NW_CONV)
        return xo, Mo, conv, int(its), float(res)

    def sample(self, x0, k, f, stats, want_phi=False):
        (ts, xs, codes, x, phi, err, st, code) = self.model.call(
            _k_sample, np.asarray(x0, float), int(k), 1.0 / f, int(self.s["samples_per_period"]),
            stats, bool(want_phi), *self._limits())
        stats[:] = st
        if code != K.OK:
            raise self._error(err)
        return ts, xs, codes, x, phi

    def scales(self, starts, f):
        return G.scales(self.model.D, np.ascontiguousarray(starts, float), 2.0 * math.pi * f)

    def _codes_out(self, codes):
        return codes[:, 0].copy() if self.model.m == 1 else codes

    def _orbit_extra(self, mult, st0, xs, codes, k) -> dict:
        stick = codes == STICK
        zr = [xs[stick[:, e], int(self.model.jd[e])] for e in range(self.model.m)]
        zr = np.concatenate(zr) if zr else np.empty(0)
        mintrans = float(st0[K.S_MINTRANS])
        return dict(
            multipliers=np.asarray(mult).tolist(),
            switches_per_period=float(st0[K.S_SWITCHES] / k),
            stick_phases=int(st0[K.S_STICKS]),
            grazing=bool(st0[K.S_GRAZE] > 0 or st0[K.S_NEARMISS] > 0),
            grazing_events=int(st0[K.S_GRAZE]),
            grazing_near_misses=int(st0[K.S_NEARMISS]),
            min_transversality=mintrans if math.isfinite(mintrans) else None,
            stick_zr_min=float(zr.min()) if zr.size else None,
            state_codes=self._codes_out(codes),
        )

    # --- the solver's methods --------------------------------------------------------
    def solve(self, frequency_hz: float, x0=None, k_hint: int = 0, xp=None) -> SteadyState:
        """The stable steady state at ``frequency_hz`` from ``x0`` (see :class:`ExactSolver`);
        ``k_hint > 0``: Newton on that period starts from the predictor ``xp`` first (see
        :meth:`ExactSolver.solve_after`)."""
        with OneBlasThread():
            return self._solve(frequency_hz, x0, k_hint, xp)

    def _solve(self, frequency_hz, x0, k_hint=0, xp=None):
        s = self.s
        f = V.frequency("frequency_hz", frequency_hz)
        T = 1.0 / f
        omega = 2.0 * math.pi * f
        x = self.check_x0(x0)
        xp = x if xp is None else np.asarray(xp, float)
        out = self.model.call(G.steady_point, omega, T, x, xp, int(k_hint), *_point_args(s))
        (outcome, k, xk, mult, kres, nk, tried, ntried, periods, newton_its, res, closure, _sc,
         stats, st0, err, ts, xs, codes) = out
        k = int(k)
        periods = int(periods)
        if outcome == K.PT_PERIODIC:
            mabs = float(np.abs(mult).max())
            extra = dict(
                self._orbit_extra(mult, st0, xs, codes, k),
                newton_iterations=int(newton_its), newton_residual=float(res),
                closure=float(closure), k_residuals={i + 1: float(kres[i]) for i in range(nk)},
                steps=int(stats[K.S_STEPS] + st0[K.S_STEPS]))
            return SteadyState(frequency_hz=f, period_multiple=k, t=ts, x=xs, x0=xk,
                               status=Status.PERIODIC, transient_time=periods * T,
                               periods_used=periods + k, stable=True, floquet_max_abs=mabs,
                               extra=extra)
        if outcome == K.PT_KERNEL_ERROR:
            exc = self._error(err, f)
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
            message = (f"no stable periodic orbit with k <= {kmax} after {periods} periods: "
                       + "; ".join(msgs[-kmax:]))
        if outcome == K.PT_NO_CONVERGENCE:
            found = self._at_noise_floor(np.asarray(xk, float), f, tried[:ntried], periods)
            if found is not None:
                return found
        if outcome != K.PT_KERNEL_ERROR and s["flip_search"]:
            found = self._flip_orbit(np.asarray(xk, float), f, periods)
            if found is not None:
                return found
        xk = np.asarray(xk, float)
        extra = dict(state_codes=self._codes_out(codes), steps=int(stats[K.S_STEPS]),
                     diagnostic_samples=True)
        if outcome != K.PT_KERNEL_ERROR and s["classify"] and np.all(np.isfinite(xk)):
            st = _new_stats(s["max_steps"])
            status, message = classified(lambda y: self.map(y, 1, f, st),
                                         lambda starts: self.scales(starts, f), xk, T, status,
                                         message, extra)
        return SteadyState(frequency_hz=f, period_multiple=0, t=ts, x=xs,
                           x0=xk.copy() if np.all(np.isfinite(xk)) else np.empty(0),
                           status=status, message=message, transient_time=periods * T,
                           periods_used=periods, stable=None, floquet_max_abs=None,
                           extra=extra)

    def _at_noise_floor(self, x, f, tried, periods):
        """The stable orbit whose Newton stalls at the period map's noise floor, or None.

        With ill-conditioned modes (8 and 16 identical sectors: condition numbers 1e6 to
        3e11) the map's rounding, amplified by the near-tangent contact closings of a
        sector that creeps shut, is noise of some 1e-8 to 1e-6 of the state's scale: a
        perturbation of 1e-14 moves ``P(x)`` by that much, away from its linearisation.
        Newton cannot go below it, so the kernel's ``newton_tol`` (1e-9) is never met.
        Here Newton is repeated from the settled state ``x``, on each period the kernel
        tried (best residual first), keeping its best iterate; the orbit is accepted
        when that residual is at most :data:`NOISE_FACTOR` times the noise measured
        around it (:data:`NOISE_PROBES` perturbations of :data:`NOISE_PROBE` of the
        scale) and below :data:`NOISE_RESIDUAL_MAX`, and its multipliers are inside the
        unit circle, and it is not a shorter orbit repeated to within ten times the
        noise. ``extra`` then gives the residual, the noise, and the bound
        ``residual / (1 - max|multiplier|)`` on the distance to the true orbit.
        """
        s = self.s
        cands = sorted((float(val), int(kk)) for kind, kk, val, _its in tried
                       if kind == K.TRY_NEWTON and float(val) < NOISE_RESIDUAL_MAX)
        stats = _new_stats(min(int(s["max_steps"]), FLIP_STEP_BUDGET))
        rng = np.random.default_rng(0)
        for _val, k in cands:
            try:
                y = x.copy()
                xe, M = self.map(y, k, f, stats)
                scale = self.scales(np.vstack([y, xe]), f)
                best = None
                for _ in range(NOISE_NEWTON):
                    res = float(np.max(np.abs(xe - y) / scale))
                    if best is None or res < best[0]:
                        best = (res, y.copy(), xe.copy(), M.copy())
                    y = y - np.linalg.solve(M - np.eye(len(y)), xe - y)
                    xe, M = self.map(y, k, f, stats)
                res, y, xe, M = best
                if not res < NOISE_RESIDUAL_MAX:
                    continue
                noise = 0.0
                for _ in range(NOISE_PROBES):
                    d = NOISE_PROBE * scale * rng.standard_normal(len(y))
                    xd, _Md = self.map(y + d, k, f, stats)
                    noise = max(noise, float(np.max(np.abs(xd - xe - M @ d) / scale)))
                if not res <= NOISE_FACTOR * noise:
                    continue
                st0 = _new_stats(max(stats[K.S_BUDGET] - stats[K.S_STEPS], 1.0))
                ts, xs, codes, xend, phi = self.sample(y, k, f, st0, True)
            except (KernelError, np.linalg.LinAlgError):
                continue
            mult = np.linalg.eigvals(phi)
            mabs = float(np.max(np.abs(mult)))
            # a shorter orbit run k/d times repeats to within the noise, not to Newton's
            # tolerance
            rep = max(repeat_tolerance(s), NOISE_FACTOR * noise)
            spp = int(s["samples_per_period"])
            if not mabs < K.STABLE_BELOW or G._minimal_period(xs, spp, k, scale, rep) < k:
                continue
            extra = dict(self._orbit_extra(mult, st0, xs, codes, k), newton_iterations=NOISE_NEWTON,
                         newton_residual=res, map_noise=noise,
                         orbit_error_bound=res / (1.0 - mabs),
                         closure=float(np.max(np.abs(xend - y) / scale)), k_residuals={},
                         steps=int(stats[K.S_STEPS]), found_by="Newton at the map's noise floor")
            return SteadyState(frequency_hz=f, period_multiple=k, t=ts, x=xs, x0=y,
                               status=Status.PERIODIC, transient_time=periods / f,
                               periods_used=periods + k, stable=True, floquet_max_abs=mabs,
                               extra=extra)
        return None

    def _flip_orbit(self, x, f, periods):
        """The stable period-2k orbit beside an unstable period-k one (see exact._flip_orbit)."""

        s = self.s
        kmax = int(s["kmax"])
        tol = float(s["newton_tol"])
        stats = _new_stats(min(int(s["max_steps"]), FLIP_STEP_BUDGET))
        for k in range(1, kmax // 2 + 1):
            try:
                xe, _ = self.map(x, k, f, stats)
                scale = self.scales(np.vstack([x, xe]), f)
                x1, _M, conv, _its, _res = self.newton(x, k, f, scale, stats)
                _, _, _, xend, phi = self.sample(x1, k, f, stats, True)
            except KernelError:
                continue
            if conv is False or np.max(np.abs(xend - x1) / scale) > 1e3 * tol:
                continue
            mult, vecs = np.linalg.eig(phi)
            i = int(np.argmin(mult.real))
            if abs(mult[i].imag) > 1e-9 or mult[i].real >= -1.0:
                continue
            v = np.real(vecs[:, i])
            v = v / np.max(np.abs(v) / scale)
            for delta in FLIP_PUSHES:
                for sign in (1.0, -1.0):
                    ss = self._shoot_stable(x1 + sign * delta * v, 2 * k, f, scale, x1, periods,
                                            stats)
                    if ss is not None:
                        return ss
                    if stats[K.S_STEPS] >= stats[K.S_BUDGET]:
                        return None
        return None

    def _shoot_stable(self, y, k, f, scale, avoid, periods, stats):
        tol = float(self.s["newton_tol"])
        try:
            xk, _M, conv, its, res = self.newton(y, k, f, scale, stats)
            if conv is False:
                return None
            st0 = _new_stats(max(stats[K.S_BUDGET] - stats[K.S_STEPS], 1.0))
            ts, xs, codes, xend, phi = self.sample(xk, k, f, st0, True)
            stats[K.S_STEPS] += st0[K.S_STEPS]
        except KernelError:
            return None
        closure = float(np.max(np.abs(xend - xk) / scale))
        if closure > 1e3 * tol or np.max(np.abs(xk - avoid) / scale) < 1e3 * tol:
            return None
        mult = np.linalg.eigvals(phi)
        mabs = float(np.max(np.abs(mult)))
        if not mabs < K.STABLE_BELOW:
            return None
        for kd in range(1, k):
            if k % kd == 0:
                n = len(ts) * kd // k
                if np.max(np.abs(xs[n] - xk) / scale) < 1e3 * tol:
                    return None
        extra = dict(self._orbit_extra(mult, st0, xs, codes, k), newton_iterations=int(its),
                     newton_residual=float(res), closure=closure, k_residuals={},
                     steps=int(stats[K.S_STEPS]),
                     found_by="period-doubling direction of the unstable lower-period orbit")
        T = 1.0 / f
        return SteadyState(frequency_hz=f, period_multiple=k, t=ts, x=xs, x0=xk,
                           status=Status.PERIODIC, transient_time=periods * T,
                           periods_used=periods + k, stable=True, floquet_max_abs=mabs,
                           extra=extra)

    def shoot(self, frequency_hz: float, x, k: int):
        """Newton shooting of the period-``k`` orbit from the guess ``x`` (see ExactSolver)."""
        with OneBlasThread():
            return self._shoot(frequency_hz, x, k)

    def _shoot(self, frequency_hz, x, k):
        f = float(frequency_hz)
        x = np.asarray(x, float)
        try:
            st = _new_stats()
            xe, _M = self.map(x, k, f, st)
            scale = self.scales(np.vstack([x, xe]), f)
            xk, _M, conv, _its, _res = self.newton(x, k, f, scale, st)
            sample = self.sample(xk, k, f, _new_stats(), True)
            res = float(np.max(np.abs(sample[3] - xk) / scale))
            if conv is None or conv:
                conv = res < 1e3 * float(self.s["newton_tol"])
        except KernelError:
            return False, x, None, None
        if not conv or G._minimal_period(sample[1], int(self.s["samples_per_period"]), int(k),
                                         scale, repeat_tolerance(self.s)) < k:
            return False, x, None, None
        z = sample[1][:, 0]
        return True, xk, np.linalg.eigvals(sample[4]), 0.5 * float(z.max() - z.min())

    def simulate(self, schedule, x0=None, samples_per_period: int = 64):
        """Exact time history under ``(frequency_hz, duration_s)`` steps (see the base)."""

        s = self.s
        spp = V.integer("samples_per_period", samples_per_period, 2, 10**6)
        if isinstance(schedule, str | bytes) or not hasattr(schedule, "__iter__"):
            raise V.InputError(f"schedule = {schedule!r}: expected (frequency_hz, duration_s) "
                               "pairs")
        schedule = list(schedule)
        if not schedule:
            raise V.InputError("schedule: the list of (frequency_hz, duration_s) pairs is empty")
        for entry in schedule:
            ok = (isinstance(entry, tuple | list) and len(entry) == 2
                  and all(V.is_number(v) and math.isfinite(v) and v > 0 for v in entry))
            if not ok:
                raise V.InputError(f"schedule entry {entry!r}: expected (f > 0 Hz, "
                                   "duration > 0 s)")
        starts = np.cumsum([0.0] + [float(d) for _, d in schedule[:-1]])
        steps_t = np.array(starts, float)
        steps_f = np.array([float(fr) for fr, _ in schedule], float)
        t_end = float(sum(float(d) for _, d in schedule))
        dt = 1.0 / steps_f[0] / spp
        n = int(math.floor(t_end / dt + 1e-9)) + 1
        t = np.arange(n) * dt
        x = self.check_x0(x0)
        xs, codes, j, code, t_reached = self.model.call(
            G.run_schedule, steps_t, steps_f, t_end, x, t, *self._limits(),
            int(s["max_steps"]))
        if code != K.OK:
            raise KernelError(_err_message(int(code), s, 0.0, t_end, t_reached),
                              _ERR_STATUS[int(code)])
        f = np.empty(j)
        for s0, fq in zip(steps_t, steps_f):
            f[t[:j] >= s0 - 1e-15] = fq
        return t[:j], xs[:j], f, self._codes_out(codes[:j])


def _modes(A: np.ndarray):
    """``(lambda, V, weights)`` of a real matrix, conjugate pairs adjacent (weights 2, 0).

    Modes are ordered as the Eq. (22) kernels order them (by modulus, then the signs
    of the imaginary and real parts). A repeated eigenvalue (identical sectors give
    them) gets its eigenvectors from the null space of ``A - lambda I`` (an SVD): the
    eigenvectors LAPACK returns for an exactly repeated eigenvalue of a non-normal
    matrix can be parallel. A defective one (too few modes) is refused.
    """
    lam, vec = np.linalg.eig(A)
    order = np.argsort(-np.abs(lam) * K.MODE_ORDER_WEIGHT - np.sign(lam.imag)
                       - 0.5 * np.sign(lam.real), kind="stable")
    lam, vec = lam[order], vec[:, order]
    n = len(lam)
    scale = max(float(np.abs(lam).max()), 1e-300)
    anorm = max(float(np.abs(A).max()), 1e-300)
    used = np.zeros(n, bool)
    out_l, out_v, out_w = [], [], []
    for i in range(n):
        if used[i] or lam[i].imag < 0.0:
            continue
        # relative to the eigenvalue itself (a looser clustering merged distinct modes
        # 5e-8 apart), with a floor at the rounding of the largest
        tol = CLUSTER_REL * abs(lam[i]) + 64.0 * np.finfo(float).eps * scale
        cl = [j for j in range(n) if not used[j] and lam[j].imag >= 0.0
              and abs(lam[j] - lam[i]) <= tol]
        mu = np.mean(lam[cl])
        if len(cl) > 1:
            # a basis of the eigenspace: the right singular vectors of the r smallest
            # singular values of A - mu I
            _u, sv, vh = np.linalg.svd(A - mu * np.eye(n))
            if sv[-len(cl)] > DEFECTIVE_REL * anorm * n:
                raise SolverError(f"a joint state has a defective repeated eigenvalue "
                                  f"{mu:.6g} 1/s (fewer modes than its multiplicity)")
            vecs = [vh[-1 - r].conj() for r in range(len(cl))]
        else:
            vecs = [vec[:, cl[0]]]
        used[cl] = True
        real = mu.imag <= PAIR_REL * abs(mu)
        if not real:
            partners = [j for j in range(n) if not used[j] and lam[j].imag < 0.0
                        and abs(lam[j] - np.conj(mu)) <= tol]
            if len(partners) < len(cl):
                raise SolverError(f"eigenvalue {mu:.6g} 1/s of a joint state has no conjugate")
            used[partners[:len(cl)]] = True
        for v in vecs:
            if real:
                out_l.append(complex(mu.real, 0.0))
                out_v.append(v)
                out_w.append(1.0)
            else:
                out_l += [mu, np.conj(mu)]
                out_v += [v, np.conj(v)]
                out_w += [2.0, 0.0]
    return np.array(out_l), np.array(out_v).T, np.array(out_w)


def _new_stats(max_steps=None):
    st = np.zeros(K.N_STATS)
    st[K.S_MINTRANS] = np.inf
    st[K.S_BUDGET] = np.inf if max_steps is None else float(max_steps)
    return st
