"""Swept-sine test simulation: a continuous logarithmic sweep through a sine spec.

The base moves as ``z_H(t) = Z(f(t)) sin(phi(t))`` with ``f(t) = f0 exp(r t)``,
``phi(t) = 2 pi f0 (exp(r t) - 1) / r`` and ``r = ln 2 * rate / 60`` (rate in
octaves per minute; ``r < 0`` sweeps down), and ``Z(f)`` the spec's
displacement amplitude (the compiled ``EXC_SPEC_SWEEP`` excitation of
:mod:`clampband.solvers.time_integration`). Eq. (22) is integrated through
the whole sweep by the compiled Rosenbrock integrator (arc-tangent friction
smoothing, ``eps`` of the parameters), in chunks of whole excitation cycles.

As a shaker controller does, the response is reduced **per cycle** (a cycle
is the interval between the excitation phase crossing ``2 pi k`` and
``2 pi (k + 1)``; its frequency is ``f0 + r phi / (2 pi)`` at the phase
``2 pi (k + 1/2)``, exactly):

* peak hold: ``max |z''|``, ``max |T|``, ``max T``, ``max -T``, ``max z_r`` over the cycle;
* tracking filter: the amplitude of the least-squares fit
  ``a + b sin(phi) + c cos(phi)`` of ``z''`` over the cycle (the component at the
  excitation frequency, insensitive to where the samples fall in the cycle).

Every cycle carries the joint's margins to gap onset, slip onset and slip-out and the
``beyond_capacity`` and ``beyond_small_displacement`` flags
(:mod:`clampband.analysis.joint_margins`), from the cycle's largest line load (per unit
length of ``2 pi R0``), opening and, in the sector model, rocking amplitude.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..analysis.joint_margins import JointLimits, JointMargins, summary_lines
from ..contact import ATAN
from ..dynamics import DynamicSystem
from ..model.excitation import LogSweep, cycle_time_s, sweep_rate_per_s
from ..parameters import JointParameters
from ..progress import Progress
from ..solvers.base import InputError, SolverError
from ..solvers.time_integration import (
    _MESSAGES,
    _STATUS,
    DEFAULTS,
    EXC_SPEC_SWEEP,
    OK,
    Plant,
    integrate,
)
from .spec import G0_M_S2, SineSpec
from .stepped import (
    SineResponse,
    add_margins,
    interface_force,
    joint_capacities,
    payload_acceleration,
)

DEFAULT_RATE_OCT_PER_MIN = 2.0
SWEPT_DEFAULTS = dict(rtol=1e-5, atol=1e-5, samples_per_cycle=64, cycles_per_chunk=16,
                      max_steps_per_cycle=200_000, max_switches_per_cycle=200)


def sweep_duration_s(f_lo_hz: float, f_hi_hz: float, rate_oct_per_min: float) -> float:
    """Time a log sweep takes from ``f_lo_hz`` to ``f_hi_hz`` (s)."""
    return math.log(f_hi_hz / f_lo_hz) / sweep_rate_per_s(rate_oct_per_min)


def spec_sweep_descriptor(spec: SineSpec, f0_hz: float, rate_per_s: float,
                          max_displacement_m: float, phase: float = 0.0) -> np.ndarray:
    """The ``EXC_SPEC_SWEEP`` excitation descriptor (see :func:`excitation`)."""
    head = np.array([EXC_SPEC_SWEEP, max_displacement_m, 0.0, phase, f0_hz, rate_per_s])
    return np.concatenate([head, spec.band_table()])


def base_motion(spec: SineSpec, t, f0_hz: float, rate_per_s: float):
    """``(z_H, phase, f)`` of the spec sweep at times ``t`` (numpy twin of the kernel)."""
    t = np.asarray(t, float)
    e = np.exp(rate_per_s * t)
    ph = 2.0 * np.pi * f0_hz * (e - 1.0) / rate_per_s
    f = f0_hz * e
    return spec.displacement_m(f) * np.sin(ph), ph, f


class _Reducer:
    """Per-cycle peak hold and tracking filter over successive chunks of samples."""

    def __init__(self):
        self.parts: dict[str, list] = {k: [] for k in (
            "cycle", "payload_g", "payload_fundamental_g", "fundamental_re",
            "fundamental_im", "interface_force_N",
            "tension_max_N", "compression_max_N", "zr_max_m")}

    def add(self, system, spec, t, x, f0, r, k_first, n_cycles):
        zh, ph, _f = base_motion(spec, t, f0, r)
        # dz_H/dt enters with the relative damping model only; the samples are dense
        # (samples_per_cycle), so a second-order difference is enough for the peak hold
        zhd = np.gradient(zh, t) if len(t) > 2 else np.zeros_like(zh)
        acc = payload_acceleration(system, x, zh, zhd)
        T = interface_force(system, x, zh)
        cyc = np.floor(ph / (2.0 * np.pi) + 1e-12).astype(np.int64)
        cyc = np.clip(cyc, k_first, k_first + n_cycles - 1)
        ks, start = np.unique(cyc, return_index=True)
        red = {"payload_g": np.maximum.reduceat(np.abs(acc), start) / G0_M_S2,
               "interface_force_N": np.maximum.reduceat(np.abs(T), start),
               "tension_max_N": np.maximum.reduceat(T, start),
               "compression_max_N": np.maximum.reduceat(-T, start),
               "zr_max_m": np.maximum.reduceat(x[:, 1], start)}
        # tracking filter: least squares a + b sin + c cos per cycle
        s, c = np.sin(ph), np.cos(ph)
        cols = [np.ones_like(s), s, c]
        G = np.empty((ks.size, 3, 3))
        rhs = np.empty((ks.size, 3))
        for i in range(3):
            rhs[:, i] = np.add.reduceat(cols[i] * acc, start)
            for j in range(i, 3):
                G[:, i, j] = G[:, j, i] = np.add.reduceat(cols[i] * cols[j], start)
        coef = np.linalg.solve(G, rhs[..., None])[..., 0]
        red["payload_fundamental_g"] = np.hypot(coef[:, 1], coef[:, 2]) / G0_M_S2
        # b sin + c cos = Re((c - i b) e^{i ph}): the cycle's complex amplitude (m/s^2)
        red["fundamental_re"], red["fundamental_im"] = coef[:, 2], -coef[:, 1]
        self.parts["cycle"].append(ks)
        for key, val in red.items():
            self.parts[key].append(val)

    def arrays(self):
        return {k: np.concatenate(v) for k, v in self.parts.items()}


def swept_sine(params: JointParameters | DynamicSystem, spec: SineSpec,
               rate_oct_per_min: float = DEFAULT_RATE_OCT_PER_MIN, direction: str = "up",
               f_lo_hz: float | None = None, f_hi_hz: float | None = None,
               x0=None, settings: dict | None = None, progress: bool = False,
               mode: int = ATAN) -> SineResponse:
    """Simulate a continuous log sweep through ``spec`` and return its per-cycle envelope.

    Parameters
    ----------
    params : JointParameters or DynamicSystem
        The joint (its excitation's ``Z_H`` is set to the spec's largest displacement
        over the sweep).
    spec : SineSpec
    rate_oct_per_min : float
        Sweep rate (octaves per minute), > 0.
    direction : ``"up"`` (f_lo -> f_hi) or ``"down"``
    f_lo_hz, f_hi_hz : float, optional
        Sweep range (default: the spec's).
    x0 : array (4,), ``"steady"`` or ``"rest"``, optional
        Initial state at phase 0. Default ``"steady"``: the steady state at the first
        frequency (exact solver), as after a shaker's level ramp-up; ``"rest"`` starts
        from rest, whose sudden start rings the payload mode for the first cycles.
    settings : dict, optional
        ``rtol``, ``atol`` (relative to the local displacement amplitude ``Z(f)``;
        velocities to ``Z(f) f``), ``samples_per_cycle`` (dense output samples per
        excitation cycle for the peak hold), ``cycles_per_chunk``,
        ``max_steps_per_cycle``, ``max_switches_per_cycle``.
    progress : progress bar on stderr
    mode : friction regularisation code (``ATAN``, the smoothed law of Eq. (18))

    Returns
    -------
    SineResponse
        ``kind = "swept"``, one entry per complete excitation cycle, ascending in
        frequency; ``attrs`` hold the sweep's duration, steps, switches.

    Raises
    ------
    SolverError
        When the integration fails (diverges, step or switch limit).
    """
    s = {**SWEPT_DEFAULTS, **(settings or {})}
    sweep = _spec_sweep(spec, rate_oct_per_min, direction, f_lo_hz, f_hi_hz)
    base = params if isinstance(params, DynamicSystem) else DynamicSystem.from_params(params)
    zmax = spec.max_displacement_m(sweep.f_lo_hz, sweep.f_hi_hz)
    system = base.with_amplitude(zmax)
    f0, r, n_total, duration = sweep.start_hz, sweep.rate_per_s, sweep.cycles, sweep.duration_s
    E = spec_sweep_descriptor(spec, f0, r, zmax)
    if x0 is None or (isinstance(x0, str) and x0 == "steady"):
        y = _steady_start(base, spec, f0)
    elif isinstance(x0, str) and x0 == "rest":
        y = base.static_state()
    else:
        y = np.array(x0, float)
    plant = Plant(system)

    def add(t, smp, k, n):
        red.add(system, spec, t, smp, f0, r, k, n)

    red = _Reducer()
    steps, switches, wall = _run_sweep(plant, y, E, f0, r, n_total, spec, s, mode, add,
                                       f"swept sine {direction} {rate_oct_per_min:g} oct/min",
                                       f"swept sine {direction}", progress)
    arr = red.arrays()
    cyc = arr.pop("cycle")
    freq = f0 + r * (cyc + 0.5)
    order = np.argsort(freq)
    freq = freq[order]
    data = {key: val[order] for key, val in arr.items()}
    data["input_g"] = np.asarray(spec.acceleration_g(freq), float)
    # the base acceleration -Z w^2 sin(ph) has the complex amplitude i Z w^2 (per cycle)
    h = (data.pop("fundamental_re") + 1j * data.pop("fundamental_im")) / (
        1j * data["input_g"] * G0_M_S2)
    data["transmissibility"], data["phase_deg"] = np.abs(h), np.degrees(np.angle(h))
    caps = joint_capacities(base)
    return SineResponse("swept", direction, freq, add_margins(data, caps), caps,
                        attrs={"rate_oct_per_min": float(rate_oct_per_min),
                               "duration_s": float(duration), "cycles": int(n_total),
                               "steps": int(steps), "switches": int(switches),
                               "spec": spec.name, "eps_m_s": float(system.params.eps),
                               "rtol": float(s["rtol"]), "atol": float(s["atol"])},
                        wall_time_s=wall)


def _spec_sweep(spec, rate_oct_per_min, direction, f_lo_hz, f_hi_hz) -> LogSweep:
    """The checked sweep within the spec's range (default all of it); InputError otherwise."""
    if not isinstance(spec, SineSpec):
        raise InputError(f"spec = {spec!r} is not a SineSpec (read one with "
                         "clampband.sine.load_spec or make one with SineSpec.from_bands)")
    lo = spec.f_min_hz if f_lo_hz is None else float(f_lo_hz)
    hi = spec.f_max_hz if f_hi_hz is None else float(f_hi_hz)
    sweep = LogSweep(lo, hi, rate_oct_per_min, direction)
    if lo < spec.f_min_hz * (1 - 1e-9) or hi > spec.f_max_hz * (1 + 1e-9):
        raise InputError(f"sweep range {lo:g}-{hi:g} Hz leaves the spec "
                         f"({spec.f_min_hz:g}-{spec.f_max_hz:g} Hz)")
    return sweep


def _run_sweep(plant, y, E, f0, r, n_total, spec, s, mode, add, title, where, progress):
    """Integrate ``n_total`` excitation cycles of the sweep ``E`` from the state ``y``.

    In chunks of ``cycles_per_chunk`` whole cycles, each sampled ``samples_per_cycle``
    times per cycle of the chunk's highest frequency; ``add(t, samples, k, n)`` reduces
    the samples of cycles ``k .. k + n - 1``. Returns ``(steps, switches, wall_s)``;
    a :class:`SolverError` naming the frequency when the integration fails.
    """
    closed = plant.closed(y)
    dim = y.shape[0]
    spc = int(s["samples_per_cycle"])
    chunk = int(s["cycles_per_chunk"])
    h = 1.0 / (200.0 * f0)
    steps = switches = 0
    bar = Progress(n_total, title, enabled=progress, unit="cyc")
    t_wall = time.perf_counter()
    k = 0
    while k < n_total:
        n = min(chunk, n_total - k)
        ta, tb = cycle_time_s(k, f0, r), cycle_time_s(k + n, f0, r)
        fa, fb = f0 + r * k, f0 + r * (k + n)
        fmax = max(fa, fb)
        dt = 1.0 / (fmax * spc)
        ns = int(math.ceil((tb - ta) / dt - 1e-9))
        smp = np.empty((ns, dim))
        period = 1.0 / fa
        z_local = float(min(spec.displacement_m(fa), spec.displacement_m(fb)))
        st, t, y, closed, h, nst, nsw, _ = integrate(
            plant.S, mode, E, ta, y, closed, tb, period, s["rtol"], s["atol"] * z_local,
            h, ta, dt, smp, np.empty((int((tb - ta) * fmax) + 4, dim)),
            int(s["max_steps_per_cycle"] * n), int(s["max_switches_per_cycle"] * n))
        steps += nst
        switches += nsw
        if st != OK:
            bar.close()
            raise SolverError(f"{where} at {f0 + r * k:.4g} Hz "
                              f"(t = {t:.4g} s): {_MESSAGES[st]}", _STATUS[st])
        add(ta + np.arange(ns) * dt, smp, k, n)
        k += n
        bar.update(n)
    bar.close()
    return steps, switches, time.perf_counter() - t_wall


def _steady_start(system: DynamicSystem, spec: SineSpec, f0: float) -> np.ndarray:
    """State at phase 0 of the steady response at ``f0`` (rest if the solver fails)."""
    from .stepped import point_response

    pt = point_response(system, f0, float(spec.displacement_m(f0)))
    return pt.x0 if np.all(np.isfinite(pt.x0)) else system.static_state()


# --- the sector model (beyond the paper) ----------------------------------------------

@dataclass
class BendingSweptSweep:
    """Per-cycle envelope of one swept sine of the sector model (arrays ascending in f).

    Every quantity is over one excitation cycle (peak hold), as the stepped sine's
    (:class:`clampband.analysis.bending.BendingSweep`) are over the steady period.
    """

    direction: str
    freqs: np.ndarray  # Hz, the cycle frequencies (ascending)
    amplitude_m: np.ndarray  # the spec's displacement amplitude Z(f) (m)
    input_g: np.ndarray  # the spec's acceleration amplitude (g)
    z_amplitude_m: np.ndarray  # payload axial, half peak-to-peak over the cycle
    rocking_deg: np.ndarray  # payload rocking, half peak-to-peak over the cycle
    moment_amplitude_Nm: np.ndarray  # interface bending moment, half peak-to-peak
    line_load_max: np.ndarray  # (n, N) N/m, largest tension line load per sector
    line_load_min: np.ndarray  # (n, N) N/m
    opening_max: np.ndarray  # (n, N) m, largest Z_R per sector
    open_fraction: np.ndarray  # (n, N) fraction of the cycle each sector is open
    attrs: dict = field(default_factory=dict)
    wall_time_s: float = 0.0

    @property
    def converged(self) -> np.ndarray:
        """All True: a swept sine has no failed points (a failure raises)."""
        return np.ones(self.freqs.size, bool)


@dataclass
class BendingSweptSine:
    """Swept sine of the sector model: the per-cycle envelope of each sweep direction."""

    params: JointParameters
    sectors: int
    input_axes: str
    theta: np.ndarray  # rad
    spec_name: str
    sweeps: list[BendingSweptSweep]
    acceleration_g: float | None = None  # (for the plot title: the spec gives the level)

    @property
    def limits(self) -> JointLimits:
        """The joint's static levels (N/m) and small-displacement limits (m, rad)."""
        return JointLimits.of(self.params)

    @property
    def levels(self) -> dict:
        """The sector's static levels (N/m): ``gap_onset``, ``slip_onset``, ``ultimate``
        (slip-out), those of :attr:`limits`."""
        lim = self.limits
        return {"gap_onset": lim.gap_onset_N_per_m, "slip_onset": lim.slip_onset_N_per_m,
                "ultimate": lim.slip_out_N_per_m}

    def margins(self, sw: BendingSweptSweep) -> JointMargins:
        """The joint's margins per cycle of a sweep (the most loaded sector, the most
        open one; the rotation is the cycle's rocking amplitude)."""
        return self.limits.assess(np.max(sw.line_load_max, axis=1),
                                  np.max(sw.opening_max, axis=1), np.radians(sw.rocking_deg))

    def capacity_lines(self) -> list[str]:
        """Where the sweeps lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        return summary_lines(self.limits, [(f"swept {sw.direction}", sw.freqs,
                                            self.margins(sw)) for sw in self.sweeps])

    def rocking_peak(self, direction: str = "up") -> tuple[float, float]:
        """``(frequency_hz, rocking_deg)`` of the largest per-cycle rocking amplitude."""
        sw = next(s for s in self.sweeps if s.direction == direction)
        i = int(np.argmax(sw.rocking_deg))
        return float(sw.freqs[i]), float(sw.rocking_deg[i])

    def to_json(self) -> dict:
        """Per direction the per-cycle arrays; the margins to the sector's levels (N/m)."""
        out = {"kind": "swept", "sectors": self.sectors, "input": self.input_axes,
               "spec": self.spec_name, "theta_deg": np.degrees(self.theta).tolist(),
               "levels_N_per_m": dict(self.levels),
               "capacity_limits": self.limits.to_json(), "sweeps": []}
        for sw in self.sweeps:
            m = self.margins(sw)
            out["sweeps"].append({
                "direction": sw.direction, "frequency_hz": sw.freqs.tolist(),
                "input_g": sw.input_g.tolist(), "base_amplitude_m": sw.amplitude_m.tolist(),
                "z_amplitude_m": sw.z_amplitude_m.tolist(),
                "rocking_deg": sw.rocking_deg.tolist(),
                "moment_amplitude_Nm": sw.moment_amplitude_Nm.tolist(),
                "opening_max_m": np.max(sw.opening_max, axis=1).tolist(),
                **m.to_json(),
                "beyond_capacity_points": int(m.beyond_capacity.sum()),
                "beyond_small_displacement_points": int(m.beyond_small_displacement.sum()),
                "wall_time_s": sw.wall_time_s, **sw.attrs})
        out["beyond_capacity_points"] = sum(s["beyond_capacity_points"]
                                            for s in out["sweeps"])
        out["beyond_small_displacement_points"] = sum(
            s["beyond_small_displacement_points"] for s in out["sweeps"])
        return out

    def plot(self, ax=None, path=None, stepped=None, title: str | None = None):
        """Rocking amplitude and largest line load against frequency (two panels), with
        the stepped sine ``stepped`` (a :class:`~clampband.analysis.bending.BendingResponse`)
        when given. Saves to ``path`` when given; returns the figure (``ax`` unused: the
        figure has two panels)."""
        from ..plotting.bending import plot_bending_sine
        from ..plotting.common import finish

        return finish(plot_bending_sine(stepped, self, title=title), path)

    def to_xarray(self):
        """One Dataset per direction, concatenated: dimensions ``frequency`` (each
        direction's own cycle frequencies, so they are kept apart by a ``direction``
        prefix) and ``sector``."""
        import xarray as xr

        ds = xr.Dataset(coords={"theta": ("sector", np.degrees(self.theta),
                                          {"units": "deg"})})
        for sw in self.sweeps:
            d = sw.direction
            dim = f"{d}_frequency"
            lab = f"swept sine {d}, per cycle"
            part = xr.Dataset(
                {f"{d}_input": (dim, sw.input_g, {"units": "g"}),
                 f"{d}_base_amplitude": (dim, sw.amplitude_m, {"units": "m"}),
                 f"{d}_z_amplitude": (dim, sw.z_amplitude_m, {
                     "units": "m", "long_name": f"{lab}: payload axial amplitude (half p-p)"}),
                 f"{d}_rocking": (dim, sw.rocking_deg, {
                     "units": "deg", "long_name": f"{lab}: payload rocking (half p-p)"}),
                 f"{d}_moment_amplitude": (dim, sw.moment_amplitude_Nm, {
                     "units": "N m", "long_name": f"{lab}: interface bending moment"}),
                 f"{d}_line_load_max": ((dim, "sector"), sw.line_load_max, {
                     "units": "N/m", "long_name": f"{lab}: largest tension line load"}),
                 f"{d}_line_load_min": ((dim, "sector"), sw.line_load_min, {"units": "N/m"}),
                 f"{d}_opening_max": ((dim, "sector"), sw.opening_max, {
                     "units": "m", "long_name": f"{lab}: largest Z_R"}),
                 f"{d}_open_fraction": ((dim, "sector"), sw.open_fraction, {
                     "units": "1", "long_name": f"{lab}: fraction of the cycle open"}),
                 **{f"{d}_{k}": (dims, a, {**attrs,
                                           "long_name": f"{lab}: {attrs['long_name']}"})
                    for k, (dims, a, attrs) in self.margins(sw).data_vars((dim,)).items()
                    if k != "line_load_max"}},  # the per-sector one is above
                coords={dim: (dim, sw.freqs, {"units": "Hz",
                                              "long_name": "cycle frequency of the sweep"})})
            ds = ds.merge(part)
            for k, v in sw.attrs.items():
                if isinstance(v, int | float | str) and not isinstance(v, bool):
                    ds.attrs[f"{d}_{k}"] = v
        ds.attrs.update({"sectors": self.sectors, "input": self.input_axes,
                         "spec": self.spec_name,
                         **{f"{k}_N_per_m": v for k, v in self.levels.items()},
                         **self.limits.attrs()})
        return ds


class _BendingReducer:
    """Per-cycle peak hold of the sector model's outputs over successive chunks."""

    def __init__(self, model, spec, f0, r, axial: float, R0: float):
        self.model, self.spec, self.f0, self.r = model, spec, f0, r
        self.axial = axial
        self.n = model.system.n_dofs
        self.rock = model.system.dof_names.index("phi") if model.sectors > 1 else None
        self.cos = np.cos(model.theta - model.direction_rad)
        self.lever = 2.0 * math.pi * R0 / model.sectors * R0  # sector arc length times R0
        self.parts: dict[str, list] = {k: [] for k in (
            "cycle", "z", "rock", "mom", "pmax", "pmin", "zmax", "open")}

    def add(self, t, x, k_first, n_cycles):
        zh, ph, _f = base_motion(self.spec, t, self.f0, self.r)
        q = x[:, :self.n]
        p = self.model.line_loads(q, self.axial * zh)
        Z = self.model.openings(q)
        mom = self.lever * (p * self.cos).sum(axis=1)
        cyc = np.floor(ph / (2.0 * np.pi) + 1e-12).astype(np.int64)
        cyc = np.clip(cyc, k_first, k_first + n_cycles - 1)
        ks, start = np.unique(cyc, return_index=True)
        count = np.diff(np.append(start, len(cyc)))

        def half(a):
            return 0.5 * (np.maximum.reduceat(a, start) - np.minimum.reduceat(a, start))

        self.parts["cycle"].append(ks)
        self.parts["z"].append(half(q[:, 0]))
        self.parts["rock"].append(np.degrees(half(q[:, self.rock])) if self.rock is not None
                                  else np.zeros(ks.size))
        self.parts["mom"].append(half(mom))
        self.parts["pmax"].append(np.maximum.reduceat(p, start, axis=0))
        self.parts["pmin"].append(np.minimum.reduceat(p, start, axis=0))
        self.parts["zmax"].append(np.maximum.reduceat(Z, start, axis=0))
        self.parts["open"].append(np.add.reduceat((Z > 0.0).astype(float), start, axis=0)
                                  / count[:, None])

    def arrays(self):
        return {k: np.concatenate(v) for k, v in self.parts.items()}


def bending_swept_sine(params: JointParameters, spec: SineSpec, sectors: int = 16,
                       input_axes: str = "lateral",
                       rate_oct_per_min: float = DEFAULT_RATE_OCT_PER_MIN,
                       direction: str = "up", f_lo_hz: float | None = None,
                       f_hi_hz: float | None = None, x0=None, settings: dict | None = None,
                       progress: bool = False, direction_deg: float = 0.0,
                       mode: int = ATAN) -> BendingSweptSine:
    """Swept sine of the sector model (beyond the paper): a continuous log sweep of
    ``spec`` on the base axis ``input_axes``, reduced per excitation cycle.

    The base moves as in :func:`swept_sine` (``Z(f(t)) sin(phi(t))``, the compiled
    ``EXC_SPEC_SWEEP`` excitation) on the axial axis (``z_H``), the lateral one (``x_H``,
    whose acceleration loads the rocking DOF through the payload's inertia,
    ``LinearStructure.base_acceleration``) or both; the sector model
    (:func:`clampband.model.bending.bending_system`) is integrated by the compiled
    Rosenbrock integrator with the arc-tangent friction law. Per cycle (peak hold, as
    :func:`clampband.analysis.bending.bending_sweep` per steady period): the payload's
    axial and rocking amplitudes (half peak-to-peak), the interface bending moment, and
    per sector the largest and smallest line load, the largest opening ``Z_R`` and the
    fraction of the cycle open.

    Parameters
    ----------
    params : JointParameters (the payload's ``M``, ``I_cg``, ``h_cg``)
    spec : SineSpec
    sectors : N (1: axisymmetric, axial input only; else >= 3)
    input_axes : ``lateral``, ``axial`` or ``both``
    rate_oct_per_min, f_lo_hz, f_hi_hz : as :func:`swept_sine`
    direction : ``up``, ``down`` or ``both`` (up, then down, each from its own start)
    x0 : array (2n,), ``"steady"`` or ``"rest"``, optional
        Initial state at phase 0; default ``"steady"``: the time solver's steady state at
        the first frequency (rest if it fails).
    settings : as :func:`swept_sine` (tolerances relative to the local ``Z(f)``; the
        rocking angle, in rad, takes the same absolute tolerance)
    progress : a progress bar on stderr
    direction_deg : the plane of bending from sector 1 (deg)
    mode : friction regularisation code

    Returns
    -------
    BendingSweptSine
        One sweep per direction (``sweeps``), each with one entry per complete
        excitation cycle.

    Raises
    ------
    InputError
        Bad input (one line).
    SolverError
        When the integration fails (diverges, step or switch limit).
    """
    from ..model.bending import bending_system
    from ..solvers.time_integration import TimeIntegrationSolver

    if direction == "both":
        parts = [bending_swept_sine(params, spec, sectors, input_axes, rate_oct_per_min, d,
                                    f_lo_hz, f_hi_hz, x0, settings, progress, direction_deg,
                                    mode) for d in ("up", "down")]
        parts[0].sweeps.append(parts[1].sweeps[0])
        return parts[0]
    s = {**SWEPT_DEFAULTS, **(settings or {})}
    sweep = _spec_sweep(spec, rate_oct_per_min, direction, f_lo_hz, f_hi_hz)
    model = bending_system(params, sectors, input_axes, direction_deg)
    ms = model.system
    f0, r, n_total, duration = sweep.start_hz, sweep.rate_per_s, sweep.cycles, sweep.duration_s
    zmax = spec.max_displacement_m(sweep.f_lo_hz, sweep.f_hi_hz)
    E = spec_sweep_descriptor(spec, f0, r, zmax)
    plant = Plant(ms, zmax)
    if x0 is None or (isinstance(x0, str) and x0 == "steady"):
        ss = TimeIntegrationSolver(ms, float(spec.displacement_m(f0))).solve(f0)
        y = ss.x0 if ss.ok and np.all(np.isfinite(ss.x0)) else plant.rest.copy()
    elif isinstance(x0, str) and x0 == "rest":
        y = plant.rest.copy()
    else:
        y = plant.check_x0(x0)
    axial = 0.0 if input_axes == "lateral" else 1.0
    red = _BendingReducer(model, spec, f0, r, axial, params.R0)

    def add(t, smp, k, n):
        red.add(t, smp, k, n)

    steps, switches, wall = _run_sweep(
        plant, np.array(y, float), E, f0, r, n_total, spec, s, mode, add,
        f"swept sine {direction} {rate_oct_per_min:g} oct/min, {model.sectors} sectors",
        f"swept sine {direction} ({input_axes} input, {model.sectors} sectors)", progress)
    arr = red.arrays()
    freq = f0 + r * (arr.pop("cycle") + 0.5)
    order = np.argsort(freq)
    freq = freq[order]
    a = {k: v[order] for k, v in arr.items()}
    sweep = BendingSweptSweep(
        direction=direction, freqs=freq, amplitude_m=np.asarray(spec.displacement_m(freq)),
        input_g=np.asarray(spec.acceleration_g(freq), float), z_amplitude_m=a["z"],
        rocking_deg=a["rock"], moment_amplitude_Nm=a["mom"], line_load_max=a["pmax"],
        line_load_min=a["pmin"], opening_max=a["zmax"], open_fraction=a["open"],
        attrs={"rate_oct_per_min": float(rate_oct_per_min), "duration_s": float(duration),
               "cycles": int(n_total), "steps": int(steps), "switches": int(switches),
               "eps_m_s": float(params.eps), "rtol": float(s["rtol"]),
               "atol": float(s["atol"])},
        wall_time_s=wall)
    return BendingSweptSine(params=params, sectors=model.sectors, input_axes=input_axes,
                            theta=model.theta, spec_name=spec.name, sweeps=[sweep])


__all__ = ["DEFAULTS", "DEFAULT_RATE_OCT_PER_MIN", "BendingSweptSine", "BendingSweptSweep",
           "base_motion", "bending_swept_sine", "spec_sweep_descriptor", "sweep_duration_s",
           "sweep_rate_per_s", "swept_sine"]
