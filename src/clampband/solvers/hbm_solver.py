"""Harmonic balance as a steady-state solver of the common contract (``method = "hbm"``).

:class:`HarmonicBalanceSolver` wraps :class:`~clampband.solvers.hbm.HarmonicBalance`
(the AFT residual of Eq. (22), Newton, Hill stability) so that it answers
:meth:`~clampband.solvers.base.SteadyStateSolver.solve` like the exact and
time solvers: one :class:`~clampband.solvers.base.SteadyState` per frequency.

What differs, and is said by the class attributes: harmonic balance solves for
a periodic solution of a given period ``k T`` (the option ``period_multiple``)
and does not simulate a transient, so it does not settle onto an attractor;
the solution it returns may be unstable (``stable`` False, from Hill's method).

The initial guess: when ``x0`` is the phase-0 state of the solution this
solver returned last (a stepped sine passes it on), that solution's Fourier
coefficients; otherwise the joint-closed linear response to the excitation
about the rest state, shifted so that it passes through ``x0``'s displacements
at phase 0 (``x0`` None: rest). From rest, where Newton fails from that guess
(near a resonance the joint opens), the solution is reached by stepping up
from half the frequency, as a stepped sine from below would.
"""

from __future__ import annotations

import math

import numpy as np

from .. import validation as V
from ..dynamics import I_ZH, DynamicSystem
from .base import Status, SteadyState, SteadyStateSolver, register
from .hbm import DEFAULT_HARMONICS, MAX_HARMONICS, MAX_SUBHARMONIC, HarmonicBalance

DEFAULTS = dict(harmonics=DEFAULT_HARMONICS, period_multiple=1, n_time=0, tol=1e-9,
                max_iter=40, samples_per_period=256, stability=True)

#: kinds and ranges of the options (``n_time`` 0: automatic, see HarmonicBalance)
SETTINGS = dict(harmonics=("int", 1, MAX_HARMONICS), period_multiple=("int", 1, MAX_SUBHARMONIC),
                n_time=("int", 0, 2**20), tol=("float", 0.0, 1.0), max_iter=("int", 1, 10**4),
                samples_per_period=("int", 2, 10**6), stability=("bool",))


@register
class HarmonicBalanceSolver(SteadyStateSolver):
    """Steady state of Eq. (22) by harmonic balance (AFT) with Hill stability.

    Options: ``harmonics`` (H, of the base frequency ``f/k``), ``period_multiple``
    (k), ``n_time`` (AFT samples per base period, 0: automatic), ``tol`` and
    ``max_iter`` of Newton, ``samples_per_period`` of the returned samples (per
    excitation period), ``stability`` (Hill multipliers; False leaves ``stable``
    None). ``extra`` holds ``coefficients`` (rows z, z_r), ``residual``,
    ``iterations`` and ``multipliers``.
    """

    name = "hbm"
    label = "harmonic balance solver"
    OPTIONS = SETTINGS
    DEFAULTS = DEFAULTS
    computes_stability = True

    def __init__(self, system: DynamicSystem, **options):
        super().__init__(system, **options)
        o = self.options
        if 4 * o["harmonics"] > o["n_time"] > 0:
            raise V.InputError(f"harmonic balance solver setting n_time = {o['n_time']}: "
                               f"must be 0 (automatic) or >= 4 H = {4 * o['harmonics']}")
        self.hb = HarmonicBalance(system, o["harmonics"], o["period_multiple"],
                                  o["n_time"] or None)
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (x0, coefficients)

    def _linear_guess(self, frequency_hz: float, x0) -> np.ndarray:
        """Joint-closed linear response about the rest state (through ``x0`` at phase 0)."""
        hb, sysm = self.hb, self.system
        M, C, K = sysm.matrices(closed=True)
        w = 2.0 * math.pi * frequency_hz
        X = np.linalg.solve(K - w * w * M + 1j * w * C,
                            (sysm.base_forcing() + 1j * w * sysm.base_velocity_forcing())
                            * sysm.P[I_ZH])
        Q = np.zeros((2, hb.nh))
        Q[:, 0] = sysm.rest[:2]
        k = hb.k
        if k <= hb.H:  # z = Im(X e^{i w t}) = Re(X) sin(k w_b t) + Im(X) cos(k w_b t)
            Q[:, 2 * k - 1] = X.imag
            Q[:, 2 * k] = X.real
        if x0 is not None:
            Q[:, 0] += np.asarray(x0[:2]) - (Q[:, 0] + Q[:, 2 * k - 1] * (k <= hb.H))
        return Q.ravel()

    def _marched(self, f: float, max_solves: int = 200):
        """The solution at ``f`` reached by stepping up from ``f / 2``, or the last failure.

        Used when Newton from the linear guess fails (near a resonance, where the
        joint opens): as a stepped sine from below would, each step starts from the
        last solution; a step that fails is halved (down to ``f / 4000``).
        """
        o, hb = self.options, self.hb
        g = 0.5 * f
        Q = self._linear_guess(g, None)
        h = f / 40.0
        sol = None
        for _ in range(max_solves):
            target = min(g + h, f) if sol is not None else g
            sol = hb.solve(Q, float(target), tol=o["tol"], max_iter=o["max_iter"])
            if sol.converged:
                g, Q = target, sol.coefficients.ravel()
                if g >= f:
                    return sol
                h *= 1.5
            elif h < f / 4000.0:
                break
            else:
                h *= 0.5
        return sol

    def solve(self, frequency_hz: float, x0=None) -> SteadyState:
        """The periodic solution of period ``k / f`` near the guess (see the module)."""
        f = V.frequency("frequency_hz", frequency_hz)
        x0 = None if x0 is None else V.state("x0", x0)
        o, hb = self.options, self.hb
        if x0 is not None and self._last is not None and np.array_equal(x0, self._last[0]):
            Q0 = self._last[1]
        else:
            Q0 = self._linear_guess(f, x0)
        sol = hb.solve(Q0, f, tol=o["tol"], max_iter=o["max_iter"])
        if not sol.converged and x0 is None:
            sol = self._marched(f)
        extra = dict(coefficients=sol.coefficients, residual=sol.residual,
                     iterations=sol.iterations)
        k = hb.k
        if not sol.converged or not np.all(np.isfinite(sol.coefficients)):
            self._last = None
            return SteadyState(frequency_hz=f, period_multiple=0, t=np.empty(0),
                               x=np.empty((0, 4)), x0=np.empty(0),
                               status=Status.NO_CONVERGENCE, message=sol.message, extra=extra)
        n = o["samples_per_period"] * k
        Q = sol.coefficients
        wb = hb.omega(f)
        x = np.empty((n, 4))
        for row in range(2):
            x[:, row] = hb.synthesise(Q[row], n)
            x[:, 2 + row] = wb * hb.synthesise(hb.D @ Q[row], n)
        stable = mabs = None
        if o["stability"]:
            mult = hb.hill_multipliers(Q.ravel(), f)
            extra["multipliers"] = [complex(m) for m in mult]
            mabs = float(np.max(np.abs(mult)))
            stable = bool(mabs < 1.0 + 1e-6)
        self._last = (x[0].copy(), Q.ravel().copy())
        return SteadyState(frequency_hz=f, period_multiple=k,
                           t=np.arange(n) * (k / f / n), x=x, x0=x[0].copy(),
                           status=Status.PERIODIC, stable=stable, floquet_max_abs=mabs,
                           extra=extra)
