"""Pseudo-arclength continuation of periodic solutions, with bifurcation detection.

One continuation core for every discretisation: a :class:`Problem` gives the
residual ``R(y, lambda)`` of a periodic orbit (harmonic balance, or
shooting on the exact return map) and its Jacobians in scaled variables;
:func:`continue_branch` follows the solution curve
``{(y, lambda): R = 0}`` through folds by Keller's pseudo-arclength method:

* predictor: along the unit tangent ``t`` of the curve, solved from
  ``[R_y R_lambda; t_prev^T] t = [0; 1]``;
* corrector: Newton on ``R(u) = 0, t^T (u - u_pred) = 0`` (bordered system);
* adaptive step: grows after quick convergence, shrinks after slow
  convergence, after a turn of the tangent above ``max_angle``, and halves
  after a failed corrector; a corrector that still fails at ``ds_min`` ends
  the branch with the reason recorded (:attr:`Branch.end_reason`).

Bifurcations are detected by sign changes of test functions between two
accepted points and located by a secant search in arclength (each trial
point is a corrected point of the branch):

* fold (saddle-node): the ``lambda`` component of the tangent;
* period doubling: ``prod(mu_i + 1)`` over the Floquet multipliers (real;
  a real multiplier crosses -1);
* Neimark-Sacker: the number of complex multipliers outside the unit circle
  changes (located by the modulus of the leaving pair).

In the piecewise-smooth clamp band system a test function may jump across
zero rather than pass through it (a contact or stick-slip event changing
the orbit's topology); the location is then the jump, to the bracket
width, and is flagged ``smooth=False``.
"""

from __future__ import annotations

import abc
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

from ..errors import InputError


class Problem(abc.ABC):
    """What a discretisation gives the continuation core (all in scaled variables).

    Subclasses set ``n`` (number of unknowns ``y``), ``period_multiple`` and
    ``parameter`` (name of ``lambda``), and implement :meth:`evaluate`; the
    other methods have defaults.
    """

    n: int = 0
    period_multiple: int = 1
    parameter: str = "frequency_hz"

    @abc.abstractmethod
    def evaluate(self, y: np.ndarray, lam: float, jacobian: bool = True):
        """``R`` (and, with ``jacobian``, ``dR/dy`` and ``dR/dlambda``)."""

    def monitor(self, y: np.ndarray, lam: float) -> dict:
        """Outputs of a converged point: ``amplitude`` (m) and ``multipliers`` (or None)."""
        return {}

    def physical(self, lam: float) -> float:
        """The parameter value (SI) of ``lambda``."""
        return lam

    def tangent(self, Jy: np.ndarray, Rl: np.ndarray, t_prev: np.ndarray) -> np.ndarray:
        """The branch's unit tangent at a point (:func:`branch_tangent`; a problem may
        compute the same compiled)."""
        return branch_tangent(Jy, Rl, t_prev)


