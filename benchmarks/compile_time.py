"""Cold and warm start of the default commands: the cost of compiling the numba kernels.

Run by hand: ``python benchmarks/compile_time.py [--only simulate] [--repeat N]``.

What it measures: for each command below, the wall time of ``python -m clampband
<command>`` in a subprocess, first with an empty numba cache
(``NUMBA_CACHE_DIR`` set to a fresh temporary folder, which numba uses for every
``cache=True`` kernel, so nothing compiled before is reused), then again with
the cache that run filled (warm). ``cold - warm`` is the compile time of the
kernels that command uses; ``warm / cold`` is printed too. Also counted: the
cache index files (``*.nbi``: one per compiled kernel) the cold run wrote.

Commands: ``params`` (must compile nothing), ``simulate --freq 120`` (time
solver), ``frf --freqs 20:600:20`` (time solver, up and down in two processes),
``frf --freqs 20:600:20 --method exact``. The machine is shared: run it when
it is quiet, and compare ``cold - warm`` rather than absolute times.
"""

from __future__ import annotations

import argparse
import os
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


def run(argv, cache_dir) -> tuple[float, int, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "clampband", *argv], env=env,
                       capture_output=True, text=True)
    dt = time.perf_counter() - t0
    return dt, r.returncode, r.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(COMMANDS), action="append",
                    help="measure only this command (repeatable)")
    ap.add_argument("--repeat", type=int, default=1, help="warm runs (the best is shown)")
    args = ap.parse_args()
    names = args.only or list(COMMANDS)
    print(f"{'command':<10} {'cold s':>8} {'warm s':>8} {'compile s':>10} {'warm/cold':>9} "
          f"{'kernels':>7}  message on cold start")
    for name in names:
        argv = COMMANDS[name]
        with tempfile.TemporaryDirectory(prefix="clampband-numba-") as d:
            cold, rc, err = run(argv, d)
            if rc != 0:
                print(f"{name}: exit {rc}: {err.strip().splitlines()[-1:]}")
                continue
            kernels = len(list(Path(d).rglob("*.nbi")))
            said = "compiling solver kernels" in err
            warm = min(run(argv, d)[0] for _ in range(max(args.repeat, 1)))
        print(f"{name:<10} {cold:8.2f} {warm:8.2f} {cold - warm:10.2f} {warm / cold:9.2f} "
              f"{kernels:7d}  {'yes' if said else 'no'}")


if __name__ == "__main__":
    main()
