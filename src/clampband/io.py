"""Writing result files whole or not at all, and JSON that stays JSON.

Every file is written under a temporary name beside its target, flushed to the disk and
renamed over it (:func:`atomic_write`); the outputs of one command are put in place
together at its end (:class:`OutputGroup`). A link given as the output is written
through (the file it points to is replaced, the link kept); a device, a named pipe or a
socket is never replaced.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import re
import secrets
import shutil
import signal
import socket
import stat
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .errors import InputError

#: Temporary files of :func:`atomic_write` are ``.<name>.tmp-<host>-<pid>-<token><suffix>``
#: beside their target: the host and pid tell a stale one (its process is gone) from a live one.
TEMP_MARK = ".tmp-"


def _host() -> str:
    # only characters that cannot be confused with the separators of a temp name
    return re.sub(r"[^A-Za-z0-9.]", "_", socket.gethostname() or "host")


def is_temp_name(name: str) -> bool:
    """Whether a file name is one of :func:`atomic_write`'s temporary files."""
    return name.startswith(".") and TEMP_MARK in name


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's live process
    except OSError:
        return True  # cannot tell: keep its file
    return True


def remove_stale_temps(path: str | Path) -> list[Path]:
    """Remove temporary siblings of ``path`` left by a killed process of this host.

    Only files named by :func:`atomic_write` for this very target, on this host,
    whose process no longer exists are removed (a file of a live process, of
    this process or of another host sharing the folder is kept). Best effort:
    returns the files removed.
    """
    path = Path(path)
    pattern = re.compile(re.escape(f".{path.name}{TEMP_MARK}{_host()}-") + r"(\d+)-[0-9a-f]+"
                         + re.escape(path.suffix) + "$")
    removed = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        m = pattern.match(entry.name)
        if m is None or int(m.group(1)) == os.getpid() or _pid_alive(int(m.group(1))):
            continue
        try:
            os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            pass
    return removed


# --- Ctrl-C held back, and what to remove if the process must leave at once ---------------
@contextlib.contextmanager
def interrupts_deferred():
    """Hold back Ctrl-C (SIGINT) in the block; it is delivered as the block ends.

    For the few steps that must not stop halfway: making a temporary file or folder and
    noting its name, moving finished outputs into place, removing a temporary folder.
    Signals reach the main thread only: elsewhere the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is None:  # a handler not set from Python
        yield
        return
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if held:
            signal.raise_signal(signal.SIGINT)  # to the handler that was there


#: temporary files and folders that hold unfinished outputs -> (a folder?, the process id
#: that made them: a forked worker inherits the table, not the files)
_OWN_TEMPS: dict[Path, tuple[bool, int]] = {}


def note_temp(path: str | Path, folder: bool = False) -> None:
    """Note a temporary file (or ``folder``) of this process, for :func:`remove_own_temps`."""
    _OWN_TEMPS[Path(path)] = (folder, os.getpid())


def forget_temp(path: str | Path) -> None:
    """It was renamed into place or removed: no longer this process's to remove."""
    _OWN_TEMPS.pop(Path(path), None)


def remove_own_temps() -> None:
    """Remove this process's temporary files and folders now (best effort).

    For a process that must leave at once (``os._exit`` runs no ``finally`` and no
    ``atexit``): a Ctrl-C while numba compiles, see :mod:`clampband.cli`.
    """
    for path, (folder, pid) in list(_OWN_TEMPS.items()):
        if pid != os.getpid():
            continue
        try:
            if folder:
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        except OSError:
            pass
        _OWN_TEMPS.pop(path, None)


