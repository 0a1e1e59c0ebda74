"""One steady-state response with its harmonic content (Fig. 12), and the jump in time (Fig. 14)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..coefficients import derive, static_line_load
from ..dynamics import DynamicSystem
from ..errors import InputError
from ..model.excitation import HarmonicBase, harmonic
from ..parameters import JointParameters, check_joint_parameters
from ..solvers.base import Status, SteadyState, get_solver
from .harmonics import ResponseSummary, summarise
from .joint_margins import JointLimits, summary_lines
from .stepping import carried_state, stepped_sine


@dataclass
class SteadyResponse:
    """A steady state at one frequency, its summary, and the inputs that made it."""

    params: JointParameters
    method: str
    settings: dict
    steady: SteadyState
    summary: ResponseSummary
    excitation: HarmonicBase = field(default_factory=harmonic)

    def margins(self):
        """The joint's margins at this steady state
        (:class:`~clampband.analysis.joint_margins.JointMargins`, scalars)."""
        return JointLimits.of(self.params).assess(self.summary.line_load_max,
                                                  self.summary.opening_max)

    def to_json(self) -> dict:
        out = self.summary.to_json()
        m = self.margins()
        out.update({k: v[0] for k, v in m.to_json().items()})
        out["capacity_limits"] = m.limits.to_json()
        out["method"] = self.method
        out["Z_H_m"] = self.excitation.amplitude_m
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
                   "excitation_Z_H_m": self.excitation.amplitude_m,
                   **self._margin_attrs(),
                   **{f"param_{k}": v for k, v in self.params.to_dict().items()}})
        return ds

    def capacity_lines(self) -> list[str]:
        """The joint's load and margins in words, and whether it lies beyond its
        capacity or the small-displacement range (empty without a steady state)."""
        m = self.margins()
        if not np.isfinite(m.line_load_max):
            return []
        lines = [f"joint: line load up to {float(m.line_load_max):.4g} N/m; margins to gap "
                 f"onset {float(m.margin_gap_onset):.4g}, slip onset "
                 f"{float(m.margin_slip_onset):.4g}, slip-out {float(m.margin_slip_out):.4g} "
                 "N/m"]
        f = [self.summary.frequency_hz]
        return lines + summary_lines(m.limits, [("", f, m)])

    def _margin_attrs(self) -> dict:
        m = self.margins()
        out = {k: (np.nan if v[0] is None else v[0]) for k, v in m.to_json().items()}
        out = {k: (int(v) if isinstance(v, bool) else v) for k, v in out.items()}
        return {**out, **m.limits.attrs()}

    def plot(self, ax=None, path=None, fig=None):
        """Time responses and spectra of the steady state, as Fig. 12.

        Without ``ax``: four panels in ``fig`` (a new figure without it). With
        ``ax``: the payload displacement only, into that axes. Saves to ``path``
        when given (.png, .svg, .pdf) and returns the
        :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.response import plot_time_response, plot_time_trace

        if ax is not None:
            return finish(plot_time_trace(self, ax), path)
        return finish(plot_time_response(self, fig=fig), path)


def steady_response(params: JointParameters, frequency_hz: float, method: str = "time",
                    settings: dict | None = None, x0=None, contact=None,
                    excitation=None) -> SteadyResponse:
    """Steady state of Eq. (22) at one frequency, started from rest (or ``x0``).

    Raises :class:`~clampband.errors.SolverError` if the solver fails
    (divergence, no convergence, budget exhausted); a response that is not
    periodic within the bound is returned flagged by its status, with its
    time history and no steady-state numbers (NaN in the summary).
    ``contact``: an identified contact law (see ``DynamicSystem.from_params``);
    ``excitation``: a HarmonicBase or an amplitude ``Z_H`` (m), default the paper's 1 mm.
    """
    check_joint_parameters("params", params)
    f = V.frequency("frequency_hz", frequency_hz)
    if x0 is not None:
        x0 = _initial_state(x0)
    settings = V.options(f"{method} solver", settings, None)
    system = DynamicSystem.from_params(params, contact, excitation)
    ss = get_solver(method)(system, **(settings or {})).solve(f, x0)
    if not ss.ok and ss.status is not Status.NOT_PERIODIC:
        ss.raise_for_status()
    return SteadyResponse(params, method, dict(settings), ss, summarise(ss, system=system),
                          system.excitation)


