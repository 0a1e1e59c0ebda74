"""What the attractor analysis needs from a dynamical system: :class:`OrbitModel`.

The search, the basin maps and the bifurcation diagram of this package work
on any periodically forced system that can

* advance a state by whole excitation periods (the stroboscopic map, phase 0),
* find a stable periodic orbit from a state (settle, period multiple ``k``,
  shooting, Floquet multipliers): a :class:`~clampband.solvers.base.SteadyState`,
* give a continuation problem (shooting on the ``k T`` return map) in the
  excitation frequency.

:class:`JointModel` is the clamp band joint of Eq. (22) with the exact
piecewise-linear solver (set-valued friction, exact monodromy);
:mod:`clampband.attractors.ode_model` gives smooth or piecewise-smooth
reference oscillators (Duffing, bilinear) used to test the analysis against
known results.
"""

from __future__ import annotations

import abc
import math

import numpy as np

from ..dynamics import STATE_NAMES, STATE_UNITS
from ..errors import InputError
from ..parameters import check_joint_parameters
from ..solvers.base import SteadyState


class OrbitModel(abc.ABC):
    """A periodically forced system seen through its stroboscopic (period) map.

    Attributes
    ----------
    state_names : names of the state components, in order (e.g. ``("z", "z_r", "dz", "dz_r")``)
    state_units : their units
    response : index of the response component whose amplitude is reported
    """

    state_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    response: int = 0

    @property
    def n(self) -> int:
        return len(self.state_names)

    @abc.abstractmethod
    def periods(self, frequency_hz: float, x0: np.ndarray, n: int) -> np.ndarray:
        """States at phase 0 after ``0..n`` excitation periods, shape ``(n + 1, dim)``.

        Raises :class:`~clampband.errors.SolverError` when the integration fails
        (divergence, chatter, budget).
        """

    @abc.abstractmethod
    def steady_state(self, frequency_hz: float, x0: np.ndarray, kmax: int) -> SteadyState:
        """A stable periodic orbit reached from ``x0`` (``k <= kmax``), or a failed point.

        ``x`` must hold ``k * samples_per_period`` uniform samples from phase 0
        so that the orbit's states at phase 0 are ``x[j * spp]``, ``j < k``.
        """

    @abc.abstractmethod
    def box(self, frequency_hz: float, hint: SteadyState | None) -> tuple[np.ndarray, np.ndarray]:
        """Centre and half-widths of the box of initial states searched at ``frequency_hz``.

        ``hint`` is a response already found there (e.g. the one from rest), if any.
        """

    @abc.abstractmethod
    def rest_state(self) -> np.ndarray:
        """The state at rest (the from-rest response starts there)."""

    @abc.abstractmethod
    def continuation_problem(self, k: int):
        """A :class:`~clampband.analysis.continuation.Problem` for period-``k`` orbits.

        The parameter is the excitation frequency: the problem has ``scaled(f_hz)``
        and ``physical(lam)`` and a ``scale`` attribute (state ``x = y * scale``),
        as :class:`~clampband.analysis.branches.ShootingProblem`.
        """

    def describe(self, samples: np.ndarray) -> dict:
        """Quantities of an orbit from its samples (SI units): amplitude and mean of the
        response component (half peak-to-peak), and model-specific extras."""
        r = samples[:, self.response]
        return {"amplitude": 0.5 * float(r.max() - r.min()), "mean": float(r.mean())}

    def describe_steady_state(self, ss: SteadyState) -> dict:
        """:meth:`describe` of a converged orbit's samples (a model whose outputs depend on
        the frequency, e.g. through its excitation, reads it from ``ss``)."""
        return self.describe(ss.x)

    def joint_limits(self):
        """The joint's static levels and small-displacement limits
        (:class:`~clampband.analysis.joint_margins.JointLimits`); None for a model without
        a clamp band joint (the reference oscillators)."""
        return None

    def joint_loads(self, ss: SteadyState):
        """``(line_load_max, opening_max, rotation_max)`` of a converged orbit: the largest
        tension line load (N/m, per unit length of ``2 pi R0``), the largest opening
        ``Z_R`` (m) and the largest rocking rotation ``|phi|`` (rad; None for a model
        without one); None for a model without a clamp band joint."""
        return None

    def releases_gil(self) -> bool:
        """True when :meth:`periods` and :meth:`steady_state` run without the GIL
        (then samples run in threads)."""
        return False

    def check_frequency(self, frequency_hz: float) -> float:
        from .. import validation as V

        return V.frequency("frequency_hz", frequency_hz)


def check_dissipation(params) -> None:
    """Refuse a joint with nothing that dissipates energy: ``xi = 0`` and ``mu = 0``.

    Without damping and friction Eq. (22) is conservative: its period map keeps phase
    volume, so no periodic orbit attracts (their Floquet multipliers multiply to 1 in
    modulus) and an attractor search would report neutral orbits or nothing, after
    following every sample to its bound. One line, before anything is computed.
    """
    if params.xi == 0.0 and params.mu == 0.0:
        raise InputError("xi = 0 and mu = 0: the joint has neither damping nor friction, so "
                         "nothing dissipates energy and no response attracts (its periodic "
                         "orbits are neutral, not stable); allowed for an attractor search: "
                         "xi > 0 or mu > 0")


