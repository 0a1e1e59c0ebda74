"""Output files: checked before computing, whole or absent
after Ctrl-C, stale temporary files cleaned, modes that follow the umask."""

from __future__ import annotations

import errno
import os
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

from clampband import io
from clampband.cli import main
from clampband.io import atomic_write, is_temp_name, output_problem, save_dataset

LONG_FRF = ["frf", "--freqs", "20:600:0.5"]  # minutes of work: must never start


def run_cli(args, capsys):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


# --- every output path is checked before any computation -----------------------------
@pytest.fixture
def blocked(tmp_path):
    """Paths that cannot be written, also as root: under a regular file, and in /proc."""
    afile = tmp_path / "afile"
    afile.write_text("x")
    (tmp_path / "adir").mkdir()
    return {"under_file": str(afile / "o"), "proc": "/proc/clampband-test",
            "folder": str(tmp_path / "adir"), "file": str(afile)}


CASES = [
    (LONG_FRF + ["--out", "{under_file}.nc"], "is a file, not a folder"),
    (LONG_FRF + ["--out", "{proc}.nc"], "cannot create files in '/proc'"),
    (LONG_FRF + ["--plot", "{under_file}.png"], "is a file, not a folder"),
    (LONG_FRF + ["--out", "{folder}/sub/deeper/../x.nc", "--plot", "{proc}.png"],
     "--plot"),
    (["simulate", "--freq", "120", "--out", "{proc}.nc"], "/proc"),
    (["jump", "--f1", "100", "--f2", "200", "--plot", "{under_file}.png"], "afile"),
    (["static", "--plot", "{under_file}.svg"], "is a file, not a folder"),
    (["branch", "--out", "{proc}.json"], "/proc"),
    (["study", "wedge", "--serial", "--no-cache", "--out", "{under_file}.nc"], "afile"),
    (["study", "wedge", "--serial", "--no-cache", "--plot", "{proc}.png"], "/proc"),
    (["study", "wedge", "--serial", "--cache", "{under_file}"], "--cache"),
    (["study", "preload", "--serial", "--cache", "{proc}/cache"], "--cache"),
    (["reproduce", "--out", "{under_file}"], "is a file, not a folder"),
    (["reproduce", "--out", "{proc}"], "/proc"),
    (["sine", "--spec", "paper", "--out", "{proc}.nc"], "/proc"),
    (["calibrate", "--out", "{under_file}.toml"], "afile"),
    (["fe", "identify", "--out", "{under_file}/fe"], "is a file, not a folder"),
    (["fe", "identify", "--out", "{file}"], "is a file"),  # click's own check
    (["sine", "--spec", "paper", "--plot", "{under_file}.pdf"], "afile"),
]


@pytest.mark.parametrize("args, expect", CASES, ids=[" ".join(c[0][:2]) + f" {i}"
                                                     for i, c in enumerate(CASES)])
