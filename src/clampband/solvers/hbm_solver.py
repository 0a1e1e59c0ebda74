"""Harmonic balance as a steady-state solver of the common contract (``method = "hbm"``).

:class:`HarmonicBalanceSolver` wraps :class:`~clampband.solvers.hbm.HarmonicBalance`
(the AFT residual of an assembled system, Newton, Hill stability) so that it
answers :meth:`~clampband.solvers.base.SteadyStateSolver.solve` like the exact and
time solvers: one :class:`~clampband.solvers.base.SteadyState` per frequency. It
takes Eq. (22) (a DynamicSystem) or any MechanicalSystem with an excitation.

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

import numpy as np

from .. import validation as V
from .base import STABILITY_METHODS, Status, SteadyState, SteadyStateSolver, register
from .hbm import DEFAULT_HARMONICS, MAX_HARMONICS, MAX_SUBHARMONIC, HarmonicBalance

DEFAULTS = dict(harmonics=DEFAULT_HARMONICS, period_multiple=1, n_time=0, tol=1e-9,
                max_iter=40, samples_per_period=256, stability=True, condense=False,
                hill_modes=0, stability_method="auto")

#: kinds and ranges of the options (``n_time`` 0: automatic, see HarmonicBalance)
SETTINGS = dict(harmonics=("int", 1, MAX_HARMONICS), period_multiple=("int", 1, MAX_SUBHARMONIC),
                n_time=("int", 0, 2**20), tol=("float", 0.0, 1.0), max_iter=("int", 1, 10**4),
                samples_per_period=("int", 2, 10**6), stability=("bool",),
                condense=("bool",), hill_modes=("int", 0, 10**6),
                stability_method=("choice", STABILITY_METHODS))


@register
class HarmonicBalanceSolver(SteadyStateSolver):
    """Steady state of an assembled system by harmonic balance (AFT) with its stability.

    Options: ``harmonics`` (H, of the base frequency ``f/k``), ``period_multiple``
    (k), ``n_time`` (AFT samples per base period, 0: automatic), ``tol`` and
    ``max_iter`` of Newton, ``samples_per_period`` of the returned samples (per
    excitation period), ``stability`` (Floquet multipliers; False leaves ``stable``
    None), ``stability_method`` (``auto``, ``hill`` or ``monodromy``, see
    :class:`~clampband.solvers.hbm.HarmonicBalance`), ``condense`` (Newton on the joint
    DOFs' harmonics only, the linear DOFs eliminated; stability on the rebuilt full
    system), ``hill_modes`` (0: Hill on every
    DOF; r > 0: on a Craig-Bampton reduction with r fixed-interface modes, for large
    structures). ``x`` holds the n DOFs' displacements then velocities; ``extra`` holds
    ``coefficients`` (one row per DOF), ``residual``, ``iterations`` and ``multipliers``.
    """

    name = "hbm"
    label = "harmonic balance solver"
    OPTIONS = SETTINGS
    DEFAULTS = DEFAULTS
    computes_stability = True
    takes_assemblies = True

    @classmethod
    def memory_bytes(cls, n_dofs: int, options: dict | None = None) -> float:
        """The dense Newton Jacobian over ``(2H + 1) n`` unknowns, its LU factors and a
        copy (three of them, 8 bytes a number); Hill's stability matrix is of that size
        too (a condensed Newton still checks stability on the full system)."""
        o = {**cls.DEFAULTS, **(options or {})}
        unknowns = (2 * int(o["harmonics"]) + 1) * float(n_dofs)
        return 3 * 8.0 * unknowns ** 2 + super().memory_bytes(n_dofs, options)

    def __init__(self, system, excitation=None, **options):
        super().__init__(system, excitation, **options)
        o = self.options
        if 4 * o["harmonics"] > o["n_time"] > 0:
            raise V.InputError(f"harmonic balance solver setting n_time = {o['n_time']}: "
                               f"must be 0 (automatic) or >= 4 H = {4 * o['harmonics']}")
        self.hb = HarmonicBalance(self.system, o["harmonics"], o["period_multiple"],
                                  o["n_time"] or None, excitation=self.excitation,
                                  condense=o["condense"], hill_modes=o["hill_modes"] or None,
                                  stability=o["stability_method"])
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (x0, coefficients)

    def _linear_guess(self, frequency_hz: float, x0) -> np.ndarray:
        """Joint-closed linear response about the rest state (through ``x0`` at phase 0)."""
        return self.hb.linear_guess(frequency_hz, x0)

    def _check_x0(self, x0):
        """``x0`` as ``2 n`` finite numbers (the DOFs' displacements, then velocities)."""
        n = self.hb.n_dofs
        if n == 2:
            return V.state("x0", x0)
        try:
            x = None if isinstance(x0, str | bytes) else np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            x = None
        if x is None or x.shape != (2 * n,) or not np.all(np.isfinite(x)):
            raise V.InputError(f"x0 = {x0!r}: expected {2 * n} finite numbers (the "
                               f"displacements of {', '.join(self.hb.dof_names)}, then their "
                               "velocities) or None (rest)")
        return x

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
        x0 = None if x0 is None else self._check_x0(x0)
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
                               x=np.empty((0, 2 * hb.n_dofs)), x0=np.empty(0),
                               status=Status.NO_CONVERGENCE, message=sol.message, extra=extra)
        n = o["samples_per_period"] * k
        Q = sol.coefficients
        wb = hb.omega(f)
        nd = hb.n_dofs
        x = np.empty((n, 2 * nd))
        for row in range(nd):
            x[:, row] = hb.synthesise(Q[row], n)
            x[:, nd + row] = wb * hb.synthesise(hb.D @ Q[row], n)
        stable = mabs = None
        if o["stability"]:
            mult = hb.multipliers(Q.ravel(), f)
            extra["multipliers"] = [complex(m) for m in mult]
            mabs = float(np.max(np.abs(mult)))
            stable = bool(mabs < 1.0 + 1e-6)
        self._last = (x[0].copy(), Q.ravel().copy())
        return SteadyState(frequency_hz=f, period_multiple=k,
                           t=np.arange(n) * (k / f / n), x=x, x0=x[0].copy(),
                           status=Status.PERIODIC, stable=stable, floquet_max_abs=mabs,
                           extra=extra)
