"""What a new user waits for: the README's commands, timed in fresh subprocesses.

Run by hand, on an idle machine: ``python benchmarks/first_hour.py [--full]``.

Each command runs as its own ``clampband`` process (``python -m clampband``,
the same interpreter), so the time includes start-up, imports and loading the
compiled kernels from the cache, as a user sees it; outputs go to a temporary
folder. Commands:

* ``clampband reproduce --quick --out DIR``
* ``clampband reproduce --out DIR`` (the README's main job; only with
  ``--full``, since it takes minutes: run it once, the machine is shared)
* ``clampband frf --freqs 20:600:1 --out DIR/frf.nc`` (default: the exact solver)
* ``clampband frf --freqs 20:600:1 --method time --out DIR/frf.nc`` (the smoothed law)

Before them, ``clampband params`` runs once so that the first timed command does
not pay for compiling the kernels; ``--cold`` skips that warm-up (then the first
command's time includes the first-run compilation). Whether CalculiX is on the
PATH is printed: the report's FE section runs only with it, and it dominates the
report's time. Printed per command: wall time, exit code and the command line;
``--json`` prints the same as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

CLAMPBAND = [sys.executable, "-m", "clampband"]


def commands(out: str, full: bool) -> list[tuple[str, list[str]]]:
    """(name, argv after 'clampband') of every timed command."""
    cmds = [("reproduce --quick", ["reproduce", "--quick", "--out", f"{out}/quick", "--quiet"])]
    if full:
        cmds.append(("reproduce (full)", ["reproduce", "--out", f"{out}/full", "--quiet"]))
    cmds += [("frf (exact)", ["frf", "--freqs", "20:600:1", "--quiet", "--out", f"{out}/e.nc"]),
             ("frf time", ["frf", "--freqs", "20:600:1", "--method", "time", "--quiet",
                           "--out", f"{out}/t.nc"])]
    return cmds


def run(argv: list[str], timeout: float) -> tuple[float, int, str]:
    """Wall time (s), exit code and the last line of stderr of one command."""
    t0 = time.perf_counter()
    try:
        p = subprocess.run(CLAMPBAND + argv, capture_output=True, text=True, timeout=timeout)
        code, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        code, err = -1, f"timed out after {timeout:g} s"
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    return time.perf_counter() - t0, code, lines[-1] if lines else ""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true",
                    help="also time the full 'clampband reproduce' (minutes; run it once)")
    ap.add_argument("--cold", action="store_true",
                    help="no warm-up: the first command includes the kernel compilation")
    ap.add_argument("--timeout", type=float, default=3600.0,
                    help="seconds after which a command is stopped (default 3600)")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)

    info = {"python": sys.version.split()[0], "cpus": os.cpu_count(),
            "ccx": shutil.which("ccx"), "load_average": os.getloadavg()}
    rows = []
    with tempfile.TemporaryDirectory(prefix="first_hour.") as out:
        if not args.cold:
            rows.append(("warm-up: clampband params", *run(["params", "--json"], args.timeout),
                         ["params", "--json"]))
        for name, cmd in commands(out, args.full):
            rows.append((name, *run(cmd, args.timeout), cmd))
    if args.json:
        print(json.dumps({**info, "results": [
            {"name": n, "seconds": round(s, 2), "exit_code": c, "command": "clampband " +
             " ".join(cmd), "stderr_last": e} for n, s, c, e, cmd in rows]}, indent=1))
    else:
        print(f"python {info['python']}, {info['cpus']} CPUs, load average "
              f"{' '.join(f'{v:.2f}' for v in info['load_average'])}, "
              f"ccx: {info['ccx'] or 'not installed (the report FE section does not run)'}")
        for name, sec, code, err, cmd in rows:
            tail = "" if code == 0 else f"  [exit {code}: {err}]"
            print(f"{sec:9.1f} s  {name:26s} clampband {' '.join(cmd)}{tail}")
    return 0 if all(c == 0 for _, _, c, _, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
