"""Branches of periodic solutions of Eq. (22): HBM and shooting problems, and the driver.

Two discretisations share the continuation core of
:mod:`clampband.analysis.continuation`:

* :class:`HBMProblem`: harmonic balance (AFT) of :mod:`clampband.solvers.hbm`,
  stability by Hill's method;
* :class:`ShootingProblem`: Newton shooting on the exact ``k T`` return map
  (``clampband.solvers.exact.periodic_map``: no truncation, set-valued
  friction, monodromy from state-transition and saltation matrices).

Both continue in the excitation frequency, in the excitation's amplitude ``Z_H``, or in
any parameter of :class:`~clampband.parameters.JointParameters` (``alpha``, ``S``,
``mu``, ...). :func:`frequency_response_branches` computes the whole
frequency response: the period-1 branch over a range, and at every period
doubling a switch to the period-2 (1/2 subharmonic) branch, followed until it
reconnects with the period-1 branch or leaves the range (Fig. 12, Fig. 13).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..contact import ATAN, law_is_exact
from ..dynamics import DynamicSystem
from ..errors import InputError
from ..model.excitation import EXCITATION_FIELDS, HarmonicBase, harmonic
from ..parameters import JointParameters, check_joint_parameters
from ..solvers.hbm import (
    DEFAULT_HARMONICS,
    HarmonicBalance,
    check_hbm_arguments,
    single_thread_blas,
)
from .continuation import (
    Branch,
    ContinuationSettings,
    Problem,
    ReturnMapProblem,
    confirmed_points,
    continue_branch,
    mark_branch_points,
)

F_SCALE = 100.0  # Hz per unit of the scaled frequency (arclength weight of f)
PARAMETER_SCALES = {"frequency_hz": F_SCALE}


def _param_scale(name: str, value: float) -> float:
    if name in PARAMETER_SCALES:
        return PARAMETER_SCALES[name]
    return abs(value) if value != 0 else 1.0


class _ParamMixin:
    """Continuation parameter: the frequency, the excitation's amplitude ``Z_H``, or a
    field of JointParameters."""

    def _setup_param(self, params: JointParameters, parameter: str, frequency_hz,
                     excitation=None):
        self.params = params
        self.parameter = parameter
        self.base_excitation = harmonic(excitation)
        if parameter == "frequency_hz":
            self.frequency_hz = None
            self.p_scale = F_SCALE
        else:
            if parameter in EXCITATION_FIELDS:
                value = self.base_excitation.amplitude_m
            elif params is not None and parameter in params.to_dict():
                value = float(getattr(params, parameter))
            else:
                raise InputError(f"parameter = '{parameter}' is neither the excitation's Z_H "
                                 f"nor a field of JointParameters; allowed: frequency_hz, "
                                 f"Z_H or a field name")
            if frequency_hz is None:
                raise InputError(f"continuation in {parameter} needs a fixed frequency "
                                 f"(frequency_hz = None; allowed: a frequency > 0)")
            self.frequency_hz = float(frequency_hz)
            self.p_scale = _param_scale(parameter, value)
        self._systems: dict[float, DynamicSystem] = {}

    def physical(self, lam: float) -> float:
        return lam * self.p_scale

    def scaled(self, value: float) -> float:
        return value / self.p_scale

    def system_at(self, lam: float) -> DynamicSystem:
        if self.parameter == "frequency_hz":
            return self.base_system
        v = self.physical(lam)
        sys_ = self._systems.get(v)
        if sys_ is None:
            if len(self._systems) > 64:
                self._systems.clear()
            if self.parameter in EXCITATION_FIELDS:  # the experiment's, not the joint's
                sys_ = self.base_system.with_amplitude(v)
            else:
                sys_ = DynamicSystem.from_params(self.params.replace(**{self.parameter: v}),
                                                 excitation=self.base_excitation)
            self._systems[v] = sys_
        return sys_

    def freq_at(self, lam: float) -> float:
        return self.physical(lam) if self.parameter == "frequency_hz" else self.frequency_hz


class HBMProblem(_ParamMixin, Problem):
    """Harmonic balance of Eq. (22), or of any MechanicalSystem, as a continuation problem.

    Unknowns ``y = Q / Z_H`` (Fourier coefficients of every DOF, or of the joint DOFs
    with ``condense``, in the base frequency ``f/k``); ``lambda`` = parameter / scale.
    ``dR/df`` is analytic; for another parameter, ``dR/dp`` is a finite difference of
    the residual (one residual evaluation per corrector iteration, no Jacobian).

    ``system``: a :class:`~clampband.model.system.MechanicalSystem` to continue in the
    frequency (with ``excitation``, its amplitude; ``params`` then unused, may be None);
    default Eq. (22) of ``params``. The monitored ``amplitude`` is that of the first DOF
    (the payload ``z`` of Eq. (22)), ``zr_min`` / ``zr_max`` the extremes of the joint
    DOFs. ``condense`` and ``hill_modes``: see
    :class:`~clampband.solvers.hbm.HarmonicBalance`.
    """

    def __init__(self, params: JointParameters | None, harmonics: int,
                 period_multiple: int = 1, parameter: str = "frequency_hz",
                 frequency_hz: float | None = None, n_time: int | None = None,
                 stability: bool = True, *, system=None, excitation=None,
                 condense: bool = False, hill_modes: int | None = None,
                 stability_method: str = "auto"):
        if system is not None and parameter != "frequency_hz":
            raise InputError(f"parameter = '{parameter}': a given system is continued in "
                             "the frequency only; allowed: frequency_hz")
        self._setup_param(params, parameter, frequency_hz,
                          excitation if system is None else None)
        self.base_system = (DynamicSystem.from_params(params, excitation=self.base_excitation)
                            if system is None else system)
        self.hb = HarmonicBalance(self.base_system, harmonics, period_multiple, n_time,
                                  excitation=excitation, condense=condense,
                                  hill_modes=hill_modes, stability=stability_method)
        self.condense = self.hb.condense
        self.period_multiple = self.hb.k
        self.n = self.hb.n_unknowns
        self.y_scale = self.hb.ZH
        self.stability = stability
        self._hbs: dict[float, HarmonicBalance] = {}
        # the tangent's layout with condense (unknowns: the joint DOFs' harmonics only)
        self._joint_index = np.arange(self.hb.n_joints, dtype=np.int64)
        self._no_dofs = np.empty(0, np.int64)
        self._corrector_work = None  # (hb, work arrays) of the compiled corrector

    def hb_at(self, lam: float) -> HarmonicBalance:
        if self.parameter == "frequency_hz":
            return self.hb
        v = self.physical(lam)
        hb = self._hbs.get(v)
        if hb is None:
            if len(self._hbs) > 64:
                self._hbs.clear()
            hb = self.hb.retarget(self.system_at(lam))
            self._hbs[v] = hb
        return hb

    def evaluate(self, y, lam, jacobian=True):
        Q = y * self.y_scale
        hb = self.hb_at(lam)
        f = self.freq_at(lam)
        if not jacobian:
            return hb.residual(Q, f, jacobian=False)
        R, J, dRdf = hb.residual(Q, f)
        if self.parameter == "frequency_hz":
            return R, J * self.y_scale, dRdf * self.p_scale
        h = 1e-6 * max(abs(lam), 1e-3)
        Rp = self.hb_at(lam + h).residual(Q, f, jacobian=False)
        Rm = self.hb_at(lam - h).residual(Q, f, jacobian=False)
        return R, J * self.y_scale, (Rp - Rm) / (2 * h)

    def corrector(self, u_pred, t, s):
        """The bordered Newton corrector in one compiled call (frequency, uncondensed).

        The loop of :func:`clampband.analysis.continuation._corrector_raw` with the same
        residual, steps and tests (:func:`~clampband.solvers._hbm_kernels.
        bordered_newton_kernel`); None (the Python loop) in a parameter other than the
        frequency or with ``condense``.
        """
        if self.parameter != "frequency_hz" or self.hb.condense:
            return None
        from ..solvers._hbm_kernels import bordered_newton_kernel

        hb, n = self.hb, self.n
        w = self._corrector_work
        if w is None or w[0] is not hb:
            w = self._corrector_work = (hb, np.empty(n + 1), np.empty(n), np.empty((n, n)),
                                        np.empty(n), np.empty(n), np.empty((n + 1, n + 1)),
                                        np.empty(n + 1), np.empty(n + 1))
        _, u, R, J, dRdf, Q, B, rhs, du = w
        U3 = hb._UVA
        status, it = bordered_newton_kernel(
            np.ascontiguousarray(u_pred, dtype=float), np.ascontiguousarray(t, dtype=float),
            int(s.max_iter), float(s.tol), float(s.step_tol), float(self.y_scale),
            float(self.p_scale), float(hb.k), hb.H, hb.joint_dofs, hb.linear_dofs, hb.K, hb.C,
            hb.M, hb.F,
            hb.Fv, hb.Fa, hb._row_weight_full, hb._cosp, hb._sinp, hb._jp, hb.mode, u, R, J,
            dRdf, hb._Gw, hb._DZ, hb._DV, hb._DA, U3[0], U3[1], U3[2], hb._T3, hb._AB, hb._S,
            Q, B, rhs, du)
        if status == 0:
            return True, u.copy(), J.copy(), dRdf.copy(), int(it), ""
        msg = {1: "residual not finite", 2: "singular bordered Jacobian"}.get(
            int(status), f"no convergence in {s.max_iter} iterations")
        return False, u.copy(), None, None, int(it), msg

    def tangent(self, Jy, Rl, t_prev):
        """:func:`~clampband.analysis.continuation.branch_tangent` in one compiled call."""
        from ..solvers._hbm_kernels import bordered_tangent_kernel

        hb = self.hb
        t = np.empty(Jy.shape[0] + 1)
        full = not hb.condense  # condensed: the unknowns are the joint DOFs' alone
        if not bordered_tangent_kernel(np.ascontiguousarray(Jy, dtype=float),
                                       np.ascontiguousarray(Rl, dtype=float),
                                       np.ascontiguousarray(t_prev, dtype=float), t,
                                       hb.n_dofs if full else hb.n_joints, hb.H,
                                       hb.joint_dofs if full else self._joint_index,
                                       hb.linear_dofs if full else self._no_dofs):
            raise np.linalg.LinAlgError("singular or non-finite bordered tangent system")
        return t

    def monitor(self, y, lam):
        Q = y * self.y_scale
        hb = self.hb_at(lam)
        f = self.freq_at(lam)
        amp, mean, zr_min, zr_max = hb.orbit_summary(hb.full(Q, f))
        out = {"amplitude": amp, "mean": mean, "zr_min": zr_min, "zr_max": zr_max}
        if self.stability:
            out["multipliers"] = hb.multipliers(Q, f)
        if self.period_multiple > 1:
            out["subharmonic_norm"] = _odd_norm(Q.reshape(-1, hb.nh), self.period_multiple) / \
                self.y_scale
        return out


def _odd_norm(Qm, k):
    """Size of the harmonics of ``f/k`` that are not harmonics of ``f`` (the subharmonic part)."""
    H = (Qm.shape[1] - 1) // 2
    j = np.arange(1, H + 1)
    sel = (j % k) != 0
    return float(np.sqrt(np.sum(Qm[:, 2 * j[sel] - 1] ** 2 + Qm[:, 2 * j[sel]] ** 2)))


class ShootingProblem(_ParamMixin, Problem):
    """Shooting on the ``k T`` return map as a continuation problem.

    Unknowns ``y = x0 / scale`` (the state at excitation phase 0, scaled by
    ``Z_H`` and ``Z_H 2 pi F_SCALE``); residual ``(P^k(x0) - x0) / scale``,
    Jacobian ``M - I`` (monodromy ``M``, exact), ``dR/dlambda`` by a central
    difference of the map in the parameter. Multipliers: eigenvalues of ``M``.
    """

    def __init__(self, params: JointParameters, period_multiple: int = 1,
                 parameter: str = "frequency_hz", frequency_hz: float | None = None,
                 settings: dict | None = None, samples_per_period: int = 256,
                 excitation=None):
        self._setup_param(params, parameter, frequency_hz, excitation)
        self.base_system = DynamicSystem.from_params(params, excitation=self.base_excitation)
        check_hbm_arguments(1, period_multiple)
        self.period_multiple = int(period_multiple)
        self.n = 4
        ZH = self.base_system.amplitude_m or 1e-3  # the state's scale (free vibration: 1 mm)
        self.scale = np.array([ZH, ZH, ZH * 2 * math.pi * F_SCALE, ZH * 2 * math.pi * F_SCALE])
        self.settings = settings
        from ..solvers.exact import periodic_map

        self._map = periodic_map
        self.spp = samples_per_period
        self.calls = 0

    def _pmap(self, x, lam, k=None):
        self.calls += 1
        return self._map(self.system_at(lam), self.freq_at(lam), x,
                         self.period_multiple if k is None else k, self.settings)

    def evaluate(self, y, lam, jacobian=True):
        x = y * self.scale
        try:
            xe, M = self._pmap(x, lam)
        except Exception as exc:  # KernelError of the exact solver: a numerical failure
            raise RuntimeError(str(exc)) from exc
        R = (xe - x) / self.scale
        if not jacobian:
            return R
        J = (M - np.eye(4)) * self.scale[None, :] / self.scale[:, None]
        h = 1e-6 * max(abs(lam), 1e-2)
        xp, _ = self._pmap(x, lam + h)
        xm, _ = self._pmap(x, lam - h)
        return R, J, (xp - xm) / (2 * h) / self.scale

    def orbit(self, y, lam):
        """States over one period ``k T`` (uniform samples)."""
        x = y * self.scale
        f = self.freq_at(lam)
        system = self.system_at(lam)
        from ..solvers import exact

        _, xs, _ = exact.simulate(system, f, x, self.period_multiple / f * (1 - 1e-12),
                                  self.spp, self.settings)
        return xs

    def monitor(self, y, lam):
        xs = self.orbit(y, lam)
        z = xs[:, 0]
        _, M = self._pmap(y * self.scale, lam)
        out = {"amplitude": 0.5 * float(z.max() - z.min()), "mean": float(z.mean()),
               "zr_min": float(xs[:, 1].min()), "zr_max": float(xs[:, 1].max()),
               "multipliers": np.linalg.eigvals(M), "monodromy": M}
        if self.period_multiple > 1:
            x1, _ = self._pmap(y * self.scale, lam, k=1)
            out["subharmonic_norm"] = float(np.max(np.abs(x1 - y * self.scale) / self.scale))
        return out


class AssemblyShootingProblem(ReturnMapProblem):
    """Shooting on the exact ``k T`` return map of any MechanicalSystem, in the frequency.

    The exact solver's general path (its combined contact states' modal solutions and
    monodromy); :class:`~clampband.analysis.continuation.ReturnMapProblem` with the
    displacements scaled by ``Z_H``, the velocities by ``Z_H 2 pi F_SCALE``. Outputs as
    Eq. (22)'s :class:`ShootingProblem`: the amplitude and mean of DOF 0 (the payload's
    interface), the extremes of the joint DOFs.
    """

    def __init__(self, system, excitation, period_multiple: int = 1,
                 settings: dict | None = None, samples_per_period: int = 256):
        from ..model.excitation import harmonic
        from ..solvers.exact import ExactSolver
        from ..solvers.exact_assembled import AssembledExact

        check_hbm_arguments(1, period_multiple)
        exc = harmonic(excitation)
        self.system = system
        self.period_multiple = int(period_multiple)
        n = system.n_dofs
        self.n = 2 * n
        Z = exc.amplitude_m if exc.amplitude_m > 0 else 1e-3
        self.F_SCALE = self.p_scale = F_SCALE
        self.scale = np.concatenate([np.full(n, Z), np.full(n, Z * 2 * math.pi * F_SCALE)])
        options = ExactSolver.check_options({**(settings or {}),
                                             "samples_per_period": samples_per_period})
        self._exact = AssembledExact(system, exc, options)
        self.calls = 0

    def period_map(self, frequency_hz, x, k):
        return self._exact.map(x, k, frequency_hz)

    def orbit_at(self, frequency_hz, x):
        from ..solvers.exact_assembled import _new_stats

        return self._exact.sample(x, self.period_multiple, frequency_hz, _new_stats())[1]

    def describe(self, xs, frequency_hz):
        z, u = xs[:, 0], xs[:, list(self.system.joint_dofs)]
        return {"amplitude": 0.5 * float(z.max() - z.min()), "mean": float(z.mean()),
                "zr_min": float(u.min()), "zr_max": float(u.max())}


# --- starting points ------------------------------------------------------------

def start_from_time(params: JointParameters, frequency_hz: float, x0=None, settings=None,
                    excitation=None):
    """A stable steady state by the time solver (guess for HBM and shooting)."""
    from ..solvers.time_integration import steady_state

    ss = steady_state(DynamicSystem.from_params(params, excitation=excitation), frequency_hz,
                      x0, settings)
    ss.raise_for_status()
    return ss


def start_state(params: JointParameters, frequency_hz: float, method: str,
                excitation=None):
    """The stable steady state a branch of Eq. (22) starts from (its guess).

    The exact solver's where its law is the branch's: shooting (the exact map itself),
    or harmonic balance without friction (``mu = 0``: the arc-tangent law is the sign
    law); else, or where the exact solution fails, the time solver's
    (:func:`start_from_time`). Why: the exact steady state at 20 Hz from rest takes
    ~1 ms, the time solver's ~50-130 ms (the flange's stiffness), some 15-30 % of a
    whole 20-600 Hz HBM continuation at ``mu = 0``; the corrected start is the same
    orbit (the branches equal to 1e-12, ``tests/test_hbm_stability.py``).
    """
    from ..solvers.base import SolverError
    from ..solvers.exact import steady_state as exact_steady_state

    if method == "shooting" or law_is_exact(params.mu, ATAN):
        try:
            ss = exact_steady_state(DynamicSystem.from_params(params, excitation=excitation),
                                    frequency_hz)
            if ss.ok and ss.stable:
                return ss
        except SolverError:
            pass
    return start_from_time(params, frequency_hz, excitation=excitation)


def hbm_start(problem: HBMProblem, ss) -> np.ndarray:
    """HBM unknowns of a sampled steady state of period ``k T``."""
    k = problem.period_multiple
    x = ss.x
    if ss.period_multiple != k:  # e.g. a period-1 state as a guess for k = 2: repeat it
        reps = k // max(ss.period_multiple, 1)
        x = np.tile(x, (max(reps, 1), 1))
    return problem.hb.unknowns(problem.hb.guess_from_samples(x)) / problem.y_scale


# --- the frequency response: period-1 branch + subharmonic branches -----------------

@dataclass
class BranchSet:
    """The branches of a frequency response with their bifurcations (Fig. 13 by continuation)."""

    params: JointParameters
    method: str
    harmonics: int | None
    f_range: tuple[float, float]
    branches: list[Branch]
    folds_hz: list[float] = field(default_factory=list)
    period_doublings_hz: list[float] = field(default_factory=list)
    neimark_sacker_hz: list[float] = field(default_factory=list)
    wall_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    excitation: HarmonicBase = field(default_factory=harmonic)  # the base's, stored once

    def to_json(self) -> dict:
        return {
            "method": self.method, "harmonics": self.harmonics,
            "Z_H_m": self.excitation.amplitude_m,
            "range_hz": list(self.f_range),
            "branches": [{"period_multiple": b.period_multiple,
                          "frequency_hz": b.value.tolist(),
                          "amplitude_m": b.amplitude.tolist(),
                          "stable": [bool(v) for v in b.stable],
                          "floquet_max_abs": b.floquet_max_abs.tolist(),
                          "end_reason": b.end_reason, "ended_early": b.ended_early,
                          "special_points": [p.to_json() for p in b.special],
                          **{k: b.extra[k] for k in ("stability_method", "stability_fallbacks")
                             if k in b.extra}}
                         for b in self.branches],
            "folds_hz": list(self.folds_hz),
            "period_doublings_hz": list(self.period_doublings_hz),
            "neimark_sacker_hz": list(self.neimark_sacker_hz),
            "wall_time_s": self.wall_time_s, "notes": list(self.notes),
        }

    def to_xarray(self):
        """One Dataset: branch points along ``point``, with ``branch`` and ``period_multiple``."""
        import xarray as xr

        rows = [(i, b, j) for i, b in enumerate(self.branches) for j in range(len(b.value))]
        ds = xr.Dataset(
            {"frequency": ("point", np.array([b.value[j] for _, b, j in rows]),
                           {"units": "Hz"}),
             "amplitude": ("point", np.array([b.amplitude[j] for _, b, j in rows]),
                           {"units": "m", "long_name": "payload amplitude (half p-p of z)"}),
             "stable": ("point", np.array([bool(b.stable[j]) for _, b, j in rows], bool)),
             "floquet_max_abs": ("point", np.array([b.floquet_max_abs[j] for _, b, j in rows]),
                                 {"units": "1", "long_name": "largest Floquet multiplier "
                                                             "modulus"}),
             "branch": ("point", np.array([i for i, _, _ in rows]),
                        {"units": "1", "long_name": "branch index"}),
             "period_multiple": ("point", np.array([b.period_multiple for _, b, _ in rows]),
                                 {"units": "1"})},
            attrs={"method": self.method, "harmonics": -1 if self.harmonics is None
                   else self.harmonics, "folds_hz": np.array(self.folds_hz, float),
                   "period_doublings_hz": np.array(self.period_doublings_hz, float),
                   "wall_time_s": self.wall_time_s,
                   "excitation_Z_H_m": self.excitation.amplitude_m,
                   "stability_method": ", ".join(sorted({str(b.extra.get("stability_method",
                                                                         self.method))
                                                         for b in self.branches})),
                   **({} if self.params is None else
                      {f"param_{k}": v for k, v in self.params.to_dict().items()})})
        return ds

    def plot(self, ax=None, path=None, sweep=None, log=True):
        """Branches, stable solid and unstable dashed, with ``sweep``'s points on top.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.branches import plot_branches
        from ..plotting.common import finish

        return finish(plot_branches(self, ax=ax, sweep=sweep, log=log), path)


