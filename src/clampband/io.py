"""Writing result files whole or not at all, and JSON that stays JSON."""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import socket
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


def _new_temp(path: Path) -> Path:
    """Create an empty temporary file beside ``path`` (mode 0666 less the umask)."""
    prefix = f".{path.name}{TEMP_MARK}{_host()}-{os.getpid()}-"
    for _ in range(100):
        tmp = path.parent / f"{prefix}{secrets.token_hex(4)}{path.suffix}"
        try:
            # the kernel applies the umask to 0o666, as for any new file
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {path}")


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it.

    A crash, an exception or Ctrl-C leaves no partial ``path`` behind and no
    temporary file; one left by a killed process is removed by the next write
    of the same ``path`` (:func:`remove_stale_temps`). A new file gets the mode
    0666 less the umask; a file that is replaced keeps its mode.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_dir():
        raise IsADirectoryError(21, "is a folder, not a file", str(path))
    remove_stale_temps(path)
    try:
        mode = os.stat(path).st_mode & 0o7777  # an overwritten file keeps its mode
    except OSError:
        mode = None
    tmp = _new_temp(path)
    try:
        if mode is None:
            mode = os.stat(tmp).st_mode & 0o7777
        write(tmp)
        os.chmod(tmp, mode)  # the writer may have recreated the file
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def output_problem(path: str | Path, folder: bool = False) -> str | None:
    """Why the output file (or ``folder``) ``path`` cannot be written; None if it can.

    Checked without creating anything that stays: the path must not be a folder
    (a file) or a file (a folder), the nearest existing ancestor must be a
    folder, and a file must be creatable there (tried: mode bits do not stop
    root, a read-only mount, an immutable folder or ``/proc`` do).
    """
    p = Path(path).expanduser()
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


def save_dataset(ds, path: str | Path) -> Path:
    """Save an xarray Dataset as NetCDF (``.nc``), CSV (``.csv``) or JSON (``.json``)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".nc":
        return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))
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
