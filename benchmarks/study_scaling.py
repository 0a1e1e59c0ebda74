"""Scaling of a 64-case wedge/preload study: serial vs a local Dask cluster (1, 2 workers).

Run::

    python benchmarks/study_scaling.py [--band 20:600:10] [--workers 1,2]

The grid is 8 wedge angles (10-20 deg) x 8 preloads (10-40 kN), each case a
``sweep`` analysis (coarse grid of ``--band``, 0.5 Hz refinement of the peaks).
No cache is used. Cluster start-up is timed separately and excluded from the
study time; each worker first runs one warm-up case (imports, compiled-code
cache). Parallel efficiency = T_serial / (n_workers * T_n). The goal is >= 80 %
on 2 cores; on a machine whose cores are shared the number is a lower bound,
so the script also prints the CPU time the workers used against the serial
run's (work efficiency: what Dask costs in CPU) and the share of the cores
the workers obtained (what the other processes left).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--band", default="20:600:10", help="F_MIN:F_MAX:STEP (Hz)")
    ap.add_argument("--workers", default="1,2", help="worker counts to try")
    args = ap.parse_args()

    import xarray as xr

    from clampband.studies.backends import DaskBackend, SerialBackend
    from clampband.studies.runner import Study, evaluate_case, run_study

    lo, hi, step = (float(v) for v in args.band.split(":"))
    study = Study.grid_study({"alpha": np.linspace(10.0, 20.0, 8),
                              "S": np.linspace(10e3, 40e3, 8)}, "sweep",
                             {"f_min": lo, "f_max": hi, "step": step}, name="scaling")
    assert len(study) == 64
    load = os.getloadavg()[0]
    print(f"64 cases (alpha x S), sweep {args.band} Hz, method {study.method}, "
          f"{os.cpu_count()} cores, 1-min load average before the run {load:.2f}")
    if load > 0.5:
        print("warning: other processes use the cores; the efficiency below is a lower bound")
    evaluate_case(study.descriptions()[0])  # warm up this process
    t0, c0 = time.perf_counter(), time.process_time()
    ref = run_study(study, backend=SerialBackend(), cache=False)
    t_serial, cpu_serial = time.perf_counter() - t0, time.process_time() - c0
    print(f"serial               : {t_serial:7.2f} s  ({t_serial / 64 * 1e3:.0f} ms/case)")
    for n in (int(v) for v in args.workers.split(",")):
        t0 = time.perf_counter()
        be = DaskBackend(n_workers=n)
        client = be.start()
        client.wait_for_workers(n)
        client.run(evaluate_case, study.descriptions()[0])  # warm up every worker
        t_start = time.perf_counter() - t0
        try:
            cpu0 = sum(client.run(time.process_time).values())
            t0 = time.perf_counter()
            res = run_study(study, backend=be, cache=False)
            t_n = time.perf_counter() - t0
            cpu_n = sum(client.run(time.process_time).values()) - cpu0
        finally:
            be.close()
        xr.testing.assert_identical(ref.dataset, res.dataset)
        eff = t_serial / (n * t_n)
        print(f"local Dask, {n} worker{'s' if n > 1 else ' '}: {t_n:7.2f} s  speed-up "
              f"{t_serial / t_n:4.2f}  efficiency {eff:6.1%}  (start-up {t_start:.1f} s, "
              f"excluded; results identical to serial)")
        print(f"    worker CPU {cpu_n:.2f} s vs serial CPU {cpu_serial:.2f} s: work efficiency "
              f"{cpu_serial / cpu_n:6.1%}; CPU obtained {cpu_n / (n * t_n):6.1%} of "
              f"{n} core{'s' if n > 1 else ''}")


if __name__ == "__main__":
    main()
