"""Stepped-sine frequency-response sweeps with jumps (Fig. 13).

Each sweep steps the excitation frequency up (or down) with
:func:`~clampband.analysis.stepping.stepped_sine`: every steady state starts
from the previous one's state at phase 0, as a stepped-sine test does. Up and
down sweeps run side by side when both are asked for (threads for a solver
that releases the GIL, else two processes).
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..dynamics import DynamicSystem, linear_reference_amplitude
from ..errors import InputError
from ..model.excitation import HarmonicBase, harmonic
from ..parameters import JointParameters, check_joint_parameters
from ..progress import Progress
from ..solvers.base import CLASSIFIED, Status, get_solver
from .harmonics import ResponseSummary, summarise
from .joint_margins import JointLimits, JointMargins, summary_lines
from .stepping import carried_state, status_attributes, status_codes, stepped_sine

MAX_POINTS = 100_000


class FrequencyError(InputError):
    """A bad frequency specification (one-line message)."""


def parse_frequencies(text: str) -> np.ndarray:
    """``START:STOP:STEP`` (STOP included when on the grid) or ``F1,F2,...`` (Hz).

    Anything else (not text, empty, a bad number, a value not finite and > 0, an
    empty or reversed range, more than :data:`MAX_POINTS` points) is refused with a
    one-line :class:`FrequencyError` quoting the text as written.
    """
    form = "use START:STOP:STEP or F1,F2,... (Hz)"
    if not isinstance(text, str):
        raise FrequencyError(f"--freqs {text!r}: expected text; {form}")
    text = text.strip()
    q = _quoted(text)
    if not text:
        raise FrequencyError(f"--freqs '' is empty; {form}")
    if ":" in text:
        try:
            start, stop, step = (float(v) for v in text.split(":"))
        except ValueError:
            raise FrequencyError(f"--freqs {q} is not START:STOP:STEP") from None
        if not all(map(math.isfinite, (start, stop, step))):
            raise FrequencyError(f"--freqs {q}: values must be finite")
        if step == 0:
            raise FrequencyError(f"--freqs {q}: step is 0; use STEP > 0")
        if step < 0 or stop < start:
            raise FrequencyError(f"--freqs {q}: empty or reversed range; use START <= STOP"
                                 " and STEP > 0 (the sweep direction is --direction)")
        if start <= 0:
            raise FrequencyError(f"--freqs {q}: START {start:g} Hz must be > 0")
        span = (stop - start) / step  # may overflow to inf for extreme values
        if not math.isfinite(span) or span + 1 > MAX_POINTS:
            count = f"{int(span) + 1}" if math.isfinite(span) else "too many"
            raise FrequencyError(f"--freqs {q} gives {count} points; at most "
                                 f"{MAX_POINTS} (use a larger STEP)")
        n = int(math.floor(span + 1e-9)) + 1
        freqs = start + step * np.arange(n)
    else:
        items = [v.strip() for v in text.split(",")]
        if len(items) > 1 and not items[-1]:
            items.pop()  # "120," is one point: a trailing comma ends the list
        if not any(items):
            raise FrequencyError(f"--freqs {q} is empty; {form}")
        if not all(items):  # "100,,200": a frequency left out, not a list of two
            raise FrequencyError(f"--freqs {q}: item {items.index('') + 1} is empty; {form}")
        if len(items) > MAX_POINTS:
            raise FrequencyError(f"--freqs: {len(items)} frequencies; at most {MAX_POINTS}")
        vals = []
        for item in items:
            try:
                v = float(item)
            except ValueError:
                raise FrequencyError(f"--freqs {q} is not START:STOP:STEP or F1,F2,... "
                                     f"(Hz): {_quoted(item)} is not a number") from None
            if not (math.isfinite(v) and v > 0):
                raise FrequencyError(f"--freqs {q}: frequency {v:g} Hz must be > 0 and finite")
            vals.append(v)
        freqs = np.array(vals)
    return check_frequencies(freqs, "--freqs")


def _quoted(text: str) -> str:
    """``'text'`` for a one-line message (control characters escaped, long text cut)."""
    if text.isprintable() and len(text) <= 60:
        return f"'{text}'"
    r = repr(text)
    return r if len(r) <= 60 else r[:56] + "...'"


def check_frequencies(freqs, name: str = "frequencies") -> np.ndarray:
    """``freqs`` as a 1-D float array of frequencies (Hz), each finite and > 0.

    Numbers of any kind (NumPy scalars too) and a scalar (one frequency) are
    accepted; None, text, booleans, nested sequences, an empty list or more
    than :data:`MAX_POINTS` values give a one-line :class:`FrequencyError`.
    """
    if isinstance(freqs, np.ndarray) and freqs.ndim > 1:
        raise FrequencyError(f"{name}: a {freqs.ndim}-D array of shape {freqs.shape}; "
                             f"expected a 1-D list of frequencies (Hz)")
    try:
        return V.frequencies(name, freqs, MAX_POINTS)
    except InputError as exc:
        raise FrequencyError(" ".join(str(exc).split())) from None


@dataclass
class SweepResult:
    """One direction of a stepped-sine sweep, ordered as swept.

    Points that did not converge keep their status and message; every
    steady-state quantity of theirs is NaN (see
    :func:`~clampband.analysis.harmonics.summarise`).
    """

    direction: str
    frequency_hz: np.ndarray
    points: list[ResponseSummary]
    wall_time_s: float = 0.0
    steady_states: list | None = None  # kept with keep_states (for bifurcation location)
    states_x0: np.ndarray | None = None  # (n, 4) state carried on from each point (NaN: none)

    def array(self, name: str) -> np.ndarray:
        vals = [getattr(pt, name) for pt in self.points]
        if name in ("stable",):
            return np.array([np.nan if v is None else float(v) for v in vals])
        if name in ("floquet_max_abs",):
            return np.array([np.nan if v is None else v for v in vals], dtype=float)
        if name in ("status", "message"):
            return np.array(vals, dtype=str)
        if name == "fundamental_z":
            return np.array(vals, dtype=complex)
        return np.array(vals, dtype=float if name != "period_multiple" else int)

    @property
    def converged(self) -> np.ndarray:
        """Boolean mask of the converged (periodic) points, in sweep order."""
        return np.array([pt.converged for pt in self.points], dtype=bool)

    def failed(self) -> list[ResponseSummary]:
        """The points that failed numerically, in sweep order (a response classified as
        not periodic, :data:`~clampband.solvers.base.CLASSIFIED`, is not a failure)."""
        return [pt for pt in self.points if Status(pt.status).failed]

    def not_periodic(self) -> list[ResponseSummary]:
        """The points whose response was named not periodic (quasi-periodic, still
        transient), in sweep order: no steady-state value is read from them."""
        return [pt for pt in self.points if Status(pt.status) in CLASSIFIED]


def _sweep_one(P_params: JointParameters, freqs, method, settings, counter=None,
               keep_states=False, contact=None, start_state=None, excitation=None):
    system = DynamicSystem.from_params(P_params, contact, excitation)
    solver = get_solver(method)(system, **(settings or {}))
    # the first point starts from start_state (e.g. an attractor's phase-0 state), else rest
    x0 = None if start_state is None else np.array(start_state, dtype=float)
    pts = []
    states = [] if keep_states else None
    carried = np.full((len(freqs), 4), np.nan)
    t0 = time.perf_counter()
    for n, ss in enumerate(stepped_sine(solver, freqs, x0)):
        pts.append(summarise(ss, harmonics=False, system=system))
        if keep_states:
            states.append(ss)
        x = carried_state(ss)
        if x is not None:
            carried[n] = x
        if counter is not None:
            with counter.get_lock():
                counter.value += 1
    return pts, time.perf_counter() - t0, states, carried


def _worker(args):
    params, freqs, method, settings, keep, contact, start_state, excitation = args
    return _sweep_one(params, freqs, method, settings, _COUNTER, keep, contact, start_state,
                      excitation)


_COUNTER = None


def _init(counter):
    global _COUNTER
    _COUNTER = counter


@dataclass
class FrequencyResponse:
    """Up and/or down stepped-sine sweeps, jumps and the linear reference (Fig. 13)."""

    params: JointParameters
    method: str
    settings: dict
    frequency_hz: np.ndarray  # ascending grid
    up: SweepResult | None
    down: SweepResult | None
    linear_amplitude: np.ndarray  # Eq. (24) as printed (k_s/2)
    linear_amplitude_paper: np.ndarray  # Eq. (24) with k_s (the paper's 242 Hz)
    jumps_hz: list[float] = field(default_factory=list)
    hysteresis_hz: list[tuple[float, float]] = field(default_factory=list)
    period_changes_hz: list[float] = field(default_factory=list)
    bifurcations: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    excitation: HarmonicBase = field(default_factory=harmonic)  # the base's, stored once

    # --- views ---------------------------------------------------------------
    def ascending(self, direction: str, name: str) -> np.ndarray:
        """Quantity ``name`` of a sweep on the ascending frequency grid."""
        sw = self.up if direction == "up" else self.down
        a = sw.converged if name == "converged_mask" else sw.array(name)
        return a if direction == "up" else a[::-1]

    def transmissibility(self, direction: str) -> np.ndarray:
        """The complex transmissibility ``A_out / A_in`` of a sweep on the ascending grid:
        the payload's acceleration at the excitation frequency over the base's (the
        displacements' ratio, ``A_z / (-i Z_H)`` for ``z_H = Z_H sin(w t)``), as a test's
        tracking filter measures it; NaN where a point did not converge."""
        return self.ascending(direction, "fundamental_z") / (-1j * self.excitation.amplitude_m)

    def measured_frfs(self, channel: str = "payload") -> list:
        """The sweeps as :class:`~clampband.testdata.MeasuredFRF` records (one per
        direction, converged points only, constant base displacement ``Z_H``): what
        ``frf --out model.uff`` writes, to overlay on a test's FRFs."""
        from ..testdata import MeasuredFRF

        out = []
        for d in ("up", "down"):
            if getattr(self, d) is None:
                continue
            h = self.transmissibility(d)
            ok = np.isfinite(h)
            if ok.sum() < 2:
                continue
            out.append(MeasuredFRF(frequency_hz=self.frequency_hz[ok], response=h[ok],
                                   level_g=None, displacement_m=self.excitation.amplitude_m,
                                   direction=d, channel=channel,
                                   source=f"clampband frf ({self.method} solver)"))
        return out

    def primary_resonance(self, direction: str = "up") -> tuple[float, float]:
        """Frequency (Hz) and amplitude (m) of the largest converged response of a sweep.

        ``(nan, nan)`` when no point of the sweep converged.
        """
        a = self.ascending(direction, "amplitude")
        if not np.any(np.isfinite(a)):
            return float("nan"), float("nan")
        i = int(np.nanargmax(a))
        return float(self.frequency_hz[i]), float(a[i])

    def sweeps(self) -> list[SweepResult]:
        """The sweeps that were run (up first)."""
        return [sw for sw in (self.up, self.down) if sw is not None]

    @property
    def limits(self) -> JointLimits:
        """The joint's static levels and small-displacement limits (N/m, m)."""
        return JointLimits.of(self.params)

    def margins(self, direction: str) -> JointMargins:
        """The joint's margins of a sweep on the ascending grid."""
        return self.limits.assess(self.ascending(direction, "line_load_max"),
                                  self.ascending(direction, "opening_max"))

    def capacity_lines(self) -> list[str]:
        """Where the sweeps lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        return summary_lines(self.limits, [(sw.direction, self.frequency_hz,
                                            self.margins(sw.direction))
                                           for sw in self.sweeps()])

    def failed_points(self) -> list[tuple[str, ResponseSummary]]:
        """``(direction, point)`` of every point that failed numerically."""
        return [(sw.direction, pt) for sw in self.sweeps() for pt in sw.failed()]

    def not_periodic_points(self) -> list[tuple[str, ResponseSummary]]:
        """``(direction, point)`` of every point named quasi-periodic or still transient."""
        return [(sw.direction, pt) for sw in self.sweeps() for pt in sw.not_periodic()]

    def not_periodic_text(self) -> str:
        """``"2 quasi-periodic, 1 still transient at the bound"``: the not-periodic points in
        words ('' if none)."""
        counts = self.not_periodic_counts()
        return ", ".join(f"{counts[st.name.lower()]} {st.value}" for st in CLASSIFIED
                         if counts[st.name.lower()])

    def not_periodic_counts(self) -> dict[str, int]:
        """How many points of each not-periodic kind (every kind, zeros included)."""
        kinds = [Status(pt.status) for _d, pt in self.not_periodic_points()]
        return {st.name.lower(): kinds.count(st) for st in CLASSIFIED}

    @property
    def n_points(self) -> int:
        """Steady states requested (both directions)."""
        return sum(len(sw.points) for sw in self.sweeps())

    def to_json(self) -> dict:
        out = {"frequency_hz": self.frequency_hz.tolist(), "method": self.method,
               "Z_H_m": self.excitation.amplitude_m}
        for d in ("up", "down"):
            if getattr(self, d) is None:
                continue
            k = self.ascending(d, "period_multiple")
            conv = self.ascending(d, "converged_mask")
            entry = {
                "amplitude_m": self.ascending(d, "amplitude").tolist(),
                "mean_m": self.ascending(d, "mean").tolist(),
                "zr_min_m": self.ascending(d, "zr_min").tolist(),
                "zr_max_m": self.ascending(d, "zr_max").tolist(),
                "period_multiple": [int(v) if c else None for v, c in zip(k, conv)],
                "converged": conv.tolist(),
                "status": self.ascending(d, "status").tolist(),
                "message": self.ascending(d, "message").tolist(),
            }
            entry.update(self.margins(d).to_json())
            stable = self.ascending(d, "stable")
            if np.any(np.isfinite(stable)):
                entry["stable"] = [None if not np.isfinite(v) else bool(v) for v in stable]
                entry["floquet_max_abs"] = self.ascending(d, "floquet_max_abs").tolist()
            out[d] = entry
        failed = self.failed_points()
        out["points"] = self.n_points
        out["failed_points"] = len(failed)
        out["failed"] = [{"direction": d, "frequency_hz": pt.frequency_hz, "status": pt.status,
                          "message": pt.message} for d, pt in failed]
        out["not_periodic_points"] = self.not_periodic_counts()
        out["capacity_limits"] = self.limits.to_json()
        out["beyond_capacity_points"] = sum(int(self.margins(sw.direction).beyond_capacity
                                                .sum()) for sw in self.sweeps())
        out["beyond_small_displacement_points"] = sum(
            int(self.margins(sw.direction).beyond_small_displacement.sum())
            for sw in self.sweeps())
        out["jumps_hz"] = list(self.jumps_hz)
        out["hysteresis_hz"] = [list(h) for h in self.hysteresis_hz]
        out["period_changes_hz"] = list(self.period_changes_hz)
        out["linear"] = {"amplitude_m": self.linear_amplitude.tolist(),
                         "amplitude_paper_convention_m": self.linear_amplitude_paper.tolist()}
        out.update(self.bifurcations)
        out["wall_time_s"] = self.wall_time_s
        return out

    def to_xarray(self):
        import xarray as xr

        data = {}
        dirs = [d for d in ("up", "down") if getattr(self, d) is not None]
        units = {"amplitude": "m", "mean": "m", "zr_min": "m", "zr_max": "m",
                 "period_multiple": "1", "stable": "1", "floquet_max_abs": "1"}
        long = {"amplitude": "payload amplitude (half peak-to-peak of z)",
                "mean": "payload balance position (mean of z)",
                "zr_min": "minimum flange opening z_r", "zr_max": "maximum flange opening z_r",
                "period_multiple": "response period in excitation periods (NaN: not "
                                   "converged)",
                "stable": "stability of the periodic orbit (NaN: not computed)",
                "floquet_max_abs": "largest Floquet multiplier modulus"}
        for name in units:
            arr = np.stack([self.ascending(d, name) for d in dirs]).astype(float)
            if name == "period_multiple":
                conv = np.stack([self.ascending(d, "converged_mask") for d in dirs])
                arr[~conv] = np.nan
            data[name] = (("direction", "frequency"), arr,
                          {"units": units[name], "long_name": long[name]})
        codes = np.stack([status_codes(self.ascending(d, "status")) for d in dirs])
        data["status"] = (("direction", "frequency"), codes, status_attributes())
        data["message"] = (("direction", "frequency"),
                           np.stack([self.ascending(d, "message") for d in dirs]),
                           {"long_name": "reason a point did not converge (empty: converged)"})
        per_dir = [self.margins(d).data_vars(("frequency",)) for d in dirs]
        for name, (_dims, _a, attrs) in per_dir[0].items():
            data[name] = (("direction", "frequency"), np.stack([v[name][1] for v in per_dir]),
                          attrs)
        h = np.stack([self.transmissibility(d) for d in dirs])
        data["transmissibility"] = (("direction", "frequency"), np.abs(h), {
            "units": "1", "long_name": "|A_out / A_in|: payload over base acceleration at "
                                       "the excitation frequency"})
        data["phase_deg"] = (("direction", "frequency"), np.degrees(np.angle(h)), {
            "units": "deg", "long_name": "phase of A_out / A_in (e^{+i w t})"})
        data["opening_max"] = (("direction", "frequency"),
                               np.stack([self.ascending(d, "opening_max") for d in dirs]),
                               {"units": "m", "long_name": "largest joint opening Z_R"})
        data["linear_amplitude"] = ("frequency", self.linear_amplitude,
                                    {"units": "m", "long_name": "Eq. (24), k_s/2 as printed"})
        data["linear_amplitude_paper"] = ("frequency", self.linear_amplitude_paper,
                                          {"units": "m", "long_name": "Eq. (24) with k_s "
                                           "(the paper's 242 Hz convention)"})
        attrs = {"method": self.method, "jumps_hz": np.array(self.jumps_hz, float),
                 "points": self.n_points, "failed_points": len(self.failed_points()),
                 **{f"{k}_points": v for k, v in self.not_periodic_counts().items()},
                 "wall_time_s": self.wall_time_s,
                 "excitation_Z_H_m": self.excitation.amplitude_m,
                 **self.limits.attrs(),
                 **{f"param_{k}": v for k, v in self.params.to_dict().items()},
                 **{f"setting_{k}": v for k, v in self.settings.items()
                    if isinstance(v, int | float)}}
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"}),
                                        "direction": dirs}, attrs=attrs)

    def plot(self, ax=None, path=None, log: bool = True):
        """Amplitude against frequency as Fig. 13 (``log``: logarithmic amplitude axis).

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.frf import plot_frf

        return finish(plot_frf(self, ax=ax, log=log), path)


def _jump_pairs(a, k=None, rel: float = 0.25, abs_frac: float = 0.005) -> list[int]:
    """Indices ``i`` where ``a`` changes abruptly from ``a[i]`` to ``a[i + 1]``.

    The change exceeds ``rel`` of the larger value and ``abs_frac`` of the
    largest amplitude, and either the period multiple ``k`` changes across it
    or the change is at least 1.5 times those of both neighbours (so a steep
    but smooth resonance flank is not a jump).
    """
    a = np.asarray(a, float)
    if a.size < 2 or not np.any(np.isfinite(a)):
        return []
    top = np.nanmax(a)
    d = np.abs(np.diff(a))
    out = []
    for i in range(d.size):
        big = max(a[i], a[i + 1])
        if not np.isfinite(d[i]) or d[i] < rel * big or d[i] < abs_frac * top:
            continue
        nb = [d[j] for j in (i - 1, i + 1) if 0 <= j < d.size and np.isfinite(d[j])]
        period_change = k is not None and k[i] != k[i + 1]
        if period_change or all(d[i] >= 1.5 * v for v in nb):
            out.append(i)
    return out


def detect_jumps(freqs, amplitudes, period_multiples=None, rel: float = 0.25,
                 abs_frac: float = 0.005) -> list[float]:
    """Frequencies (midpoints) where a sweep's amplitude changes abruptly between neighbours.

    A candidate test on the points given (see :func:`_jump_pairs`): on a coarse
    grid a steep but continuous change (a supercritical period doubling, say)
    passes it too. :func:`confirm_jump` re-steps a candidate finely and keeps
    only a real discontinuity; :func:`frequency_sweep` reports confirmed jumps.
    """
    f = np.asarray(freqs, float)
    k = None if period_multiples is None else np.asarray(period_multiples)
    return [float(0.5 * (f[i] + f[i + 1]))
            for i in _jump_pairs(amplitudes, k, rel, abs_frac)]


#: width of the bracket to which a jump is confirmed and located (Hz)
JUMP_RESOLUTION_HZ = 0.01


def confirm_jump(solver, f_a: float, x_a, amp_a: float, f_b: float,
                 amp_b: float, top: float, rel: float = 0.25, abs_frac: float = 0.005,
                 resolution_hz: float = JUMP_RESOLUTION_HZ, n: int = 8) -> float | None:
    """Re-step a candidate jump from ``f_a`` (state ``x_a``) to ``f_b`` until it is resolved.

    The bracket is stepped in ``n`` equal steps, as the sweep would, starting
    from the state at ``f_a``; the step with the largest abrupt change (the
    criterion of :func:`_jump_pairs` against ``top``, the sweep's largest
    amplitude) becomes the new bracket, until it is narrower than
    ``resolution_hz``. A real jump (the response leaving its branch) survives
    any refinement; a steep but continuous change does not. Where the
    re-stepped points between two converged ones all fail to converge, the
    bracket cannot shrink: the change is not confirmed (None; those points are
    flagged as failed where the sweep has them). Returns the jump's frequency
    (midpoint of the final bracket) or None.
    """
    lo_f, lo_x, lo_a = float(f_a), x_a, float(amp_a)
    hi_f = float(f_b)
    while abs(hi_f - lo_f) > resolution_hz:
        width = abs(hi_f - lo_f)
        grid = lo_f + (hi_f - lo_f) * np.arange(1, n + 1) / n
        prev = (lo_f, lo_x, lo_a)
        best = None
        for g, ss in zip(grid, stepped_sine(solver, grid, lo_x)):
            sm = summarise(ss, harmonics=False)
            x = carried_state(ss)
            if not sm.converged:
                continue
            d = abs(sm.amplitude - prev[2])
            if d >= rel * max(sm.amplitude, prev[2]) and d >= abs_frac * top \
                    and (best is None or d > best[0]):
                best = (d, prev, float(g))
            prev = (float(g), x, sm.amplitude)
        if best is None:
            return None  # continuous at this resolution: no jump
        (lo_f, lo_x, lo_a), hi_f = best[1], best[2]
        if abs(hi_f - lo_f) > 0.5 * width:
            return None  # only failed points inside: not resolvable, not confirmed
    return 0.5 * (lo_f + hi_f)


def sweep_jumps(sweep: SweepResult, solver) -> list[float]:
    """Confirmed jumps of one sweep (see :func:`confirm_jump`), ascending."""
    conv = [i for i, pt in enumerate(sweep.points) if pt.converged]
    if len(conv) < 2:
        return []
    a = np.array([sweep.points[i].amplitude for i in conv])
    k = np.array([sweep.points[i].period_multiple for i in conv])
    top = float(np.nanmax(a))
    out = []
    for m in _jump_pairs(a, k):
        i, j = conv[m], conv[m + 1]
        x_a = sweep.states_x0[i] if sweep.states_x0 is not None else None
        if x_a is not None and not np.all(np.isfinite(x_a)):
            x_a = None
        fj = confirm_jump(solver, sweep.frequency_hz[i], x_a, a[m],
                          sweep.frequency_hz[j], a[m + 1], top)
        if fj is not None:
            out.append(fj)
    return sorted(out)


def converged_ascending(sw: SweepResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(f, amplitude, k)`` of a sweep's converged points, ascending in frequency.

    Jumps and period changes are read from these only: a point that did not
    converge has no amplitude, and the points on either side of it are
    neighbours (so a gap of failed points beside a jump does not hide it).
    """
    order = np.argsort(sw.frequency_hz)
    keep = sw.converged[order]
    idx = order[keep]
    return (np.asarray(sw.frequency_hz, float)[idx], sw.array("amplitude")[idx],
            sw.array("period_multiple")[idx])


def period_changes(freqs, period_multiples) -> list[float]:
    """Midpoints where the response period (period multiple k) changes along a sweep."""
    k = np.asarray(period_multiples)
    f = np.asarray(freqs, float)
    return [float(0.5 * (f[i] + f[i + 1])) for i in range(k.size - 1) if k[i] != k[i + 1]]


def hysteresis_regions(freqs, up, down, rel: float = 0.02) -> list[tuple[float, float]]:
    """Frequency intervals where up and down sweeps disagree by more than ``rel``."""
    up, down = np.asarray(up, float), np.asarray(down, float)
    scale = np.nanmax(np.concatenate([up, down]))
    diff = np.abs(up - down) > rel * np.maximum(np.maximum(up, down), 0.05 * scale)
    regions, start = [], None
    for i, flag in enumerate(diff):
        if flag and start is None:
            start = i
        if (not flag or i == len(diff) - 1) and start is not None:
            end = i if flag else i - 1
            regions.append((float(freqs[start]), float(freqs[end])))
            start = None
    return regions


def frequency_sweep(params: JointParameters | DynamicSystem, freqs, direction: str = "both",
                    method: str = "time", settings: dict | None = None,
                    progress: bool = False, parallel: bool = True,
                    keep_states: bool | None = None, contact=None,
                    confirm_jumps: bool | None = None,
                    start_state=None, excitation=None) -> FrequencyResponse:
    """Stepped-sine sweep(s) over ``freqs`` (Hz) with solver ``method``.

    Parameters
    ----------
    params : parameter set (or a DynamicSystem, whose parameters and excitation are used)
    freqs : frequencies (any order; sorted ascending here)
    direction : ``up``, ``down`` or ``both``
    method : a registered steady-state solver (``time``, ``exact``, ...)
    settings : solver settings
    progress : show a progress bar on stderr
    parallel : run the up and down sweeps in two processes
    keep_states : keep every SteadyState (default: for the ``exact`` method, whose
        Floquet data locate bifurcations)
    contact : optional identified contact law (see ``DynamicSystem.from_params``)
    confirm_jumps : re-step every jump candidate down to :data:`JUMP_RESOLUTION_HZ` and
        keep only real discontinuities (:func:`confirm_jump`), so that the jumps do
        not depend on the grid. Default: for the ``exact`` method (a few ms per
        candidate); for ``time`` it costs tens of seconds per candidate near a
        period doubling (slow convergence), so its jumps are the grid's candidates
        unless this is True.
    start_state : 4 numbers (z, z_r, dz/dt, dz_r/dt in m and m/s), optional
        The state at phase 0 at the first frequency of each direction swept (the
        lowest for ``up``, the highest for ``down``), e.g. the phase-0 point of an
        attractor (:func:`clampband.attractors.find_attractors`) so that the sweep
        starts on that branch. Default: rest, as a test from rest.
    excitation : a :class:`~clampband.model.excitation.HarmonicBase` or an amplitude
        ``Z_H`` (m); default the DynamicSystem's, else the paper's 1 mm (Sec. 5.1)
    """
    if isinstance(params, DynamicSystem):
        excitation = params.excitation if excitation is None else excitation
        params = params.params
    excitation = harmonic(excitation)
    check_joint_parameters("params", params)
    V.choice("direction", direction, ("up", "down", "both"))
    solver_cls = get_solver(method)  # fail early on an unknown method
    freqs = np.sort(V.frequencies("freqs", freqs, MAX_POINTS))
    settings = V.options(f"{method} solver", settings, None)
    solver_cls.check_options(settings)  # fail early on a bad option
    if start_state is not None:
        start_state = V.state("start_state", start_state)
    exact_states = solver_cls.resolves_contact_states
    keep = exact_states if keep_states is None else keep_states
    confirm = exact_states if confirm_jumps is None else V.flag("confirm_jumps", confirm_jumps)
    jobs = []
    if direction in ("up", "both"):
        jobs.append(("up", freqs))
    if direction in ("down", "both"):
        jobs.append(("down", freqs[::-1]))
    t0 = time.perf_counter()
    results = {}
    use_pool = parallel and len(jobs) > 1 and (os.cpu_count() or 1) > 1
    if use_pool and solver_cls.releases_gil:
        # a solver whose inner loop releases the GIL runs both sweeps in threads:
        # no process start-up, no pickling
        import threading
        from concurrent.futures import ThreadPoolExecutor

        stop = threading.Event()

        class _StoppableTick(_Tick):
            # asked after every point: a Ctrl-C (or error) here stops both sweeps there,
            # else leaving the pool would wait for them to finish
            def get_lock(self):
                if stop.is_set():
                    raise KeyboardInterrupt
                return self

        with _bar(len(freqs) * len(jobs), progress) as bar, \
                ThreadPoolExecutor(len(jobs)) as pool:
            futures = {name: pool.submit(_sweep_one, params, fr, method, settings,
                                         _StoppableTick(bar), keep, contact, start_state,
                                         excitation)
                       for name, fr in jobs}
            try:
                for name, fr in jobs:
                    pts, wall, states, carried = futures[name].result()
                    results[name] = SweepResult(name, fr, pts, wall, states, carried)
            except BaseException:
                stop.set()
                raise
    elif use_pool:
        # compile once here: the forked workers inherit it
        solver_cls(DynamicSystem.from_params(params, contact, excitation),
                   **settings).warm_up(
            float(freqs[0]))
        ctx = mp.get_context("fork") if sys.platform.startswith("linux") else mp.get_context()
        counter = ctx.Value("i", 0)
        import signal
        import threading

        # the workers inherit an ignored SIGINT: a Ctrl-C reaches this process, which
        # terminates the pool, instead of a traceback from each worker
        main_thread = threading.current_thread() is threading.main_thread()
        sigint = signal.getsignal(signal.SIGINT) if main_thread else None
        if sigint is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            pool = ctx.Pool(len(jobs), initializer=_init, initargs=(counter,))
        finally:
            if sigint is not None:
                signal.signal(signal.SIGINT, sigint)
        with pool:
            async_res = {name: pool.apply_async(_worker, ((params, fr, method, settings,
                                                                   keep, contact,
                                                                   start_state,
                                                                   excitation),))
                         for name, fr in jobs}
            _wait_with_progress(async_res, counter, len(freqs) * len(jobs), progress)
            for name, fr in jobs:
                pts, wall, states, carried = async_res[name].get()
                results[name] = SweepResult(name, fr, pts, wall, states, carried)
    else:
        with _bar(len(freqs) * len(jobs), progress) as bar:
            for name, fr in jobs:
                pts, wall, states, carried = _sweep_one(params, fr, method, settings,
                                                        _Tick(bar), keep, contact,
                                                        start_state, excitation)
                results[name] = SweepResult(name, fr, pts, wall, states, carried)
    wall = time.perf_counter() - t0
    up, down = results.get("up"), results.get("down")
    system = DynamicSystem.from_params(params, contact, excitation)
    solver = solver_cls(system, **settings)
    jumps: list[float] = []
    changes: list[float] = []
    for sw in (up, down):
        if sw is None:
            continue
        f, a, k = converged_ascending(sw)
        if confirm:
            jumps.extend(sweep_jumps(sw, solver))
        else:
            jumps.extend(detect_jumps(f, a, k))
        changes.extend(period_changes(f, k))
    jumps = sorted(set(round(j, 6) for j in jumps))
    changes = sorted(set(changes))
    hyst = []
    if up is not None and down is not None:
        hyst = hysteresis_regions(freqs, up.array("amplitude"), down.array("amplitude")[::-1])
    bifurcations = {}
    if keep and solver_cls.shoots_orbits:
        bifurcations = _bifurcations(solver, (up, down))
    return FrequencyResponse(
        params=params, method=method, settings=settings, frequency_hz=freqs, up=up, down=down,
        bifurcations=bifurcations,
        linear_amplitude=linear_reference_amplitude(params, freqs, 0.5, excitation),
        linear_amplitude_paper=linear_reference_amplitude(params, freqs, 1.0, excitation),
        jumps_hz=jumps, hysteresis_hz=hyst, period_changes_hz=changes, wall_time_s=wall,
        excitation=excitation,
    )


def _bifurcations(solver, sweeps) -> dict:
    """Folds and period doublings located by shooting from the sweeps' Floquet data."""
    from .bifurcations import locate_bifurcations, merged_bifurcations

    folds, pds = [], []
    for sw in sweeps:
        if sw is None or not sw.steady_states:
            continue
        res = locate_bifurcations(solver, sw.frequency_hz, sw.steady_states)
        folds += res.get("folds_hz", [])
        pds += res.get("period_doublings_hz", [])
    # one value per bifurcation (the up and the down sweep may both locate it)
    return {"folds_hz": [round(f, 4) for f in merged_bifurcations(folds)],
            "period_doublings_hz": [round(f, 4) for f in merged_bifurcations(pds)]}


def _bar(total, progress) -> Progress:
    return Progress(total, "steady states", enabled=bool(progress), unit="pt")


class _Tick:
    """A stand-in for the shared counter that ticks a progress bar in-process."""

    def __init__(self, bar: Progress):
        self.bar = bar
        self.value = 0

    def get_lock(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.bar.update(1)


def _wait_with_progress(async_res, counter, total, progress):
    with _bar(total, progress) as bar:
        while not all(r.ready() for r in async_res.values()):
            time.sleep(0.1)
            bar.set(counter.value)
        bar.set(counter.value)
