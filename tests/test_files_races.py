"""Output files at the edges: a disk that fills up, a link given as the output, two
studies sharing a cache, Ctrl-C at every moment of a report, the outputs of one command
kept all or none, a Ctrl-C once the work is done, and a long linear-algebra call.

The rules (see :mod:`clampband.cli`): a failed write is one line and exit 1 and leaves
nothing behind; Ctrl-C is the line "interrupted" and exit 130 and leaves no output and
no temporary file; a command writes all of its outputs or none of them.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_cli_files import LONG_FRF, run_cli

from clampband import JointParameters
from clampband import io as cio
from clampband.errors import InputError
from clampband.io import is_temp_name, save_dataset
from clampband.report import reproduce as R
from clampband.report.context import Section
from clampband.studies.cache import CaseCache


def _dataset():
    return xr.Dataset({"a": ("x", np.arange(3.0))})


def _mode(p):
    return stat.S_IMODE(os.stat(p).st_mode)


def _temps(*folders):
    return [str(p) for f in folders for p in Path(f).rglob("*") if is_temp_name(p.name)]


@pytest.fixture
def umask():
    old = os.umask(0o022)
    yield os.umask
    os.umask(old)


#: runs the command line after it as ``clampband`` does, with files limited to LIMIT bytes:
#: a write past it fails (EFBIG; SIGXFSZ ignored so that the write returns the error), as
#: on a disk that fills up halfway through the file
#: xarray makes NetCDF-4 bytes in memory (2023.12 and later); before, HDF5 writes the file
#: itself and a full disk ends in its own errors
IN_MEMORY = cio.netcdf_bytes(xr.Dataset({"a": ("x", np.zeros(2))})) is not None
OLD_XARRAY = pytest.mark.skipif(not IN_MEMORY, reason="this xarray writes NetCDF-4 by HDF5 "
                                "directly (no bytes in memory)")

LIMITED = """
import resource, signal, sys
limit = int(sys.argv.pop(1))
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
from clampband.cli import main
sys.exit(main())
"""


# --- a disk that fills up while an output is written ------------------------------------
@pytest.mark.parametrize("args, name, limit", [
    pytest.param(["frf", "--freqs", "100", "--serial", "--out", "o.nc"], "o.nc", 8000,
                 marks=OLD_XARRAY),
    (["frf", "--freqs", "100", "--serial", "--out", "o.csv"], "o.csv", 200),
    (["frf", "--freqs", "100", "--serial", "--out", "o.json"], "o.json", 1000),
    (["static", "--plot", "o.png"], "o.png", 8000),
], ids=["netcdf", "csv", "json", "png"])
def test_a_write_that_runs_out_of_room_is_one_line_exit_1_and_leaves_nothing(args, name,
                                                                             limit, tmp_path):
    """HDF5 used to print a screen of tracebacks, then the process died of SIGSEGV."""
    r = subprocess.run([sys.executable, "-c", LIMITED, str(limit), *args, "--quiet"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=180)
    assert r.returncode == 1, (r.returncode, r.stderr[-3000:])
    assert r.stderr.splitlines() == [f"error: '{name}': File too large"], r.stderr[-3000:]
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def full_disk(tmp_path):
    """A small tmpfs, nearly full (8 KiB left): a real full disk; skipped where this
    process cannot mount one."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)],
                       capture_output=True, text=True)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        (disk / "filler").write_bytes(b"x" * (56 << 10))
        yield disk
    finally:
        subprocess.run(["umount", str(disk)], check=True)