class ReturnMapProblem(Problem):
    """Shooting on a ``k T`` return map, in the frequency, for a model that gives the map.

    Unknowns ``y = x0 / scale`` (the state at phase 0), parameter ``lam = f / F_SCALE``;
    residual ``(P^k(x0) - x0) / scale``, ``dR/dy = M - I`` (scaled, ``M`` the monodromy),
    ``dR/dlam`` by a central difference of the map. Multipliers: eigenvalues of ``M``.
    Subclasses set ``n``, ``scale``, ``F_SCALE``, ``period_multiple`` and give
    :meth:`period_map` (``(P^k(x), M)`` at ``f``), :meth:`orbit_at` (the states over
    ``k T``) and :meth:`describe` (a converged orbit's outputs); a solver's failure there
    is a :class:`~clampband.solvers.base.SolverError`.
    """

    parameter = "frequency_hz"
    F_SCALE = 1.0
    calls = 0

    @abc.abstractmethod
    def period_map(self, frequency_hz: float, x: np.ndarray, k: int):
        """``(P^k(x), M)``: the state after ``k`` periods and its monodromy."""

    @abc.abstractmethod
    def orbit_at(self, frequency_hz: float, x: np.ndarray) -> np.ndarray:
        """The states over ``k T`` from ``x`` (uniform samples)."""

    def describe(self, xs: np.ndarray, frequency_hz: float) -> dict:
        """A converged orbit's outputs (``amplitude`` at least)."""
        return {}

    def physical(self, lam):
        return lam * self.F_SCALE

    def scaled(self, value):
        return value / self.F_SCALE

    def _pmap(self, x, lam, k=None):
        from ..solvers.base import SolverError

        self.calls += 1
        f = self.physical(lam)
        if not (f > 0 and math.isfinite(f)):
            raise RuntimeError(f"frequency {f:g} Hz is not > 0")
        try:
            return self.period_map(f, x, self.period_multiple if k is None else k)
        except SolverError as exc:
            raise RuntimeError(str(exc)) from exc

    def evaluate(self, y, lam, jacobian=True):
        x = y * self.scale
        xe, M = self._pmap(x, lam)
        R = (xe - x) / self.scale
        if not jacobian:
            return R
        J = (M - np.eye(self.n)) * self.scale[None, :] / self.scale[:, None]
        h = 1e-6 * max(abs(lam), 1e-2)
        xp, _ = self._pmap(x, lam + h)
        xm, _ = self._pmap(x, lam - h)
        return R, J, (xp - xm) / (2 * h) / self.scale

    def orbit(self, y, lam):
        """States over one period ``k T``."""
        from ..solvers.base import SolverError

        try:
            return self.orbit_at(self.physical(lam), y * self.scale)
        except SolverError as exc:
            raise RuntimeError(str(exc)) from exc

    def monitor(self, y, lam):
        f = self.physical(lam)
        xs = self.orbit(y, lam)
        _, M = self._pmap(y * self.scale, lam)
        out = {**self.describe(xs, f), "multipliers": np.linalg.eigvals(M), "monodromy": M}
        if self.period_multiple > 1:
            x1, _ = self._pmap(y * self.scale, lam, k=1)
            out["subharmonic_norm"] = float(np.max(np.abs(x1 - y * self.scale) / self.scale))
        return out


@dataclass
class ContinuationSettings:
    """Step control of :func:`continue_branch` (scaled arclength units)."""

    ds: float = 0.05
    ds_min: float = 1e-5
    ds_max: float = 0.5
    max_steps: int = 2000
    tol: float = 1e-8  # max-norm of the (weighted) residual
    step_tol: float = 1e-7  # max-norm of the last Newton correction
    max_iter: int = 8
    max_angle: float = 0.35  # rad between successive tangents
    locate_tol: float = 1e-4  # relative width in lambda of a located bifurcation
    max_locate: int = 12
    detect: bool = True

    def check(self):
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise InputError(f"continuation steps need 0 < ds_min <= ds <= ds_max; got "
                             f"{self.ds_min}, {self.ds}, {self.ds_max}")
        if self.max_steps < 1:
            raise InputError(f"max_steps = {self.max_steps}: must be >= 1")


@dataclass
class SpecialPoint:
    """A located bifurcation on a branch."""

    kind: str  # "fold", "period_doubling", "neimark_sacker"
    lam: float
    value: float  # physical parameter value
    index: int  # the branch point after which it lies
    y: np.ndarray
    multipliers: np.ndarray | None = None
    smooth: bool = True
    bracket: tuple[float, float] = (math.nan, math.nan)
    #: how the point was checked: "" (not), "shooting" (located again on the exact return
    #: map: ``value`` and ``bracket`` are its), "unconfirmed" (the exact map has no such
    #: point nearby: a truncation artefact of the balance), "branch point" (a multiplier
    #: +1 of a period-2k branch where it meets its parent's doubling: the period-2k orbit
    #: is the period-k one twice there, not a fold)
    refined: str = ""
    hbm_value: float = math.nan  # the harmonic balance's own value, where refined

    @property
    def confirmed(self) -> bool:
        return self.refined not in ("unconfirmed", "branch point")

    def to_json(self) -> dict:
        out = {"kind": self.kind, "value": self.value, "index": self.index,
               "smooth": self.smooth, "bracket": list(self.bracket)}
        if self.refined:
            out["refined"] = self.refined
            out["hbm_value"] = self.hbm_value
        return out


