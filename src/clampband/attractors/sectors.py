"""The joint under bending as an :class:`~clampband.attractors.model.OrbitModel` (beyond the paper).

:class:`SectorModel` is the sector model of :mod:`clampband.model.bending` (the joint in
``N`` circumferential sectors under a rocking rigid payload, base input axial, lateral or
both) seen by the attractor analysis of this package: the stroboscopic map, the stable
periodic orbits and their shooting problem all come from the exact piecewise-linear
solver's general path (:mod:`clampband.solvers.exact_assembled`: set-valued friction,
every sector's events located exactly, Floquet multipliers from the monodromy matrix),
as :class:`~clampband.attractors.model.JointModel` uses the Eq. (22) kernels.

The state is ``(q, q')`` with ``q = (z, phi, z_r1 .. z_rN)`` (``z`` and ``z_r`` in m,
the rocking angle ``phi`` in rad; ``N = 1`` has no ``phi``). The response component
whose amplitude orders the attractors is ``phi`` when the input has a lateral part,
else ``z``. :meth:`SectorModel.describe` adds the sector model's outputs of an orbit:
the rocking amplitude (deg), the payload's axial amplitude, the largest tension line
load of any sector and its sector, the largest opening ``Z_R`` and the interface
bending moment's amplitude (half peak-to-peak), as the stepped sine
(:func:`clampband.analysis.bending.bending_sweep`) reports them per frequency.

With ``N = 1`` and axial input the model is Eq. (22) (the general path on the paper's
assembly) and its box of initial states is :class:`JointModel`'s, so a search
reproduces the axisymmetric one.
"""

from __future__ import annotations

import math

import numpy as np

from .. import validation as V
from ..analysis.continuation import ReturnMapProblem
from ..errors import InputError, SolverError
from ..model.excitation import PAPER_AMPLITUDE_M
from ..parameters import check_joint_parameters
from ..solvers.base import SteadyState
from .model import OrbitModel, check_dissipation

G0 = 9.80665  # standard gravity (m/s^2), for accelerations given in g


