"""Running CalculiX (``ccx``) and checking that it really succeeded.

A CalculiX run can fail quietly (a singular matrix reported only in
``spooles.out``, an increment cut back below the minimum with exit status
0), so :func:`run_ccx` checks the exit status, the ``*ERROR`` lines of the
log, the final ``Job finished`` message and ``spooles.out``, and raises
:class:`CalculixError` naming the step and increment where the run stopped.
The run directory is kept for inspection.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..solvers.base import SolverError

INSTALL_HINT = ("CalculiX 'ccx' was not found on PATH: install it (Debian/Ubuntu: "
                "'sudo apt-get install calculix-ccx'; conda: 'conda install -c conda-forge "
                "calculix') or set CLAMPBAND_CCX to the executable")


class CalculixNotFound(SolverError):
    """The ``ccx`` executable is missing (message says how to install it)."""


class CalculixError(SolverError):
    """A CalculiX run failed or did not converge (message names step and increment)."""

    def __init__(self, message: str, workdir: Path | None = None, step: int | None = None,
                 increment: int | None = None):
        super().__init__(message)
        self.workdir = workdir
        self.step = step
        self.increment = increment


def find_ccx() -> str:
    """Path of the ``ccx`` executable (``$CLAMPBAND_CCX`` or ``ccx`` on PATH)."""
    exe = os.environ.get("CLAMPBAND_CCX") or shutil.which("ccx")
    if not exe or not (Path(exe).is_file() or shutil.which(exe)):
        raise CalculixNotFound(INSTALL_HINT)
    return exe


def ccx_version(exe: str | None = None) -> str:
    """CalculiX version string, e.g. ``"2.20"``."""
    exe = exe or find_ccx()
    out = subprocess.run([exe, "-v"], capture_output=True, text=True, timeout=30)
    m = re.search(r"Version\s+(\S+)", out.stdout + out.stderr)
    return m.group(1) if m else "unknown"


@dataclass(frozen=True)
class StaRow:
    """One converged increment from the ``.sta`` file."""

    step: int
    increment: int
    iterations: int
    total_time: float
    step_time: float


def read_sta(path: str | Path) -> list[StaRow]:
    """Converged increments listed in a CalculiX ``.sta`` file."""
    rows = []
    path = Path(path)
    if not path.exists():
        return rows
    for line in path.read_text(errors="replace").splitlines():
        parts = line.split()
        if len(parts) == 7 and parts[0].isdigit() and parts[1].isdigit():
            try:
                rows.append(StaRow(int(parts[0]), int(parts[1]), int(parts[3]),
                                   float(parts[4]), float(parts[5])))
            except ValueError:
                continue
    return rows


def _last_position(log: str, sta: list[StaRow]) -> tuple[int | None, int | None]:
    steps = re.findall(r"^\s*STEP\s+(\d+)", log, re.M)
    incs = re.findall(r"increment\s+(\d+)\s+attempt", log)
    step = int(steps[-1]) if steps else (sta[-1].step if sta else None)
    inc = int(incs[-1]) if incs else None
    return step, inc


def run_ccx(workdir: str | Path, job: str, threads: int = 1, timeout: float = 3600.0,
            progress: Callable[[StaRow], None] | None = None) -> list[StaRow]:
    """Run ``ccx -i job`` in ``workdir`` and return the converged increments.

    Parameters
    ----------
    workdir : directory holding ``job.inp``; all outputs are written there.
    job : job name (input file without ``.inp``).
    threads : ``OMP_NUM_THREADS`` for CalculiX (1 or 2 on a shared 2-core machine).
    timeout : wall-clock limit (s).
    progress : called with each newly converged increment (step, increment).

    Raises
    ------
    CalculixNotFound
        No ``ccx`` executable.
    CalculixError
        Non-zero exit, ``*ERROR`` in the output, a solver error in ``spooles.out``,
        no ``Job finished`` message, or the timeout; names the step and increment.
    """
    exe = find_ccx()
    workdir = Path(workdir)
    env = dict(os.environ, OMP_NUM_THREADS=str(int(threads)),
               CCX_NPROC_EQUATION_SOLVER=str(int(threads)))
    log_path = workdir / f"{job}.log"
    sta_path = workdir / f"{job}.sta"
    for stale in (sta_path, workdir / "spooles.out"):
        if stale.exists():
            stale.unlink()
    seen = 0
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        proc = subprocess.Popen([exe, "-i", job], cwd=workdir, stdout=log,
                                stderr=subprocess.STDOUT, env=env)
        try:
            while proc.poll() is None:
                time.sleep(0.25)
                if progress is not None:
                    rows = read_sta(sta_path)
                    for row in rows[seen:]:
                        progress(row)
                    seen = len(rows)
                if time.monotonic() - t0 > timeout:
                    proc.kill()
                    proc.wait()
                    break
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    rows = read_sta(sta_path)
    if progress is not None:
        for row in rows[seen:]:
            progress(row)
    text = log_path.read_text(errors="replace")
    step, inc = _last_position(text, rows)
    where = f"step {step}, increment {inc}" if step is not None else "before the first step"
    keep = f"files kept in {workdir}"
    if time.monotonic() - t0 > timeout:
        raise CalculixError(f"CalculiX timed out after {timeout:g} s at {where}; {keep}",
                            workdir, step, inc)
    errors = [ln.strip() for ln in text.splitlines() if "*ERROR" in ln]
    if errors:
        raise CalculixError(f"CalculiX failed at {where}: {errors[0]}; {keep}",
                            workdir, step, inc)
    spooles = workdir / "spooles.out"
    if spooles.exists():
        sp = spooles.read_text(errors="replace")
        if re.search(r"error|fatal|singular", sp, re.I):
            first = next(ln for ln in sp.splitlines() if re.search(r"error|fatal|singular",
                                                                   ln, re.I))
            raise CalculixError(f"CalculiX linear solver failed at {where}: {first.strip()}; "
                                f"{keep}", workdir, step, inc)
    if proc.returncode != 0:
        raise CalculixError(f"CalculiX exited with status {proc.returncode} at {where}; {keep}",
                            workdir, step, inc)
    if "Job finished" not in text:
        raise CalculixError(f"CalculiX stopped without 'Job finished' at {where}; {keep}",
                            workdir, step, inc)
    return rows