def default_settings(method: str) -> ContinuationSettings:
    if method == "hbm":
        return ContinuationSettings(ds=0.02, ds_min=1e-5, ds_max=0.3, tol=1e-8, step_tol=1e-7,
                                    max_steps=20000)
    return ContinuationSettings(ds=0.02, ds_min=1e-5, ds_max=0.3, tol=1e-9, step_tol=1e-8,
                                max_steps=20000)


def make_problem(method, params, k, harmonics=None, parameter="frequency_hz",
                 frequency_hz=None, settings=None, model=None, stability_method="auto",
                 excitation=None):
    """The continuation problem of ``method``; ``model``: None (Eq. (22) of ``params``
    under ``excitation``, default the paper's) or ``(system, excitation, condense,
    hill_modes)`` of a MechanicalSystem (shooting: in the frequency; ``condense`` and
    ``hill_modes`` are HBM's). ``stability_method``: HBM's (see
    :class:`~clampband.solvers.hbm.HarmonicBalance`)."""
    if method == "hbm":
        system, excitation, condense, hill_modes = model or (None, excitation, False, None)
        return HBMProblem(params, k * (harmonics or DEFAULT_HARMONICS), k, parameter,
                          frequency_hz, system=system, excitation=excitation,
                          condense=condense, hill_modes=hill_modes,
                          stability_method=stability_method)
    if method == "shooting":
        if model is not None:
            if parameter != "frequency_hz":
                raise InputError(f"parameter = '{parameter}' with a given system; allowed: "
                                 "frequency_hz")
            return AssemblyShootingProblem(model[0], model[1], k, settings)
        return ShootingProblem(params, k, parameter, frequency_hz, settings,
                               excitation=excitation)
    raise InputError(f"method = '{method}'; allowed: hbm, shooting")


