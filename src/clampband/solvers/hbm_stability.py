"""Floquet multipliers of a harmonic balance orbit from the exact one-period map (monodromy).

The second stability method of :class:`~clampband.solvers.hbm.HarmonicBalance`
(``stability="monodromy"``), beside Hill's method. From the orbit's state at phase 0,
``x0 = (q(0), q'(0))`` of its Fourier series, the exact piecewise-linear solution
(:mod:`clampband.solvers.exact`) is followed over one response period ``k T``; its
Jacobian, the monodromy matrix (the segments' state-transition matrices and the
switches' saltation matrices), has the Floquet multipliers as eigenvalues. This is
the classical monodromy test of a harmonic balance solution (integrate the
variational equation over one period from the HBM state, as in Peletan et al.,
Nonlinear Dyn. 72, 2013), with the exact flow in place of a time integrator.

Where it applies: the exact solver's law must be the balance's law, i.e. the sign
friction law, or no friction at all (``mu = 0`` on every element: the wedge force is
then the same on both sides of a slip reversal and the arc-tangent law is the sign
law). The regularised law with friction has no exact counterpart, and Hill's method
stays its method (``stability="auto"`` chooses).

Why: Hill's eigenproblem has ``2 n (2H+1)`` unknowns (84 on Eq. (22) at H = 10: one
LAPACK ``dgeev`` of about 3-4 ms, more than the rest of a continuation point), while
the exact map costs a few switches' worth of closed-form segments (some 50-70 us on
Eq. (22)). Measured on the 20-600 Hz period-1 branches of Eq. (22) at ``mu = 0``,
H = 10: the stability verdict of both methods is the same at every one of the 252
(constant damping) and 280 (paper damping) points, and at the 153 points of the
``mu = 0.2`` branch (where the exact map is not the default); the largest multipliers
agree to about 1e-3 away from the doublings (``tests/test_hbm_stability.py``).

What moves: the located period doublings. They are where the exact flow around the
balanced orbit doubles, not where the balance's own period-2 solution branches off (its
Jacobian's subharmonic block turns singular), which is what Hill's method on the same
Jacobian finds. On Eq. (22), paper damping, ``mu = 0``, H = 10 (190-320 Hz): Hill
213.03 / 301.35 Hz, this method 212.85 / 301.95 Hz, shooting on the exact map 213.08 /
301.60 Hz (so neither is closer on both). The period-2 branch is still followed from
the balance's own branch point (213.03 Hz).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..contact import law_is_exact
from ..dynamics import DynamicSystem
from ..model.joint import J_MU
from . import _exact_kernels as K
from .exact import ExactModel, KernelError, _kernel_error, _limits, _new_stats, check_exact_settings


def exact_law(joint_rows: np.ndarray, mode: int) -> bool:
    """The balance's law is the exact solver's (:func:`clampband.contact.law_is_exact` of
    every element's ``mu``)."""
    return law_is_exact(np.asarray(joint_rows)[:, J_MU], mode)


@numba.njit(cache=True)
def phase_zero_state(Q, n, H, w_base, x0):
    """``x0 = (q(0), q'(0))`` (2n) of the Fourier coefficients ``Q`` (n (2H+1), DOF by DOF,
    ``c0, a1, b1, ...``) in the base frequency ``w_base`` (rad/s)."""
    nh = 2 * H + 1
    for d in range(n):
        u = Q[d * nh]
        v = 0.0
        for j in range(1, H + 1):
            u += Q[d * nh + 2 * j - 1]
            v += j * Q[d * nh + 2 * j]
        x0[d] = u
        x0[n + d] = w_base * v
    return x0


@numba.njit(cache=True)
def _eq22_multipliers(D, omega, w_base, Q, H, k, stats, max_sw, t_tol, h_floor, max_steps,
                      x0, xe, phi, err, mult):
    """Eq. (22)'s multipliers of the orbit ``Q`` (2 x (2H+1)) in one compiled call.

    The phase-0 state of ``Q`` (:func:`phase_zero_state`), the exact ``k T`` map and its
    monodromy ``phi``, whose eigenvalues go to ``mult`` (complex, 4). Returns the map's
    error code (``mult`` untouched unless OK).
    """
    phase_zero_state(Q, 2, H, w_base, x0)
    F = K.freq_data(D, omega)
    code = K.map_k(D, F, x0, k, 2.0 * math.pi / omega, stats, max_sw, t_tol, h_floor,
                   max_steps, xe, phi, err)
    if code != K.OK:
        return code
    for r in range(4):
        for c in range(4):
            if not math.isfinite(phi[r, c]):
                return -1
    ev = np.linalg.eigvals(phi.astype(np.complex128))
    for i in range(4):
        mult[i] = ev[i]
    return code


class ExactMonodromy:
    """The exact ``k T`` map of the system an HBM balances, for its orbits' multipliers.

    Parameters
    ----------
    system : DynamicSystem or MechanicalSystem
        What the balance solves (Eq. (22)'s own kernels for a DynamicSystem, the exact
        solver's general path for an assembly).
    amplitude_m : float
        The base displacement amplitude ``Z_H`` (m) of the balance.
    """

    def __init__(self, system, amplitude_m: float):
        self.options = check_exact_settings(None)
        self.n_dofs = system.n_dofs if not isinstance(system, DynamicSystem) else 2
        self._limits = _limits(self.options)
        if isinstance(system, DynamicSystem):
            if system.amplitude_m != float(amplitude_m):
                system = system.with_amplitude(float(amplitude_m))
            self._eq22 = ExactModel.of(system)
            self._general = None
            self._work = (np.empty(4), np.empty(4), np.empty((4, 4)), np.empty(4),
                          np.empty(4, complex))
        else:
            from ..model.excitation import harmonic
            from .exact_assembled import AssembledExact

            self._eq22 = None
            self._general = AssembledExact(system, harmonic(float(amplitude_m)), self.options)

    def multipliers(self, Q: np.ndarray, k: int, frequency_hz: float) -> np.ndarray:
        """The multipliers of the orbit ``Q`` (all DOFs' coefficients, ``n x (2H+1)``).

        The eigenvalues of the monodromy matrix of ``k`` periods of the exact solution
        from the orbit's state at phase 0 (:func:`phase_zero_state`). Raises
        :class:`~clampband.solvers.exact.KernelError` where the exact solution fails (too
        many switches, grazing, a non-finite state).
        """
        f = float(frequency_hz)
        Q = np.ascontiguousarray(Q, dtype=float).ravel()
        n = self.n_dofs
        H = (Q.size // n - 1) // 2
        w_base = 2.0 * math.pi * f / int(k)
        if self._general is not None:
            x0 = phase_zero_state(Q, n, H, w_base, np.empty(2 * n))
            _xe, phi = self._general.map(x0, int(k), f)
            if not np.all(np.isfinite(phi)):
                raise KernelError(f"monodromy matrix not finite at {f:g} Hz")
            return np.linalg.eigvals(phi)
        x0, xe, phi, err, mult = self._work
        err[:] = np.nan
        code = _eq22_multipliers(self._eq22.D, 2.0 * math.pi * f, w_base, Q, H, int(k),
                                 _new_stats(), *self._limits, x0, xe, phi, err, mult)
        if code == -1:
            raise KernelError(f"monodromy matrix not finite at {f:g} Hz")
        if code != K.OK:
            raise _kernel_error(err, self.options, f)
        return mult.copy()