class SectorModel(OrbitModel):
    """The sector model with the exact solver, as the attractor analysis sees it.

    Parameters
    ----------
    params : JointParameters (the payload's ``M``, ``I_cg``, ``h_cg``)
    sectors : N (1: axisymmetric, axial input only; else 3..31, the exact solver's limit)
    input_axes : ``lateral``, ``axial`` or ``both`` (see
        :func:`clampband.model.bending.bending_system`)
    amplitude_m : the base's displacement amplitude (m); default the paper's ``Z_H`` = 1 mm
    accel_g : instead, a constant base acceleration amplitude (g): the displacement
        amplitude ``a / (2 pi f)^2`` at each frequency
    direction_deg : the plane of bending from sector 1 (deg)
    settings : options of the exact solver (``kmax`` is set by the search)
    box_factor : half-widths of the box of initial states in units of the response
        scale (see :meth:`box`)
    """

    def __init__(self, params, sectors: int, input_axes: str = "lateral",
                 amplitude_m: float | None = None, accel_g: float | None = None,
                 direction_deg: float = 0.0, settings: dict | None = None,
                 box_factor: float = 5.0):
        from ..analysis.bending import check_acceleration
        from ..model.bending import bending_system
        from ..solvers.exact import ExactSolver
        from ..solvers.exact_assembled import MAX_ELEMENTS

        self.params = check_joint_parameters("params", params)
        check_dissipation(self.params)
        self.bending = bending_system(self.params, sectors, input_axes, direction_deg)
        if self.bending.sectors > MAX_ELEMENTS:
            raise InputError(f"sectors = {sectors}: the exact solver (attractor search) takes "
                             f"at most {MAX_ELEMENTS} joint elements; allowed: 1 or "
                             f"3..{MAX_ELEMENTS}")
        self.system = self.bending.system
        self.input_axes = input_axes
        self.sectors = self.bending.sectors
        self.accel_g = check_acceleration(accel_g)
        if self.accel_g is not None and amplitude_m is not None:
            raise InputError("give the base amplitude or the acceleration, not both")
        if self.accel_g is None:
            a = PAPER_AMPLITUDE_M if amplitude_m is None else amplitude_m
            self.amplitude_m = V.number("amplitude_m", a, 0.0, unit="m")
        else:
            self.amplitude_m = None
        self._given = dict(settings or {})
        ExactSolver.check_options({**self._given, "kmax": 1})  # bad options: now, one line
        self.box_factor = V.number("box_factor", box_factor, 0.0)
        names = tuple(self.system.dof_names)
        self.state_names = names + tuple(f"d{n}" for n in names)
        units = tuple("rad" if n == "phi" else "m" for n in names)
        self.state_units = units + tuple(f"{u}/s" for u in units)
        lateral = input_axes != "axial" and "phi" in names
        self.response = names.index("phi") if lateral else 0
        self._rock = names.index("phi") if "phi" in names else None
        self._solvers: dict = {}
        self._spp = int(ExactSolver.check_options(self._given)["samples_per_period"])

    def levels(self) -> dict:
        """The sector's static line-load levels (N/m): gap_onset, slip_onset, ultimate."""
        from ..capacity import JointStatics

        return JointStatics(self.params).levels.as_dict()

    # --- the excitation ------------------------------------------------------------
    def amplitude(self, frequency_hz: float) -> float:
        """The base displacement amplitude (m) at ``frequency_hz``."""
        if self.accel_g is None:
            return float(self.amplitude_m)
        return self.accel_g * G0 / (2.0 * math.pi * float(frequency_hz)) ** 2

    def _solver(self, frequency_hz: float, kmax: int = 1):
        """The exact solver's general path at the amplitude of ``frequency_hz``."""
        from ..model.excitation import HarmonicBase
        from ..solvers.exact import ExactSolver
        from ..solvers.exact_assembled import AssembledExact

        key = (self.amplitude(frequency_hz), int(kmax))
        hit = self._solvers.get(key)
        if hit is None:
            if len(self._solvers) > 64:
                self._solvers.clear()
            # the search sorts what is not periodic itself: no extra periods to name it
            options = ExactSolver.check_options({"classify": False, **self._given,
                                                 "kmax": int(kmax)})
            hit = self._solvers[key] = AssembledExact(self.system, HarmonicBase(key[0]),
                                                      options)
        return hit

    # --- OrbitModel ----------------------------------------------------------------
    def rest_state(self) -> np.ndarray:
        return np.array(self.system.rest_state(), float)

    def periods(self, frequency_hz, x0, n):
        f = float(frequency_hz)
        n = int(n)
        # the exact time history sampled twice a period: the period starts are every other
        t, x, _f, _c = self._solver(f).simulate([(f, n / f)], np.asarray(x0, float), 2)
        starts = x[::2]
        if len(starts) != n + 1:
            raise SolverError(f"at {f:g} Hz: the exact time history ended after "
                              f"{len(starts) - 1} of {n} periods")
        return starts

    def steady_state(self, frequency_hz, x0, kmax) -> SteadyState:
        return self._solver(float(frequency_hz), int(kmax)).solve(float(frequency_hz),
                                                                  np.asarray(x0, float))

    def box(self, frequency_hz, hint=None):
        """Box of initial states, centred on the mean of the response ``hint`` (else rest).

        As :meth:`JointModel.box <clampband.attractors.model.JointModel.box>` per DOF:
        ``z`` half-width ``box_factor`` times the larger of the linear (rings-fixed)
        axial amplitude of Eq. (24) (axial input; else the base amplitude), the base
        amplitude and the hint's amplitude; ``phi`` the larger of the hint's amplitude
        and that of ``z`` over ``R0``; each ``z_r<i>`` from ``box_factor`` times the
        deepest contact penetration (rest or hint) up to ``box_factor`` times the larger
        of the hint's largest opening and 5 % of the sector's largest displacement
        amplitude (``z``'s plus ``R0`` times ``phi``'s). Velocities: the displacement
        half-widths times ``2 pi f``. For ``N = 1`` this is ``JointModel``'s box.
        """
        from ..dynamics import linear_reference_amplitude

        f = self.check_frequency(frequency_hz)
        w = 2.0 * math.pi * f
        A = self.amplitude(f)
        n = self.system.n_dofs
        rest = self.rest_state()
        centre_q = rest[:n].copy()
        if self.input_axes == "lateral":
            a_z = A
        else:
            a_z = max(float(linear_reference_amplitude(self.params, f, excitation=A)), A)
        lo = np.minimum(rest[:n], 0.0)
        hi = np.zeros(n)
        amp = np.zeros(n)
        if hint is not None and hint.ok:
            xs = hint.x[:, :n]
            centre_q = xs.mean(axis=0)
            amp = 0.5 * np.ptp(xs, axis=0)
            lo = np.minimum(lo, xs.min(axis=0))
            hi = np.maximum(hi, xs.max(axis=0))
        a_z = max(a_z, float(amp[0]))
        half = np.empty(n)
        centre = np.zeros(2 * n)
        half[0] = self.box_factor * a_z
        centre[0] = centre_q[0]
        a_w = a_z
        if self._rock is not None:
            r = self._rock
            a_phi = max(float(amp[r]), a_z / self.params.R0)
            half[r] = self.box_factor * a_phi
            centre[r] = centre_q[r]
            a_w = a_z + self.params.R0 * a_phi
        for d in range(n):
            if d == 0 or d == self._rock:
                continue
            zlo = self.box_factor * lo[d]
            zhi = self.box_factor * max(hi[d], 0.05 * a_w)
            centre[d] = 0.5 * (zlo + zhi)
            half[d] = 0.5 * (zhi - zlo)
        return centre, np.concatenate([half, w * half])

    def continuation_problem(self, k):
        return SectorShootingProblem(self, V.integer("k", k, 1, 64))

    def outputs(self, samples: np.ndarray, frequency_hz: float | None = None) -> dict:
        """The sector model's outputs of uniform samples from phase 0 (SI; rocking in deg).

        The axial base displacement at sample ``j`` is ``Z sin(2 pi j / spp)`` (the
        samples of :meth:`steady_state` are ``samples_per_period`` a period from phase 0).
        """
        n = self.system.n_dofs
        q = np.asarray(samples, float)[:, :n]
        zh = np.zeros(len(q))
        if self.input_axes != "lateral":
            A = self.amplitude(frequency_hz) if frequency_hz is not None else (
                self.amplitude_m if self.amplitude_m is not None else 0.0)
            zh = A * np.sin(2.0 * math.pi * np.arange(len(q)) / self._spp)
        m = self.bending
        p = m.line_loads(q, zh)
        Z = m.openings(q)
        cos = np.cos(m.theta - m.direction_rad)
        # the interface bending moment (none in the axisymmetric model)
        mom = (2.0 * math.pi * self.params.R0 / m.sectors * self.params.R0
               * (p * cos).sum(axis=1)) if m.sectors > 1 else np.zeros(len(q))
        pmax = p.max(axis=0)
        out = {"z_amplitude_m": 0.5 * float(np.ptp(q[:, 0])),
               "rocking_deg": (math.degrees(0.5 * float(np.ptp(q[:, self._rock])))
                               if self._rock is not None else 0.0),
               "line_load_max_N_per_m": float(pmax.max()),
               "line_load_max_sector": int(np.argmax(pmax)) + 1,
               "opening_max_m": float(Z.max()),
               "moment_amplitude_Nm": 0.5 * float(np.ptp(mom))}
        return out

    def joint_limits(self):
        from ..analysis.joint_margins import JointLimits

        return JointLimits.of(self.params)

    def joint_loads(self, ss: SteadyState):
        """The largest tension line load of any sector (N/m, per unit length of
        ``2 pi R0``, the static levels' convention), the largest opening ``Z_R`` of any
        sector (m) and the largest rocking rotation ``|phi|`` (rad; None for ``N = 1``)
        of a converged orbit (NaN if it has none)."""
        rot = None if self._rock is None else math.nan
        if not ss.ok or len(ss.x) == 0 or not np.all(np.isfinite(ss.x)):
            return math.nan, math.nan, rot
        out = self.outputs(ss.x, ss.frequency_hz)
        if self._rock is not None:
            rot = float(np.max(np.abs(ss.x[:, self._rock])))
        return out["line_load_max_N_per_m"], out["opening_max_m"], rot

    def describe(self, samples: np.ndarray, frequency_hz: float | None = None) -> dict:
        out = super().describe(samples)
        out.update(self.outputs(samples, frequency_hz))
        return out

    def describe_steady_state(self, ss: SteadyState) -> dict:
        return self.describe(ss.x, ss.frequency_hz)