def test_unwritable_output_refused_before_computing(args, expect, blocked, tmp_path, capsys,
                                                    monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    t0 = time.perf_counter()
    rc, out, err = run_cli([a.format(**blocked) for a in args], capsys)
    elapsed = time.perf_counter() - t0
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and expect in err, err
    assert "Traceback" not in err
    assert elapsed < 20, f"took {elapsed:.1f} s: the computation ran before the check"
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing created
    assert not (tmp_path / "adir" / "sub").exists()


def test_folder_given_as_output_file_and_file_as_folder(blocked):
    assert output_problem(blocked["folder"]) == "is a folder, not a file"
    assert output_problem(blocked["file"], folder=True) == "is a file, not a folder"
    assert output_problem(Path(blocked["folder"]) / "new" / "x.nc") is None
    assert not (Path(blocked["folder"]) / "new").exists()  # checking creates nothing
    assert output_problem("/etc/passwd/o.nc") == "'/etc/passwd' is a file, not a folder"
    with pytest.raises(IsADirectoryError):
        atomic_write(blocked["folder"], lambda tmp: tmp.write_text("x"))


def test_read_only_folder_refused(tmp_path, capsys):
    """Mode bits for a user; an immutable folder for root (mode bits do not stop root),
    or, where chattr does not work, sysfs, where not even root creates files."""
    ro = tmp_path / "ro"
    ro.mkdir()
    undo = None
    if os.geteuid() != 0:
        ro.chmod(0o555)
        undo = ["chmod", "755", str(ro)]
    elif subprocess.run(["chattr", "+i", str(ro)], capture_output=True).returncode == 0:
        undo = ["chattr", "-i", str(ro)]
    else:
        ro = Path("/sys")
    before = sorted(p.name for p in ro.iterdir())
    try:
        assert "cannot create files in" in output_problem(ro / "o.nc")
        rc, _, err = run_cli(LONG_FRF + ["--out", str(ro / "o.nc")], capsys)
        assert rc == 2 and len(err.strip().splitlines()) == 1, err
        assert sorted(p.name for p in ro.iterdir()) == before
    finally:
        if undo:
            subprocess.run(undo, check=True)


def test_write_error_after_computing_is_one_line_exit_1(tmp_path, capsys, monkeypatch):
    """A disk that fills up meanwhile: exit 1 (the run failed, the input was fine)."""
    def full(path, write):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(io, "atomic_write", full)
    rc, _, err = run_cli(["static", "--quiet", "--plot", str(tmp_path / "s.png")], capsys)
    assert rc == 1
    assert err.strip().splitlines() == [f"error: '{tmp_path / 's.png'}': No space left on "
                                        "device"]
    assert list(tmp_path.iterdir()) == []


# --- Ctrl-C ---------------------------------------------------------------------------
def _interrupt(args, cwd, delay=0.0, ready=None, timeout=180):
    """Start ``python -m clampband ARGS``, let it compute, Ctrl-C its process group.

    It computes once it has printed a line on stderr (progress, a note: main() runs,
    past the imports), or once ``ready()`` is true. Returns (exit code, stderr lines,
    seconds from the interrupt to the exit).
    """
    proc = subprocess.Popen([sys.executable, "-m", "clampband", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # its own group, as a terminal's job
    lines: list[str] = []
    first = threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line.rstrip("\n"))
            first.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert first.wait(timeout), "no output: never started?"
        t_start = time.perf_counter()
        while ready is not None and not ready():
            assert time.perf_counter() - t_start < timeout and proc.poll() is None, lines
            time.sleep(0.05)
        time.sleep(delay)
        assert proc.poll() is None, f"finished before the interrupt: {lines}"
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        t0 = time.perf_counter()
        proc.wait(timeout=60)
        elapsed = time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    reader.join(10)
    return proc.returncode, lines, elapsed


def _assert_clean_interrupt(rc, lines, folder):
    assert rc == 130, lines
    text = "\n".join(lines)
    assert "Traceback" not in text and "Error" not in text, text
    assert lines[-1] == "interrupted" and lines.count("interrupted") == 1, text
    leftovers = [str(p) for p in Path(folder).rglob("*")
                 if p.suffix in (".nc", ".png") or is_temp_name(p.name)]
    assert leftovers == [], leftovers


@pytest.mark.parametrize("extra", [["--serial"], [], ["--method", "exact"]],
                         ids=["serial", "two-processes", "two-threads-exact"])
def test_ctrl_c_frf(extra, tmp_path):
    grid = "20:600:0.1" if "exact" in extra else "20:600:1"
    rc, lines, elapsed = _interrupt(["frf", "--freqs", grid, *extra, "--out", "o.nc",
                                     "--plot", "o.png"], tmp_path, delay=0.5)
    _assert_clean_interrupt(rc, lines, tmp_path)
    assert elapsed < 15, f"{elapsed:.1f} s from Ctrl-C to exit"


def test_ctrl_c_while_numba_compiles_exits_at_once():
    """A Ctrl-C that lands while numba holds its compiler lock (a cold kernel compiling)
    leaves with "interrupted" and 130 there, raising nothing inside the compiler (which
    made the process die of SIGSEGV, or of SIGINT after "interrupted", at exit)."""
    code = ("import os, signal, time\n"
            "from numba.core.compiler_lock import global_compiler_lock\n"
            "from clampband.cli import _Sigint\n"
            "with _Sigint():\n"
            "    with global_compiler_lock:\n"
            "        os.kill(os.getpid(), signal.SIGINT)\n"
            "        time.sleep(10)\n"
            "print('not reached')\n")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 130 and r.stderr == "interrupted\n", (r.returncode, r.stderr)
    assert "not reached" not in r.stdout and time.perf_counter() - t0 < 9.0


def test_ctrl_c_study_serial_leaves_whole_cache_entries(tmp_path):
    cache = tmp_path / "cache"
    rc, lines, _ = _interrupt(["study", "run", "--grid", "alpha=10:17:1", "--band",
                               "20:600:10", "--serial", "--cache", str(cache), "--out",
                               "s.nc"], tmp_path, delay=1.0)
    _assert_clean_interrupt(rc, lines, tmp_path)
    for entry in cache.rglob("*.json"):  # whatever was stored is whole
        assert not is_temp_name(entry.name)
        assert entry.read_text().endswith("}")


def test_ctrl_c_study_on_the_local_dask_cluster(tmp_path):
    """The workers get the Ctrl-C too (one process group): none may print a traceback."""
    pytest.importorskip("distributed")
    cache = tmp_path / "cache"
    rc, lines, elapsed = _interrupt(
        ["study", "run", "--grid", "alpha=10:17:1", "--band", "20:600:10", "--workers", "2",
         "--cache", str(cache), "--out", "s.nc"], tmp_path,
        ready=lambda: any(cache.glob("??/*.json")))  # computing: a first case is stored
    _assert_clean_interrupt(rc, lines, tmp_path)
    assert elapsed < 30


# --- temporary files of a killed process -----------------------------------------------
KILLED_WRITER = """
import sys, time
from clampband.io import atomic_write
def write(tmp):
    tmp.write_text("half")
    print("writing", flush=True)
    time.sleep(60)
atomic_write(sys.argv[1], write)
"""


def test_temp_file_of_a_killed_process_is_removed_by_the_next_write(tmp_path):
    target = tmp_path / "o.json"
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(target)],
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    temps = [p for p in tmp_path.iterdir() if is_temp_name(p.name)]
    assert len(temps) == 1 and not target.exists()
    proc.kill()  # SIGKILL: no cleanup runs
    proc.wait()
    assert temps[0].exists()
    # a live writer's temp file and another host's are left alone
    live = tmp_path / f".o.json.tmp-{io._host()}-{os.getppid()}-0123abcd.json"
    other_host = tmp_path / ".o.json.tmp-elsewhere-999999-0123abcd.json"
    for p in (live, other_host):
        p.write_text("busy")
    atomic_write(target, lambda tmp: tmp.write_text("{}"))
    assert target.read_text() == "{}"
    assert not temps[0].exists()
    assert live.exists() and other_host.exists()


def test_atomic_write_leaves_no_temp_file_on_error(tmp_path):
    def fail(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "o.csv", fail)
    assert list(tmp_path.iterdir()) == []


# --- modes follow the umask; an overwritten file keeps its mode -------------------------
@pytest.fixture
def umask():
    old = os.umask(0o022)
    yield os.umask
    os.umask(old)


def _mode(p):
    return stat.S_IMODE(os.stat(p).st_mode)


def _dataset():
    return xr.Dataset({"a": ("x", np.arange(3.0))})


@pytest.mark.parametrize("suffix", [".nc", ".csv", ".json"])
def test_new_file_mode_follows_umask(suffix, tmp_path, umask):
    for mask, expected in ((0o022, 0o644), (0o027, 0o640), (0o002, 0o664)):
        umask(mask)
        path = tmp_path / f"new{mask:o}{suffix}"
        save_dataset(_dataset(), path)
        assert _mode(path) == expected, (oct(mask), oct(_mode(path)))


def test_figure_mode_follows_umask(tmp_path, umask):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from clampband.cli.options import save_figure

    umask(0o027)
    fig = plt.figure()
    save_figure(fig, str(tmp_path / "f.png"))
    plt.close(fig)
    assert _mode(tmp_path / "f.png") == 0o640


@pytest.mark.parametrize("old_mode", [0o644, 0o640, 0o600])
def test_overwritten_file_keeps_its_mode(old_mode, tmp_path, umask):
    path = tmp_path / "o.nc"
    path.write_text("old")
    path.chmod(old_mode)
    umask(0o077 if old_mode != 0o600 else 0o002)  # a umask that would give another mode
    save_dataset(_dataset(), path)
    assert _mode(path) == old_mode
    xr.testing.assert_identical(xr.load_dataset(path), _dataset())