def switch_at_period_doubling(method, params, branch: Branch, sp, harmonics=None,
                              solver_settings=None, delta=0.05, model=None,
                              stability_method="auto", excitation=None):
    """Start of the period-2 branch at a period doubling ``sp`` of a period-k branch.

    Returns ``(problem, y, lam, tangent)`` on the period-``2k`` branch, or None.
    The new branch leaves the old one along the critical Floquet mode: for
    shooting the eigenvector of the monodromy for the multiplier -1; for HBM the
    null vector of the harmonics of ``f/2k`` that are not harmonics of ``f/k``
    (that block of the ``2k`` Jacobian is singular exactly at the doubling).
    A point at distance ``delta`` along that mode is corrected with the
    period-``2k`` residual under ``mode^T (y - y*) = delta``.
    """
    k2 = 2 * branch.period_multiple
    prob = make_problem(method, params, k2, harmonics, settings=solver_settings, model=model,
                        stability_method=stability_method, excitation=excitation)
    lam = sp.value / prob.p_scale
    if method == "shooting":
        old = make_problem(method, params, branch.period_multiple,
                           settings=solver_settings, model=model, excitation=excitation)
        y_star = sp.y * old.scale / prob.scale
        M = old.monitor(sp.y, sp.lam)["monodromy"]
        mu, V = np.linalg.eig(M)
        i = int(np.argmin(np.abs(mu + 1.0)))
        v = np.real(V[:, i]) / prob.scale
    else:
        old_hb = make_problem(method, params, branch.period_multiple, harmonics,
                              model=model, excitation=excitation).hb
        y_star = prob.hb.embed(sp.y, old_hb.H, old_hb.k)
        _, J, _ = prob.evaluate(y_star, lam)
        H = prob.hb.H
        nh = prob.hb.nh
        j = np.arange(1, H + 1)
        odd = j[(j * branch.period_multiple) % k2 != 0]
        idx = np.concatenate([[d * nh + 2 * jj - 1, d * nh + 2 * jj]
                              for d in range(prob.n // nh) for jj in odd]).astype(int)
        _, _, Vt = np.linalg.svd(J[np.ix_(idx, idx)])
        v = np.zeros(prob.n)
        v[idx] = Vt[-1]
    v = v / np.linalg.norm(v)
    n = prob.n
    # correct R2(y, lam) = 0 with v.(y - y*) = delta: bordered Newton in (y, lam)
    for sign in (1.0, -1.0):
        y = y_star + sign * delta * v
        lam_c = lam
        ok = False
        for _ in range(30):
            R, Jy, Rl = prob.evaluate(y, lam_c)
            A = np.zeros((n + 1, n + 1))
            A[:n, :n] = Jy
            A[:n, n] = Rl
            A[n, :n] = v
            rhs = -np.concatenate([R, [v @ (y - y_star) - sign * delta]])
            try:
                du = np.linalg.solve(A, rhs)
            except np.linalg.LinAlgError:
                break
            y = y + du[:n]
            lam_c = lam_c + du[n]
            if np.max(np.abs(du)) < 1e-9 and np.max(np.abs(R)) < 1e-7:
                ok = True
                break
        if ok:
            R, Jy, Rl = prob.evaluate(y, lam_c)
            # tangent pointing away from the doubling (growing subharmonic part)
            t0 = np.concatenate([sign * v, [0.0]])
            return prob, y, lam_c, prob.tangent(Jy, Rl, t0)
    return None


def frequency_response_branches(params: JointParameters, f_from: float, f_to: float,
                                method: str = "hbm", harmonics: int | None = None,
                                settings: ContinuationSettings | None = None,
                                solver_settings: dict | None = None,
                                follow_subharmonics: bool = True,
                                max_branches: int = 6, *, system=None, excitation=None,
                                condense: bool = False,
                                hill_modes: int | None = None,
                                stability_method: str = "auto",
                                refine: bool = True) -> BranchSet:
    """Period-1 branch over ``[f_from, f_to]`` and the subharmonic branches from its doublings.

    Parameters
    ----------
    params : parameter set
    f_from, f_to : frequency range (Hz), ``0 < f_from < f_to``
    method : ``hbm`` (harmonic balance, ``harmonics`` per excitation harmonic; the
        period-``k`` branch uses ``k H`` harmonics of ``f/k``) or ``shooting``
        (exact return map)
    settings : step control (default :func:`default_settings`)
    solver_settings : settings of the exact map (shooting)
    follow_subharmonics : switch to and follow the period-2 branch at each doubling
    system, excitation : a :class:`~clampband.model.system.MechanicalSystem` and its
        excitation (amplitude ``Z_H``) in place of Eq. (22) of ``params`` (``params``
        then None or unused; ``method`` hbm, or shooting on the exact solver's general
        path; the start point by the time solver). Without ``system``, ``excitation``
        is Eq. (22)'s (a HarmonicBase or an amplitude in m; default the paper's 1 mm).
    condense, hill_modes : HBM with the linear DOFs condensed, Hill's method on a
        Craig-Bampton reduction (see :class:`~clampband.solvers.hbm.HarmonicBalance`)
    stability_method : HBM's stability: ``auto`` (default: the exact one-period map where
        the balance's law is the exact solver's, else Hill), ``hill`` or ``monodromy``
    refine : HBM: locate every special point again by shooting on the exact return map
        (:func:`refine_by_shooting`); the summaries list the confirmed points only

    Returns
    -------
    BranchSet
    """
    if system is None:
        check_joint_parameters("params", params)
        model = None
    else:
        model = (system, excitation, V.flag("condense", condense), hill_modes)
    f_from, f_to = V.frequency("f_from", f_from), V.frequency("f_to", f_to)
    if not f_to > f_from:
        raise InputError(f"frequency range {f_from:g}..{f_to:g} Hz: need f_from < f_to")
    V.choice("method", method, ("hbm", "shooting"))
    if method == "hbm":
        H = DEFAULT_HARMONICS if harmonics is None else harmonics
        check_hbm_arguments(H)
    else:
        H = None
    t0 = time.perf_counter()
    cs = settings or default_settings(method)
    branches, notes = [], []
    with single_thread_blas():
        if model is None:
            ss = start_state(params, f_from, method, excitation)
        else:
            from ..solvers.time_integration import TimeIntegrationSolver

            ss = TimeIntegrationSolver(system, excitation).solve(f_from).raise_for_status()
        prob = make_problem(method, params, 1, H, settings=solver_settings, model=model,
                            stability_method=stability_method,
                            excitation=excitation if model is None else None)
        y0 = hbm_start(prob, ss) if method == "hbm" else ss.x0 / prob.scale
        if method == "hbm" and model is not None:
            y0 = _start_through_smoothing(prob, y0, f_from, model, H, stability_method,
                                          cs)
        bounds = (f_from / prob.p_scale, f_to / prob.p_scale)
        main = continue_branch(prob, y0, f_from / prob.p_scale, bounds, cs, +1,
                               method=method, harmonics=H)
        _note_stability(main, prob)
        branches.append(main)
        queue = [main]
        while follow_subharmonics and queue and len(branches) < max_branches:
            b = queue.pop(0)
            if b.period_multiple >= 4:
                continue
            for sp in [p for p in b.special if p.kind == "period_doubling"]:
                if any(abs(sp.value - q.value) < 0.05 for br in branches[1:]
                       for q in br.special if q.kind == "period_doubling") and b is not main:
                    continue  # the other end of a branch already followed
                if _near_existing_start(branches, sp, b):
                    continue
                start = switch_at_period_doubling(method, params, b, sp, H, solver_settings,
                                                  model=model,
                                                  stability_method=stability_method,
                                                  excitation=excitation
                                                  if model is None else None)
                if start is None:
                    notes.append(f"branch switching at {sp.value:.4g} Hz failed")
                    continue
                p2, y2, l2, t2 = start
                thr = 0.02
                start_norm = p2.monitor(y2, l2).get("subharmonic_norm", 1.0)

                def stop(y, lam, info, thr=thr, start_norm=start_norm,
                         k_old=b.period_multiple):
                    sn = info.get("subharmonic_norm")
                    if sn is not None and sn < min(thr, 0.5 * start_norm):
                        return (f"reconnected with the period-{k_old} branch "
                                f"near {lam * F_SCALE:.6g} Hz")
                    return ""

                nb = continue_branch(p2, y2, l2, bounds, cs, tangent=t2, stop=stop,
                                     method=method, harmonics=H)
                nb.extra["born_at_hz"] = sp.value
                _note_stability(nb, p2)
                branches.append(nb)
                queue.append(nb)
        mark_branch_points(branches)
        if method == "hbm" and refine:
            notes.extend(refine_by_shooting(branches, params, H, model, excitation,
                                            solver_settings))
    fset = BranchSet(params=params, method=method, harmonics=H, f_range=(f_from, f_to),
                     branches=branches, notes=notes, excitation=harmonic(excitation))
    fset.folds_hz = confirmed_points(branches, "fold")
    fset.period_doublings_hz = confirmed_points(branches, "period_doubling")
    fset.neimark_sacker_hz = confirmed_points(branches, "neimark_sacker")
    fset.wall_time_s = time.perf_counter() - t0
    return fset


#: half-width (Hz, at least; 1 % of the frequency above 200 Hz) of the window in which a
#: harmonic-balance special point is located again by shooting: the balance's doublings
#: lie 0.2-1 Hz from the exact map's at H = 10 and do not converge in H (the non-smooth
#: law's harmonics decay slowly), so the exact map's value is the one reported
REFINE_WINDOW_HZ = 2.0


def refine_by_shooting(branches, params, harmonics, model=None, excitation=None,
                       solver_settings=None) -> list[str]:
    """Locate each special point of harmonic-balance ``branches`` again on the exact map.

    From the balance's located point (its phase-0 state, the exact solver's start; else
    the branch's corrected points beside it), the same-period orbit is continued by
    shooting both ways
    across a window of :data:`REFINE_WINDOW_HZ` around it. A point of the same kind found
    there replaces the balance's value and bracket (``refined = "shooting"``, the
    balance's value kept as ``hbm_value``); none, on a window crossed from end to end,
    marks it ``"unconfirmed"`` (a truncation artefact). Where the exact map fails (too
    many switches, grazing) the point is left as the balance found it, with a note.
    Returns the notes.
    """
    from ..solvers.hbm_stability import phase_zero_state

    notes = []
    for b in branches:
        if not b.special:
            continue
        k = b.period_multiple
        try:
            hp = make_problem("hbm", params, k, harmonics, model=model,
                              stability_method="hill", excitation=None
                              if model is not None else excitation)
            sp_prob = make_problem("shooting", params, k, settings=solver_settings,
                                   model=model, excitation=None if model is not None
                                   else excitation)
        except Exception as exc:  # noqa: BLE001  (the exact map does not apply: a note)
            notes.append(f"the period-{k} branch's special points were not checked by "
                         f"shooting: {exc}")
            continue
        cs = default_settings("shooting")
        n = hp.hb.n_dofs
        for sp in b.special:
            if sp.refined:
                continue  # a branch point: no fold to locate
            half = max(REFINE_WINDOW_HZ, 0.01 * sp.value)
            bounds = (sp_prob.scaled(sp.value - half), sp_prob.scaled(sp.value + half))
            # starts: the located point itself, then the corrected points around it (at a
            # fold the exact map's own fold may lie just beyond the balance's)
            j = min(max(sp.index, 0), len(b.value) - 1)
            starts = [(sp.y[:hp.n], sp.value)] + [
                (b.y[i], float(b.value[i])) for i in (j, j + 1) if i < len(b.value)
                and abs(b.value[i] - sp.value) < half]
            found, crossed = [], True
            try:
                for y_h, f_s in starts:
                    Q = np.ascontiguousarray(hp.hb.full(y_h * hp.y_scale, f_s), float).ravel()
                    H = (Q.size // n - 1) // 2
                    x0 = phase_zero_state(Q, n, H, 2.0 * math.pi * f_s / k, np.empty(2 * n))
                    runs = [continue_branch(sp_prob, x0 / sp_prob.scale, sp_prob.scaled(f_s),
                                            bounds, cs, d, method="shooting") for d in (1, -1)]
                    if any(len(r.value) for r in runs):
                        break
                for br in runs:
                    found += [q for q in br.special if q.kind == sp.kind]
                    crossed = crossed and br.end_reason.startswith("reached the bound")
            except Exception as exc:  # noqa: BLE001  (a failed check is a note)
                notes.append(f"the {sp.kind.replace('_', ' ')} at {sp.value:.6g} Hz was not "
                             f"checked by shooting: {exc}")
                continue
            sp.hbm_value = sp.value
            if found:
                q = min(found, key=lambda q: abs(q.value - sp.value))
                sp.value, sp.lam, sp.bracket = q.value, q.lam, q.bracket
                sp.multipliers = q.multipliers
                sp.refined = "shooting"
            elif crossed:
                sp.refined = "unconfirmed"
                notes.append(f"the balance's {sp.kind.replace('_', ' ')} at "
                             f"{sp.hbm_value:.6g} Hz (period {k}) is not on the exact map "
                             f"within {half:g} Hz: a truncation artefact, left out of the "
                             "summaries")
            else:
                sp.hbm_value = math.nan
                notes.append(f"the {sp.kind.replace('_', ' ')} at {sp.value:.6g} Hz was not "
                             "checked by shooting: its continuation ended early")
    return notes


#: the friction smoothings (m/s) a balance's start is corrected through, coarse to fine,
#: where it does not converge at the system's own
START_SMOOTHINGS = (1e-4, 1e-5)


def _start_through_smoothing(prob, y0, f_hz, model, H, stability_method, cs):
    """The balance's start ``y0``, corrected through coarser friction smoothings first
    where it does not converge at the system's own.

    At a small ``eps`` (e.g. ``--set eps=1e-6``, which a flexible payload's accuracy asks
    for, docs/structures.md) the friction law is nearly a step, and a low-H balance's
    Newton stalls from the time solver's orbit (two-mass payload, H = 5: residual 1e-3).
    Corrected at 1e-4, then 1e-5 m/s, each from the last, it converges at the system's
    own. Returns the start (the input where no coarser smoothing helps: the continuation
    then says so).
    """
    import dataclasses

    from .continuation import _correct_fixed

    lam0 = f_hz / prob.p_scale
    ok, y, _ = _correct_fixed(prob, np.array(y0, float), lam0, cs)
    if ok:
        return y
    system, excitation, condense, hill_modes = model
    own = min(j.eps for j in system.joints)
    y = np.array(y0, float)
    for eps in [e for e in START_SMOOTHINGS if e > own]:
        coarse = dataclasses.replace(system, joints=tuple(
            dataclasses.replace(j, eps=max(j.eps, eps)) for j in system.joints))
        p_eps = make_problem("hbm", None, 1, H, model=(coarse, excitation, condense,
                                                       hill_modes),
                             stability_method=stability_method)
        ok, y_eps, _ = _correct_fixed(p_eps, y, lam0, cs)
        if ok:
            y = y_eps
    ok, y_own, _ = _correct_fixed(prob, y, lam0, cs)
    return y_own if ok else np.array(y0, float)


def _note_stability(branch: Branch, problem) -> None:
    """Record on an HBM branch how its stability was computed (and where the exact map
    failed and Hill's method stood in)."""
    hb = getattr(problem, "hb", None)
    if hb is not None:
        branch.extra["stability_method"] = hb.stability_method
        branch.extra["stability_fallbacks"] = int(hb.stability_fallbacks)


def _near_existing_start(branches, sp, b):
    """A doubling that is the birth or the reconnection of a branch already followed."""
    for br in branches:
        if br is b or br.period_multiple != 2 * b.period_multiple:
            continue
        if abs(br.extra.get("born_at_hz", -1e9) - sp.value) < 0.5:
            return True
        if "reconnected" in br.end_reason and len(br.value) and \
                abs(br.value[-1] - sp.value) < max(1.0, 0.01 * sp.value):
            return True
    return False