class JointModel(OrbitModel):
    """The clamp band joint, Eq. (22), with the exact piecewise-linear solver.

    Parameters
    ----------
    params : JointParameters
    settings : dict, optional
        Settings of the exact solver (:mod:`clampband.solvers.exact`); ``kmax``
        is set by the search.
    box_factor : float
        Size of the box of initial states in units of the response scale (see :meth:`box`).
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base's (default the paper's 1 mm, Sec. 5.1).
    """

    state_names = STATE_NAMES
    state_units = STATE_UNITS
    response = 0

    def __init__(self, params, settings: dict | None = None, box_factor: float = 5.0,
                 excitation=None):
        from .. import validation as V
        from ..dynamics import DynamicSystem
        from ..solvers import exact

        self.params = check_joint_parameters("params", params)
        check_dissipation(self.params)
        self.system = DynamicSystem.from_params(params, excitation=excitation)
        self.settings = exact.check_exact_settings(settings or {})
        self._given = dict(settings or {})
        self.model = exact.ExactModel.of(self.system)
        self.box_factor = V.number("box_factor", box_factor, 0.0)
        self._fd: dict = {}

    def releases_gil(self) -> bool:
        return True

    def rest_state(self) -> np.ndarray:
        return np.array(self.model.rest, float)

    def _freq(self, f: float):
        fd = self._fd.get(f)
        if fd is None:
            if len(self._fd) > 256:
                self._fd.clear()
            fd = self._fd[f] = self.model.freq(f)
        return fd

    def periods(self, frequency_hz, x0, n):
        from ..solvers import _exact_kernels as K

        f = float(frequency_hz)
        x = np.array(x0, float)
        st = self.model.classify(x, 0.0, 2.0 * math.pi * f)
        stats = K.new_stats()
        _, starts = self.model.periods(st, x, int(n), 1.0 / f, self._freq(f), stats,
                                       self.settings)
        return starts

    def steady_state(self, frequency_hz, x0, kmax):
        from ..solvers import exact

        return exact.steady_state(self.system, float(frequency_hz), np.asarray(x0, float),
                                  {**self._given, "kmax": int(kmax)})

    def box(self, frequency_hz, hint=None):
        """Box of initial states, centred on the mean of the response ``hint`` (else rest).

        ``z``: half-width ``box_factor`` times the larger of the linear
        (rings-fixed) amplitude of Eq. (24), the hint's amplitude and ``Z_H``.
        ``z_r`` (the joint opening) spans from ``box_factor`` times the deepest
        contact penetration (the rest state's or the hint's smallest ``z_r``,
        micrometres: deeper states are not physical) up to ``box_factor`` times
        the larger of the hint's largest opening and 5 % of the ``z``
        amplitude. Velocities: the displacement half-widths times ``2 pi f``.
        """
        from ..dynamics import linear_reference_amplitude

        f = float(frequency_hz)
        w = 2.0 * math.pi * f
        rest = self.rest_state()
        z_c = float(rest[0])
        Z_H = self.system.amplitude_m
        a_z = max(float(linear_reference_amplitude(self.params, f, excitation=Z_H)), Z_H)
        zr_lo, zr_hi = min(float(rest[1]), 0.0), 0.0
        if hint is not None and hint.ok:
            xs = hint.x
            z_c = float(xs[:, 0].mean())
            a_z = max(a_z, 0.5 * float(np.ptp(xs[:, 0])))
            zr_lo = min(zr_lo, float(xs[:, 1].min()))
            zr_hi = max(zr_hi, float(xs[:, 1].max()))
        zr_hi = max(zr_hi, 0.05 * a_z)
        lo, hi = self.box_factor * zr_lo, self.box_factor * zr_hi
        a_z *= self.box_factor
        a_zr = 0.5 * (hi - lo)
        centre = np.array([z_c, 0.5 * (lo + hi), 0.0, 0.0])
        return centre, np.array([a_z, a_zr, w * a_z, w * a_zr])

    def continuation_problem(self, k):
        from ..analysis.branches import ShootingProblem

        return ShootingProblem(self.params, int(k), settings=self._given or None)

    def describe(self, samples):
        out = super().describe(samples)
        out["zr_min"] = float(samples[:, 1].min())
        out["zr_max"] = float(samples[:, 1].max())
        return out

    def joint_limits(self):
        from ..analysis.joint_margins import JointLimits

        return JointLimits.of(self.params)

    def joint_loads(self, ss):
        """The shell's largest tension ``k_s ((z - z_H)/2 - z_r)`` in the static convention
        and the largest ``Z_R = 2 z_r``
        (:func:`~clampband.analysis.joint_margins.axisymmetric_loads`); no rotation."""
        from ..analysis.joint_margins import axisymmetric_loads

        p, z = axisymmetric_loads(ss, self.system)
        return p, z, None


def poincare_points(ss: SteadyState) -> np.ndarray:
    """The states of a period-``k`` orbit at phase 0 of each of its ``k`` periods, ``(k, dim)``."""
    k = int(ss.period_multiple)
    spp = len(ss.t) // k
    return np.array([ss.x0] + [ss.x[j * spp] for j in range(1, k)], float)

