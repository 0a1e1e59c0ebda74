"""The joint's static capacity under axial force and bending moment (beyond the paper).

The joint is the sector model of :mod:`clampband.model.bending`: ``N`` equal
circumferential sectors under a rigid payload, sector ``i`` at ``theta_i``
carrying the tension line load ``p_i`` (N/m). Static equilibrium with an
axial force ``F`` (N, tension positive) and a bending moment ``M`` (N m, in
the plane at ``psi``, tension on the side at ``theta = psi``)::

    F = dL sum_i p_i,    M = dL sum_i p_i R0 cos(theta_i - psi),    dL = 2 pi R0 / N,

with the payload's axial displacement at the sector ``w_i = z + R0 cos(theta_i - psi) beta``
(``beta`` the rotation) and each sector's law ``w(p) = 2 p / k_s + Z_R(p)``: the
shell (Eq. (22) with ``z_r`` condensed) in series with the static joint of
Eq. (23), its contact and set-valued wedge friction (:func:`clampband.static.equilibrium`,
the one home of that law). For a ring that stays linear this is the line-load formula

    N(theta) = F / (2 pi R0) + M cos(theta - psi) / (pi R0^2)            (N >= 3).

Per unit length the sector law has three levels (Eq. (23)):

* gap onset ``p_gap``: the contact pressure between the rings vanishes
  (Eq. (23)'s numerator with the frictionless wedge force is zero);
* slip onset ``p_slip``: the wedge force reaches its opening-slip value of
  Eq. (18) and the joint opens (between the two the rings touch without
  pressing and friction holds ``Z_R = 0``, docs/errata.md);
* ultimate ``p_ult``: the rigid-wedge slip-out line load ``f_v(+1)`` of Eq. (18),
  ``T_max / (2 pi R0)`` (docs/errata.md, the closed form of the slip capacity).

The envelope in the F-M plane gives, for each ``F``, the moment at which the
most loaded sector reaches each level, with the redistribution of the line load
as sectors soften (the nonlinear sector law), beside the line-load formula's
value. Choices, stated: the load path is ``F`` first, then ``M`` at constant
``F`` (a quasi-static axial acceleration, then the lateral load), followed in
increments: a sector whose line load turns back on the way (the redistribution as
others soften) continues on Eq. (23) from its state at the turn
(:meth:`SectorRing.path_threshold_moments`; at 32 sectors and F = 300 kN two sectors
do, and the ultimate moment is 0.31 % below the one with every load monotone,
:meth:`SectorRing.threshold_moment`, which the envelope gives beside it); the
ultimate is the first sector's slip-out (conservative: the sectors beside it would
carry more before the joint unzips).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .coefficients import ROTATION_LIMIT_RAD, derive, opening_limit
from .errors import InputError
from .model.bending import check_sectors, sector_angles
from .parameters import JointParameters
from .static import _Joint, equilibrium, zero_load_state

LEVELS = ("gap_onset", "slip_onset", "ultimate")


@dataclass(frozen=True, eq=False)
class SectorLaw:
    """One sector's static law, per unit length: ``w(p)`` from a given start state.

    ``w`` is the payload's axial displacement at the sector (m), ``p`` the tension
    line load (N/m); piecewise linear in ``p`` between the breakpoints, exact there
    (the breakpoints are where Eq. (23)'s state changes).
    """

    p: np.ndarray  # breakpoints (N/m), ascending
    w: np.ndarray  # w(p) at the breakpoints (m), non-decreasing
    Z_R: np.ndarray  # Z_R(p) there (m)
    k_s: float
    start_p: float  # the line load of the start state (N/m)

    def line_load(self, w) -> np.ndarray:
        """``p(w)`` (N/m), the inverse of the law (linear beyond the end breakpoints)."""
        return _interp(w, self.w, self.p)

    def opening(self, p) -> np.ndarray:
        """``Z_R(p)`` (m)."""
        return _interp(p, self.p, self.Z_R)

    def displacement(self, p) -> np.ndarray:
        """``w(p)`` (m)."""
        return _interp(p, self.p, self.w)


class _RingLaws:
    """Every sector's law, batched: ``p(w)`` and ``Z_R(p)`` of all sectors at once
    (piecewise linear, linear beyond the end breakpoints, as :class:`SectorLaw`)."""

    def __init__(self, laws: list[SectorLaw]):
        self.laws = list(laws)
        self._pack()

    def _pack(self):
        K = max(law.p.size for law in self.laws)
        P, W, Z = (np.empty((len(self.laws), K)) for _ in range(3))
        for i, law in enumerate(self.laws):
            n = law.p.size
            P[i, :n], W[i, :n], Z[i, :n] = law.p, law.w, law.Z_R
            # padded along the last segment, each point further out
            span = law.p[-1] - law.p[0]
            for j in range(n, K):
                t = (j - n + 1) * span
                P[i, j] = law.p[-1] + t
                W[i, j] = law.w[-1] + t * (law.w[-1] - law.w[-2]) / (law.p[-1] - law.p[-2])
                Z[i, j] = law.Z_R[-1] + t * (law.Z_R[-1] - law.Z_R[-2]) / (
                    law.p[-1] - law.p[-2])
        self.P, self.W, self.Z = P, W, Z
        self.rows = np.arange(len(self.laws))

    def replace(self, i: int, law: SectorLaw):
        self.laws[i] = law
        self._pack()

    @staticmethod
    def _batched(x, xp, fp, rows):
        k = np.clip((xp <= x[:, None]).sum(axis=1) - 1, 0, xp.shape[1] - 2)
        x0, x1 = xp[rows, k], xp[rows, k + 1]
        return fp[rows, k] + (x - x0) * (fp[rows, k + 1] - fp[rows, k]) / (x1 - x0)

    def line_loads(self, w) -> np.ndarray:
        return self._batched(np.asarray(w, float), self.W, self.P, self.rows)

    def openings(self, p) -> np.ndarray:
        return self._batched(np.asarray(p, float), self.P, self.Z, self.rows)

    def displacement_of_mean(self, p: float) -> float:
        """The mean over the sectors of ``w(p)`` at one line load ``p`` (a start point)."""
        return float(self._batched(np.full(len(self.laws), p), self.P, self.W,
                                   self.rows).mean())


def _interp(x, xp, fp):
    """``np.interp`` with linear extrapolation from the end segments."""
    x = np.asarray(x, float)
    y = np.interp(x, xp, fp)
    lo, hi = x < xp[0], x > xp[-1]
    if np.any(lo):
        y = np.where(lo, fp[0] + (x - xp[0]) * (fp[1] - fp[0]) / (xp[1] - xp[0]), y)
    if np.any(hi):
        y = np.where(hi, fp[-1] + (x - xp[-1]) * (fp[-1] - fp[-2]) / (xp[-1] - xp[-2]), y)
    return y


@dataclass(frozen=True)
class SectorLevels:
    """The three line-load levels of a sector (N/m) and the joint's state after preload."""

    gap_onset: float
    slip_onset: float
    ultimate: float
    Z_R_at_zero_load: float

    def as_dict(self) -> dict:
        return {"gap_onset": self.gap_onset, "slip_onset": self.slip_onset,
                "ultimate": self.ultimate}


class JointStatics:
    """Eq. (23) per unit length for one parameter set: levels and sector laws."""

    def __init__(self, p: JointParameters):
        self.params = p
        c = derive(p)
        self.coefficients = c
        self.joint = _Joint.of(p, c)
        self.R0 = p.R0
        self.circumference = self.joint.circumference
        self.Z0 = zero_load_state(p, c)
        j = self.joint
        self.levels = SectorLevels(
            gap_onset=(j.two_a * j.fv_closed - j.wedge) / j.two_r0,
            slip_onset=self._slip_onset(),
            ultimate=c.slip_capacity_N / self.circumference,
            Z_R_at_zero_load=self.Z0)

    def Z_R(self, p: float, Z_start: float) -> float:
        """``Z_R`` at line load ``p`` reached monotonically from a state with ``Z_start``."""
        return equilibrium(self.joint, p * self.circumference, Z_start)[0]

    def state(self, p: float, Z_start: float) -> str:
        """Eq. (23)'s state name at ``p`` from ``Z_start``."""
        return equilibrium(self.joint, p * self.circumference, Z_start)[1]

    def _candidates(self, Z_start: float) -> np.ndarray:
        """Line loads where the state of Eq. (23) may change, from ``Z_start``."""
        j = self.joint
        fvs = (j.fv_closed, j.fv_open, j.fv_close)
        cand = [(j.two_a * f - j.wedge) / j.two_r0 for f in fvs]
        cand += [(j.two_a * f - j.wedge + j.k_open * Z_start) / j.two_r0
                 for f in (j.fv_open, j.fv_close)]
        return np.array(cand)

    def _slip_onset(self) -> float:
        """The lowest tension line load at which the wedge slips open, from zero load."""
        cand = np.sort(np.append(self._candidates(self.Z0), 0.0))
        span = max(abs(cand).max(), 1.0)
        ends = np.concatenate([cand, [cand[-1] + span]])
        for lo, hi in zip(ends[:-1], ends[1:]):
            if hi > 0.0 and self.state(0.5 * (max(lo, 0.0) + hi), self.Z0) == "slip-opening":
                return max(lo, 0.0)
        raise RuntimeError("no slip onset found")  # unreachable: the open branch is last

    def law(self, start_p: float = 0.0) -> SectorLaw:
        """The sector law for monotone loading from the state at ``start_p``.

        ``start_p`` is reached from zero load monotonically (the virgin curve),
        and the law gives ``w(p)`` for ``p`` moved monotonically from there in
        either direction (Eq. (23)'s one-step equilibrium is that path).
        """
        return self.law_from(start_p, self.Z_R(start_p, self.Z0))

    def law_from(self, start_p: float, Z_start: float) -> SectorLaw:
        """The sector law for ``p`` moved monotonically, either way, from the state
        ``(start_p, Z_start)`` (a sector whose load has reversed: its state there)."""
        cand = np.append(self._candidates(Z_start), [start_p, 0.0])
        span = max(abs(cand).max(), abs(self.levels.ultimate), 1.0)
        p = np.unique(np.concatenate([cand, [cand.min() - 4.0 * span,
                                             cand.max() + 4.0 * span]]))
        Z = np.array([self.Z_R(x, Z_start) for x in p])
        w = 2.0 * p / self.coefficients.k_s + Z
        return SectorLaw(p=p, w=w, Z_R=Z, k_s=self.coefficients.k_s, start_p=start_p)


def _check_number(name: str, v, unit: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating) or \
            not math.isfinite(v):
        raise InputError(f"{name} = {v!r}; allowed: a finite number in {unit}")
    return float(v)


class SectorRing:
    """The joint's sectors under a rigid payload: equilibrium for ``(F, M)``."""

    def __init__(self, p: JointParameters, sectors: int, direction_deg: float = 0.0):
        self.sectors = check_sectors(sectors, rocking=True)
        self.statics = JointStatics(p)
        self.direction_rad = math.radians(_check_number("direction", direction_deg, "deg"))
        self.theta = sector_angles(self.sectors)
        self.cos = np.cos(self.theta - self.direction_rad)
        self.R0 = p.R0
        self.dL = 2.0 * math.pi * p.R0 / self.sectors

    def _loads(self, law: SectorLaw, z: float, beta: float) -> np.ndarray:
        return law.line_load(z + self.R0 * self.cos * beta)

    def _axial(self, law, z, beta) -> float:
        return self.dL * float(self._loads(law, z, beta).sum())

    def _z_for(self, law: SectorLaw, F: float, beta: float) -> float:
        """The axial displacement that carries ``F`` at rotation ``beta`` (monotone in z)."""
        w_mid = float(law.displacement(F / (2.0 * math.pi * self.R0)))
        span = abs(self.R0 * beta) + abs(w_mid) + 1e-9
        lo, hi = w_mid - span, w_mid + span
        while self._axial(law, lo, beta) > F:
            lo -= 2.0 * (hi - lo)
        while self._axial(law, hi, beta) < F:
            hi += 2.0 * (hi - lo)
        return brentq(lambda z: self._axial(law, z, beta) - F, lo, hi, xtol=1e-18,
                      rtol=1e-14, maxiter=200)

    def distribution(self, F: float, M: float) -> LineLoadDistribution:
        """Line load, opening and state of every sector under ``F`` then ``M``."""
        F = _check_number("axial load", F, "N")
        M = _check_number("moment", M, "N m")
        st = self.statics
        if self.sectors == 1:
            if M != 0.0:
                raise InputError("moment: sectors = 1 (axisymmetric) carries no moment; "
                                 "allowed: sectors >= 3")
        p_F = F / (2.0 * math.pi * self.R0)
        law = st.law(p_F)
        if self.sectors == 1 or M == 0.0:
            beta = 0.0
            z = float(law.displacement(p_F))
            p = self._loads(law, z, beta)
            Z = law.opening(p)
            states = [st.state(float(x), float(st.Z_R(p_F, st.Z0))) for x in p]
        else:
            beta = self._monotone_rotation(law, F, M)
            # along the load path, on the monotone solution's scale (100 increments)
            path = _LoadPath(self, F, beta / 100.0)
            for _ in range(100 * 100):
                q = path.advance()
                if (self.moment_of(q) - M) * np.sign(M) >= 0.0:
                    beta = path.locate(lambda x: self.moment_of(x) - M)
                    break
                path.commit(q)
            else:  # pragma: no cover - the moment grows with the rotation
                raise InputError(f"moment = {M:g} N m: no equilibrium found along the path")
            z = self._z_batched(path.laws, F, beta)
            p = path.loads(beta)
            Z = path.laws.openings(p)
            states = path.states(p)
        linear = p_F + (M * self.cos / (math.pi * self.R0 ** 2) if self.sectors > 1 else 0.0)
        return LineLoadDistribution(F=F, M=M, sectors=self.sectors, theta=self.theta,
                                    direction_rad=self.direction_rad, line_load=p,
                                    line_load_linear=linear, Z_R=Z, state=states,
                                    levels=st.levels, rotation_rad=float(beta),
                                    displacement_m=float(z),
                                    opening_limit_m=opening_limit(st.params))

    def _monotone_rotation(self, law: SectorLaw, F: float, M: float) -> float:
        """The rotation (rad) that carries ``M`` with every sector's load monotone on
        ``law`` (the load path's scale)."""
        def moment(beta):
            z = self._z_for(law, F, beta)
            return self.moment_of(self._loads(law, z, beta))

        b0 = self._linear_rotation(M)  # then bracket: the moment grows with beta
        lo, hi = (0.0, b0) if M > 0 else (-b0, 0.0)
        for _ in range(200):
            if moment(lo) <= M <= moment(hi):
                break
            lo, hi = (lo, 2.0 * hi) if M > 0 else (2.0 * lo, hi)
        else:
            raise InputError(f"moment = {M:g} N m: no equilibrium found")
        return brentq(lambda b: moment(b) - M, lo, hi, xtol=1e-22, rtol=1e-14, maxiter=200)

    def threshold_moment(self, F: float, level: float) -> float:
        """The moment (N m, >= 0) at which the most loaded sector reaches ``level`` (N/m)
        under ``F`` applied first; NaN when ``F`` alone reaches it."""
        p_F = F / (2.0 * math.pi * self.R0)
        if p_F > level:
            return math.nan
        law = self.statics.law(p_F)
        k = int(np.argmax(self.cos))
        ck = self.cos[k]
        w_k = float(law.displacement(level))
        dc = self.cos - ck  # <= 0

        def axial(beta):  # the most loaded sector held at the level
            return self.dL * float(law.line_load(w_k + self.R0 * dc * beta).sum()) - F

        if axial(0.0) <= 0.0:
            return 0.0
        hi = 1e-6
        while axial(hi) > 0.0:
            hi *= 2.0
            if hi > 1e3:
                return math.nan  # pragma: no cover - a compression law without bound
        beta = brentq(axial, 0.0, hi, xtol=1e-22, rtol=1e-14, maxiter=200)
        p = law.line_load(w_k + self.R0 * dc * beta)
        return self.dL * self.R0 * float((p * self.cos).sum())

    def path_threshold_moments(self, F: float, levels, steps: int = 100
                               ) -> tuple[list[float], int]:
        """The moments (N m) at which the most loaded sector reaches each of ``levels``
        (N/m) under ``F`` applied first, following the load path; with the number of
        sectors whose line load turned back on the way.

        The rotation grows in ``steps`` increments up to the monotone estimate's for the
        highest level (further if needed), each with ``F`` held (:class:`_LoadPath`).
        NaN for a level ``F`` alone reaches.
        """
        p_F = F / (2.0 * math.pi * self.R0)
        levels = [float(v) for v in levels]
        out = [math.nan] * len(levels)
        todo = [k for k, v in enumerate(levels) if p_F <= v]
        if not todo:
            return out, 0
        M_mono = self.threshold_moment(F, max(levels[k] for k in todo))
        if not math.isfinite(M_mono) or M_mono <= 0.0:
            for k in todo:
                out[k] = self.threshold_moment(F, levels[k])
            return out, 0
        path = _LoadPath(self, F, self._linear_rotation(M_mono) / steps)
        for _ in range(100 * steps):
            p = path.advance()
            for k in [k for k in todo if p.max() >= levels[k]]:
                b = path.locate(lambda q, L=levels[k]: float(q.max()) - L)
                out[k] = self.moment_of(path.loads(b))
                todo.remove(k)
            if not todo:
                break
            path.commit(p)
        return out, len(path.turned)

    def moment_of(self, p: np.ndarray) -> float:
        """The bending moment (N m) of the sectors' line loads ``p``."""
        return self.dL * self.R0 * float((p * self.cos).sum())

    def _linear_rotation(self, M: float) -> float:
        """The rotation (rad) of a linear, closed ring under ``M``: the path's scale."""
        st = self.statics
        k = 1.0 / (2.0 / st.coefficients.k_s + st.joint.two_r0 / st.joint.k_closed)
        return abs(M) / (k * math.pi * self.R0 ** 3)

    def _z_batched(self, laws, F: float, beta: float) -> float:
        """The axial displacement that carries ``F`` at rotation ``beta``, every sector on
        its own law."""
        def axial(z):
            return self.dL * float(laws.line_loads(z + self.R0 * self.cos * beta).sum()) - F

        w_mid = float(laws.displacement_of_mean(F / (2.0 * math.pi * self.R0)))
        span = abs(self.R0 * beta) + abs(w_mid) + 1e-9
        lo, hi = w_mid - span, w_mid + span
        while axial(lo) > 0.0:
            lo -= 2.0 * (hi - lo)
        while axial(hi) < 0.0:
            hi += 2.0 * (hi - lo)
        return brentq(axial, lo, hi, xtol=1e-18, rtol=1e-14, maxiter=200)

    def linear_threshold_moment(self, F: float, level: float) -> float:
        """The line-load formula's moment at which ``N(psi) = level`` (NaN when F alone does)."""
        p_F = F / (2.0 * math.pi * self.R0)
        return math.nan if p_F > level else (level - p_F) * math.pi * self.R0 ** 2


class _LoadPath:
    """The sector ring along its load path: ``F`` held, the rotation in increments.

    Every sector starts on the monotone law from its state under ``F``. A sector whose
    line load turns back (it sheds load as others soften) continues on the law from its
    state at the turn (:meth:`JointStatics.law_from`), so each increment is monotone for
    every sector and Eq. (23)'s one-step equilibrium holds within it.
    """

    def __init__(self, ring: SectorRing, F: float, step: float):
        st = ring.statics
        self.ring, self.F, self.step = ring, F, step
        p_F = F / (2.0 * math.pi * ring.R0)
        self.laws = _RingLaws([st.law(p_F)] * ring.sectors)
        self.p = np.full(ring.sectors, p_F)
        self.Z = np.full(ring.sectors, st.Z_R(p_F, st.Z0))
        self.trend = np.zeros(ring.sectors)
        self.beta, self.turned, self.scale = 0.0, set(), max(abs(p_F), st.levels.ultimate)

    def loads(self, beta: float) -> np.ndarray:
        """The sectors' line loads (N/m) at rotation ``beta`` within the current step."""
        r = self.ring
        return self.laws.line_loads(r._z_batched(self.laws, self.F, beta)
                                    + r.R0 * r.cos * beta)

    def advance(self) -> np.ndarray:
        """The line loads one step on; sectors that turn back restart from their state."""
        st = self.ring.statics
        for _ in range(self.ring.sectors + 1):
            p = self.loads(self.beta + self.step)
            d = np.sign(p - self.p)
            turned = np.nonzero((d * self.trend < 0)
                                & (np.abs(p - self.p) > 1e-12 * self.scale))[0]
            if not turned.size:
                break
            for i in turned:  # continue from the state at the turn
                self.laws.replace(int(i), st.law_from(float(self.p[i]), float(self.Z[i])))
                self.trend[i] = 0.0
                self.turned.add(int(i))
        self._d = d
        return p

    def locate(self, g) -> float:
        """The rotation within the step where ``g(loads)`` crosses zero."""
        a, b = sorted((self.beta, self.beta + self.step))
        return brentq(lambda x: g(self.loads(x)), a, b, xtol=1e-22, rtol=1e-14,
                      maxiter=200)

    def commit(self, p: np.ndarray) -> None:
        """Accept the step that gave ``p``."""
        moved = self._d != 0
        self.trend[moved] = self._d[moved]
        self.Z = self.laws.openings(p)
        self.p, self.beta = p, self.beta + self.step

    def states(self, p: np.ndarray) -> list[str]:
        """Eq. (23)'s state of each sector at ``p``, from its state at the step's start."""
        st = self.ring.statics
        return [st.state(float(x), float(z)) for x, z in zip(p, self.Z)]


@dataclass
class LineLoadDistribution:
    """Line load and opening around the circumference under ``F`` then ``M``."""

    F: float
    M: float
    sectors: int
    theta: np.ndarray
    direction_rad: float
    line_load: np.ndarray  # N/m, tension positive
    line_load_linear: np.ndarray  # the line-load formula (N/m)
    Z_R: np.ndarray  # m
    state: list[str]
    levels: SectorLevels
    rotation_rad: float
    displacement_m: float
    opening_limit_m: float = math.inf  # coefficients.opening_limit

    @property
    def most_loaded(self) -> int:
        return int(np.argmax(self.line_load))

    @property
    def beyond_capacity(self) -> bool:
        """The most loaded sector is above the slip-out level: the V-segment slides out
        and the static law (the V-segment stays on) no longer holds."""
        return bool(self.line_load.max() > self.levels.ultimate)

    @property
    def beyond_small_displacement(self) -> bool:
        """An opening above :func:`~clampband.coefficients.opening_limit` or a rotation
        above :data:`~clampband.coefficients.ROTATION_LIMIT_RAD`."""
        return bool(self.Z_R.max() > self.opening_limit_m
                    or abs(self.rotation_rad) > ROTATION_LIMIT_RAD)

    def limit_lines(self) -> list[str]:
        """The flags in words (none when within both)."""
        out = []
        if self.beyond_capacity:
            out.append(f"beyond the joint's capacity: line load {self.line_load.max():.4g} "
                       f"N/m above the slip-out level {self.levels.ultimate:.4g} N/m, where "
                       "the V-segment slides out and the model no longer holds")
        if self.beyond_small_displacement:
            out.append(f"beyond the small-displacement range: opening {self.Z_R.max():.4g} m "
                       f"(limit {self.opening_limit_m:.4g} m, where the V-segment leaves the "
                       f"flank), rotation {self.rotation_rad:.4g} rad (limit "
                       f"{ROTATION_LIMIT_RAD:g} rad): the numbers below are not physical")
        return out

    def to_json(self) -> dict:
        return {"sectors": self.sectors, "axial_N": self.F, "moment_Nm": self.M,
                "direction_deg": math.degrees(self.direction_rad),
                "theta_deg": np.degrees(self.theta).tolist(),
                "line_load_N_per_m": self.line_load.tolist(),
                "line_load_linear_N_per_m": np.broadcast_to(self.line_load_linear,
                                                            self.theta.shape).tolist(),
                "Z_R_m": self.Z_R.tolist(), "state": list(self.state),
                "levels_N_per_m": self.levels.as_dict(),
                "margin_gap_N_per_m": float(self.levels.gap_onset - self.line_load.max()),
                "margin_slip_N_per_m": float(self.levels.slip_onset - self.line_load.max()),
                "margin_ultimate_N_per_m": float(self.levels.ultimate - self.line_load.max()),
                "rotation_rad": self.rotation_rad, "displacement_m": self.displacement_m,
                "opening_limit_m": self.opening_limit_m,
                "rotation_limit_rad": ROTATION_LIMIT_RAD,
                "beyond_capacity": self.beyond_capacity,
                "beyond_small_displacement": self.beyond_small_displacement}

    def to_xarray(self):
        import xarray as xr

        lin = np.broadcast_to(self.line_load_linear, self.theta.shape)
        return xr.Dataset(
            {"line_load": ("theta", self.line_load, {"units": "N/m", "long_name":
                           "tension line load of the sector"}),
             "line_load_linear": ("theta", np.array(lin), {"units": "N/m", "long_name":
                                  "line-load formula F/(2 pi R0) + M cos/(pi R0^2)"}),
             "Z_R": ("theta", self.Z_R, {"units": "m", "long_name":
                     "relative axial displacement at the joint, Eq. (23)"}),
             "state": ("theta", np.array(self.state, dtype=str))},
            coords={"theta": ("theta", np.degrees(self.theta), {"units": "deg"})},
            attrs={"axial_N": self.F, "moment_Nm": self.M, "sectors": self.sectors,
                   **{f"{k}_N_per_m": v for k, v in self.levels.as_dict().items()},
                   "rotation_rad": self.rotation_rad, "opening_limit_m": self.opening_limit_m,
                   "beyond_capacity": int(self.beyond_capacity),
                   "beyond_small_displacement": int(self.beyond_small_displacement)})

    def plot(self, ax=None, path=None):
        """Line load against theta, with the formula and the three levels."""
        from .plotting.capacity import plot_line_load
        from .plotting.common import finish

        return finish(plot_line_load(self, ax=ax), path)


@dataclass
class CapacityEnvelope:
    """The F-M capacity envelope: for each axial load, the moment of each level."""

    params: JointParameters
    sectors: int
    direction_rad: float
    axial_N: np.ndarray
    moment: dict  # level -> (n,) N m along the load path, NaN where F alone reaches it
    moment_linear: dict  # the line-load formula's
    levels: SectorLevels
    notes: list[str] = field(default_factory=list)
    moment_monotone: dict = field(default_factory=dict)  # every sector's load monotone
    sectors_turned: np.ndarray = None  # (n,) sectors whose line load turns back on the path

    def to_json(self) -> dict:
        def listed(a):
            return [None if not math.isfinite(x) else float(x) for x in a]

        out = {"sectors": self.sectors, "direction_deg": math.degrees(self.direction_rad),
               "axial_N": self.axial_N.tolist()}
        for lv in LEVELS:
            out[f"moment_{lv}_Nm"] = listed(self.moment[lv])
        for lv in LEVELS:
            out[f"moment_{lv}_linear_Nm"] = listed(self.moment_linear[lv])
        for lv in self.moment_monotone:
            out[f"moment_{lv}_monotone_Nm"] = listed(self.moment_monotone[lv])
        if self.sectors_turned is not None:
            out["sectors_turned"] = [int(v) for v in self.sectors_turned]
        out["levels_N_per_m"] = self.levels.as_dict()
        out["axial_capacity_N"] = {lv: v * 2.0 * math.pi * self.params.R0
                                   for lv, v in self.levels.as_dict().items()}
        out["Z_R_at_zero_load_m"] = self.levels.Z_R_at_zero_load
        out["notes"] = list(self.notes)
        return out

    def to_xarray(self):
        import xarray as xr

        level = np.array(LEVELS, dtype=str)
        data = np.array([self.moment[lv] for lv in LEVELS])
        lin = np.array([self.moment_linear[lv] for lv in LEVELS])
        return xr.Dataset(
            {"moment": (("level", "axial"), data, {"units": "N m", "long_name":
                        "bending moment at which the most loaded sector reaches the level"}),
             "moment_linear": (("level", "axial"), lin, {"units": "N m", "long_name":
                               "the same by the line-load formula"})},
            coords={"level": level, "axial": ("axial", self.axial_N, {
                "units": "N", "long_name": "axial load, tension positive"})},
            attrs={"sectors": self.sectors, "direction_deg": math.degrees(self.direction_rad),
                   **{f"{k}_N_per_m": v for k, v in self.levels.as_dict().items()},
                   **{f"param_{k}": v for k, v in self.params.to_dict().items()}})

    def plot(self, ax=None, path=None):
        """The envelope in the F-M plane: each level, nonlinear and by the formula."""
        from .plotting.capacity import plot_envelope
        from .plotting.common import finish

        return finish(plot_envelope(self, ax=ax), path)


def capacity_envelope(p: JointParameters, sectors: int = 32, axial_N=None,
                      direction_deg: float = 0.0) -> CapacityEnvelope:
    """The F-M capacity envelope of the joint in ``sectors`` sectors.

    Parameters
    ----------
    p : the joint
    sectors : N >= 3 (the moment needs them), default 32
    axial_N : axial loads (N, tension positive); default 50 levels from
        ``-T_max / 2`` to ``T_max`` (``T_max`` the slip-out capacity, docs/errata.md)
    direction_deg : the plane of bending from sector 1 (deg)
    """
    if isinstance(sectors, bool) or not isinstance(sectors, int | np.integer) \
            or not 3 <= sectors <= 4096:
        raise InputError(f"sectors = {sectors!r}; allowed for the capacity envelope: an "
                         "integer in 3..4096 (the moment needs three sectors or more)")
    ring = SectorRing(p, sectors, direction_deg)
    lv = ring.statics.levels
    T_max = lv.ultimate * ring.statics.circumference
    if axial_N is None:
        axial_N = np.linspace(-0.5 * T_max, T_max, 50)
    axial_N = np.atleast_1d(np.asarray(axial_N, float))
    if axial_N.ndim != 1 or axial_N.size == 0 or not np.all(np.isfinite(axial_N)):
        raise InputError("axial: expected one or more finite loads in N")
    # along the load path (a sector whose load turns back continues from its state there)
    path = [ring.path_threshold_moments(F, [getattr(lv, k) for k in LEVELS]) for F in axial_N]
    moment = {k: np.array([m[i] for m, _ in path]) for i, k in enumerate(LEVELS)}
    turned = np.array([n for _, n in path])
    monotone = {k: np.array([ring.threshold_moment(F, getattr(lv, k)) for F in axial_N])
                for k in LEVELS}
    linear = {k: np.array([ring.linear_threshold_moment(F, getattr(lv, k)) for F in axial_N])
              for k in LEVELS}
    notes = []
    if lv.Z_R_at_zero_load > 0.0:
        notes.append(f"the joint has a gap after preloading (Z_R = {lv.Z_R_at_zero_load:.3g} "
                     "m): the gap onset is below zero load")
    if np.any(~np.isfinite(moment["ultimate"])):
        notes.append("missing moments: the axial load alone reaches that level")
    with np.errstate(invalid="ignore", divide="ignore"):
        change = {k: moment[k] / monotone[k] - 1.0 for k in LEVELS}
    worst = max(((abs(v[i]), k, i) for k, v in change.items() for i in range(v.size)
                 if math.isfinite(v[i])), default=(0.0, None, 0))
    if worst[0] > 1e-9:
        k, i = worst[1], worst[2]
        notes.append(f"along the load path some sectors' line loads turn back (at "
                     f"{int(np.count_nonzero(turned))} of {axial_N.size} axial loads); the "
                     f"largest change from every load monotone is {change[k][i]:+.2%} "
                     f"({k.replace('_', ' ')} at F = {axial_N[i]:.4g} N)")
    return CapacityEnvelope(params=p, sectors=ring.sectors, direction_rad=ring.direction_rad,
                            axial_N=axial_N, moment=moment, moment_linear=linear, levels=lv,
                            notes=notes, moment_monotone=monotone, sectors_turned=turned)


MAX_LEVELS = 10_000


def parse_loads(text: str, option: str = "--axial", unit: str = "N") -> np.ndarray:
    """Loads from ``START:STOP:STEP`` (STOP included when on the grid; negative values
    allowed) or ``V1,V2,...``; anything else is one line naming ``option``."""
    form = f"use START:STOP:STEP or V1,V2,... ({unit})"
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{option} {text!r}: empty; {form}")
    t = text.strip()
    try:
        vals = np.array([float(v) for v in t.split(":" if ":" in t else ",")])
    except ValueError:
        raise InputError(f"{option} '{t}' is not a list of numbers; {form}") from None
    if ":" in t:
        if vals.size != 3 or not np.all(np.isfinite(vals)):
            raise InputError(f"{option} '{t}' is not START:STOP:STEP of finite numbers; "
                             f"{form}")
        start, stop, step = vals
        if step <= 0 or stop < start:
            raise InputError(f"{option} '{t}': needs STEP > 0 and START <= STOP; {form}")
        count = math.floor((stop - start) / step * (1 + 1e-12)) + 1
        if count > MAX_LEVELS:
            raise InputError(f"{option} '{t}': {count} values; allowed: at most {MAX_LEVELS}")
        return start + step * np.arange(count)
    if not np.all(np.isfinite(vals)) or vals.size > MAX_LEVELS:
        raise InputError(f"{option} '{t}': values must be finite, at most {MAX_LEVELS}")
    return vals