class SectorShootingProblem(ReturnMapProblem):
    """Shooting on the ``k T`` return map of a :class:`SectorModel`, in the frequency
    (:class:`~clampband.analysis.continuation.ReturnMapProblem`, with the exact
    solver's monodromy): displacements scaled by the base amplitude ``Z``, ``phi`` by
    ``Z / R0``, velocities by those times ``2 pi F_SCALE``; ``F_SCALE`` the joint-closed
    rocking frequency, or 100 Hz for ``N = 1``.
    """

    def __init__(self, model: SectorModel, period_multiple: int = 1):
        from ..model.bending import linear_rocking_frequency_hz

        self.model = model
        self.period_multiple = int(period_multiple)
        self.n = len(model.state_names)
        self.F_SCALE = (linear_rocking_frequency_hz(model.params) if model._rock is not None
                        else 100.0)
        A = model.amplitude(self.F_SCALE) or 1e-3
        nd = model.system.n_dofs
        q = np.full(nd, A)
        if model._rock is not None:
            q[model._rock] = A / model.params.R0
        self.scale = np.concatenate([q, q * 2.0 * math.pi * self.F_SCALE])
        self.calls = 0

    def period_map(self, frequency_hz, x, k):
        return self.model._solver(frequency_hz).map(x, k, frequency_hz)

    def orbit_at(self, frequency_hz, x):
        from ..solvers.exact_assembled import _new_stats

        _ts, xs, _c, _x, _phi = self.model._solver(frequency_hz).sample(
            x, self.period_multiple, frequency_hz, _new_stats())
        return xs

    def describe(self, xs, frequency_hz):
        return self.model.describe(xs, frequency_hz)


__all__ = ["SectorModel", "SectorShootingProblem"]