@dataclass
class Branch:
    """A continued solution branch: points in order of arclength, with stability."""

    parameter: str
    period_multiple: int
    lam: np.ndarray
    value: np.ndarray  # physical parameter values
    y: np.ndarray  # (n_points, n)
    amplitude: np.ndarray  # payload amplitude (m)
    stable: np.ndarray  # bool; True where all multipliers are inside the unit circle
    floquet_max_abs: np.ndarray
    multipliers: list
    special: list[SpecialPoint] = field(default_factory=list)
    end_reason: str = ""
    method: str = ""
    harmonics: int | None = None
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)

    #: the starts of the end reasons that mean the branch was not followed to its end
    EARLY_ENDS = ("corrector failed", "step limit", "start point did not converge",
                  "no tangent")

    @property
    def ended_early(self) -> bool:
        """The continuation stopped before a bound, a reconnection or a closed loop: the
        corrector failed or the step limit was reached (the rest of the branch is
        unknown, not absent)."""
        return self.end_reason.startswith(self.EARLY_ENDS)

    def points(self, kind: str) -> list[float]:
        return [p.value for p in self.special if p.kind == kind]

    def to_json(self) -> dict:
        return {"period_multiple": self.period_multiple, "parameter": self.parameter,
                f"{self.parameter}": self.value.tolist(),
                "amplitude_m": self.amplitude.tolist(),
                "stable": [bool(s) for s in self.stable],
                "floquet_max_abs": self.floquet_max_abs.tolist(),
                "special_points": [p.to_json() for p in self.special],
                "end_reason": self.end_reason, "ended_early": self.ended_early,
                "method": self.method, "harmonics": self.harmonics,
                **{k: v for k, v in self.extra.items() if isinstance(v, int | float | str)}}


#: a fold of a period-2k branch this close (Hz, or 0.1 % of the frequency) to a doubling
#: of its parent is the branch point (the continuation's locate tolerance is 0.01 %)
BRANCH_POINT_HZ = 0.1


def confirmed_points(branches, kind: str) -> list[float]:
    """The values of the confirmed special points of ``kind`` on ``branches``, sorted
    (branch points and a balance's unconfirmed points left out)."""
    return sorted(p.value for b in branches for p in b.special
                  if p.kind == kind and p.confirmed)


