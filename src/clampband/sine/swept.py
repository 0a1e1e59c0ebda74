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
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..contact import ATAN
from ..dynamics import DynamicSystem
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


def sweep_rate_per_s(rate_oct_per_min: float) -> float:
    """``r = d ln f / dt`` (1/s) of a sweep at ``rate_oct_per_min`` octaves per minute."""
    return math.log(2.0) * rate_oct_per_min / 60.0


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


def _cycle_time(k, f0, r):
    """Time at which the sweep phase reaches ``2 pi k``."""
    return math.log1p(r * k / f0) / r


class _Reducer:
    """Per-cycle peak hold and tracking filter over successive chunks of samples."""

    def __init__(self):
        self.parts: dict[str, list] = {k: [] for k in (
            "cycle", "payload_g", "payload_fundamental_g", "interface_force_N",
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
        The joint (``Z_H`` is set to the spec's largest displacement over the sweep).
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
    if direction not in ("up", "down"):
        raise InputError(f"direction = '{direction}'; allowed: up, down")
    if not (rate_oct_per_min > 0 and math.isfinite(rate_oct_per_min)):
        raise InputError(f"rate_oct_per_min = {rate_oct_per_min}: the sweep rate must be "
                         f"> 0 and finite (oct/min)")
    lo = spec.f_min_hz if f_lo_hz is None else float(f_lo_hz)
    hi = spec.f_max_hz if f_hi_hz is None else float(f_hi_hz)
    if not (0 < lo < hi):
        raise InputError(f"sweep range f_lo_hz-f_hi_hz = {lo:g}-{hi:g} Hz: "
                         f"need 0 < f_lo < f_hi")
    if lo < spec.f_min_hz * (1 - 1e-9) or hi > spec.f_max_hz * (1 + 1e-9):
        raise InputError(f"sweep range {lo:g}-{hi:g} Hz leaves the spec "
                         f"({spec.f_min_hz:g}-{spec.f_max_hz:g} Hz)")
    base = params if isinstance(params, DynamicSystem) else DynamicSystem.from_params(params)
    zmax = spec.max_displacement_m(lo, hi)
    p = base.params.replace(Z_H=zmax)
    system = DynamicSystem(params=p, P=_with_zh(base.P, zmax), rest=base.rest,
                           contact=base.contact)
    r = sweep_rate_per_s(rate_oct_per_min)
    f0, f1 = (lo, hi) if direction == "up" else (hi, lo)
    r = r if direction == "up" else -r
    E = spec_sweep_descriptor(spec, f0, r, zmax)
    n_total = int(math.floor((f1 - f0) / r + 1e-9))  # complete cycles in the sweep
    if n_total < 1:
        raise InputError(f"sweep {f0:g} -> {f1:g} Hz at {rate_oct_per_min:g} oct/min has "
                         f"less than one cycle; allowed: a range or a rate giving >= 1 cycle")
    duration = _cycle_time(n_total, f0, r)
    if x0 is None or (isinstance(x0, str) and x0 == "steady"):
        y = _steady_start(base, spec, f0)
    elif isinstance(x0, str) and x0 == "rest":
        y = base.static_state()
    else:
        y = np.array(x0, float)
    plant = Plant(system)
    closed = plant.closed(y)
    spc = int(s["samples_per_cycle"])
    chunk = int(s["cycles_per_chunk"])
    h = 1.0 / (200.0 * f0)
    red = _Reducer()
    steps = switches = 0
    bar = Progress(n_total, f"swept sine {direction} {rate_oct_per_min:g} oct/min",
                   enabled=progress, unit="cyc")
    t_wall = time.perf_counter()
    k = 0
    while k < n_total:
        n = min(chunk, n_total - k)
        ta, tb = _cycle_time(k, f0, r), _cycle_time(k + n, f0, r)
        fa, fb = f0 + r * k, f0 + r * (k + n)
        fmax = max(fa, fb)
        dt = 1.0 / (fmax * spc)
        ns = int(math.ceil((tb - ta) / dt - 1e-9))
        smp = np.empty((ns, 4))
        period = 1.0 / fa
        z_local = float(min(spec.displacement_m(fa), spec.displacement_m(fb)))
        st, t, y, closed, h, nst, nsw, _ = integrate(
            plant.S, mode, E, ta, y, closed, tb, period, s["rtol"], s["atol"] * z_local,
            h, ta, dt, smp, np.empty((int((tb - ta) * fmax) + 4, 4)),
            int(s["max_steps_per_cycle"] * n), int(s["max_switches_per_cycle"] * n))
        steps += nst
        switches += nsw
        if st != OK:
            bar.close()
            raise SolverError(f"swept sine {direction} at {f0 + r * k:.4g} Hz "
                              f"(t = {t:.4g} s): {_MESSAGES[st]}", _STATUS[st])
        red.add(system, spec, ta + np.arange(ns) * dt, smp, f0, r, k, n)
        k += n
        bar.update(n)
    bar.close()
    wall = time.perf_counter() - t_wall
    arr = red.arrays()
    cyc = arr.pop("cycle")
    freq = f0 + r * (cyc + 0.5)
    order = np.argsort(freq)
    freq = freq[order]
    data = {key: val[order] for key, val in arr.items()}
    data["input_g"] = np.asarray(spec.acceleration_g(freq), float)
    caps = joint_capacities(base)
    return SineResponse("swept", direction, freq, add_margins(data, caps), caps,
                        attrs={"rate_oct_per_min": float(rate_oct_per_min),
                               "duration_s": float(duration), "cycles": int(n_total),
                               "steps": int(steps), "switches": int(switches),
                               "spec": spec.name, "eps_m_s": float(p.eps),
                               "rtol": float(s["rtol"]), "atol": float(s["atol"])},
                        wall_time_s=wall)


def _steady_start(system: DynamicSystem, spec: SineSpec, f0: float) -> np.ndarray:
    """State at phase 0 of the steady response at ``f0`` (rest if the solver fails)."""
    from .stepped import point_response

    pt = point_response(system, f0, float(spec.displacement_m(f0)))
    return pt.x0 if np.all(np.isfinite(pt.x0)) else system.static_state()


def _with_zh(P, zh):
    from ..dynamics import I_ZH

    P = P.copy()
    P[I_ZH] = zh
    P.setflags(write=False)
    return P


__all__ = ["DEFAULTS", "DEFAULT_RATE_OCT_PER_MIN", "base_motion", "spec_sweep_descriptor",
           "sweep_duration_s", "sweep_rate_per_s", "swept_sine"]
