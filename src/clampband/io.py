"""Writing result files whole or not at all, and JSON that stays JSON."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it.

    A crash or an exception leaves no partial ``path`` behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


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
    raise ValueError(f"output file '{path}': unknown format '{suffix}' (allowed .nc, .csv, .json)")


def read_toml(path: str | Path, what: str, error: type[Exception]) -> dict:
    """Parse a TOML file, turning a missing or malformed file into one-line ``error``.

    ``what`` names the file's role in the message ("parameter file", ...).
    """
    import tomllib

    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise error(f"{what} '{path}' does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} '{path}' is not valid TOML: {exc}") from None
