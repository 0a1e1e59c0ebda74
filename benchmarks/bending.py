"""Speed of the joint-under-bending model, against its performance goals.

Run by hand: ``python benchmarks/bending.py [--sectors 16] [--points 200]``.

Goals: ``N = 16`` sectors (18 DOFs, 16 joint elements), a 200-point lateral stepped
sine in under 60 s with the fastest solver that takes the sector model; the capacity
envelope at 50 axial levels in under 10 s. Printed with a reference measured in the
same run, so that a busy machine shows as a ratio: the axisymmetric model (Eq. (22),
2 DOFs, one element) over the same number of points with the same solver and input
level scaled to the same joint state (the ratio is the cost of the sectors).
Kernels are compiled (and cached) before the clocks start. With the time solver,
``--scheme`` picks its Rosenbrock scheme (``ode23s`` or ``rodas4``; default: the
sweep's own choice), and ``--compare K`` also times K consecutive points
(``--compare-from``, default the first ones) on a previous path against the one
measured: ``--compare-with ode23s`` (default: the ode23s scheme, all else the
same) or ``dense`` (ode23s without return-map extrapolation, dense kernels): a
speedup measured in the same run, with the largest relative difference of the
rocking amplitudes.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

#: the previous paths of --compare-with (time solver options)
PREVIOUS = {"ode23s": {"scheme": "ode23s"},
            "dense": {"scheme": "ode23s", "extrapolate": False, "block_sparse": False}}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sectors", type=int, default=16)
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--accel", type=float, default=0.5, help="lateral level (g)")
    ap.add_argument("--method", default="time", help="solver (default time: measured here "
                    "the fastest on the sector model; exact takes it too but stops on too "
                    "many contact/friction switches at 46-50 Hz, 0.5 g, 16 sectors)")
    ap.add_argument("--scheme", choices=("ode23s", "rodas4"), default=None,
                    help="time solver: its Rosenbrock scheme (default: the sweep's choice)")
    ap.add_argument("--compare", type=int, default=10, help="time solver: also run COMPARE "
                    "consecutive points with a previous path (--compare-with) and print "
                    "the speedup and the largest rocking difference (0: not)")
    ap.add_argument("--compare-with", choices=tuple(PREVIOUS), default="ode23s",
                    help="the previous path: ode23s (the ode23s scheme, all else the same) "
                    "or dense (ode23s, extrapolate=False, block_sparse=False)")
    ap.add_argument("--compare-from", type=float, default=20.0, help="the first frequency "
                    "(Hz) of the --compare window (default 20: the sweep's first points)")
    a = ap.parse_args(argv)

    from clampband.analysis.bending import bending_sweep
    from clampband.capacity import capacity_envelope
    from clampband.parameters import JointParameters
    from clampband.solvers.base import solver_names

    p = JointParameters()
    names = solver_names("takes_assemblies")
    method = a.method
    freqs = np.linspace(20.0, 80.0, a.points)
    opts = {"scheme": a.scheme} if a.scheme and method == "time" else None
    print(f"load average {os.getloadavg()[0]:.2f}; solver {method}"
          f"{' (scheme ' + a.scheme + ')' if opts else ''}; solvers that take the "
          f"sector model: {', '.join(names)}")
    bending_sweep(p, freqs[:2], a.sectors, "lateral", acceleration_g=a.accel, method=method,
                  options=opts)
    if method == "time" and a.compare > 0:  # compile the previous path's kernels too
        bending_sweep(p, freqs[:2], a.sectors, "lateral", acceleration_g=a.accel,
                      method=method, options=PREVIOUS[a.compare_with])

    t0 = time.perf_counter()
    env = capacity_envelope(p, 32)
    t_env = time.perf_counter() - t0
    print(f"capacity envelope, 32 sectors, {env.axial_N.size} axial levels: {t_env:.3f} s "
          f"(goal < 10 s)")

    t0 = time.perf_counter()
    r = bending_sweep(p, freqs, a.sectors, "lateral", acceleration_g=a.accel, method=method,
                      options=opts)
    t_lat = time.perf_counter() - t0
    ok = int(r.sweeps[0].converged.sum())
    t0 = time.perf_counter()
    ref = bending_sweep(p, freqs * 2.5, 1, "axial", acceleration_g=2.0 * a.accel,
                        method=method, options=opts)
    t_ref = time.perf_counter() - t0
    print(f"lateral stepped sine, {a.sectors} sectors, {freqs.size} points at {a.accel:g} g: "
          f"{t_lat:.1f} s ({1e3 * t_lat / freqs.size:.0f} ms per point, {ok} converged; "
          f"goal < 60 s)")
    print(f"reference: axial stepped sine of Eq. (22), {freqs.size} points: {t_ref:.1f} s "
          f"({ref.sweeps[0].converged.sum()} converged); ratio {t_lat / t_ref:.1f}")
    f_pk, r_pk = r.rocking_peak()
    print(f"rocking peak {r_pk:.4g} deg at {f_pk:.4g} Hz")
    if method == "time" and a.compare > 0:
        i0 = min(int(np.searchsorted(freqs, a.compare_from)), freqs.size - 1)
        fc = freqs[i0:i0 + a.compare]
        times, rock = [], []
        for o in (PREVIOUS[a.compare_with], opts):
            t0 = time.perf_counter()
            rc = bending_sweep(p, fc, a.sectors, "lateral", acceleration_g=a.accel,
                               method=method, options=o)
            times.append(time.perf_counter() - t0)
            rock.append(np.where(rc.sweeps[0].converged, rc.sweeps[0].rocking_deg, np.nan))
        rel = np.nanmax(np.abs(rock[1] / rock[0] - 1.0))
        prev = ", ".join(f"{k}={v}" for k, v in PREVIOUS[a.compare_with].items())
        print(f"{fc.size} points from {fc[0]:.4g} Hz (from rest), previous path "
              f"({prev}) {times[0]:.1f} s, this one "
              f"{times[1]:.1f} s: speedup {times[0] / times[1]:.1f}; "
              f"largest relative rocking difference {rel:.1e} "
              f"({int(np.isfinite(rock[0]).sum())}/{int(np.isfinite(rock[1]).sum())} "
              "converged)")


if __name__ == "__main__":
    main()
