"""Test-data FRFs as NetCDF-4 (h5netcdf): clampband's own layout, and the stepped-sine
results of ``clampband sine --out``.

The layout (attribute ``clampband_testdata = 1``) holds the FRFs as contiguous ragged
arrays (the CF convention): the points of every FRF one after the other along
``point``, and per FRF along ``record``:

- ``frequency_hz(point)`` (Hz), ``real(point)``, ``imag(point)`` (NaN without phase),
  ``magnitude(point)``;
- ``point_count(record)`` (the points of each FRF, in order; ``sample_dimension =
  "point"``), ``level_g(record)`` (g; NaN for a sweep at constant displacement),
  ``displacement_m(record)`` (m; NaN for a sweep at constant acceleration; files
  without it are all at constant acceleration), ``direction(record)``,
  ``channel(record)``, ``kind(record)``, ``has_phase(record)`` (0 or 1),
  ``source(record)``.

A ``clampband sine --out`` file gives the payload transmissibility magnitude
``payload_fundamental_g / input_g`` of its stepped-sine response (per direction), one
FRF per input level (a constant-acceleration band is one FRF; each point of a
constant-displacement band has a level of its own), channel ``payload``, no phase.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import atomic_write
from ..io import write_netcdf as _write_dataset
from ._files import check_file, output_frfs
from .measured import (
    MeasuredFRF,
    check_direction,
    given_input,
    merged_direction,
    merged_input,
    show,
)

#: the attribute that marks the layout, and its version
MARK = "clampband_testdata"
VERSION = 1
SINE_CHANNEL = "payload"
_RECORD_VARS = ("point_count", "level_g", "direction", "channel", "kind", "has_phase")
_POINT_VARS = ("frequency_hz", "real", "imag", "magnitude")


def _dataset(frfs: list[MeasuredFRF]):
    import xarray as xr

    f = np.concatenate([fr.frequency_hz for fr in frfs])
    nan = [np.full(fr.frequency_hz.size, np.nan) for fr in frfs]
    re = np.concatenate([fr.response.real if fr.has_phase else n for fr, n in zip(frfs, nan)])
    im = np.concatenate([fr.response.imag if fr.has_phase else n for fr, n in zip(frfs, nan)])
    mag = np.concatenate([fr.magnitude for fr in frfs])
    unit = {fr.units for fr in frfs}
    unit = unit.pop() if len(unit) == 1 else "1 (transmissibility) or 1/kg (accelerance)"

    def rec(values, dtype=None, **attrs):
        return ("record", np.array(values, dtype=dtype), attrs)

    data = {
        "frequency_hz": ("point", f, {"units": "Hz"}),
        "real": ("point", re, {"units": unit, "long_name": "real part of H (NaN: no phase)"}),
        "imag": ("point", im, {"units": unit,
                               "long_name": "imaginary part of H, e^{+i w t} (NaN: no phase)"}),
        "magnitude": ("point", mag, {"units": unit, "long_name": "|H|"}),
        "point_count": rec([fr.frequency_hz.size for fr in frfs], np.int64,
                           sample_dimension="point",
                           long_name="points of each FRF, one FRF after the other"),
        "level_g": rec([np.nan if fr.level_g is None else fr.level_g for fr in frfs], float,
                       units="g", long_name="base acceleration amplitude, 0-peak (NaN: a "
                                            "sweep at constant displacement)"),
        "displacement_m": rec([np.nan if fr.displacement_m is None else fr.displacement_m
                               for fr in frfs], float, units="m",
                              long_name="base displacement amplitude, 0-peak (NaN: a sweep "
                                        "at constant acceleration)"),
        "direction": rec([fr.direction for fr in frfs], str, long_name="sweep direction"),
        "channel": rec([fr.channel for fr in frfs], str, long_name="response channel"),
        "kind": rec([fr.kind for fr in frfs], str,
                    long_name="transmissibility (1) or accelerance (1/kg)"),
        "has_phase": rec([int(fr.has_phase) for fr in frfs], np.int8,
                         long_name="1: complex H, 0: magnitude only"),
        "source": rec([fr.source for fr in frfs], str, long_name="where the FRF came from"),
    }
    attrs = {MARK: VERSION,
             "description": "clampband test data: FRFs H = payload / base acceleration "
                            "(or acceleration / force), as contiguous ragged arrays along "
                            "point, one FRF per record"}
    return xr.Dataset(data, attrs=attrs)


def write_netcdf(path, frfs) -> Path:
    """Write FRFs in clampband's NetCDF layout (:mod:`clampband.testdata.netcdf_io`).

    Exact to float64. Written whole or not at all
    (:func:`clampband.io.atomic_write`).

    Parameters
    ----------
    path : str or path-like
        The ``.nc`` file; its folder must exist.
    frfs : iterable of MeasuredFRF

    Returns
    -------
    pathlib.Path
    """
    path, frfs = output_frfs(path, frfs, "write_netcdf")
    ds = _dataset(frfs)
    return atomic_write(path, lambda tmp: _write_dataset(ds, tmp))


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _own_layout(ds, path: Path, level_g, displacement_m, direction) -> list[MeasuredFRF]:
    missing = [v for v in _RECORD_VARS + _POINT_VARS if v not in ds.variables]
    if missing:
        raise InputError(f"{path}: a clampband test-data file without the variable(s) "
                         f"{', '.join(missing)}")
    counts = np.asarray(ds["point_count"].values, dtype=np.int64)
    n = int(ds["frequency_hz"].size)
    if np.any(counts < 1) or int(counts.sum()) != n:
        raise InputError(f"{path}: point_count sums to {int(counts.sum())} for {n} points")
    ends = np.cumsum(counts)
    f, re, im = (np.asarray(ds[v].values, float) for v in ("frequency_hz", "real", "imag"))
    mag = np.asarray(ds["magnitude"].values, float)
    levels = np.asarray(ds["level_g"].values, float)
    disps = np.asarray(ds["displacement_m"].values, float) if "displacement_m" in ds.variables \
        else np.full(levels.shape, np.nan)
    if disps.shape != levels.shape:
        raise InputError(f"{path}: displacement_m has {disps.size} values for "
                         f"{levels.size} records")
    out = []
    for i, (start, end) in enumerate(zip(ends - counts, ends)):
        where = f"{path} record {i + 1}"
        has_phase = bool(int(ds["has_phase"].values[i]))
        part = slice(int(start), int(end))
        h = re[part] + 1j * im[part] if has_phase else mag[part]
        level, disp = merged_input(_finite_or_none(levels[i]), _finite_or_none(disps[i]),
                                   level_g, displacement_m, where)
        sweep = merged_direction(str(ds["direction"].values[i]), direction, where)
        out.append(MeasuredFRF(f[part], h, level, sweep, str(ds["channel"].values[i]),
                               has_phase=has_phase, kind=str(ds["kind"].values[i]),
                               source=where, displacement_m=disp))
    return out


def _level_groups(levels: np.ndarray) -> list[np.ndarray]:
    """Indices of the points of each input level (equal to 9 digits), in order."""
    keys = [f"{v:.9g}" for v in levels]
    out: dict[str, list[int]] = {}
    for i, k in enumerate(keys):
        out.setdefault(k, []).append(i)
    return [np.array(v) for v in out.values()]


def _sine_result(ds, path: Path, level_g, displacement_m, direction) -> list[MeasuredFRF]:
    """The payload transmissibility magnitudes of a ``clampband sine --out`` file."""
    pf, inp = ds["payload_fundamental_g"], ds["input_g"]
    freq = np.asarray(ds["frequency"].values, float)
    if "direction" in pf.dims:
        dirs = [str(d) for d in ds["direction"].values]
    else:
        dirs = [str(ds.attrs.get("direction", "unknown"))]
    out = []
    for k, d in enumerate(dirs):
        sel = {"direction": k} if "direction" in pf.dims else {}
        p = np.asarray(pf.isel(sel).transpose("frequency").values, float)
        a = np.asarray(inp.isel(sel).transpose("frequency").values, float)
        ok = np.flatnonzero(np.isfinite(p) & np.isfinite(a) & (a > 0) & (p >= 0))
        own_dir = check_direction(d, str(path))
        for idx in _level_groups(a[ok]):
            pts = ok[idx]
            level = float(a[pts[0]])
            where = f"{path} stepped sine {d}, {level:.6g} g"
            level, _ = merged_input(level, None, level_g, displacement_m, where)
            sweep = merged_direction(own_dir, direction, where)
            out.append(MeasuredFRF(freq[pts], p[pts] / a[pts], level, sweep, SINE_CHANNEL,
                                   has_phase=False, source=where))
    if not out:
        raise InputError(f"{path}: a clampband sine result without a converged point")
    return out


def read_netcdf(path, level_g: float | None = None, direction: str | None = None, *,
                displacement_m: float | None = None) -> list[MeasuredFRF]:
    """The FRFs of a NetCDF file: clampband's test-data layout (attribute
    ``clampband_testdata = 1``) or a ``clampband sine --out`` result.

    Parameters
    ----------
    path : str or path-like
    level_g, direction : float, str or None
        Must agree with the levels and directions the file holds (a file of
        ``direction = "unknown"`` takes the one given).
    displacement_m : float or None
        Must agree with the displacements the file holds (a record at constant
        acceleration is refused with it); not with ``level_g``.

    Returns
    -------
    list of MeasuredFRF
        ``source`` is ``"<path> record N"`` (the layout) or ``"<path> stepped sine
        <direction>, <level> g"``.

    Raises
    ------
    clampband.errors.InputError
        One line: no such file, not NetCDF-4, another NetCDF file, or a broken layout.
    """
    import xarray as xr

    path = Path(path)
    check_file(path)
    given_level, given_disp, given_dir = given_input(level_g, displacement_m, direction,
                                                     str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds.load()
    except Exception as exc:  # h5py/h5netcdf raise OSError, ValueError, KeyError, ...
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"{path} cannot be read as NetCDF-4: {detail}") from None
    if MARK in ds.attrs:
        if show(ds.attrs[MARK]) != repr(VERSION):
            raise InputError(f"{path}: clampband test-data layout {show(ds.attrs[MARK])}, "
                             f"this clampband reads {VERSION}")
        return _own_layout(ds, path, given_level, given_disp, given_dir)
    if {"payload_fundamental_g", "input_g"} <= set(ds.variables) \
            and "frequency" in ds["payload_fundamental_g"].dims:
        return _sine_result(ds, path, given_level, given_disp, given_dir)
    raise InputError(f"{path} is not a test-data NetCDF file: clampband reads its own "
                     f"(attribute {MARK} = {VERSION}, written by write_netcdf) and the "
                     "results of 'clampband sine --out'")
