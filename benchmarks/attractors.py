"""Speed of the attractor analysis against its goals and references of the same run.

Run by hand: ``python benchmarks/attractors.py [--preset paper-calibrated] [--skip-map]``.

1. One frequency (412 Hz), 256 samples, kmax 6: ``find_attractors`` wall time
   (goal: under 2 s). Reference: 256 from-rest steady states of the exact
   solver at the same frequency, one after the other (the cost of "one
   steady state per sample" done naively, without proximity classification).
2. The map 20-600 Hz at 2 Hz steps, 64 samples per frequency, with
   continuation of every branch (goal: under 2 minutes on 2 cores). Reference:
   the exact from-rest stepped sine (up and down) over the same grid.

The machine is shared: the kernels are compiled before timing (a warm-up
call), and the ratios are the numbers to compare between runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from clampband import presets
from clampband.analysis.frf import frequency_sweep
from clampband.attractors import JointModel, find_attractors
from clampband.attractors.diagram import attractor_diagram


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-calibrated")
    ap.add_argument("--skip-map", action="store_true", help="only the one-frequency search")
    ap.add_argument("--workers", type=int, default=None, help="threads (default: CPUs)")
    args = ap.parse_args()
    params = presets.get(args.preset)
    model = JointModel(params)
    find_attractors(model, 412.0, samples=4, kmax=6)  # compile

    t0 = time.perf_counter()
    res = find_attractors(model, 412.0, samples=256, kmax=6, workers=args.workers)
    t_search = time.perf_counter() - t0
    t0 = time.perf_counter()
    x = model.rest_state()
    for _ in range(256):
        model.steady_state(412.0, x, 6)
    t_ref = time.perf_counter() - t0
    print(f"preset {args.preset}")
    print(f"one frequency, 412 Hz, 256 samples, kmax 6: {t_search:.2f} s "
          f"(goal < 2 s); {len(res.attractors)} attractors "
          f"{[(a.period_multiple, round(a.basin_fraction, 3)) for a in res.attractors]}, "
          f"{res.not_settled} not settled")
    print(f"  reference, 256 from-rest steady states: {t_ref:.2f} s; "
          f"ratio search / reference = {t_search / t_ref:.2f}")
    if args.skip_map:
        return
    grid = np.arange(20.0, 600.0 + 1e-9, 2.0)
    t0 = time.perf_counter()
    d = attractor_diagram(model, grid, samples=64, kmax=6, workers=args.workers)
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    frequency_sweep(params, grid, "both", "exact")
    t_sweep = time.perf_counter() - t0
    print(f"map 20-600 Hz / 2 Hz, 64 samples, continuation: {t_map:.1f} s (goal < 120 s): "
          f"search {d.search_time_s:.1f} s, continuation {d.continuation_time_s:.1f} s, "
          f"{len(d.branches)} branches, coexisting at {len(d.coexisting())} frequencies")
    print(f"  reference, exact from-rest sweep up and down on the grid: {t_sweep:.1f} s; "
          f"ratio map / sweep = {t_map / t_sweep:.1f}")


if __name__ == "__main__":
    main()