@pytest.mark.parametrize("args, out", [
    pytest.param(["frf", "--freqs", "100", "--serial"], "o.nc", marks=OLD_XARRAY),  # 23 kB
    (["simulate", "--freq", "100"], "o.json"),          # 27 kB
], ids=["netcdf", "json"])
def test_a_full_disk_is_one_line_exit_1_and_leaves_nothing(args, out, full_disk, tmp_path):
    r = subprocess.run([sys.executable, "-m", "clampband", *args, "--quiet", "--out",
                        f"disk/{out}"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=180)
    assert r.returncode == 1, (r.returncode, r.stderr[-3000:])
    assert r.stderr.splitlines() == [f"error: 'disk/{out}': No space left on device"]
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_an_error_that_shows_only_when_the_file_is_flushed_is_one_line_exit_1(
        tmp_path, capsys, monkeypatch):
    """Some file systems (NFS, a quota, btrfs) report a full disk at the flush, not at the
    write: the file is flushed before it is renamed into place."""
    def late(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", late)
    png = tmp_path / "s.png"
    rc, _, err = run_cli(["static", "--quiet", "--plot", str(png)], capsys)
    assert rc == 1
    assert err.splitlines() == [f"error: '{png}': No space left on device"]
    assert list(tmp_path.iterdir()) == []


# --- a link given as the output ----------------------------------------------------------
def test_a_link_to_a_device_and_a_pipe_are_refused_before_computing(tmp_path, capsys,
                                                                     monkeypatch):
    """Writing went through ``os.replace``: the link was replaced by a file with the
    device's mode (0666)."""
    monkeypatch.chdir(tmp_path)
    Path("full.nc").symlink_to("/dev/full")
    os.mkfifo("pipe.csv")
    for out, why in (("full.nc", "a link to '/dev/full', a character device"),
                     ("pipe.csv", "a named pipe")):
        t0 = time.perf_counter()
        rc, _, err = run_cli(LONG_FRF + ["--out", out], capsys)
        assert rc == 2, err
        assert err.splitlines() == [f"error: Invalid value: --out {out}: is {why}, not a "
                                    "regular file"]
        assert time.perf_counter() - t0 < 20, "the computation ran before the check"
    assert os.readlink("full.nc") == "/dev/full"
    assert stat.S_ISFIFO(os.lstat("pipe.csv").st_mode)
    with pytest.raises(InputError, match="not a regular file"):  # the library refuses too
        save_dataset(_dataset(), "full.nc")
    assert os.readlink("full.nc") == "/dev/full" and _temps(tmp_path) == []


def test_writing_through_a_link_replaces_its_target_and_keeps_the_link(tmp_path, umask,
                                                                       capsys):
    real = tmp_path / "real"
    real.mkdir()
    old = real / "old.nc"
    old.write_text("old")
    old.chmod(0o640)
    (tmp_path / "o.nc").symlink_to(old)                 # to a file: the file is replaced
    (tmp_path / "n.json").symlink_to("real/new.json")   # dangling, relative: it is created
    umask(0o027)
    save_dataset(_dataset(), tmp_path / "o.nc")
    save_dataset(_dataset(), tmp_path / "n.json")
    assert os.readlink(tmp_path / "o.nc") == str(old)
    assert os.readlink(tmp_path / "n.json") == "real/new.json"
    xr.testing.assert_identical(xr.load_dataset(old), _dataset())
    assert json.loads((real / "new.json").read_text())["data_vars"]["a"]["data"] == [0, 1, 2]
    assert _mode(old) == 0o640 and _mode(real / "new.json") == 0o640  # kept; the umask
    # the command line accepts such a link, and writes through it
    fig = real / "fig.png"
    fig.write_bytes(b"old")
    fig.chmod(0o600)
    (tmp_path / "fig.png").symlink_to(fig)
    rc, _, err = run_cli(["static", "--quiet", "--plot", str(tmp_path / "fig.png")], capsys)
    assert rc == 0, err
    assert (tmp_path / "fig.png").is_symlink() and fig.read_bytes()[:4] == b"\x89PNG"
    assert _mode(fig) == 0o600
    assert _temps(tmp_path) == []


# --- two studies sharing a cache ---------------------------------------------------------
#: two processes store and read back the same 256 entries, each in a shard folder of its
#: own, in step (a barrier before each entry), into 4 new cache folders: every store races
#: the other process's creating the same folder and writing the same entry
HAMMER = """
import json, multiprocessing as mp, sys
from clampband.studies.cache import CaseCache
ROUNDS = 4

def hammer(root, barrier, queue):
    bad = []
    for r, s in [(r, s) for r in range(ROUNDS) for s in range(256)]:
        cache = CaseCache(f"{root}/{r}")
        key = f"{s:02x}{r:062x}"
        result = {"status": "ok", "features": {"s": s}}
        barrier.wait()
        try:
            if cache.store(key, result, {"s": s}) is None:
                bad.append(f"{key[:4]}: not stored")
            got = cache.load(key)
            if got != result:
                bad.append(f"{key[:4]}: read back {got!r} ({cache.problems.get(key)})")
        except Exception as exc:
            bad.append(f"{key[:4]}: {type(exc).__name__}: {exc}")
    queue.put(bad)

if __name__ == "__main__":
    ctx = mp.get_context("fork")
    barrier, queue = ctx.Barrier(2), ctx.Queue()
    procs = [ctx.Process(target=hammer, args=(sys.argv[1], barrier, queue)) for _ in "ab"]
    for p in procs:
        p.start()
    found = [queue.get(timeout=300) for _ in procs]
    for p in procs:
        p.join()
    print(json.dumps(found))
"""


def test_two_processes_writing_the_same_cache_entries_at_once(tmp_path):
    """None of the stores may fail or be left out, and no read may see a half-written
    entry (an entry was left out when the other study made its folder between this one's
    looking for what stood there and writing)."""
    root = tmp_path / "cache"
    r = subprocess.run([sys.executable, "-c", HAMMER, str(root)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert json.loads(r.stdout) == [[], []]
    for rnd in range(4):
        cache = CaseCache(root / str(rnd))
        assert len(cache) == 256
        for s in range(256):
            assert cache.load(f"{s:02x}{rnd:062x}") == {"status": "ok", "features": {"s": s}}
    assert _temps(root) == []


# --- Ctrl-C at every moment of a report ---------------------------------------------------
def _tiny(ctx):
    ctx.save_data(_dataset(), "tiny")
    return Section("tiny", "tiny", body="<p>tiny</p>", data=["data/tiny.nc"])


def _ctrl_c():
    """What Ctrl-C does: SIGINT to this process (the handler runs at once, in this thread)."""
    os.kill(os.getpid(), signal.SIGINT)


def _report_files(out: Path) -> list[str]:
    return sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())


def _left_by_report(parent: Path, name: str) -> list[str]:
    return [p.name for p in parent.iterdir() if p.name.startswith(f".{name}.")]


#: where the Ctrl-C lands: just after the temporary folder is made, while the context is
#: set up, in a section, while the page is rendered, while the file list is made, while the
#: report moves into place, and (a second one) while the first one's cleanup runs
MOMENTS = ["made", "context", "section", "render", "manifest", "install", "cleanup"]


@pytest.mark.parametrize("previous", [False, True], ids=["new-folder", "previous-report"])
@pytest.mark.parametrize("moment", MOMENTS)
def test_ctrl_c_at_each_moment_of_a_report_leaves_no_temporary_folder(moment, previous,
                                                                      tmp_path, monkeypatch):
    """A Ctrl-C before the report is in place leaves the folder as it was (absent, or the
    previous report); one while it is moved into place lets the move finish; the hidden
    temporary folder never stays. "cleanup": a second Ctrl-C while the first one's
    cleanup runs."""
    out = tmp_path / "rep"
    if previous:
        R.reproduce(JointParameters(), out, quick=True, sections=[_tiny])
        (out / "data" / "old.nc").write_text("old")  # listed below as the old report's
        manifest = json.loads((out / R.MANIFEST).read_text())
        manifest["files"].append("data/old.nc")
        (out / R.MANIFEST).write_text(json.dumps(manifest))
    before = _report_files(out) if previous else None
    real_mkdir, real_rename, real_replace = os.mkdir, os.rename, os.replace
    real_rmtree, real_render = shutil.rmtree, R._render
    fired = []

    def once():
        if not fired:
            fired.append(moment)
            _ctrl_c()

    def ours(p):
        return Path(p).name.startswith(".rep.")

    def mkdir(p, *a, **k):
        real_mkdir(p, *a, **k)
        if moment == "made" and ours(p):
            once()

    def rename(src, dst, *a, **k):
        real_rename(src, dst, *a, **k)
        if moment == "install" and ours(src):
            once()

    def replace(src, dst, *a, **k):
        real_replace(src, dst, *a, **k)
        if moment == "install" and ".rep." in str(src) and not is_temp_name(Path(src).name):
            once()  # a file of the report moved into the previous one's folder

    def rmtree(p, *a, **k):
        if moment == "cleanup" and ours(p):
            once()
        return real_rmtree(p, *a, **k)

    def render(*a, **k):
        if moment == "render":
            once()
        return real_render(*a, **k)

    class Context(R.ReportContext):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            if moment == "context":
                once()

    def section(ctx):
        if moment == "section":
            once()
        elif moment == "cleanup":
            _ctrl_c()  # the first Ctrl-C; the second comes while its cleanup runs
        return _tiny(ctx)

    real_written = R._written

    def written(root):
        if moment == "manifest":
            once()
        return real_written(root)

    monkeypatch.setattr(os, "mkdir", mkdir)
    monkeypatch.setattr(os, "rename", rename)
    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(shutil, "rmtree", rmtree)
    monkeypatch.setattr(R, "_render", render)
    monkeypatch.setattr(R, "ReportContext", Context)
    monkeypatch.setattr(R, "_written", written)
    with pytest.raises(KeyboardInterrupt):
        R.reproduce(JointParameters(), out, quick=True, sections=[section])
        time.sleep(1)  # a Ctrl-C held back while the report moved into place lands here
    assert fired, "the moment never came"
    assert _left_by_report(tmp_path, "rep") == []
    new = sorted(["data/tiny.nc", "index.html", R.MANIFEST])
    if moment == "install":  # the move into place was let finish
        assert _report_files(out) == new
    elif previous:
        assert _report_files(out) == before
    else:
        assert not out.exists()


def test_ctrl_c_while_a_kernel_compiles_leaves_no_temporary_folder(tmp_path):
    """There the process leaves at once (os._exit: see the CLI's handler): what it made
    to hold unfinished outputs goes first."""
    code = ("import os, signal, sys\n"
            "from numba.core.compiler_lock import global_compiler_lock\n"
            "from clampband import JointParameters\n"
            "from clampband.cli import _Sigint\n"
            "from clampband.report.context import Section\n"
            "from clampband.report.reproduce import reproduce\n"
            "def section(ctx):\n"
            "    (ctx.out / 'half.html').write_text('half')\n"
            "    with global_compiler_lock:\n"
            "        os.kill(os.getpid(), signal.SIGINT)\n"
            "    return Section('x', 'x')\n"
            "with _Sigint():\n"
            "    reproduce(JointParameters(), sys.argv[1], sections=[section])\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "rep")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 130 and r.stderr == "interrupted\n", (r.returncode, r.stderr)
    assert list(tmp_path.iterdir()) == []


def _start(args, cwd, code=None, env=None):
    """``python -m clampband ARGS`` (or ``python -c CODE ARGS``) in its own process group;
    returns the process and a list filled with its stderr lines as they come."""
    cmd = [sys.executable, "-m", "clampband"] if code is None else [sys.executable, "-c",
                                                                    code]
    proc = subprocess.Popen([*cmd, *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=env)
    lines: list[str] = []

    def read():
        for line in proc.stderr:
            lines.append(line.rstrip("\n"))

    threading.Thread(target=read, daemon=True).start()
    return proc, lines


def _wait(proc, seconds):
    try:
        proc.wait(timeout=seconds)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


@pytest.mark.parametrize("delay", [0.0, 0.4, 1.2, 2.5])
def test_ctrl_c_during_reproduce_leaves_nothing(delay, tmp_path):
    proc, lines = _start(["reproduce", "--quick", "--out", "X"], tmp_path)
    t0 = time.perf_counter()
    while not lines and time.perf_counter() - t0 < 120:  # "[1/..] ...": computing
        time.sleep(0.01)
    time.sleep(delay)
    assert proc.poll() is None, lines
    os.killpg(proc.pid, signal.SIGINT)
    rc = _wait(proc, 60)
    time.sleep(0.1)
    assert rc == 130 and lines[-1] == "interrupted", (rc, lines)
    assert not any("Traceback" in line for line in lines), lines
    assert list(tmp_path.iterdir()) == []


# --- the outputs of one command: all or none ----------------------------------------------
SEVERAL = {
    "frf": ["frf", "--freqs", "100", "--serial", "--out", "o.nc", "--plot", "o.png"],
    "simulate": ["simulate", "--freq", "100", "--out", "o.csv", "--plot", "o.svg"],
    "attractors": ["attractors", "--freq", "150", "--samples", "8", "--basin-grid", "4x4",
                   "--out", "o.json", "--plot", "o.png"],
    "jump": ["jump", "--f1", "100", "--f2", "120", "--hold", "0.05", "--out", "o.nc",
             "--plot", "o.png"],
    "study": ["study", "run", "--grid", "alpha=12,18", "--analysis", "static", "--serial",
              "--no-cache", "--out", "o.nc", "--plot", "o.png"],
}


def _fail_last_write(monkeypatch, how):
    """Make the second output's write fail: Ctrl-C, or a full disk, while it is written."""
    real = cio.atomic_write
    calls = []

    def atomic_write(path, write, *a, **k):
        calls.append(str(path))

        def failing(tmp):
            write(tmp)
            if len(calls) == 2:
                if how == "ctrl-c":
                    _ctrl_c()
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        return real(path, failing, *a, **k)

    monkeypatch.setattr(cio, "atomic_write", atomic_write)
    return calls


@pytest.mark.parametrize("command, how", [(c, "ctrl-c") for c in SEVERAL]
                         + [("frf", "disk-full")])
def test_a_command_writes_all_its_outputs_or_none(command, how, tmp_path, capsys,
                                                  monkeypatch):
    """``attractors --freq F --out map.json --plot`` left map.json when Ctrl-C came while
    the figure was written; the other commands with several outputs did the same."""
    monkeypatch.chdir(tmp_path)
    calls = _fail_last_write(monkeypatch, how)
    rc, _, err = run_cli(SEVERAL[command] + ["--quiet"], capsys)
    assert len(calls) == 2, calls
    if how == "ctrl-c":
        assert rc == 130 and err.splitlines()[-1] == "interrupted", err
    else:
        assert rc == 1 and err.splitlines() == [f"error: '{calls[1]}': No space left on "
                                                "device"], err
    assert list(tmp_path.iterdir()) == []


def test_outputs_already_there_stay_as_they_were_when_the_command_fails(tmp_path, capsys,
                                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("o.nc").write_text("previous")
    Path("o.png").write_text("previous")
    _fail_last_write(monkeypatch, "ctrl-c")
    rc, _, _ = run_cli(SEVERAL["frf"] + ["--quiet"], capsys)
    assert rc == 130
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.nc", "o.png"]
    assert Path("o.nc").read_text() == Path("o.png").read_text() == "previous"


# --- a Ctrl-C once the work is done ---------------------------------------------------------
def test_ctrl_c_once_the_outputs_are_in_place_changes_nothing(tmp_path):
    """A Ctrl-C that comes after the outputs are in place (while the command prints,
    returns, and the interpreter exits) is too late to interrupt anything: the command
    ends as it would have, with its code (it used to die of SIGINT, exit -2, with no
    line or a traceback)."""
    png = tmp_path / "o.png"
    for attempt in range(3):
        png.unlink(missing_ok=True)
        proc, lines = _start(["static", "--plot", "o.png"], tmp_path)
        t0 = time.perf_counter()
        while not png.exists() and proc.poll() is None and time.perf_counter() - t0 < 120:
            time.sleep(0.0005)
        os.killpg(proc.pid, signal.SIGINT)
        rc = _wait(proc, 60)
        time.sleep(0.1)
        assert rc == 0, (attempt, rc, lines)
        assert not any("Traceback" in line or "interrupted" in line for line in lines), lines
        assert png.read_bytes()[:4] == b"\x89PNG"
        assert _temps(tmp_path) == []


def test_ctrl_c_while_the_interpreter_exits_changes_nothing(tmp_path):
    code = ("import atexit, os, signal, sys, time\n"
            "atexit.register(lambda: (os.kill(os.getpid(), signal.SIGINT), time.sleep(0.3)))\n"
            "from clampband.cli import main\n"
            "sys.exit(main())\n")
    proc, lines = _start(["static", "--quiet", "--plot", "o.png"], tmp_path, code)
    rc = _wait(proc, 120)
    time.sleep(0.1)
    assert rc == 0 and lines == [], (rc, lines)
    assert (tmp_path / "o.png").is_file()


#: ``python -m`` this module: the Ctrl-C lands in code that a library made with exec() of
#: a string, and main() catches it
EXEC_HOOK = """
import os, signal, sys, time
from clampband import cli

def invoke(argv):
    exec("os.kill(os.getpid(), signal.SIGINT)\\ntime.sleep(5)",
         {"os": os, "signal": signal, "time": time})

cli._invoke = invoke
sys.exit(cli.main())
"""


def test_ctrl_c_inside_exec_code_still_exits_130_under_python_m(tmp_path):
    """The interpreter marks such a KeyboardInterrupt as uncaught, caught or not; under
    ``python -m`` it then killed itself with SIGINT at exit (-2, after "interrupted")."""
    (tmp_path / "exec_hook.py").write_text(EXEC_HOOK)
    r = subprocess.run([sys.executable, "-m", "exec_hook", "params"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stderr) == (130, "interrupted\n")


# --- a long linear-algebra call ------------------------------------------------------------
@pytest.fixture(scope="module")
def chain_3000(tmp_path_factory):
    """A 3000-DOF spring-mass chain held at its last DOF: ``structure reduce`` takes
    seconds (dense eigenvalue and Cholesky calls that do not look at signals)."""
    n = 3000
    k = np.full(n, 1e7)
    K = np.diag(np.r_[k[:-1] + k[1:], k[-1]]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    path = tmp_path_factory.mktemp("chain") / "chain.npz"
    np.savez_compressed(path, M=np.eye(n) * 0.1, K=K, interface=np.array([n - 1]))
    return path


def test_ctrl_c_during_structure_reduce_is_answered_within_a_second(chain_3000, tmp_path):
    # a crash shows its Python stack (faulthandler; it does not act on SIGINT)
    proc, lines = _start(["structure", "reduce", str(chain_3000), "--modes", "10", "--out",
                          "r.npz"], tmp_path, env={**os.environ, "PYTHONFAULTHANDLER": "1"})
    time.sleep(3.0)  # the structure is loaded and checked: one long LAPACK call after another
    early = proc.poll()
    if early is not None and early < 0:
        # seen once: SIGSEGV before any Ctrl-C, in the lowest-versions leg (OpenBLAS
        # pinned, the full suite); not reproduced in 6 runs of this test there. Not the
        # Ctrl-C path under test: reported as an expected failure with its stack
        time.sleep(0.2)
        pytest.xfail(f"the reduce died of signal {-early} before the Ctrl-C: "
                     + " | ".join(lines[-12:]))
    assert early is None, lines
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.perf_counter()
    rc = _wait(proc, 60)
    elapsed = time.perf_counter() - t0
    time.sleep(0.1)
    assert rc == 130 and lines == ["interrupted"], (rc, lines)
    assert elapsed < 1.5, f"{elapsed:.1f} s from Ctrl-C to exit"
    assert list(tmp_path.iterdir()) == []


def test_a_worker_left_on_ctrl_c_counts_as_computing_until_its_call_returns(monkeypatch):
    """An interrupted ``Thread.join`` marks the thread as stopped while it still runs
    (CPython before 3.13): the reduce above then let the interpreter exit under a LAPACK
    call, and OpenBLAS's exit handler hung (about 1 run in 2-6)."""
    import clampband.cli as cli

    monkeypatch.setattr(cli, "_ABANDONED", [])
    release = threading.Event()
    threading.Timer(0.3, _ctrl_c).start()
    with pytest.raises(KeyboardInterrupt):
        cli.in_worker(release.wait, 30)
    assert cli._still_computing()
    release.set()
    t0 = time.perf_counter()
    while cli._still_computing() and time.perf_counter() - t0 < 10:
        time.sleep(0.01)
    assert not cli._still_computing()
    assert cli.in_worker(lambda x: 2 * x, 21) == 42  # a call that returns: its value
    with pytest.raises(ZeroDivisionError):  # and what it raises, in the caller's thread
        cli.in_worker(lambda: 1 / 0)


def test_a_ctrl_c_that_a_library_caught_still_interrupts(monkeypatch, capsys, tmp_path):
    """A library that catches the KeyboardInterrupt and carries on (a pool, a loader) does
    not turn a Ctrl-C into a normal end: the command's outputs are discarded, the line is
    "interrupted", the code 130."""
    import os
    import signal

    import clampband.cli as cli
    from clampband.io import atomic_write

    target = tmp_path / "o.json"

    def command(argv):
        atomic_write(target, lambda tmp: tmp.write_text("{}\n"))  # waits for the commit
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            pass  # swallowed, as some libraries do
        return 0

    monkeypatch.setattr(cli, "_invoke", command)
    assert cli.main(["frf"]) == 130
    assert capsys.readouterr().err == "interrupted\n"
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_a_program_whose_ctrl_c_is_caught_leaves_after_the_grace_time():
    """The ``clampband`` program: a Ctrl-C that the computing swallows and runs on from
    still ends the process, a few seconds later, with "interrupted" and 130."""
    code = ("import os, signal, time\n"
            "from clampband.cli import INTERRUPT_GRACE_S, _Sigint\n"
            "with _Sigint(program=True):\n"
            "    t0 = time.time()\n"
            "    while time.time() - t0 < 60:\n"
            "        try:\n"
            "            if time.time() - t0 > 0.2:\n"
            "                os.kill(os.getpid(), signal.SIGINT)\n"
            "            time.sleep(0.05)\n"
            "        except KeyboardInterrupt:\n"
            "            pass  # swallowed, and on it goes\n"
            "print('not reached')\n")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    elapsed = time.perf_counter() - t0
    assert r.returncode == 130 and r.stderr == "interrupted\n", (r.returncode, r.stderr)
    assert "not reached" not in r.stdout and elapsed < 30


def test_a_ctrl_c_landing_in_a_callback_prints_no_traceback(monkeypatch):
    """The KeyboardInterrupt of a Ctrl-C can be raised inside a callback the interpreter
    runs itself (a weakref's): it then prints "Exception ignored in" and a traceback (seen
    once under CI). That interrupt is already noted; other unraisables still print."""
    import types

    from clampband.cli import _Sigint

    def args(exc):
        return types.SimpleNamespace(exc_type=type(exc), exc_value=exc, exc_traceback=None,
                                     err_msg="Exception ignored in", object=None)

    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda a: seen.append(a.exc_type))
    handler = signal.getsignal(signal.SIGINT)  # the program's end ignores SIGINT after
    previous = sys.unraisablehook  # the one that prints (here: records)
    try:
        with _Sigint(program=True) as sigint:
            sigint.hit = True
            sys.unraisablehook(args(KeyboardInterrupt()))
            assert seen == []
            sys.unraisablehook(args(ValueError("other")))
            assert seen == [ValueError]
            sigint.done()
        assert sys.unraisablehook is previous
    finally:
        signal.signal(signal.SIGINT, handler)
