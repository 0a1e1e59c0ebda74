"""Speed of the full 20-600 Hz, 1 Hz, up+down FRF sweep (1162 steady states) at baseline.

Run by hand: ``python benchmarks/frf_speed.py [--quick]``.

Methods, all in this process on one core, after a warm-up (numba compile):

* ``exact``: event-driven exact piecewise-linear solver + shooting,
  the whole sweep, through the solver directly (stepped sine, state carried),
  repeated ``--repeat`` times (default 7): best, median and spread of the wall
  time and the process CPU time are printed (the machine is shared, so the
  best is the figure of the method, the spread that of the machine).
* ``time``: the compiled Rosenbrock time integrator through
  ``clampband.analysis.frf.frequency_sweep(..., method="time", parallel=False)``,
  on a subset (every 10th frequency) when the whole sweep would take more
  than 60 s, extrapolated per point (stated in the output).
* ``rk4``: a plain fixed-step RK4 in numba on the arctan-smoothed law
  (eps = 1e-5), the reference that the compiled integrators were first measured
  against, on a few points,
  extrapolated.
* ``lsoda``: scipy ``solve_ivp(method="LSODA")`` on the smoothed law, on a
  few points, extrapolated.

For rk4 and lsoda each point starts from the exact orbit of the frequency
1 Hz below (as in a 1 Hz stepped sweep) and integrates whole periods until
the period-k return map and the amplitude are within 0.1 %
of the exact orbit's, so all methods are timed at the same 0.1 % accuracy.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import time
import tracemalloc

import numba
import numpy as np

from clampband import JointParameters
from clampband.analysis.bifurcations import locate_bifurcations
from clampband.contact import ATAN
from clampband.dynamics import DynamicSystem
from clampband.solvers import exact as E
from clampband.solvers import time_integration as TI

FREQS = np.arange(20.0, 601.0, 1.0)


def amp(x):
    return 0.5 * (x[:, 0].max() - x[:, 0].min())


def exact_sweep(system, freqs):
    out, x0 = [], None
    for f in freqs:
        ss = E.steady_state(system, f, x0)
        out.append(ss)
        x0 = ss.x0
    for f in freqs[::-1]:
        ss = E.steady_state(system, f, x0)
        out.append(ss)
        x0 = ss.x0
    return out


@numba.njit
def _rhs(x, t, S, E, out):
    cl = np.empty(1, np.bool_)
    cl[0] = x[1] <= 0.0
    TI.state_derivative(t, x, S, cl, ATAN, E, np.empty(1), out)


@numba.njit(cache=True)
def _rk4_periods(x, f, S, E, n_periods, steps_per_period, zmax):
    """Fixed-step RK4 of Eq. (22), smoothed law; returns the payload min/max of the last period."""
    h = 1.0 / f / steps_per_period
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    y = np.empty(4)
    t = 0.0
    for p in range(n_periods):
        zlo, zhi = 1e300, -1e300
        for i in range(steps_per_period):
            t = (p * steps_per_period + i) * h
            _rhs(x, t, S, E, k1)
            for j in range(4):
                y[j] = x[j] + 0.5 * h * k1[j]
            _rhs(y, t + 0.5 * h, S, E, k2)
            for j in range(4):
                y[j] = x[j] + 0.5 * h * k2[j]
            _rhs(y, t + 0.5 * h, S, E, k3)
            for j in range(4):
                y[j] = x[j] + h * k3[j]
            _rhs(y, t + h, S, E, k4)
            for j in range(4):
                x[j] += h / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])
            zlo = min(zlo, x[0])
            zhi = max(zhi, x[0])
        zmax[p, 0] = zlo
        zmax[p, 1] = zhi
    return x


def rk4_point(system_eps, f, x_start, k, amp_ref, max_periods=300, dt=2e-8):
    spp = int(math.ceil(1.0 / f / dt))
    x = x_start.copy()
    S = TI.Plant(system_eps).S
    E = TI.harmonic_excitation(system_eps.amplitude_m, f)
    mm = np.empty((1, 2))
    hist = []
    for p in range(max_periods):
        _rk4_periods(x, f, S, E, 1, spp, mm)
        hist.append((x.copy(), mm[0].copy()))
        if p >= 2 * k:
            lo = min(h[1][0] for h in hist[-k:])
            hi = max(h[1][1] for h in hist[-k:])
            a = 0.5 * (hi - lo)
            if abs(a - amp_ref) < 1e-3 * amp_ref and np.max(
                    np.abs(hist[-1][0] - hist[-1 - k][0])[[0, 2]]
                    / np.abs([amp_ref, amp_ref * 2 * math.pi * f])) < 1e-3:
                return p + 1, a
    return max_periods, a


def lsoda_point(system_eps, f, x_start, k, amp_ref, max_periods=200):
    from scipy.integrate import solve_ivp

    S = TI.Plant(system_eps).S
    E = TI.harmonic_excitation(system_eps.amplitude_m, f)
    w = 2 * math.pi * f
    out = np.empty(4)

    def rhs(t, x):
        _rhs(x, t, S, E, out)
        return out.copy()

    x = x_start.copy()
    T = 1.0 / f
    scale = np.array([1e-3, 1e-6, 1e-3 * w, 1e-6 * w]) * 1e-4
    starts = [x.copy()]
    zs = []
    for p in range(max_periods):
        sol = solve_ivp(rhs, (p * T, (p + 1) * T), x, method="LSODA", rtol=1e-7, atol=scale,
                        t_eval=np.linspace(p * T, (p + 1) * T, 257)[:-1])
        x = sol.y[:, -1].copy() if sol.t[-1] == (p + 1) * T else _end(sol, rhs, p, T, scale)
        zs.append(sol.y[0])
        starts.append(x.copy())
        if p >= 2 * k:
            z = np.concatenate(zs[-k:])
            a = 0.5 * np.ptp(z)
            if abs(a - amp_ref) < 1e-3 * amp_ref and abs(starts[-1][0] - starts[-1 - k][0]) \
                    < 1e-3 * amp_ref:
                return p + 1, a
    return max_periods, a


def _end(sol, rhs, p, T, scale):
    from scipy.integrate import solve_ivp

    s2 = solve_ivp(rhs, (sol.t[-1], (p + 1) * T), sol.y[:, -1], method="LSODA", rtol=1e-7,
                   atol=scale)
    return s2.y[:, -1].copy()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer reference points")
    ap.add_argument("--repeat", type=int, default=7, help="timed exact sweeps")
    args = ap.parse_args()
    params = JointParameters()
    system = DynamicSystem.from_params(params)
    n_pts = 2 * len(FREQS)
    print(f"full sweep: {FREQS[0]:g}-{FREQS[-1]:g} Hz, 1 Hz, up+down = {n_pts} steady states")

    # --- exact -----------------------------------------------------------------------
    exact_sweep(system, FREQS[:5])  # warm-up (compile / load the numba cache)
    walls, cpus = [], []
    for _ in range(max(args.repeat, 1)):
        t0, c0 = time.perf_counter(), time.process_time()
        res = exact_sweep(system, FREQS)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    walls, cpus = np.array(walls), np.array(cpus)
    t_exact = float(walls.min())
    n_bad = sum(not r.ok for r in res)
    print(f"exact : {t_exact:8.3f} s wall (best of {len(walls)}; median "
          f"{np.median(walls):.3f}, max {walls.max():.3f}), CPU best {cpus.min():.3f} s "
          f"median {np.median(cpus):.3f} s")
    print(f"        {n_pts / t_exact:8.0f} points/s, {1e3 * t_exact / n_pts:.3f} ms/point, "
          f"{n_bad} flagged points "
          f"({', '.join(f'{r.frequency_hz:g} Hz {r.status.name}' for r in res if not r.ok)})")
    print(f"        all wall times: {', '.join(f'{w:.3f}' for w in walls)} s "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    # the library's sweep: up and down in two threads (the compiled pipeline releases the
    # GIL), no spectra, no bifurcation location
    from clampband.analysis.frf import frequency_sweep

    frequency_sweep(params, FREQS[:5], "both", "exact", keep_states=False)
    tw = []
    for _ in range(max(args.repeat, 1)):
        t0 = time.perf_counter()
        frequency_sweep(params, FREQS, "both", "exact", keep_states=False)
        tw.append(time.perf_counter() - t0)
    t_threads = float(np.min(tw))
    print(f"exact, frequency_sweep (up and down in 2 threads): {t_threads:.3f} s wall (best of "
          f"{len(tw)}; median {np.median(tw):.3f}); all: {', '.join(f'{w:.3f}' for w in tw)} s")
    t0 = time.perf_counter()
    bif = locate_bifurcations(system, np.concatenate([FREQS, FREQS[::-1]]), res)
    print(f"        bifurcations located in {time.perf_counter() - t0:.3f} s: "
          f"folds {[round(f, 2) for f in bif['folds_hz']]}, "
          f"period doublings {[round(f, 2) for f in bif['period_doublings_hz']]}")
    # peak memory
    tracemalloc.start()
    exact_sweep(system, FREQS[::4])
    _cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"        peak traced Python memory of a sweep: {peak / 2**20:.2f} MiB "
          f"(process max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} "
          "MiB, includes numba/LLVM)")
    # cost growth with the number of points
    for n in (100, 300, 581):
        fr = np.linspace(20.0, 600.0, n)
        dt = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            exact_sweep(system, fr)
            dt = min(dt, time.perf_counter() - t0)
        print(f"        {2 * n:5d} points ({580 / (n - 1):.2f} Hz steps): {dt:.3f} s (best of 3), "
              f"{1e3 * dt / (2 * n):.3f} ms/point")
    # cost growth with k (periods of a subharmonic): the k T map with monodromy
    model = E.ExactModel.of(system)
    ss = E.steady_state(system, 300.0)
    for k in (1, 2, 3, 4):
        fd = model.freq(300.0)
        dt = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in range(50):
                E._map(model, ss.x0, k, fd, 1 / 300.0, E._settings(None))
            dt = min(dt, (time.perf_counter() - t0) / 50)
        print(f"        k = {k}: one k T return map + monodromy at 300 Hz: {1e6 * dt:.1f} us")
    by_k, t_k = {}, {}
    x0 = None
    for f in np.concatenate([FREQS, FREQS[::-1]]):
        t0 = time.perf_counter()
        r = E.steady_state(system, f, x0)
        dt = time.perf_counter() - t0
        x0 = r.x0
        key = r.period_multiple if r.ok else "flagged"
        by_k.setdefault(key, []).append(r.periods_used)
        t_k.setdefault(key, []).append(dt)
    print("        per point by k (one sweep): "
          + "; ".join(f"{k}: {len(v)} points, {np.mean(v):.1f} periods, median "
                      f"{1e3 * np.median(t_k[k]):.3f} ms"
                      for k, v in sorted(by_k.items(), key=lambda kv: str(kv[0]))))

    # --- time integrator (lead's frf.frequency_sweep) --------------------------------------
    try:
        from clampband.analysis.frf import frequency_sweep
    except ImportError:
        frequency_sweep = None
    t_time = None
    if frequency_sweep is not None:
        frequency_sweep(params, FREQS[:3], direction="up", method="time", parallel=False)
        sub = FREQS[::10]
        t0 = time.perf_counter()
        frequency_sweep(params, sub, direction="both", method="time", parallel=False)
        dt = time.perf_counter() - t0
        per = dt / (2 * len(sub))
        if per * n_pts < 60.0:
            t0 = time.perf_counter()
            frequency_sweep(params, FREQS, direction="both", method="time", parallel=False)
            t_time = time.perf_counter() - t0
            note = "all points"
        else:
            t_time = per * n_pts
            note = f"extrapolated from {2 * len(sub)} points (every 10th frequency)"
        print(f"time  : {t_time:8.3f} s wall ({note}), {n_pts / t_time:8.1f} points/s")
    else:
        print("time  : clampband.analysis.frf.frequency_sweep not available")

    # --- rk4 and lsoda on a few points, same accuracy ----------------------------------------
    sys_eps = DynamicSystem.from_params(JointParameters(eps=1e-5))
    pts = [100.0, 450.0] if args.quick else [100.0, 250.0, 450.0]
    per_rk4, per_lsoda = [], []
    _rk4_periods(system.static_state().copy(), 100.0, sys_eps.P, 1, 10, np.empty((1, 2)))
    for f in pts:
        prev = E.steady_state(system, f - 1.0)
        ref = E.steady_state(system, f, prev.x0)
        a_ref = amp(ref.x)
        t0 = time.perf_counter()
        n, a = rk4_point(sys_eps, f, prev.x0, ref.period_multiple, a_ref)
        per_rk4.append(time.perf_counter() - t0)
        print(f"rk4   : {f:6.1f} Hz: {per_rk4[-1]:7.3f} s, {n} periods, amplitude "
              f"{a * 1e3:.5f} mm vs exact {a_ref * 1e3:.5f} mm")
        t0 = time.perf_counter()
        n, a = lsoda_point(sys_eps, f, prev.x0, ref.period_multiple, a_ref)
        per_lsoda.append(time.perf_counter() - t0)
        print(f"lsoda : {f:6.1f} Hz: {per_lsoda[-1]:7.3f} s, {n} periods, amplitude "
              f"{a * 1e3:.5f} mm vs exact {a_ref * 1e3:.5f} mm")
    t_rk4 = np.mean(per_rk4) * n_pts
    t_lsoda = np.mean(per_lsoda) * n_pts
    print(f"rk4   : {t_rk4:8.1f} s extrapolated to {n_pts} points")
    print(f"lsoda : {t_lsoda:8.1f} s extrapolated to {n_pts} points")

    print("\nratios (wall time of the method / exact):")
    if t_time is not None:
        print(f"  time  / exact = {t_time / t_exact:10.1f}   (goal >= 30)")
    print(f"  rk4   / exact = {t_rk4 / t_exact:10.1f}")
    print(f"  lsoda / exact = {t_lsoda / t_exact:10.1f}   (goal >= 1000)")
    print(f"  (ratios use the best exact wall time; with the median "
          f"{np.median(walls):.3f} s: lsoda / exact = {t_lsoda / np.median(walls):.0f})")
    if t_time is not None:
        print(f"  rk4   / time  = {t_rk4 / t_time:10.1f}   (the compiled Rosenbrock integrator "
              f"against the plain fixed-step RK4 reference)")
    print(f"  exact sweep wall {t_exact:.3f} s on one core, {t_threads:.3f} s with the library's "
          f"two-thread sweep (goal < 0.5 s in-process); "
          f"{1e3 * t_exact / n_pts:.3f} ms/point vs ~3-5 ms/point for pyHarm HBM")


if __name__ == "__main__":
    main()
