"""Stepped-sine frequency-response sweeps with jumps (Fig. 13).

Each sweep steps the excitation frequency up (or down) and starts every
steady state from the previous one's state at phase 0, as a stepped-sine
test does: that is how the jumps of a nonlinear response appear, and why up
and down sweeps differ inside hysteresis regions. Up and down sweeps run in
two processes when both are asked for.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..dynamics import DynamicSystem, linear_reference_amplitude
from ..errors import InputError
from ..parameters import JointParameters
from ..solvers.base import get_solver
from .harmonics import ResponseSummary, summarise

MAX_POINTS = 100_000


class FrequencyError(InputError):
    """A bad frequency specification (one-line message)."""


def parse_frequencies(text: str) -> np.ndarray:
    """``START:STOP:STEP`` (STOP included when on the grid) or ``F1,F2,...`` (Hz)."""
    text = text.strip()
    if ":" in text:
        try:
            start, stop, step = (float(v) for v in text.split(":"))
        except ValueError:
            raise FrequencyError(f"--freqs '{text}' is not START:STOP:STEP") from None
        if not all(map(math.isfinite, (start, stop, step))):
            raise FrequencyError(f"--freqs '{text}': values must be finite")
        if step == 0:
            raise FrequencyError(f"--freqs '{text}': step is 0; use STEP > 0")
        if step < 0 or stop < start:
            raise FrequencyError(f"--freqs '{text}': empty or reversed range; use START <= STOP"
                                 " and STEP > 0 (the sweep direction is --direction)")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_POINTS:
            raise FrequencyError(f"--freqs '{text}' gives {n} points; at most {MAX_POINTS}")
        freqs = start + step * np.arange(n)
    else:
        try:
            freqs = np.array([float(v) for v in text.split(",") if v.strip()])
        except ValueError:
            raise FrequencyError(f"--freqs '{text}' is not START:STOP:STEP or F1,F2,...") \
                from None
    return check_frequencies(freqs)


def check_frequencies(freqs) -> np.ndarray:
    freqs = np.asarray(freqs, dtype=float)
    if freqs.size == 0:
        raise FrequencyError("frequency list is empty")
    if freqs.size > MAX_POINTS:
        raise FrequencyError(f"{freqs.size} frequencies; at most {MAX_POINTS}")
    bad = freqs[~np.isfinite(freqs) | (freqs <= 0)]
    if bad.size:
        raise FrequencyError(f"frequency {bad[0]} Hz must be > 0 and finite")
    return freqs


@dataclass
class SweepResult:
    """One direction of a stepped-sine sweep, ordered as swept."""

    direction: str
    frequency_hz: np.ndarray
    points: list[ResponseSummary]
    wall_time_s: float = 0.0
    steady_states: list | None = None  # kept with keep_states (for bifurcation location)

    def array(self, name: str) -> np.ndarray:
        vals = [getattr(pt, name) for pt in self.points]
        if name in ("stable",):
            return np.array([np.nan if v is None else float(v) for v in vals])
        if name in ("floquet_max_abs",):
            return np.array([np.nan if v is None else v for v in vals], dtype=float)
        if name in ("status", "message"):
            return np.array(vals, dtype=str)
        return np.array(vals, dtype=float if name != "period_multiple" else int)


def _sweep_one(P_params: JointParameters, freqs, method, settings, counter=None,
               keep_states=False, contact=None):
    system = DynamicSystem.from_params(P_params, contact)
    solver = get_solver(method)
    x0 = None
    pts = []
    states = [] if keep_states else None
    t0 = time.perf_counter()
    for f in freqs:
        ss = solver(system, float(f), x0, settings)
        pts.append(summarise(ss, harmonics=False))
        if keep_states:
            states.append(ss)
        if len(ss.x0) and np.all(np.isfinite(ss.x0)):
            x0 = ss.x0  # carry the state: stepped sine
        else:
            x0 = None  # diverged: restart from rest
        if counter is not None:
            with counter.get_lock():
                counter.value += 1
    return pts, time.perf_counter() - t0, states


def _worker(args):
    params, freqs, method, settings, keep, contact = args
    return _sweep_one(params, freqs, method, settings, _COUNTER, keep, contact)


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

    # --- views ---------------------------------------------------------------
    def ascending(self, direction: str, name: str) -> np.ndarray:
        """Quantity ``name`` of a sweep on the ascending frequency grid."""
        sw = self.up if direction == "up" else self.down
        a = sw.array(name)
        return a if direction == "up" else a[::-1]

    def primary_resonance(self, direction: str = "up") -> tuple[float, float]:
        """Frequency (Hz) and amplitude (m) of the largest response of a sweep."""
        a = self.ascending(direction, "amplitude")
        i = int(np.nanargmax(a))
        return float(self.frequency_hz[i]), float(a[i])

    def to_json(self) -> dict:
        out = {"frequency_hz": self.frequency_hz.tolist(), "method": self.method}
        for d in ("up", "down"):
            if getattr(self, d) is None:
                continue
            entry = {
                "amplitude_m": self.ascending(d, "amplitude").tolist(),
                "mean_m": self.ascending(d, "mean").tolist(),
                "zr_min_m": self.ascending(d, "zr_min").tolist(),
                "zr_max_m": self.ascending(d, "zr_max").tolist(),
                "period_multiple": self.ascending(d, "period_multiple").tolist(),
                "status": self.ascending(d, "status").tolist(),
            }
            stable = self.ascending(d, "stable")
            if np.any(np.isfinite(stable)):
                entry["stable"] = [None if not np.isfinite(v) else bool(v) for v in stable]
                entry["floquet_max_abs"] = self.ascending(d, "floquet_max_abs").tolist()
            out[d] = entry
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
                "period_multiple": "response period in excitation periods (0: not periodic)",
                "stable": "stability of the periodic orbit (NaN: not computed)",
                "floquet_max_abs": "largest Floquet multiplier modulus"}
        for name in units:
            arr = np.stack([self.ascending(d, name) for d in dirs]).astype(float)
            data[name] = (("direction", "frequency"), arr,
                          {"units": units[name], "long_name": long[name]})
        data["status"] = (("direction", "frequency"),
                          np.stack([self.ascending(d, "status") for d in dirs]))
        data["linear_amplitude"] = ("frequency", self.linear_amplitude,
                                    {"units": "m", "long_name": "Eq. (24), k_s/2 as printed"})
        data["linear_amplitude_paper"] = ("frequency", self.linear_amplitude_paper,
                                          {"units": "m", "long_name": "Eq. (24) with k_s "
                                           "(the paper's 242 Hz convention)"})
        attrs = {"method": self.method, "jumps_hz": np.array(self.jumps_hz, float),
                 "wall_time_s": self.wall_time_s,
                 **{f"param_{k}": v for k, v in self.params.to_dict().items()},
                 **{f"setting_{k}": v for k, v in self.settings.items()
                    if isinstance(v, int | float)}}
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"}),
                                        "direction": dirs}, attrs=attrs)

    def plot(self, ax=None, log: bool = True):
        from ..report.plotting import plot_frf

        return plot_frf(self, ax=ax, log=log)


def detect_jumps(freqs, amplitudes, period_multiples=None, rel: float = 0.25,
                 abs_frac: float = 0.005) -> list[float]:
    """Frequencies (midpoints) where a sweep's amplitude changes abruptly.

    A jump between neighbouring points: the amplitude changes by more than
    ``rel`` of the larger value and by more than ``abs_frac`` of the sweep's
    maximum, and either the response period changes across it (a
    subharmonic born or dying) or the change is at least 1.5 times those of
    both neighbours (so a steep but smooth resonance flank is not a jump).
    """
    a = np.asarray(amplitudes, float)
    f = np.asarray(freqs, float)
    k = None if period_multiples is None else np.asarray(period_multiples)
    out = []
    if a.size < 2 or not np.any(np.isfinite(a)):
        return out
    top = np.nanmax(a)
    d = np.abs(np.diff(a))
    for i in range(d.size):
        big = max(a[i], a[i + 1])
        if not np.isfinite(d[i]) or d[i] < rel * big or d[i] < abs_frac * top:
            continue
        nb = [d[j] for j in (i - 1, i + 1) if 0 <= j < d.size and np.isfinite(d[j])]
        period_change = k is not None and k[i] != k[i + 1]
        if period_change or all(d[i] >= 1.5 * v for v in nb):
            out.append(float(0.5 * (f[i] + f[i + 1])))
    return out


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
                    keep_states: bool | None = None, contact=None) -> FrequencyResponse:
    """Stepped-sine sweep(s) over ``freqs`` (Hz) with solver ``method``.

    Parameters
    ----------
    params : parameter set (or a DynamicSystem, whose parameters are used)
    freqs : frequencies (any order; sorted ascending here)
    direction : ``up``, ``down`` or ``both``
    method : a registered steady-state solver (``time``, ``exact``, ...)
    settings : solver settings
    progress : show a progress bar on stderr
    parallel : run the up and down sweeps in two processes
    keep_states : keep every SteadyState (default: for the ``exact`` method, whose
        Floquet data locate bifurcations)
    contact : optional identified contact law (see ``DynamicSystem.from_params``)
    """
    if isinstance(params, DynamicSystem):
        params = params.params
    if direction not in ("up", "down", "both"):
        raise ValueError(f"direction = '{direction}'; allowed: up, down, both")
    get_solver(method)  # fail early on an unknown method
    freqs = np.sort(check_frequencies(freqs))
    settings = dict(settings or {})
    keep = (method == "exact") if keep_states is None else keep_states
    jobs = []
    if direction in ("up", "both"):
        jobs.append(("up", freqs))
    if direction in ("down", "both"):
        jobs.append(("down", freqs[::-1]))
    t0 = time.perf_counter()
    results = {}
    use_pool = parallel and len(jobs) > 1 and (os.cpu_count() or 1) > 1
    if use_pool and getattr(get_solver(method), "releases_gil", False):
        # a solver whose inner loop releases the GIL runs both sweeps in threads:
        # no process start-up, no pickling
        from concurrent.futures import ThreadPoolExecutor

        bar = _bar(len(freqs) * len(jobs), progress)
        with ThreadPoolExecutor(len(jobs)) as pool:
            futures = {name: pool.submit(_sweep_one, params, fr, method, settings, _Tick(bar),
                                         keep, contact) for name, fr in jobs}
            for name, fr in jobs:
                pts, wall, states = futures[name].result()
                results[name] = SweepResult(name, fr, pts, wall, states)
        if bar is not None:
            bar.close()
    elif use_pool:
        ctx = mp.get_context("fork") if sys.platform.startswith("linux") else mp.get_context()
        counter = ctx.Value("i", 0)
        with ctx.Pool(len(jobs), initializer=_init, initargs=(counter,)) as pool:
            async_res = {name: pool.apply_async(_worker, ((params, fr, method, settings,
                                                                   keep, contact),))
                         for name, fr in jobs}
            _wait_with_progress(async_res, counter, len(freqs) * len(jobs), progress)
            for name, fr in jobs:
                pts, wall, states = async_res[name].get()
                results[name] = SweepResult(name, fr, pts, wall, states)
    else:
        bar = _bar(len(freqs) * len(jobs), progress)
        for name, fr in jobs:
            pts, wall, states = _sweep_one(params, fr, method, settings, _Tick(bar), keep,
                                           contact)
            results[name] = SweepResult(name, fr, pts, wall, states)
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    up, down = results.get("up"), results.get("down")
    jumps: list[float] = []
    for sw in (up, down):
        if sw is not None:
            order = np.argsort(sw.frequency_hz)
            jumps.extend(detect_jumps(sw.frequency_hz[order], sw.array("amplitude")[order],
                                      sw.array("period_multiple")[order]))
    jumps = sorted(set(round(j, 6) for j in jumps))
    changes = sorted(set(
        c for sw in (up, down) if sw is not None
        for c in period_changes(np.sort(sw.frequency_hz),
                                sw.array("period_multiple")[np.argsort(sw.frequency_hz)])))
    hyst = []
    if up is not None and down is not None:
        hyst = hysteresis_regions(freqs, up.array("amplitude"), down.array("amplitude")[::-1])
    bifurcations = {}
    if keep and method == "exact":
        bifurcations = _bifurcations(params, (up, down), settings, contact)
    return FrequencyResponse(
        params=params, method=method, settings=settings, frequency_hz=freqs, up=up, down=down,
        bifurcations=bifurcations,
        linear_amplitude=linear_reference_amplitude(params, freqs, 0.5),
        linear_amplitude_paper=linear_reference_amplitude(params, freqs, 1.0),
        jumps_hz=jumps, hysteresis_hz=hyst, period_changes_hz=changes, wall_time_s=wall,
    )


def _bifurcations(params, sweeps, settings, contact=None) -> dict:
    """Folds and period doublings located from the exact solver's Floquet data."""
    from ..analysis.bifurcations import locate_bifurcations

    system = DynamicSystem.from_params(params, contact)
    folds, pds = set(), set()
    for sw in sweeps:
        if sw is None or not sw.steady_states:
            continue
        res = locate_bifurcations(system, sw.frequency_hz, sw.steady_states, settings=settings)
        folds.update(round(f, 4) for f in res.get("folds_hz", []))
        pds.update(round(f, 4) for f in res.get("period_doublings_hz", []))
    return {"folds_hz": sorted(folds), "period_doublings_hz": sorted(pds)}


def _bar(total, progress):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="pt", desc="steady states", file=sys.stderr)


class _Tick:
    """A stand-in for the shared counter that ticks a progress bar in-process."""

    def __init__(self, bar):
        self.bar = bar
        self.value = 0

    def get_lock(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.update(1)


def _wait_with_progress(async_res, counter, total, progress):
    bar = _bar(total, progress)
    while not all(r.ready() for r in async_res.values()):
        time.sleep(0.1)
        if bar is not None:
            bar.n = counter.value
            bar.refresh()
    if bar is not None:
        bar.n = counter.value
        bar.close()