# --- what a path given as an output is ------------------------------------------------------
_SPECIAL_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                  (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"))


def _special(path: Path) -> str | None:
    """What ``path``, or the file a link at ``path`` points to, is when it is neither a
    regular file nor a folder (a device, a named pipe, a socket, a link that cannot be
    followed); None when it is one of those, or when nothing is there yet."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return None  # nothing there, or a dangling link: the file it names is created
    except OSError as exc:
        if path.is_symlink():
            return f"is a link that cannot be followed ({exc.strerror})"
        return None
    for test, kind in _SPECIAL_KINDS:
        if test(mode):
            if path.is_symlink():
                return f"is a link to '{os.path.realpath(path)}', {kind}"
            return f"is {kind}"
    return None


def destination(path: str | Path) -> Path:
    """The file a write of ``path`` replaces: ``path``, or the file a link there points to.

    Writing through the link keeps it (as a shell's ``>`` does); renaming over it would
    put a file in its place. Raises :class:`~clampband.errors.InputError` for a device,
    a named pipe, a socket or a link to one (never replaced by a file).
    """
    path = Path(path)
    why = _special(path)
    if why:
        raise InputError(f"'{path}' {why}, not a regular file")
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _new_temp(path: Path) -> Path:
    """Create an empty temporary file beside ``path`` (mode 0666 less the umask), noted as
    this process's (:func:`note_temp`); call with Ctrl-C held back."""
    prefix = f".{path.name}{TEMP_MARK}{_host()}-{os.getpid()}-"
    for _ in range(100):
        tmp = path.parent / f"{prefix}{secrets.token_hex(4)}{path.suffix}"
        try:
            # the kernel applies the umask to 0o666, as for any new file
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        note_temp(tmp)
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {path}")


def _flush(path: Path) -> None:
    """Make the file's data reach the disk: some file systems (NFS, a quota, btrfs) report
    a full disk only here, and a file renamed into place must be whole."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _named(exc: OSError, path: Path) -> OSError:
    """``exc`` naming ``path`` (the output as given) where it named no file or the hidden
    temporary one: the one line the user reads says which output failed."""
    if exc.errno is None or (exc.filename is not None
                             and not is_temp_name(Path(str(exc.filename)).name)):
        return exc
    return OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path))


def _unlink_temp(tmp: Path) -> None:
    with interrupts_deferred():
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        forget_temp(tmp)


_GROUP: contextvars.ContextVar[OutputGroup | None] = contextvars.ContextVar(
    "clampband_output_group", default=None)


class OutputGroup:
    """The outputs of one command: all put in place at its end, or none of them.

    While the group collects (:meth:`collecting`), :func:`atomic_write` leaves each
    finished file (written and flushed) under its temporary name; :meth:`commit` renames
    them all into place, Ctrl-C held back meanwhile; :meth:`discard` removes them. A
    command whose last output fails (a full disk, Ctrl-C while its figure is drawn) thus
    leaves none of its outputs, and the files they would have replaced as they were.
    """

    def __init__(self):
        self._staged: list[tuple[Path, Path, Path]] = []  # (temporary, target, as given)

    @contextlib.contextmanager
    def collecting(self):
        """:func:`atomic_write` in the block (in this thread) stages its file here."""
        token = _GROUP.set(self)
        try:
            yield self
        finally:
            _GROUP.reset(token)

    def _stage(self, tmp: Path, target: Path, given: Path) -> None:
        for item in [it for it in self._staged if it[1] == target]:
            self._staged.remove(item)  # written twice: the later file wins
            _unlink_temp(item[0])
        self._staged.append((tmp, target, given))

    def commit(self) -> list[Path]:
        """Rename every staged file into place; returns their paths.

        If one rename fails, the files already renamed (this command's) are removed and
        the rest discarded: still none of the outputs.
        """
        placed: list[Path] = []
        with interrupts_deferred():
            try:
                for tmp, target, given in self._staged:
                    try:
                        os.replace(tmp, target)
                    except OSError as exc:
                        raise _named(exc, given) from exc
                    forget_temp(tmp)
                    placed.append(target)
            except BaseException:
                for target in placed:
                    with contextlib.suppress(OSError):
                        target.unlink()
                self.discard()
                raise
            self._staged.clear()
        return placed

    def discard(self) -> None:
        """Remove every staged file (none of them was put in place)."""
        for tmp, _, _ in self._staged:
            _unlink_temp(tmp)
        self._staged.clear()


@contextlib.contextmanager
def writes_in_place():
    """In the block, :func:`atomic_write` puts each file in place at once, also while an
    :class:`OutputGroup` collects: for files that are not outputs of the command (a
    study's cache entries, kept as each case ends, so that an interrupted study resumes;
    a report's files, inside its own temporary folder)."""
    token = _GROUP.set(None)
    try:
        yield
    finally:
        _GROUP.reset(token)


def atomic_write(path: str | Path, write: Callable[[Path], None],
                 follow_links: bool = True) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, flush it, then rename it.

    A crash, an exception or Ctrl-C leaves no partial ``path`` behind and no
    temporary file; one left by a killed process is removed by the next write
    of the same ``path`` (:func:`remove_stale_temps`). A new file gets the mode
    0666 less the umask; a file that is replaced keeps its mode (and, where this
    process may set them, its owner and group). An error of the write names ``path``.

    A link at ``path`` is written through: the file it points to is replaced (created
    for a dangling link) and the link kept; with ``follow_links=False`` the link itself
    is replaced. A device, a named pipe or a socket is refused
    (:class:`~clampband.errors.InputError`). While an :class:`OutputGroup` collects, the
    finished file waits under its temporary name until the group commits.
    """
    path = Path(path)
    target = destination(path) if follow_links else path
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.is_dir() and not target.is_symlink():  # (a link only with follow_links=False)
        raise IsADirectoryError(21, "is a folder, not a file", str(path))
    remove_stale_temps(target)
    try:
        old = os.lstat(target)
    except OSError:
        old = None
    if old is not None and not stat.S_ISREG(old.st_mode):
        old = None  # a link replaced as such (follow_links=False): a new file's mode
    group = _GROUP.get()
    tmp = None
    try:
        with interrupts_deferred():  # made and known here, or not made
            tmp = _new_temp(target)
        mode = stat.S_IMODE((old or os.stat(tmp)).st_mode)
        write(tmp)
        os.chmod(tmp, mode)  # the writer may have recreated the file
        if old is not None and (old.st_uid, old.st_gid) != (os.geteuid(), os.getegid()):
            with contextlib.suppress(OSError):  # only root (or the owner, for its groups)
                os.chown(tmp, old.st_uid, old.st_gid)
        _flush(tmp)
        if group is not None:
            group._stage(tmp, target, path)
            tmp = None  # the group's now
        else:
            os.replace(tmp, target)
    except OSError as exc:
        raise _named(exc, path) from exc
    finally:
        if tmp is not None:
            _unlink_temp(tmp)
    return path


def output_problem(path: str | Path, folder: bool = False) -> str | None:
    """Why the output file (or ``folder``) ``path`` cannot be written; None if it can.

    Checked without creating anything that stays: the path must not be a folder
    (a file) or a file (a folder), nor a device, a named pipe or a socket, or a link
    to one (a link to a file is written through, :func:`atomic_write`); the nearest
    existing ancestor must be a folder, and a file must be creatable there (tried:
    mode bits do not stop root, a read-only mount, an immutable folder or ``/proc``
    do).
    """
    p = Path(path).expanduser()
    if not folder:
        why = _special(p)
        if why:
            return f"{why}, not a regular file"
        if p.is_symlink():  # written through: the file it points to is what is written
            p = Path(os.path.realpath(p))
    if p.is_dir():
        if not folder:
            return "is a folder, not a file"
        where = p
    elif p.exists() or p.is_symlink():
        if folder:
            return "is a file, not a folder"
        where = p.parent
    else:
        where = p if folder else p.parent
    while not where.exists() and where != where.parent:
        where = where.parent
    if not where.is_dir():
        return f"'{where}' is a file, not a folder"
    probe = where / f".clampband-probe{TEMP_MARK}{_host()}-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        return f"cannot create files in '{where}' ({exc.strerror})"
    os.close(fd)
    try:
        probe.unlink()
    except OSError:
        pass
    return None


def to_jsonable(obj):
    """Numpy scalars/arrays to lists, non-finite floats to None (valid JSON)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps(obj) -> str:
    """JSON text of ``obj`` (see :func:`to_jsonable`)."""
    return json.dumps(to_jsonable(obj), allow_nan=False)


def netcdf_bytes(ds):
    """The NetCDF-4 file of the xarray Dataset ``ds`` (h5netcdf), made in memory, or None
    where xarray cannot (before 2023.12 it makes bytes with the scipy engine only).

    HDF5 does not survive a failed write to a disk (a full disk leaves its file open in
    a broken state: tracebacks, then the process dies at exit); in memory it cannot fail
    that way, and the bytes are then written by Python, whose errors are OSErrors.
    """
    try:
        return ds.to_netcdf(engine="h5netcdf")
    except ValueError:
        return None


def write_netcdf(ds, tmp: Path) -> None:
    """Write ``ds`` as NetCDF-4 to ``tmp``: from memory where xarray can (see
    :func:`netcdf_bytes`), else by HDF5 directly (an older xarray: a full disk there may
    still end in HDF5's tracebacks)."""
    data = netcdf_bytes(ds)
    if data is None:
        ds.to_netcdf(tmp, engine="h5netcdf")
    else:
        Path(tmp).write_bytes(data)


def save_dataset(ds, path: str | Path) -> Path:
    """Save an xarray Dataset as NetCDF (``.nc``), CSV (``.csv``) or JSON (``.json``)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".nc":
        return atomic_write(path, lambda tmp: write_netcdf(ds, tmp))
    if suffix == ".csv":
        return atomic_write(path, lambda tmp: ds.to_dataframe().to_csv(tmp))
    if suffix == ".json":
        return atomic_write(path, lambda tmp: tmp.write_text(dumps(ds.to_dict())))
    raise InputError(f"output file '{path}': unknown format '{suffix}' (allowed .nc, .csv, .json)")


def read_toml(path: str | Path, what: str, error: type[Exception]) -> dict:
    """Parse a TOML file, turning a missing or malformed file into one-line ``error``.

    ``what`` names the file's role in the message ("parameter file", ...). Also one
    line: a folder given as the file, an unreadable file, and text that is not UTF-8
    (TOML is UTF-8 whatever the locale; a leading byte-order mark is accepted).
    """
    import tomllib

    try:
        path = Path(path)
    except TypeError:
        raise error(f"{what} {path!r}: expected a file path") from None
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{what} '{path}' does not exist") from None
    except IsADirectoryError:
        raise error(f"{what} '{path}' is a folder, not a file") from None
    except PermissionError:
        raise error(f"{what} '{path}' cannot be read: permission denied") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the name
        reason = getattr(exc, "strerror", None) or str(exc)
        raise error(f"{what} '{path}' cannot be read: {reason}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} '{path}' is not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
                    f"offset {exc.start}); save it as UTF-8") from None
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except ValueError as exc:  # TOMLDecodeError, or an integer too long to convert
        detail = " ".join(str(exc).split())
        raise error(f"{what} '{path}' is not valid TOML: {detail}") from None
