"""Reference oscillators for the attractor analysis: :class:`ForcedOscillator`.

A one-degree-of-freedom oscillator under a harmonic force,

    m x'' + c x' + g(x) = F cos(2 pi f t) + F0,      state (x, v = x'),

is a periodically forced ODE ``y' = F(t, y)`` of period ``T = 1/f``. Two
restoring forces ``g`` are compiled:

* Duffing, ``g = k x + k3 x^3`` (:func:`duffing`; hardening ``k3 > 0``, the
  double well ``k < 0 < k3``);
* bilinear, ``g = k1 x`` for ``x < 0`` and ``k2 x`` for ``x > 0``
  (:func:`bilinear`): continuous, with a Jacobian that jumps at ``x = 0``.

They are the known-answer systems of the analysis in this package (coexisting
responses of the Duffing oscillator, the 1/3 subharmonic of the bilinear
oscillator, the symmetric double well), independent of the clamp band model.

Integration
-----------
Fixed-step classical Runge-Kutta (RK4), ``steps_per_period`` steps per
excitation period. Fixed steps give the uniform samples of a
:class:`~clampband.solvers.base.SteadyState` for free and make the
stroboscopic map a fixed composition of steps; the variational equations are
integrated by differentiating the same RK4 stages (internal
differentiation), so the monodromy matrix is the derivative of the discrete
map itself and Newton shooting converges quadratically to the discrete
orbit. Fourth order is enough: with the default 256 steps the amplitudes
of the reference cases change by less than 1e-7 (relative) when the step is
halved (``tests/test_ode_model.py``). An adaptive or higher-order scheme would
need dense output for the uniform samples and buys nothing at these sizes.

The switch of the bilinear force is located inside the step: each step is
integrated with the side ("mode") of its start, on which the force is one
linear function extended beyond ``x = 0``; when the end of the step lies on
the other side, the crossing ``x(theta h) = 0`` is found by the Illinois
method on the RK4 substep (a smooth function of ``theta``), the step is split
there and finished in the other mode. Each piece therefore integrates a
smooth field and keeps fourth order. The vector field is continuous at the
switch, so the saltation matrix is the identity and the state transition
matrix is the product of the pieces'. A grazing excursion across ``x = 0``
that enters and leaves within one step (depth ``O(h^2)``) is not seen.

All kernels are ``numba`` functions compiled with ``nogil=True`` and
``cache=True``: samples of a search run in threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import validation as V
from ..analysis.continuation import ReturnMapProblem
from ..errors import InputError
from ..solvers.base import SolverError, Status, SteadyState
from ..solvers.time_integration import illinois_update
from .model import OrbitModel

KIND_DUFFING = 0
KIND_BILINEAR = 1

# parameter vector of the kernels
P_KIND, P_M, P_C, P_K1, P_K2, P_K3, P_F, P_F0, P_LOCATE = range(9)

BIG = 1e12  # |state| / scale beyond this: diverged


# --- compiled kernels ------------------------------------------------------------------

@njit(cache=True, nogil=True)
def _force(x, mode, p):
    """Restoring force g(x) and its slope, on the side ``mode`` (-1: x < 0, +1: x > 0)."""
    if p[P_KIND] == KIND_BILINEAR:
        kk = p[P_K2] if mode > 0 else p[P_K1]
        return kk * x, kk
    return p[P_K1] * x + p[P_K3] * x * x * x, p[P_K1] + 3.0 * p[P_K3] * x * x


@njit(cache=True, nogil=True)
def _acc(t, x, v, mode, p, w):
    g, dg = _force(x, mode, p)
    im = 1.0 / p[P_M]
    a = (p[P_F] * math.cos(w * t) + p[P_F0] - p[P_C] * v - g) * im
    return a, -dg * im, -p[P_C] * im


@njit(cache=True, nogil=True)
def _rk4(t, x, v, h, mode, p, w):
    """One RK4 step in fixed ``mode``: end state and the step's 2x2 Jacobian (internal
    differentiation of the stages)."""
    # stage 1
    a1, ax1, av1 = _acc(t, x, v, mode, p, w)
    k1x, k1v = v, a1
    # d(k1)/d(y0): rows (x, v), columns (x0, v0)
    d1xx, d1xv = 0.0, 1.0
    d1vx, d1vv = ax1, av1
    # stage 2
    hh = 0.5 * h
    x2, v2 = x + hh * k1x, v + hh * k1v
    Y2xx, Y2xv = 1.0 + hh * d1xx, hh * d1xv
    Y2vx, Y2vv = hh * d1vx, 1.0 + hh * d1vv
    a2, ax2, av2 = _acc(t + hh, x2, v2, mode, p, w)
    k2x, k2v = v2, a2
    d2xx, d2xv = Y2vx, Y2vv
    d2vx = ax2 * Y2xx + av2 * Y2vx
    d2vv = ax2 * Y2xv + av2 * Y2vv
    # stage 3
    x3, v3 = x + hh * k2x, v + hh * k2v
    Y3xx, Y3xv = 1.0 + hh * d2xx, hh * d2xv
    Y3vx, Y3vv = hh * d2vx, 1.0 + hh * d2vv
    a3, ax3, av3 = _acc(t + hh, x3, v3, mode, p, w)
    k3x, k3v = v3, a3
    d3xx, d3xv = Y3vx, Y3vv
    d3vx = ax3 * Y3xx + av3 * Y3vx
    d3vv = ax3 * Y3xv + av3 * Y3vv
    # stage 4
    x4, v4 = x + h * k3x, v + h * k3v
    Y4xx, Y4xv = 1.0 + h * d3xx, h * d3xv
    Y4vx, Y4vv = h * d3vx, 1.0 + h * d3vv
    a4, ax4, av4 = _acc(t + h, x4, v4, mode, p, w)
    k4x, k4v = v4, a4
    d4xx, d4xv = Y4vx, Y4vv
    d4vx = ax4 * Y4xx + av4 * Y4vx
    d4vv = ax4 * Y4xv + av4 * Y4vv
    h6 = h / 6.0
    xn = x + h6 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    vn = v + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    Sxx = 1.0 + h6 * (d1xx + 2.0 * d2xx + 2.0 * d3xx + d4xx)
    Sxv = h6 * (d1xv + 2.0 * d2xv + 2.0 * d3xv + d4xv)
    Svx = h6 * (d1vx + 2.0 * d2vx + 2.0 * d3vx + d4vx)
    Svv = 1.0 + h6 * (d1vv + 2.0 * d2vv + 2.0 * d3vv + d4vv)
    return xn, vn, Sxx, Sxv, Svx, Svv


@njit(cache=True, nogil=True)
def _mode_of(t, x, v, p, w):
    """Side of the bilinear switch a trajectory from (x, v) at t is on (or enters)."""
    if x > 0.0:
        return 1
    if x < 0.0:
        return -1
    if v > 0.0:
        return 1
    if v < 0.0:
        return -1
    a, _, _ = _acc(t, 0.0, 0.0, 1, p, w)
    return 1 if a >= 0.0 else -1


@njit(cache=True, nogil=True)
def _step(t, x, v, h, mode, p, w, J):
    """One step of length ``h`` with the bilinear switch located inside it.

    ``J`` (2x2) is multiplied in place by the step's state transition matrix;
    returns ``(x, v, mode, switches)``.
    """
    tau = 0.0  # time done within the step
    nsw = 0
    while True:
        hr = h - tau
        xn, vn, a, b, c, d = _rk4(t + tau, x, v, hr, mode, p, w)
        crossed = p[P_KIND] == KIND_BILINEAR and ((mode > 0 and xn < 0.0) or
                                                 (mode < 0 and xn > 0.0))
        if crossed and p[P_LOCATE] == 0.0:
            # switch not located (for the convergence test): the next step takes the new side
            _mul(J, a, b, c, d)
            return xn, vn, -mode, nsw + 1
        if not crossed or nsw >= 8:
            break
        # Illinois on theta in (0, 1]: x(theta hr) = 0 on the smooth field of `mode`
        lo, flo = 0.0, x
        hi, fhi = 1.0, xn
        side = 0
        th = 1.0
        for _ in range(60):
            th = (lo * fhi - hi * flo) / (fhi - flo)
            if not (lo < th < hi):
                th = 0.5 * (lo + hi)
            xs, _, _, _, _, _ = _rk4(t + tau, x, v, th * hr, mode, p, w)
            if xs == 0.0 or hi - lo < 1e-14:
                break
            hi, fhi, lo, flo, side = illinois_update(th, xs, hi, fhi, lo, flo, side)
            if abs(xs) <= 1e-15 * (abs(x) + abs(xn)):
                break
        hs = th * hr
        if hs <= 0.0:
            hs = 1e-300
        xs, vs, a, b, c, d = _rk4(t + tau, x, v, hs, mode, p, w)
        _mul(J, a, b, c, d)
        x, v = 0.0, vs  # on the switch (the residual of the root is below round-off)
        tau += hs
        mode = -mode
        nsw += 1
        if tau >= h:
            return x, v, mode, nsw
    _mul(J, a, b, c, d)
    return xn, vn, mode, nsw


@njit(cache=True, nogil=True)
def _mul(J, a, b, c, d):
    j00 = a * J[0, 0] + b * J[1, 0]
    j01 = a * J[0, 1] + b * J[1, 1]
    j10 = c * J[0, 0] + d * J[1, 0]
    j11 = c * J[0, 1] + d * J[1, 1]
    J[0, 0] = j00
    J[0, 1] = j01
    J[1, 0] = j10
    J[1, 1] = j11


@njit(cache=True, nogil=True)
def run_periods(p, w, T, spp, x0, v0, n, starts, samples, M, scale_x, scale_v):
    """Integrate ``n`` periods from phase 0; fills ``starts`` (n+1, 2), ``samples``
    (n*spp, 2, when its length allows) and the state transition matrix ``M`` over the
    ``n`` periods. Returns ``(status, switches)``: status 0 ok, 1 diverged."""
    h = T / spp
    x, v = x0, v0
    mode = _mode_of(0.0, x, v, p, w)
    M[0, 0] = 1.0
    M[0, 1] = 0.0
    M[1, 0] = 0.0
    M[1, 1] = 1.0
    starts[0, 0] = x
    starts[0, 1] = v
    keep = samples.shape[0] >= n * spp
    nsw = 0
    for j in range(n):
        for i in range(spp):
            if keep:
                samples[j * spp + i, 0] = x
                samples[j * spp + i, 1] = v
            # time from the start of the period: the phase is exact, no drift of t
            x, v, mode, s = _step(i * h, x, v, h, mode, p, w, M)
            nsw += s
        if not (abs(x) < BIG * scale_x and abs(v) < BIG * scale_v):
            return 1, nsw
        starts[j + 1, 0] = x
        starts[j + 1, 1] = v
    return 0, nsw


def _peak(r: np.ndarray, sign: float) -> float:
    """Largest value of ``sign * r`` (periodic uniform samples) by a parabola through the
    largest sample and its neighbours (the sampled maximum alone is off by ``O(h^2)``)."""
    q = sign * r
    i = int(np.argmax(q))
    a, b, c = q[i - 1], q[i], q[(i + 1) % len(q)]
    den = a - 2.0 * b + c
    if den >= 0.0:  # flat or not a maximum (a constant orbit): the sample
        return float(b)
    d = 0.5 * (a - c) / den
    return float(b - 0.25 * (a - c) * d)


def amplitude_of(samples: np.ndarray, component: int = 0) -> float:
    """Half peak-to-peak of one component of periodic uniform samples, peaks interpolated."""
    r = np.asarray(samples, float)[:, component]
    return 0.5 * (_peak(r, 1.0) + _peak(r, -1.0))


# --- the model -------------------------------------------------------------------------

class ForcedOscillator(OrbitModel):
    """``m x'' + c x' + g(x) = F cos(2 pi f t) + F0`` as an :class:`OrbitModel`.

    Build it with :func:`duffing` or :func:`bilinear`.

    Parameters
    ----------
    kind : ``KIND_DUFFING`` or ``KIND_BILINEAR``
    m, c, k1, k2, k3, F, F0 : mass (kg), damping (N s/m), stiffnesses (N/m; ``k1`` is
        the Duffing ``k``, ``k2`` unused there; ``k3`` N/m^3, bilinear: unused),
        force amplitude and static force (N)
    steps_per_period : RK4 steps (= samples) per excitation period
    settle_periods : periods integrated before the period is guessed (and again on
        each retry)
    retries : further settling stretches after an unstable or unconverged orbit
    box_factor : half-widths of :meth:`box` in units of the characteristic amplitude
    newton_tol : max-norm of the scaled shooting residual accepted
    recurrence_tol : scaled distance below which ``P^k(x) = x`` counts as recurrent
    locate_switch : locate the bilinear switch inside the step (False only to measure
        what it buys: the step then keeps the side of its start)

    Attributes
    ----------
    f_scale : Hz per unit of the continuation parameter (the linear natural frequency)
    x_ref : characteristic displacement (m): the static deflection under ``F``
    """

    state_names = ("x", "v")
    state_units = ("m", "m/s")
    response = 0

    def __init__(self, kind: int, m: float, c: float, k1: float, k2: float, k3: float,
                 F: float, F0: float = 0.0, steps_per_period: int = 256,
                 settle_periods: int = 100, retries: int = 3, box_factor: float = 2.0,
                 newton_tol: float = 1e-10, recurrence_tol: float = 1e-3,
                 locate_switch: bool = True):
        self.kind = int(kind)
        self.m = V.number("m", m, 0.0, unit="kg")
        self.c = V.number("c", c, 0.0, low_inclusive=True, unit="N s/m")
        self.k1 = V.number("k1", k1, unit="N/m")
        self.k2 = V.number("k2", k2, unit="N/m")
        self.k3 = V.number("k3", k3, unit="N/m^3")
        self.F = V.number("F", F, unit="N")
        self.F0 = V.number("F0", F0, unit="N")
        self.spp = V.integer("steps_per_period", steps_per_period, 8, 1_000_000)
        self.settle_periods = V.integer("settle_periods", settle_periods, 1, 10_000_000)
        self.retries = V.integer("retries", retries, 0, 1000)
        self.box_factor = V.number("box_factor", box_factor, 0.0)
        self.newton_tol = V.number("newton_tol", newton_tol, 0.0)
        self.recurrence_tol = V.number("recurrence_tol", recurrence_tol, 0.0)
        if self.kind == KIND_BILINEAR:
            if self.k1 <= 0 or self.k2 <= 0:
                raise InputError(f"bilinear stiffnesses k1 = {self.k1:g}, k2 = {self.k2:g} N/m:"
                                 " both must be > 0")
        elif self.kind != KIND_DUFFING:
            raise InputError(f"kind = {kind!r} is not known; allowed 0 (Duffing), 1 (bilinear)")
        self.locate_switch = V.flag("locate_switch", locate_switch)
        self.p = np.array([self.kind, self.m, self.c, self.k1, self.k2, self.k3, self.F,
                           self.F0, float(self.locate_switch)], float)
        kl = self.linear_stiffness()
        self.f_scale = math.sqrt(abs(kl) / self.m) / (2 * math.pi) if kl != 0 else 1.0
        self.x_ref = max(abs(self.F), abs(self.F0)) / abs(kl) if kl != 0 else 1.0
        if self.x_ref == 0.0:
            self.x_ref = self.well_position() or 1.0

    # --- system quantities ---------------------------------------------------------
    def linear_stiffness(self) -> float:
        """Stiffness of the small oscillations about the rest state (N/m)."""
        if self.kind == KIND_BILINEAR:
            # the bilinear ("effective") stiffness: half periods on each side
            s1, s2 = math.sqrt(self.k1), math.sqrt(self.k2)
            return (2 * s1 * s2 / (s1 + s2)) ** 2
        if self.k1 < 0 < self.k3:
            return -2.0 * self.k1  # about a well of the double well
        return self.k1

    def well_position(self) -> float:
        """``sqrt(-k/k3)`` for the double well, else 0."""
        if self.kind == KIND_DUFFING and self.k1 < 0 < self.k3:
            return math.sqrt(-self.k1 / self.k3)
        return 0.0

    def linear_amplitude(self, frequency_hz: float, stiffness: float | None = None) -> float:
        """``|F| / |k - m w^2 + i c w|`` (m) for ``stiffness`` (default the linear one)."""
        w = 2 * math.pi * frequency_hz
        kk = self.linear_stiffness() if stiffness is None else stiffness
        return abs(self.F) / math.hypot(kk - self.m * w * w, self.c * w)

    def harmonic_balance(self, frequency_hz: float) -> np.ndarray:
        """First-order harmonic balance amplitudes of the Duffing response (m), ascending.

        ``A^2 [(k - m w^2 + 3/4 k3 A^2)^2 + (c w)^2] = F^2`` (a cubic in ``A^2``);
        the real positive roots. Duffing about ``x = 0`` only.
        """
        if self.kind != KIND_DUFFING:
            raise InputError(f"harmonic_balance: kind = {self.kind}; allowed: {KIND_DUFFING} "
                             f"(Duffing oscillators only)")
        w = 2 * math.pi * frequency_hz
        a = self.k1 - self.m * w * w
        b = 0.75 * self.k3
        cw = self.c * w
        # u = A^2: b^2 u^3 + 2 a b u^2 + (a^2 + cw^2) u - F^2 = 0
        roots = np.roots([b * b, 2 * a * b, a * a + cw * cw, -self.F ** 2]) if b != 0 else \
            np.array([self.F ** 2 / (a * a + cw * cw)])
        u = np.sort(roots[(np.abs(roots.imag) < 1e-9 * np.abs(roots).max()) &
                          (roots.real > 0)].real)
        return np.sqrt(u)

    def characteristic_amplitude(self, frequency_hz: float) -> float:
        """Amplitude scale of the responses at ``frequency_hz`` (m), for the search box.

        The largest of: the linear response with each stiffness of the force (both
        bilinear slopes and the bilinear stiffness), the largest first-order harmonic
        balance amplitude (Duffing), and the well position (double well).
        """
        f = float(frequency_hz)
        ks = [self.linear_stiffness()]
        if self.kind == KIND_BILINEAR:
            ks += [self.k1, self.k2]
        elif self.k1 > 0:
            ks.append(self.k1)
        a = max(self.linear_amplitude(f, kk) for kk in ks)
        if self.kind == KIND_DUFFING and self.k3 != 0 and self.k1 >= 0:
            hb = self.harmonic_balance(f)
            if len(hb):
                a = max(a, float(hb[-1]))
        a = max(a, self.well_position())
        return a if a > 0 else self.x_ref

    # --- the contract --------------------------------------------------------------
    def describe(self, samples: np.ndarray) -> dict:
        """Amplitude (half peak-to-peak of ``x``, peaks interpolated between samples) and
        mean of ``x`` (m)."""
        return {"amplitude": amplitude_of(samples, self.response),
                "mean": float(np.asarray(samples)[:, self.response].mean())}

    def releases_gil(self) -> bool:
        return True

    def rest_state(self) -> np.ndarray:
        """The stable static equilibrium under ``F0`` (the right well of a double well)."""
        if self.kind == KIND_DUFFING and self.k1 < 0 < self.k3:
            r = np.roots([self.k3, 0.0, self.k1, -self.F0])
            r = r[np.abs(r.imag) < 1e-12].real
            return np.array([float(r.max()), 0.0])
        if self.kind == KIND_BILINEAR:
            kk = self.k2 if self.F0 > 0 else self.k1
            return np.array([self.F0 / kk, 0.0])
        if self.k3 != 0:
            r = np.roots([self.k3, 0.0, self.k1, -self.F0])
            r = r[np.abs(r.imag) < 1e-12].real
            return np.array([float(r[np.argmin(np.abs(r))]), 0.0])
        return np.array([self.F0 / self.k1 if self.k1 else 0.0, 0.0])

    def scale(self, frequency_hz: float) -> np.ndarray:
        """State scale at ``frequency_hz``: ``(x_ref, x_ref * max(w, w_n))``."""
        w = 2 * math.pi * max(float(frequency_hz), self.f_scale)
        return np.array([self.x_ref, self.x_ref * w])

    def _check_x(self, x0) -> np.ndarray:
        x = np.asarray(x0, float).reshape(-1)
        if x.shape != (2,) or not np.all(np.isfinite(x)):
            raise InputError(f"x0 = {x0!r}: needs 2 finite components (x, v)")
        return x

    def _run(self, f, x, n, samples=False, M=None):
        """``(status, starts, samples, M, switches)`` of ``n`` periods from ``x``."""
        T = 1.0 / f
        starts = np.empty((n + 1, 2))
        smp = np.empty((n * self.spp if samples else 0, 2))
        MM = np.empty((2, 2)) if M is None else M
        sc = self.scale(f)
        st, nsw = run_periods(self.p, 2 * math.pi * f, T, self.spp, float(x[0]), float(x[1]),
                              int(n), starts, smp, MM, sc[0], sc[1])
        return st, starts, smp, MM, nsw

    def periods(self, frequency_hz, x0, n):
        f = self.check_frequency(frequency_hz)
        n = V.integer("n", n, 0)
        st, starts, _, _, _ = self._run(f, self._check_x(x0), n)
        if st != 0:
            raise SolverError(f"at {f:g} Hz: the state diverged (|x| > {BIG:g} times the "
                              "state scale)", Status.DIVERGED)
        return starts

    def period_map(self, frequency_hz: float, x0, k: int = 1):
        """``(P^k(x0), monodromy)``; raises SolverError when the state diverges."""
        f = float(frequency_hz)
        st, starts, _, M, _ = self._run(f, np.asarray(x0, float), int(k))
        if st != 0:
            raise SolverError(f"at {f:g} Hz: the state diverged", Status.DIVERGED)
        return starts[-1].copy(), M.copy()

    def orbit(self, frequency_hz: float, x0, k: int) -> np.ndarray:
        """``k * steps_per_period`` uniform samples over ``k`` periods from phase 0."""
        f = float(frequency_hz)
        st, _, smp, _, _ = self._run(f, np.asarray(x0, float), int(k), samples=True)
        if st != 0:
            raise SolverError(f"at {f:g} Hz: the state diverged", Status.DIVERGED)
        return smp

    def _newton(self, f, x, k, sc):
        """Newton shooting on ``P^k(x) - x``: ``(ok, x, M, residual, iterations)``."""
        r = math.inf
        M = np.eye(2)
        for it in range(1, 31):
            st, starts, _, M, _ = self._run(f, x, k)
            if st != 0:
                return False, x, M, math.inf, it
            R = starts[-1] - x
            r = float(np.max(np.abs(R / sc)))
            if r < self.newton_tol:
                return True, x, M.copy(), r, it
            try:
                dx = -np.linalg.solve(M - np.eye(2), R)
            except np.linalg.LinAlgError:
                return False, x, M, r, it
            # damped: at most one state scale (times the orbit size) per iteration
            size = max(1.0, float(np.max(np.abs(x / sc))))
            step = float(np.max(np.abs(dx / sc)))
            if step > size:
                dx *= size / step
            x = x + dx
            if not np.all(np.isfinite(x)):
                return False, x, M, math.inf, it
        return False, x, M, r, 30

    def steady_state(self, frequency_hz, x0, kmax):
        """A stable periodic orbit reached from ``x0``: settle, guess ``k``, shoot.

        ``settle_periods`` periods are integrated from ``x0``; ``k <= kmax`` is
        guessed from the recurrence ``|P^{j+k}(x) - P^j(x)|`` of ``2 kmax`` further
        periods (candidates in order of recurrence, the smallest ``k`` first among
        the recurrent ones); each candidate is shot by Newton with the monodromy. An
        orbit of a smaller period ``j | k`` is reported with ``k = j``. Only a stable
        orbit (all multipliers inside the unit circle) is accepted; otherwise the
        trajectory is integrated ``settle_periods`` further and the guess repeated,
        ``retries`` times.

        Returns
        -------
        SteadyState
            ``extra``: ``multipliers``, ``monodromy``, ``newton_iterations``,
            ``newton_residual``, ``recurrence`` (k -> scaled distance),
            ``switches_per_period`` (bilinear). A failure: status ``DIVERGED``,
            ``NOT_PERIODIC`` (no recurrence with ``k <= kmax``) or
            ``NO_CONVERGENCE`` (recurrent, but shooting failed or found only
            unstable orbits), with the reason in ``message``.
        """
        f = self.check_frequency(frequency_hz)
        kmax = V.integer("kmax", kmax, 1, 1000)
        x = self._check_x(x0)
        T = 1.0 / f
        sc = self.scale(f)
        used = 0
        tried: list[str] = []
        recurrent = False
        for _attempt in range(self.retries + 1):
            st, starts, smp, _, _ = self._run(f, x, self.settle_periods + 2 * kmax,
                                              samples=False)
            used += self.settle_periods + 2 * kmax
            if st != 0:
                return self._failed(f, Status.DIVERGED, "the state diverged while settling",
                                    np.empty(0), used)
            pts = starts[self.settle_periods:]
            x = starts[-1].copy()
            d = {}
            for k in range(1, kmax + 1):
                d[k] = float(np.max(np.abs((pts[k:] - pts[:-k]) / sc))) / \
                    max(1.0, float(np.max(np.abs(pts / sc))))
            rec = [k for k in d if d[k] < self.recurrence_tol]
            recurrent = recurrent or bool(rec)
            order = rec + sorted((k for k in d if k not in rec), key=lambda k: d[k])
            for k in order[:3]:
                ok, xs, M, res, its = self._newton(f, pts[0].copy(), k, sc)
                if not ok:
                    tried.append(f"k={k}: Newton residual {res:.2g} after {its} iterations")
                    continue
                k, xs, M = self._reduce(f, xs, k, sc, M)
                mult = np.linalg.eigvals(M)
                mabs = float(np.max(np.abs(mult)))
                if mabs >= 1.0:
                    tried.append(f"k={k}: unstable orbit, max |multiplier| = {mabs:.4g}")
                    continue
                return self._periodic(f, xs, k, M, mult, res, its, used, d)
        status = Status.NO_CONVERGENCE if recurrent or tried else Status.NOT_PERIODIC
        msg = (f"no stable periodic orbit with k <= {kmax} after {used} periods: "
               + "; ".join(tried[-kmax:]))
        return self._failed(f, status, msg, x, used, T)

    def _reduce(self, f, xs, k, sc, M):
        """The smallest period ``j`` dividing ``k`` with ``P^j(xs) = xs``."""
        for j in range(1, k):
            if k % j:
                continue
            xj, Mj = self.period_map(f, xs, j)
            if float(np.max(np.abs((xj - xs) / sc))) < 1e3 * self.newton_tol:
                ok, x2, M2, _, _ = self._newton(f, xs, j, sc)
                if ok:
                    return j, x2, M2
        return k, xs, M

    def _periodic(self, f, xs, k, M, mult, res, its, used, d):
        smp = self.orbit(f, xs, k)
        T = 1.0 / f
        t = np.arange(k * self.spp) * (T / self.spp)
        _, _, _, _, nsw = self._run(f, xs, k)
        extra = {"multipliers": [complex(m) for m in mult], "monodromy": M,
                 "newton_iterations": int(its), "newton_residual": float(res),
                 "recurrence": d}
        if self.kind == KIND_BILINEAR:
            extra["switches_per_period"] = nsw / k
        return SteadyState(frequency_hz=f, period_multiple=int(k), t=t, x=smp, x0=xs.copy(),
                           status=Status.PERIODIC, transient_time=used * T,
                           periods_used=used + k, stable=True,
                           floquet_max_abs=float(np.max(np.abs(mult))), extra=extra)

    def _failed(self, f, status, msg, x, used, T=None):
        T = 1.0 / f
        xs = np.empty((0, 2))
        ts = np.empty(0)
        if x.size and np.all(np.isfinite(x)):
            try:
                xs = self.orbit(f, x, 1)
                ts = np.arange(self.spp) * (T / self.spp)
            except SolverError:
                pass
        return SteadyState(frequency_hz=f, period_multiple=0, t=ts, x=xs,
                           x0=x.copy() if x.size and np.all(np.isfinite(x)) else np.empty(0),
                           status=status, message=f"at {f:g} Hz: {msg}",
                           transient_time=used * T, periods_used=used,
                           extra={"diagnostic_samples": True})

    def box(self, frequency_hz, hint=None):
        """Box of initial states at phase 0: centred on the origin (symmetric under
        ``x -> -x``), half-widths ``box_factor`` times the larger of
        :meth:`characteristic_amplitude` and the hint's amplitude (m), velocity
        half-width that times ``max(2 pi f, w_n)``."""
        f = self.check_frequency(frequency_hz)
        a = self.characteristic_amplitude(f)
        if hint is not None and hint.ok:
            r = hint.x[:, 0]
            a = max(a, 0.5 * float(r.max() - r.min()), float(np.max(np.abs(r))))
        a *= self.box_factor
        w = 2 * math.pi * max(f, self.f_scale)
        return np.zeros(2), np.array([a, a * w])

    def continuation_problem(self, k):
        return OscillatorShootingProblem(self, V.integer("k", k, 1, 1000))


class OscillatorShootingProblem(ReturnMapProblem):
    """Shooting on the ``k T`` return map of a :class:`ForcedOscillator`, in the frequency
    (:class:`~clampband.analysis.continuation.ReturnMapProblem`): ``scale = (x_ref, x_ref
    2 pi f_scale)``, ``F_SCALE`` the model's linear natural frequency."""

    def __init__(self, model: ForcedOscillator, period_multiple: int = 1):
        self.model = model
        self.period_multiple = int(period_multiple)
        self.n = 2
        self.F_SCALE = model.f_scale
        self.scale = np.array([model.x_ref, model.x_ref * 2 * math.pi * model.f_scale])
        self.spp = model.spp
        self.calls = 0

    def period_map(self, frequency_hz, x, k):
        return self.model.period_map(frequency_hz, x, k)

    def orbit_at(self, frequency_hz, x):
        return self.model.orbit(frequency_hz, x, self.period_multiple)

    def describe(self, xs, frequency_hz):
        return self.model.describe(xs)


def duffing(m: float = 1.0, c: float = 0.1, k: float = 1.0, k3: float = 1.0, F: float = 1.0,
            F0: float = 0.0, **options) -> ForcedOscillator:
    """``m x'' + c x' + k x + k3 x^3 = F cos(2 pi f t) + F0`` (``k < 0``: double well).

    ``options`` go to :class:`ForcedOscillator` (``steps_per_period``, ...).
    """
    return ForcedOscillator(KIND_DUFFING, m, c, k, 0.0, k3, F, F0, **options)


def bilinear(m: float = 1.0, c: float = 0.02, k1: float = 1.0, k2: float = 10.0,
             F: float = 1.0, F0: float = 0.0, **options) -> ForcedOscillator:
    """``m x'' + c x' + g(x) = F cos(2 pi f t) + F0``, ``g = k1 x`` (x < 0), ``k2 x`` (x > 0).

    ``options`` go to :class:`ForcedOscillator`.
    """
    return ForcedOscillator(KIND_BILINEAR, m, c, k1, k2, 0.0, F, F0, **options)


__all__ = ["ForcedOscillator", "OscillatorShootingProblem", "bilinear", "duffing"]
