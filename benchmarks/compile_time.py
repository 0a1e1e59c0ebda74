"""Cold and warm start of the default commands: the cost of compiling the numba kernels.

Run by hand: ``python benchmarks/compile_time.py [--only simulate] [--repeat N]``.

What it measures: for each command below, the wall time of ``python -m clampband
<command>`` in a subprocess, first with an empty numba cache
(``NUMBA_CACHE_DIR`` set to a fresh temporary folder, which numba uses for every
``cache=True`` kernel, so nothing compiled before is reused), then again with
the cache that run filled (warm). ``cold - warm`` is the compile time of the
kernels that command uses; ``warm / cold`` is printed too, and the same for the
CPU time (user + system) of the subprocess, which a busy machine inflates much
less than the wall time. Also counted: the cache index files (``*.nbi``: one
per compiled kernel) and data files (``*.nbc``: one per compiled signature;
more than one per kernel means a kernel was compiled twice) the cold run wrote.

Commands: ``params`` (must compile nothing), ``simulate --freq 120`` (time
solver), ``frf --freqs 20:600:20`` (time solver, up and down in two processes),
``frf --freqs 20:600:20 --method exact``. The machine is shared: run it when
it is quiet, compare ``cold - warm`` rather than absolute times, and look at the
CPU columns when the load average (printed) is above 1.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = {
    "params": ["params"],
    "simulate": ["simulate", "--freq", "120"],
    "frf-time": ["frf", "--freqs", "20:600:20"],
    "frf-exact": ["frf", "--freqs", "20:600:20", "--method", "exact"],
}


def run(argv, cache_dir) -> tuple[float, float, int, str]:
    """Wall and CPU (user + system) seconds of one ``python -m clampband argv``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "clampband", *argv], env=env,
                       capture_output=True, text=True)
    dt = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return dt, cpu, r.returncode, r.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(COMMANDS), action="append",
                    help="measure only this command (repeatable)")
    ap.add_argument("--repeat", type=int, default=1, help="warm runs (the best is shown)")
    args = ap.parse_args()
    names = args.only or list(COMMANDS)
    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"{'command':<10} {'cold s':>7} {'warm s':>7} {'compile s':>9} {'warm/cold':>9} "
          f"{'cold cpu':>8} {'warm cpu':>8} {'compile cpu':>11} {'kernels':>7} {'sigs':>5}"
          "  message on cold start")
    for name in names:
        argv = COMMANDS[name]
        with tempfile.TemporaryDirectory(prefix="clampband-numba-") as d:
            cold, cold_cpu, rc, err = run(argv, d)
            if rc != 0:
                print(f"{name}: exit {rc}: {err.strip().splitlines()[-1:]}")
                continue
            kernels = len(list(Path(d).rglob("*.nbi")))
            sigs = len(list(Path(d).rglob("*.nbc")))
            said = "compiling solver kernels" in err
            warm_runs = [run(argv, d) for _ in range(max(args.repeat, 1))]
            warm = min(w[0] for w in warm_runs)
            warm_cpu = min(w[1] for w in warm_runs)
        print(f"{name:<10} {cold:7.2f} {warm:7.2f} {cold - warm:9.2f} {warm / cold:9.2f} "
              f"{cold_cpu:8.2f} {warm_cpu:8.2f} {cold_cpu - warm_cpu:11.2f} {kernels:7d} "
              f"{sigs:5d}  {'yes' if said else 'no'}")


if __name__ == "__main__":
    main()