def _initial_state(x0) -> np.ndarray:
    """``x0`` as 4 finite numbers (z, z_r, z', z_r'), or an InputError."""
    return V.state("x0", x0)


ENVELOPE_PERIODS = 4


@dataclass
class JumpSimulation:
    """A time simulation whose frequency steps f1 -> f2 -> f1 (Fig. 14)."""

    params: JointParameters
    schedule: list[tuple[float, float]]
    t: np.ndarray
    x: np.ndarray
    f: np.ndarray
    period_t: np.ndarray  # start time of each excitation period
    period_amplitude: np.ndarray  # half peak-to-peak of z over 4 periods from period_t
    excitation: HarmonicBase = field(default_factory=harmonic)  # its amplitude Z_H

    def _segment(self, i: int, last: float = 0.1):
        """Envelope samples in the last fraction ``last`` of schedule segment ``i``."""
        t_end = sum(d for _, d in self.schedule[: i + 1])
        dur = self.schedule[i][1]
        f = self.schedule[i][0]
        sel = (self.period_t < t_end - ENVELOPE_PERIODS / f) & \
            (self.period_t >= t_end - max(last * dur, 5.0 / f) - ENVELOPE_PERIODS / f)
        return self.period_amplitude[sel]

    def segment_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """The largest line load (N/m, per ``2 pi R0``) and opening ``Z_R`` (m) of each
        schedule segment.

        The shell's ``k_s ((z - z_H)/2 - z_r)`` of Eq. (22) at the samples, with the base
        ``z_H = Z_H sin(phi)`` of the phase-continuous schedule (as the time integrator
        steps it); the largest sample, so below the true peak by what falls between two
        samples (about 1 % at 32 samples a period near the paper's jump).
        """
        k_s = derive(self.params).k_s
        t = np.asarray(self.t, float)
        z, zr = self.x[:, 0], self.x[:, 1]
        loads, openings = [], []
        t0 = phase = 0.0
        for f, dur in self.schedule:
            sel = (t >= t0 - 1e-12) & (t < t0 + dur - 1e-12)
            zh = self.excitation.amplitude_m * np.sin(phase + 2.0 * math.pi * f * (t[sel] - t0))
            p = k_s * (0.5 * (z[sel] - zh) - zr[sel])
            ok = sel.any() and np.all(np.isfinite(p))
            loads.append(float(static_line_load(self.params, p.max())) if ok else math.nan)
            openings.append(float(2.0 * zr[sel].max()) if ok else math.nan)
            phase += 2.0 * math.pi * f * dur
            t0 += dur
        return np.array(loads), np.array(openings)

    def margins(self):
        """The joint's margins per schedule segment
        (:class:`~clampband.analysis.joint_margins.JointMargins`)."""
        return JointLimits.of(self.params).assess(*self.segment_loads())

    def capacity_lines(self) -> list[str]:
        """Where the segments lie beyond the joint's capacity (none if nowhere)."""
        m = self.margins()
        return summary_lines(m.limits, [("", [f for f, _d in self.schedule], m)])

    def segment_amplitudes(self) -> list[float]:
        """Payload amplitude at the end of each schedule segment (median of its last 10 %)."""
        return [float(np.median(a)) if a.size else float("nan")
                for a in (self._segment(i) for i in range(len(self.schedule)))]

    def verdict(self) -> tuple[bool, str]:
        """Did the response stay on the other branch after returning to f1?

        Hysteresis: back at f1 the amplitude is nearer the f2 branch than the first f1
        branch, and it is no longer drifting (last quarter of the segment within 2 %).
        """
        seg = self.segment_amplitudes()
        if len(seg) < 3 or not all(np.isfinite(seg)):
            return False, "not enough data"
        if abs(seg[2] - seg[0]) <= 0.05 * max(seg[0], seg[2]):
            return False, "returned to the first branch"
        tail = self._segment(2, last=0.25)
        drift = (tail[-1] - tail[0]) / max(abs(tail).max(), 1e-300) if tail.size > 1 else 0.0
        if abs(drift) > 0.02:
            return False, (f"still drifting back ({drift:+.1%} over the last quarter): the "
                           f"other branch is weakly unstable, no lasting hysteresis")
        return True, "stays on the other branch (hysteresis)"

    def to_json(self) -> dict:
        seg = self.segment_amplitudes()
        return {
            "schedule": [{"frequency_hz": f, "duration_s": d} for f, d in self.schedule],
            "Z_H_m": self.excitation.amplitude_m,
            "segment_end_amplitude_m": seg,
            **{f"segment_{k}": v for k, v in self.margins().to_json().items()},
            "capacity_limits": JointLimits.of(self.params).to_json(),
            "hysteresis": self.verdict()[0],
            "verdict": self.verdict()[1],
            "period_t_s": self.period_t.tolist(),
            "period_amplitude_m": self.period_amplitude.tolist(),
        }

    def to_xarray(self):
        import xarray as xr

        seg = self.segment_amplitudes()
        hysteresis, verdict = self.verdict()
        return xr.Dataset(
            {"z": ("time", self.x[:, 0], {"units": "m", "long_name": "payload displacement"}),
             "z_r": ("time", self.x[:, 1], {"units": "m", "long_name": "flange opening z_r"}),
             "frequency": ("time", self.f, {"units": "Hz", "long_name": "excitation "
                                                                      "frequency"})},
            # one dimension only, so that a .csv of it stays one row per sample
            coords={"time": ("time", self.t, {"units": "s"})},
            attrs={"schedule_frequency_hz": np.array([f for f, _ in self.schedule], float),
                   "schedule_duration_s": np.array([d for _, d in self.schedule], float),
                   "segment_end_amplitude_m": np.array(seg, float),
                   "hysteresis": int(hysteresis), "verdict": verdict,
                   "excitation_Z_H_m": self.excitation.amplitude_m,
                   **{f"param_{k}": v for k, v in self.params.to_dict().items()}})

    def plot(self, ax=None, path=None):
        """Payload displacement through the frequency schedule, as Fig. 14.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.response import plot_jump

        return finish(plot_jump(self, ax=ax), path)


def jump_in_time(params: JointParameters, f1: float, f2: float, hold_s: float = 0.2,
                 x0=None, settle: bool = True, settings: dict | None = None,
                 samples_per_period: int = 32, excitation=None) -> JumpSimulation:
    """Simulate ``f1`` for ``hold_s``, then ``f2``, then ``f1`` again, each for ``hold_s``.

    With ``settle`` the run starts on the steady state at ``f1`` reached by a
    stepped-sine sweep up to ``f1`` from 0.9 f1 (so it starts on the branch an
    upward sweep would be on, as in Fig. 14). ``excitation``: a HarmonicBase or an
    amplitude ``Z_H`` (m), default the paper's 1 mm.
    """
    from ..model.excitation import FrequencySchedule
    from ..solvers.time_integration import simulate

    check_joint_parameters("params", params)
    f1, f2 = V.frequency("f1", f1), V.frequency("f2", f2)
    if f2 == f1:  # no step: nothing could jump
        raise InputError(f"f2 = {f2:g} Hz equals f1; allowed: a frequency other than f1 "
                         "(the run steps f1 -> f2 -> f1)")
    hold_s = V.number("hold_s", hold_s, low=0.0, unit="s")
    schedule = FrequencySchedule.jump(f1, f2, hold_s)
    samples_per_period = V.integer("samples_per_period", samples_per_period, low=2)
    if x0 is not None:
        x0 = _initial_state(x0)
    settings = V.options("time solver", settings, None) or None
    system = DynamicSystem.from_params(params, excitation=excitation)
    if settle and x0 is None:
        x = None
        for ss in stepped_sine(get_solver("time")(system, **(settings or {})),
                               np.linspace(0.9 * f1, f1, 11)):
            x = carried_state(ss)
        x0 = x
    t, x, f = simulate(system, list(schedule.segments), x0=x0,
                       samples_per_period=samples_per_period, settings=settings)
    # envelope: half peak-to-peak of z over windows of ENVELOPE_PERIODS periods, so a
    # 1/2 (or 1/4) subharmonic reads as one amplitude, as a peak-hold would
    starts, amps = [], []
    t_seg = 0.0
    for fr, dur in schedule.segments:
        n_per = int(round(dur * fr))
        for j in range(n_per - ENVELOPE_PERIODS + 1):
            a = t_seg + j / fr
            sel = (t >= a) & (t < a + ENVELOPE_PERIODS / fr)
            if np.any(sel):
                starts.append(a)
                amps.append(0.5 * float(np.ptp(x[sel, 0])))
        t_seg += dur
    return JumpSimulation(params, list(schedule.segments), t, x, f, np.array(starts),
                          np.array(amps), system.excitation)
