"""One steady-state response with its harmonic content (Fig. 12), and the jump in time (Fig. 14)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..dynamics import DynamicSystem
from ..parameters import JointParameters
from ..solvers.base import SteadyState, get_solver
from .harmonics import ResponseSummary, summarise


@dataclass
class SteadyResponse:
    """A steady state at one frequency, its summary, and the inputs that made it."""

    params: JointParameters
    method: str
    settings: dict
    steady: SteadyState
    summary: ResponseSummary

    def to_json(self) -> dict:
        out = self.summary.to_json()
        out["method"] = self.method
        out["periods_used"] = self.steady.periods_used
        out["extra"] = {k: v for k, v in self.steady.extra.items()
                        if isinstance(v, int | float | bool | str)}
        return out

    def to_xarray(self):
        import xarray as xr

        ss = self.steady
        ds = xr.Dataset(
            {"z": ("time", ss.x[:, 0], {"units": "m", "long_name": "payload displacement"}),
             "z_r": ("time", ss.x[:, 1], {"units": "m", "long_name": "flange opening z_r"}),
             "dz": ("time", ss.x[:, 2], {"units": "m/s"}),
             "dz_r": ("time", ss.x[:, 3], {"units": "m/s"})},
            coords={"time": ("time", ss.t, {"units": "s"})},
            attrs={"frequency_hz": ss.frequency_hz, "period_multiple": ss.period_multiple,
                   "status": ss.status.value, "method": self.method,
                   "amplitude_m": self.summary.amplitude, "mean_m": self.summary.mean,
                   **{f"param_{k}": v for k, v in self.params.to_dict().items()}})
        return ds

    def plot(self, fig=None):
        from ..report.plotting import plot_time_response

        return plot_time_response(self, fig=fig)


def steady_response(params: JointParameters, frequency_hz: float, method: str = "time",
                    settings: dict | None = None, x0=None) -> SteadyResponse:
    """Steady state of Eq. (22) at one frequency, started from rest (or ``x0``).

    Raises :class:`~clampband.solvers.base.SolverError` if the solver fails
    (divergence, no convergence); a response that is not periodic within the
    bound is returned, flagged by its status.
    """
    if not (frequency_hz > 0 and math.isfinite(frequency_hz)):
        raise ValueError(f"frequency = {frequency_hz} Hz must be > 0 and finite")
    system = DynamicSystem.from_params(params)
    ss = get_solver(method)(system, float(frequency_hz), x0, settings)
    if ss.status.name in ("DIVERGED", "NO_CONVERGENCE", "TOO_MANY_SWITCHES"):
        ss.raise_for_status()
    return SteadyResponse(params, method, dict(settings or {}), ss, summarise(ss))


@dataclass
class JumpSimulation:
    """A time simulation whose frequency steps f1 -> f2 -> f1 (Fig. 14)."""

    params: JointParameters
    schedule: list[tuple[float, float]]
    t: np.ndarray
    x: np.ndarray
    f: np.ndarray
    period_t: np.ndarray  # start time of each excitation period
    period_amplitude: np.ndarray  # half peak-to-peak of z in each period

    def segment_amplitudes(self) -> list[float]:
        """Payload amplitude at the end of each schedule segment (last 5 periods)."""
        out, t_end = [], 0.0
        for f, dur in self.schedule:
            t_end += dur
            sel = (self.period_t < t_end) & (self.period_t >= t_end - 5.0 / f)
            out.append(float(np.median(self.period_amplitude[sel])) if np.any(sel) else
                       float("nan"))
        return out

    def to_json(self) -> dict:
        seg = self.segment_amplitudes()
        return {
            "schedule": [{"frequency_hz": f, "duration_s": d} for f, d in self.schedule],
            "segment_end_amplitude_m": seg,
            "hysteresis": bool(len(seg) >= 3 and abs(seg[0] - seg[2]) > 0.05 * max(seg[0],
                                                                                     seg[2])),
            "period_t_s": self.period_t.tolist(),
            "period_amplitude_m": self.period_amplitude.tolist(),
        }

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"z": ("time", self.x[:, 0], {"units": "m"}),
             "z_r": ("time", self.x[:, 1], {"units": "m"}),
             "frequency": ("time", self.f, {"units": "Hz"})},
            coords={"time": ("time", self.t, {"units": "s"})})

    def plot(self, ax=None):
        from ..report.plotting import plot_jump

        return plot_jump(self, ax=ax)


def jump_in_time(params: JointParameters, f1: float, f2: float, hold_s: float = 0.2,
                 x0=None, settle: bool = True, settings: dict | None = None,
                 samples_per_period: int = 32) -> JumpSimulation:
    """Simulate ``f1`` for ``hold_s``, then ``f2``, then ``f1`` again, each for ``hold_s``.

    With ``settle`` the run starts on the steady state at ``f1`` reached by a
    stepped-sine sweep up to ``f1`` from 0.9 f1 (so it starts on the branch an
    upward sweep would be on, as in Fig. 14).
    """
    from ..solvers.time_integration import simulate

    for name, v in (("f1", f1), ("f2", f2), ("hold", hold_s)):
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"{name} = {v} must be > 0 and finite")
    system = DynamicSystem.from_params(params)
    if settle and x0 is None:
        solver = get_solver("time")
        x = None
        for f in np.linspace(0.9 * f1, f1, 11):
            ss = solver(system, float(f), x, settings)
            x = ss.x0 if len(ss.x0) else None
        x0 = x
    schedule = [(f1, hold_s), (f2, hold_s), (f1, hold_s)]
    t, x, f = simulate(system, schedule, x0=x0, samples_per_period=samples_per_period,
                       settings=settings)
    # per-period amplitude (half peak-to-peak of z)
    starts, amps = [], []
    t_seg = 0.0
    for fr, dur in schedule:
        n_per = int(round(dur * fr))
        for j in range(n_per):
            a = t_seg + j / fr
            sel = (t >= a) & (t < a + 1.0 / fr)
            if np.any(sel):
                starts.append(a)
                amps.append(0.5 * float(np.ptp(x[sel, 0])))
        t_seg += dur
    return JumpSimulation(params, schedule, t, x, f, np.array(starts), np.array(amps))