def mark_branch_points(branches) -> None:
    """Mark the folds of period-2k branches that are their parent's doublings.

    Where a period-2k branch meets the period-k branch it was born from, the period-2k
    orbit is the period-k one traversed twice, and the doubling's multiplier -1 is a
    multiplier +1 of the 2k map: the test function of a fold changes sign there without a
    fold (a truncated balance even turns the branch a little). Such a point is
    ``refined = "branch point"``, on the branch, and not in the summaries.
    """
    doublings = {}
    for b in branches:
        doublings.setdefault(b.period_multiple, []).extend(
            v for p in b.special if p.kind == "period_doubling"
            for v in (p.value, p.hbm_value) if math.isfinite(v))
    for b in branches:
        if b.period_multiple % 2:
            continue
        # the parent's doublings, and where this branch was born and reconnected (a
        # truncated balance's branch meets its parent where its own orbit does)
        parent = list(doublings.get(b.period_multiple // 2, []))
        parent += [b.extra["born_at_hz"]] if "born_at_hz" in b.extra else []
        parent += [float(b.value[-1])] if "reconnected" in b.end_reason and len(b.value) \
            else []
        for sp in b.special:
            if sp.kind == "fold" and any(abs(sp.value - v) < max(BRANCH_POINT_HZ, 1e-3 * v)
                                         for v in parent):
                sp.refined = "branch point"


def branch_tangent(Jy, Rl, t_prev):
    """Unit tangent of the branch ``R(y, lambda) = 0`` oriented like ``t_prev``.

    Solves ``[dR/dy, dR/dlambda; t_prev^T] t = (0, ..., 0, 1)``.
    """
    n = Jy.shape[0]
    A = np.empty((n + 1, n + 1), order="F")  # LAPACK's order: dgesv copies nothing
    A[:n, :n] = Jy
    A[:n, n] = Rl
    A[n] = t_prev
    b = np.zeros(n + 1)
    b[n] = 1.0
    if not (np.all(np.isfinite(A))):
        raise np.linalg.LinAlgError("bordered tangent system not finite")
    # LAPACK's dgesv directly (np.linalg.solve's checks cost as much as the n ~ 40 solve)
    _lu, _piv, t, info = _dgesv(A, b, overwrite_a=1, overwrite_b=1)
    if info != 0:
        raise np.linalg.LinAlgError("singular bordered tangent system")
    t /= math.sqrt(float(t @ t))
    if t @ t_prev < 0:
        t = -t
    return t


def _tangent(problem, Jy, Rl, t_prev):
    """``problem.tangent``, or None where the bordered system is singular or not finite."""
    try:
        t = problem.tangent(Jy, Rl, t_prev)
    except (np.linalg.LinAlgError, FloatingPointError, ArithmeticError):
        return None
    return t if np.all(np.isfinite(t)) else None


def _corrector(problem, u_pred, t, s: ContinuationSettings):
    """Newton on the bordered system; returns (ok, u, Jy, Rl, iterations, message).

    A problem may offer ``corrector(u_pred, t, settings)``, the same loop compiled (one
    call per corrector instead of one Python round per iteration); it returns None where
    it does not apply.
    """
    try:
        fast = getattr(problem, "corrector", None)
        out = None if fast is None else fast(u_pred, t, s)
        if out is not None:
            return out
        return _corrector_raw(problem, u_pred, t, s)
    except (FloatingPointError, ArithmeticError, RuntimeError, np.linalg.LinAlgError) as exc:
        return False, u_pred, None, None, s.max_iter, f"evaluation failed ({exc})"


def _corrector_raw(problem, u_pred, t, s: ContinuationSettings):
    n = problem.n
    u = u_pred.copy()
    A = np.zeros((n + 1, n + 1))
    for it in range(1, s.max_iter + 1):
        try:
            R, Jy, Rl = problem.evaluate(u[:n], u[n])
        except (FloatingPointError, ArithmeticError, RuntimeError) as exc:
            return False, u, None, None, it, f"evaluation failed ({exc})"
        if not np.all(np.isfinite(R)):
            return False, u, None, None, it, "residual not finite"
        A[:n, :n] = Jy
        A[:n, n] = Rl
        A[n] = t
        rhs = -np.concatenate([R, [t @ (u - u_pred)]])
        try:
            du = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            return False, u, None, None, it, "singular bordered Jacobian"
        u = u + du
        if np.max(np.abs(du)) < s.step_tol and np.max(np.abs(R)) < max(s.tol, 1e-3):
            R, Jy, Rl = problem.evaluate(u[:n], u[n])
            if np.max(np.abs(R)) < s.tol:
                return True, u, Jy, Rl, it, ""
        elif np.max(np.abs(R)) < s.tol and np.max(np.abs(du)) < 1e2 * s.step_tol:
            R, Jy, Rl = problem.evaluate(u[:n], u[n])
            if np.max(np.abs(R)) < s.tol:
                return True, u, Jy, Rl, it, ""
    return False, u, None, None, s.max_iter, f"no convergence in {s.max_iter} iterations"


#: a multiplier this close to the unit circle is on it: the stability verdict and the
#: Neimark-Sacker count both use it, so that multipliers of a conservative branch, on
#: the circle to rounding, neither flip stability nor make a Neimark-Sacker point at
#: every step
UNIT_CIRCLE_TOL = 1e-6


def test_functions(mult, tangent_lam):
    """Values of the fold, period-doubling and Neimark-Sacker tests at a point."""
    out = {"fold": tangent_lam}
    if mult is None or len(mult) == 0:
        return out
    # a handful of numbers: plain complex arithmetic (numpy's per-call cost dominated)
    ms = [complex(m) for m in mult]
    prod = 1.0 + 0.0j
    for m in ms:
        prod *= m + 1.0
    out["period_doubling"] = float(prod.real)
    cplx = [m for m in ms if abs(m.imag) > 1e-4 * max(1e-12, abs(m))]
    out["neimark_sacker"] = sum(1 for m in cplx if abs(m) > 1.0 + UNIT_CIRCLE_TOL)
    out["ns_modulus"] = max(abs(m) for m in cplx) if cplx else 0.0
    out["to_one"] = min(abs(m - 1.0) for m in ms)
    return out


def _is_stable(mult):
    if mult is None or len(mult) == 0:
        return False, math.nan
    m = float(np.max(np.abs(mult)))
    return m < 1.0 + UNIT_CIRCLE_TOL, m


def continue_branch(problem: Problem, y0, lam0: float, lam_bounds: tuple[float, float],
                    settings: ContinuationSettings | None = None, direction: int = 1,
                    tangent: np.ndarray | None = None, stop=None, method: str = "",
                    harmonics: int | None = None) -> Branch:
    """Follow the branch of ``problem`` from a solution ``(y0, lam0)``.

    Parameters
    ----------
    problem : Problem
        The discretisation (HBM or shooting), in scaled variables.
    y0, lam0 : a point on or near the branch (it is corrected at fixed ``lam0``
        first when no ``tangent`` is given).
    lam_bounds : the branch ends when ``lambda`` leaves ``[lo, hi]``.
    settings : ContinuationSettings
    direction : +1 continues towards increasing ``lambda``, -1 decreasing
        (for the first step; then the curve is followed through folds).
    tangent : initial unit tangent (e.g. the new branch at a branch point).
    stop : optional ``stop(y, lam, info) -> str`` ending the branch with that
        reason when it returns a non-empty string.

    Returns
    -------
    Branch
        With ``end_reason`` saying why it ended (bound reached, corrector failure
        at the minimum step, step limit, stop condition).
    """
    s = settings or ContinuationSettings()
    s.check()
    t_start = time.perf_counter()
    n = problem.n
    y = np.array(y0, float)
    lam = float(lam0)
    lo, hi = lam_bounds
    if tangent is None:
        ok, y, msg = _correct_fixed(problem, y, lam, s)
        if not ok:
            return _empty_branch(problem, f"start point did not converge ({msg})", method,
                                 harmonics)
    R, Jy, Rl = problem.evaluate(y, lam)
    u = np.concatenate([y, [lam]])
    if tangent is None:
        t0 = np.zeros(n + 1)
        t0[n] = float(direction)
        t = _tangent(problem, Jy, Rl, t0)
        if t is None:
            return _empty_branch(problem, "no tangent at the start point (singular bordered "
                                 "system)", method, harmonics)
    else:
        t = np.asarray(tangent, float) / np.linalg.norm(tangent)
    pts_u = [u.copy()]
    visited, n_visited = np.array(pts_u), 1
    infos = [problem.monitor(y, lam)]
    tests = [test_functions(infos[0].get("multipliers"), t[n])]
    special: list[SpecialPoint] = []
    ds = s.ds
    hops: list[float] = []
    reason = f"step limit ({s.max_steps}) reached"
    for _step in range(s.max_steps):
        while True:
            u_pred = u + ds * t
            ok, u_new, Jy_n, Rl_n, its, msg = _corrector(problem, u_pred, t, s)
            if ok:
                t_new = _tangent(problem, Jy_n, Rl_n, t)
                if t_new is None:
                    ok, msg = False, "no tangent (singular bordered system)"
            if ok:
                # orient by the direction of travel (the secant): at a corner of the
                # piecewise-smooth branch the old tangent is no guide
                if t_new @ (u_new - u) < 0:
                    t_new = -t_new
                ang = math.acos(max(-1.0, min(1.0, float(t_new @ t))))
                if ang > s.max_angle and ds > s.ds_min * 1.0000001:
                    ok, msg = False, f"tangent turned {ang:.2f} rad"
            if ok and len(pts_u) > 3:
                # back on a point already visited: the corrector is cycling between the
                # sheets of a piecewise-smooth corner (visited: the points' array, grown
                # by doubling rather than rebuilt from the list at every step)
                if visited.shape[0] < len(pts_u):
                    visited = np.array(pts_u + pts_u)
                else:
                    for i in range(n_visited, len(pts_u)):
                        visited[i] = pts_u[i]
                n_visited = len(pts_u)
                # the max-norm distance, taken only where the parameter alone is close
                # enough (the same test: the parameter is one of the coordinates)
                old = visited[:len(pts_u) - 2]
                near = np.nonzero(np.abs(old[:, n] - u_new[n]) < 0.25 * ds)[0]
                dist = (float(np.min(np.max(np.abs(old[near] - u_new), axis=1)))
                        if near.size else math.inf)
                if dist < 0.25 * ds:
                    ok, msg = False, "returned to a visited point"
                    ds = s.ds_min
            if ok:
                break
            if ds <= s.ds_min * 1.0000001:
                # a corner of the piecewise-smooth branch (grazing, stick-slip change):
                # try stepping over it at fixed parameter before giving up
                far = _furthest(pts_u, n, direction)
                jump = _step_over(problem, far, direction, s)
                if jump is not None:
                    u_new, Jy_n, Rl_n, t_new = jump
                    its, ok = s.max_iter, True
                    hops.append(float(problem.physical(u_new[n])))
                    break
                reason = (f"corrector failed at the minimum step ds = {s.ds_min:g} near "
                          f"{problem.physical(u[n]):.6g} ({msg})")
                break
            ds = max(s.ds_min, 0.5 * ds)
        if not ok:
            break
        info = problem.monitor(u_new[:n], u_new[n])
        tst = test_functions(info.get("multipliers"), t_new[n])
        if s.detect:
            special.extend(_detect(problem, u, t, ds, tests[-1], tst, len(pts_u) - 1, s))
        u, t = u_new, t_new
        pts_u.append(u.copy())
        infos.append(info)
        tests.append(tst)
        if stop is not None:
            why = stop(u[:n], u[n], info)
            if why:
                reason = why
                break
        if not (lo <= u[n] <= hi):
            reason = f"reached the bound {problem.physical(hi if u[n] > hi else lo):.6g}"
            break
        if its <= 2:
            ds = min(s.ds_max, ds * 1.6)
        elif its <= 4:
            ds = min(s.ds_max, ds * 1.2)
        elif its >= 7:
            ds = max(s.ds_min, ds * 0.6)
    U = np.array(pts_u)
    stab = [_is_stable(i.get("multipliers")) for i in infos]
    return Branch(
        parameter=problem.parameter, period_multiple=problem.period_multiple, lam=U[:, n],
        value=np.array([problem.physical(v) for v in U[:, n]]), y=U[:, :n],
        amplitude=np.array([i.get("amplitude", math.nan) for i in infos]),
        stable=np.array([st for st, _ in stab], bool),
        floquet_max_abs=np.array([m for _, m in stab]),
        multipliers=[i.get("multipliers") for i in infos], special=special,
        end_reason=reason, method=method, harmonics=harmonics,
        wall_time_s=time.perf_counter() - t_start, extra={"stepped_over_hz": hops})


def _furthest(pts_u, n, direction):
    U = np.array(pts_u)
    return U[int(np.argmax(direction * U[:, n]))]


def _step_over(problem, u, direction, s: ContinuationSettings):
    """Natural-parameter steps past a point where the arclength corrector fails.

    From the furthest point reached, in the branch's overall direction: a
    piecewise-smooth corner is passed, a genuine end (no solution beyond) is not.
    """
    n = problem.n
    sgn = 1.0 if direction >= 0 else -1.0
    for dl in (1e-4, 1e-3, 5e-3, 2e-2):
        lam = u[n] + sgn * dl
        try:
            ok, y, _ = _correct_fixed(problem, u[:n].copy(), lam, s)
        except (FloatingPointError, ArithmeticError, RuntimeError, np.linalg.LinAlgError):
            ok = False
        if ok:
            _, Jy, Rl = problem.evaluate(y, lam)
            un = np.concatenate([y, [lam]])
            tn = _tangent(problem, Jy, Rl, (un - u) / np.linalg.norm(un - u))
            if tn is not None:
                return un, Jy, Rl, tn
    return None


def _empty_branch(problem, reason, method, harmonics):
    e = np.empty(0)
    return Branch(problem.parameter, problem.period_multiple, e, e, np.empty((0, problem.n)),
                  e, np.empty(0, bool), e, [], [], reason, method, harmonics)


def _correct_fixed(problem, y, lam, s: ContinuationSettings):
    """Newton at fixed ``lambda`` (the start point)."""
    for _ in range(4 * s.max_iter):
        R, Jy, _ = problem.evaluate(y, lam)
        if not np.all(np.isfinite(R)):
            return False, y, "residual not finite"
        try:
            dy = -np.linalg.solve(Jy, R)
        except np.linalg.LinAlgError:
            return False, y, "singular Jacobian"
        step = 1.0
        r0 = np.max(np.abs(R))
        while step > 1e-3:
            yn = y + step * dy
            rn = np.max(np.abs(problem.evaluate(yn, lam, jacobian=False)))
            if np.isfinite(rn) and rn < (1 - 0.25 * step) * r0 or r0 < s.tol:
                break
            step *= 0.5
        y = yn
        if np.max(np.abs(step * dy)) < s.step_tol and rn < s.tol:
            return True, y, ""
    R = problem.evaluate(y, lam, jacobian=False)
    r = float(np.max(np.abs(R)))
    return r < s.tol, y, f"residual {r:.3g}"


def _detect(problem, u0, t0, ds, ta, tb, index, s: ContinuationSettings):
    """Special points between an accepted point ``u0`` and the next one (step ``ds``)."""
    found = []
    n = problem.n

    def point(sigma):
        ok, u, Jy, Rl, _, _ = _corrector(problem, u0 + sigma * t0, t0, s)
        if not ok:
            return None
        tt = _tangent(problem, Jy, Rl, t0)
        if tt is None:
            return None
        info = problem.monitor(u[:n], u[n])
        return u, test_functions(info.get("multipliers"), tt[n]), info

    for kind in ("fold", "period_doubling"):
        if kind not in ta or kind not in tb:
            continue
        fa, fb = ta[kind], tb[kind]
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0 or fa == fb:
            continue
        if kind == "period_doubling" and tb.get("fold", 1) * ta.get("fold", 1) < 0:
            # a fold in the same step: a real multiplier passing +1 flips the product too
            pass
        sa, sb = 0.0, ds
        # the bracket's ends as frequencies of the corrected points (the located point is
        # one of them), not of the predictor line, off which the corrector moves
        va, vb = problem.physical(u0[n]), problem.physical(u0[n] + ds * t0[n])
        best = (u0, None)
        smooth = True
        for _ in range(s.max_locate):
            sm = sa - fa * (sb - sa) / (fb - fa) if fb != fa else 0.5 * (sa + sb)
            if not (sa < sm < sb) or abs(sm - sa) < 0.05 * (sb - sa) or \
                    abs(sb - sm) < 0.05 * (sb - sa):
                sm = 0.5 * (sa + sb)
            res = point(sm)
            if res is None:
                break
            um, tm, im = res
            fm = tm.get(kind, math.nan)
            if not np.isfinite(fm):
                break
            best = (um, im.get("multipliers"))
            if fm * fa > 0:
                sa, fa, va = sm, fm, problem.physical(um[n])
            else:
                sb, fb, vb = sm, fm, problem.physical(um[n])
            lam_w = abs(problem.physical(u0[n] + sb * t0[n]) - problem.physical(
                u0[n] + sa * t0[n]))
            if lam_w <= s.locate_tol * abs(problem.physical(um[n])) or abs(fm) < 1e-10:
                break
        else:
            smooth = False
        # a test function that does not shrink towards zero while the bracket does: a jump
        if min(abs(fa), abs(fb)) > 1e-2 * max(abs(ta[kind]), abs(tb[kind]), 1e-12):
            smooth = smooth and (sb - sa) > 0.5 * ds
        um, mult = best
        near_one = min([ta.get("to_one", np.inf), tb.get("to_one", np.inf)]
                       + ([float(np.min(np.abs(np.asarray(mult) - 1.0)))]
                          if mult is not None and len(mult) else []))
        if kind == "fold" and near_one > 0.05 and "to_one" in ta:
            kind = "corner"  # a turning point without a multiplier at +1: nonsmooth
        found.append(SpecialPoint(kind=kind, lam=float(um[n]), value=float(problem.physical(
            um[n])), index=index, y=um[:n].copy(), multipliers=mult, smooth=smooth,
            bracket=(float(min(va, vb)), float(max(va, vb)))))
    if "neimark_sacker" in ta and "neimark_sacker" in tb and \
            ta["neimark_sacker"] != tb["neimark_sacker"]:
        ma, mb = ta["ns_modulus"] - 1.0, tb["ns_modulus"] - 1.0
        frac = ma / (ma - mb) if (ma - mb) != 0 else 0.5
        frac = min(1.0, max(0.0, frac))
        lam_ns = u0[n] + frac * ds * t0[n]
        ends = sorted((float(problem.physical(u0[n])),
                       float(problem.physical(u0[n] + ds * t0[n]))))
        found.append(SpecialPoint(kind="neimark_sacker", lam=float(lam_ns),
                                  value=float(problem.physical(lam_ns)), index=index,
                                  y=(u0[:n] + frac * ds * t0[:n]).copy(), smooth=True,
                                  bracket=(ends[0], ends[1])))
    return found


__all__ = ["Branch", "ContinuationSettings", "Problem", "SpecialPoint", "continue_branch",
           "test_functions"]
