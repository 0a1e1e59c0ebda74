"""Base-motion specifications of a sine vibration test, and unit conversions.

A launch vehicle's sine environment is a table of frequency bands, each at a
constant base **acceleration** (g or m/s^2, 0-peak) or a constant base
**displacement** (mm or m, 0-peak), e.g. 10 mm from 5 to 10 Hz, then 0.8 g
to 100 Hz. :class:`SineSpec` holds such a table in SI units and gives the
displacement amplitude ``Z(f)`` that drives Eq. (22), ``z_H = Z sin(w t)``,
whose base acceleration amplitude is ``Z w^2``.

A band may also ramp as a power law, ``level(f) = level (f / f_lo)^slope``
(``slope`` in ``d ln level / d ln f``; 6 dB/oct is slope 1). Specs read
from TOML always have ``slope = 0``; ramps are used for notched inputs
(:mod:`clampband.sine.notching`), which interpolate a notch depth
log-log between grid frequencies.

TOML format (``[[band]]`` tables, ascending, contiguous, non-overlapping)::

    name = "illustrative"
    description = "ILLUSTRATIVE levels, not any launcher's official spec"
    [[band]]
    f_lo_hz = 5.0
    f_hi_hz = 10.0
    level = 10.0
    unit = "mm"        # "mm", "m", "g" or "m/s^2"
    [[band]]
    f_lo_hz = 10.0
    f_hi_hz = 100.0
    level = 0.8
    unit = "g"
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..validation import is_number

G0_M_S2 = 9.80665
"""Standard gravity (m/s^2); ``1 g`` of every level and output in this package."""

ACCELERATION_UNITS = {"g": G0_M_S2, "m/s^2": 1.0, "m/s2": 1.0}
DISPLACEMENT_UNITS = {"mm": 1e-3, "m": 1.0}
UNITS = (*ACCELERATION_UNITS, *DISPLACEMENT_UNITS)

#: relative tolerance on band edges meeting (f_hi of one band == f_lo of the next)
EDGE_RTOL = 1e-9


class SpecError(InputError):
    """A bad sine specification (one-line message naming the band)."""


# --- unit conversions -----------------------------------------------------------

def g_to_m_s2(a_g):
    """Acceleration in g to m/s^2 (``g = 9.80665 m/s^2``)."""
    return np.asarray(a_g, float) * G0_M_S2 if np.ndim(a_g) else float(a_g) * G0_M_S2


def m_s2_to_g(a_m_s2):
    """Acceleration in m/s^2 to g."""
    return np.asarray(a_m_s2, float) / G0_M_S2 if np.ndim(a_m_s2) else float(a_m_s2) / G0_M_S2


def mm_to_m(d_mm):
    """Displacement in mm to m."""
    return np.asarray(d_mm, float) * 1e-3 if np.ndim(d_mm) else float(d_mm) * 1e-3


def m_to_mm(d_m):
    """Displacement in m to mm."""
    return np.asarray(d_m, float) * 1e3 if np.ndim(d_m) else float(d_m) * 1e3


def displacement_to_acceleration(displacement_m, frequency_hz):
    """Acceleration amplitude ``Z w^2`` (m/s^2) of a sine of displacement amplitude ``Z`` (m)."""
    w = 2.0 * np.pi * np.asarray(frequency_hz, float)
    return np.asarray(displacement_m, float) * w * w


def acceleration_to_displacement(acceleration_m_s2, frequency_hz):
    """Displacement amplitude ``A / w^2`` (m) of a sine of acceleration amplitude ``A`` (m/s^2)."""
    w = 2.0 * np.pi * np.asarray(frequency_hz, float)
    return np.asarray(acceleration_m_s2, float) / (w * w)


def crossover_frequency_hz(displacement_m: float, acceleration_m_s2: float) -> float:
    """Frequency where a displacement level and an acceleration level are equal (Hz)."""
    return math.sqrt(acceleration_m_s2 / displacement_m) / (2.0 * math.pi)


def to_si(level: float, unit: str) -> tuple[float, bool]:
    """``(value in SI, is_acceleration)`` of a level in ``g``, ``m/s^2``, ``mm`` or ``m``."""
    if unit in ACCELERATION_UNITS:
        return float(level) * ACCELERATION_UNITS[unit], True
    if unit in DISPLACEMENT_UNITS:
        return float(level) * DISPLACEMENT_UNITS[unit], False
    raise SpecError(f"unit '{unit}' is not known; allowed: {', '.join(UNITS)}")


# --- the specification ----------------------------------------------------------

@dataclass(frozen=True)
class Band:
    """One frequency band of a sine specification (SI).

    Attributes
    ----------
    f_lo_hz, f_hi_hz : band edges (Hz), ``0 < f_lo_hz < f_hi_hz``
    level_si : level at ``f_lo_hz``: acceleration (m/s^2, 0-peak) when
        ``is_acceleration``, else displacement (m, 0-peak)
    is_acceleration : constant-acceleration (True) or constant-displacement band
    slope : power-law exponent of the level inside the band, ``d ln level / d ln f``
        (0: constant level)
    """

    f_lo_hz: float
    f_hi_hz: float
    level_si: float
    is_acceleration: bool
    slope: float = 0.0

    def level_at(self, frequency_hz):
        """The band's level (SI) at ``frequency_hz``."""
        f = np.asarray(frequency_hz, float)
        return self.level_si * (f / self.f_lo_hz) ** self.slope

    def describe(self) -> str:
        """A short text, e.g. ``5-10 Hz: 10 mm``."""
        if self.is_acceleration:
            lv = f"{m_s2_to_g(self.level_si):.4g} g"
        else:
            lv = f"{m_to_mm(self.level_si):.4g} mm"
        ramp = f" x (f/{self.f_lo_hz:g} Hz)^{self.slope:.3g}" if self.slope else ""
        return f"{self.f_lo_hz:g}-{self.f_hi_hz:g} Hz: {lv}{ramp}"


def _band_name(i: int) -> str:
    return f"band {i + 1}"


@dataclass(frozen=True)
class SineSpec:
    """A sine base-motion specification: contiguous frequency bands (SI).

    Build it with :meth:`from_bands` (levels in any supported unit),
    :func:`load_spec` (TOML) or :func:`paper_spec`; the constructor validates.

    Examples
    --------
    >>> s = SineSpec.from_bands([(5, 10, 10.0, "mm"), (10, 100, 0.8, "g")])
    >>> round(float(s.acceleration_g(50.0)), 6)
    0.8
    >>> round(float(s.displacement_m(5.0)) * 1e3, 6)
    10.0
    """

    bands: tuple[Band, ...]
    name: str = "spec"
    description: str = ""
    extra: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        validate_bands(self.bands)

    # --- construction -------------------------------------------------------
    @classmethod
    def from_bands(cls, rows, name: str = "spec", description: str = "") -> SineSpec:
        """From rows ``(f_lo_hz, f_hi_hz, level, unit)`` (unit ``g``, ``m/s^2``, ``mm``, ``m``)."""
        if isinstance(rows, str | bytes | dict) or not hasattr(rows, "__iter__"):
            raise SpecError(f"sine spec bands = {rows!r}: expected rows (f_lo_hz, f_hi_hz, "
                            f"level, unit)")
        bands = []
        for i, row in enumerate(rows):
            if isinstance(row, str | bytes | dict) or not hasattr(row, "__len__") \
                    or len(row) != 4:
                raise SpecError(f"{_band_name(i)}: expected (f_lo_hz, f_hi_hz, level, unit), "
                                f"got {row!r}")
            f_lo, f_hi, level, unit = row
            bands.append(_make_band(i, f_lo, f_hi, level, unit))
        return cls(tuple(bands), name=name, description=description)

    # --- levels ---------------------------------------------------------------
    @property
    def f_min_hz(self) -> float:
        """Lowest frequency of the spec (Hz)."""
        return self.bands[0].f_lo_hz

    @property
    def f_max_hz(self) -> float:
        """Highest frequency of the spec (Hz)."""
        return self.bands[-1].f_hi_hz

    def band_index(self, frequency_hz) -> np.ndarray:
        """Index of the band of each frequency (the first band whose ``f_hi >= f``).

        Frequencies outside the spec take the edge bands (as the compiled
        excitation does); callers that must not extrapolate check the range.
        """
        f = np.asarray(frequency_hz, float)
        hi = np.array([b.f_hi_hz for b in self.bands])
        return np.minimum(np.searchsorted(hi, f, side="left"), len(self.bands) - 1)

    def _levels(self, frequency_hz):
        f = np.atleast_1d(np.asarray(frequency_hz, float))
        idx = self.band_index(f)
        lo = np.array([b.f_lo_hz for b in self.bands])[idx]
        lv = np.array([b.level_si for b in self.bands])[idx]
        sl = np.array([b.slope for b in self.bands])[idx]
        acc = np.array([b.is_acceleration for b in self.bands])[idx]
        return f, lv * (f / lo) ** sl, acc

    def displacement_m(self, frequency_hz):
        """Base displacement amplitude ``Z(f)`` (m, 0-peak)."""
        f, lv, acc = self._levels(frequency_hz)
        out = np.where(acc, acceleration_to_displacement(lv, f), lv)
        return out if np.ndim(frequency_hz) else float(out[0])

    def acceleration_m_s2(self, frequency_hz):
        """Base acceleration amplitude ``Z(f) w^2`` (m/s^2, 0-peak)."""
        f, lv, acc = self._levels(frequency_hz)
        out = np.where(acc, lv, displacement_to_acceleration(lv, f))
        return out if np.ndim(frequency_hz) else float(out[0])

    def acceleration_g(self, frequency_hz):
        """Base acceleration amplitude (g, 0-peak)."""
        return m_s2_to_g(self.acceleration_m_s2(frequency_hz))

    def max_displacement_m(self, f_lo_hz: float | None = None,
                           f_hi_hz: float | None = None) -> float:
        """Largest displacement amplitude over ``[f_lo_hz, f_hi_hz]`` (default: the spec's range).

        Each band's displacement is a power law in ``f``, so its extremes are at band edges.
        """
        lo = self.f_min_hz if f_lo_hz is None else f_lo_hz
        hi = self.f_max_hz if f_hi_hz is None else f_hi_hz
        pts = [lo, hi] + [e for b in self.bands for e in (b.f_lo_hz, b.f_hi_hz) if lo <= e <= hi]
        # evaluate just inside each edge on both sides (bands may be discontinuous)
        fs = np.array(pts)
        fs = np.concatenate([fs, fs * (1 + 1e-12), fs * (1 - 1e-12)])
        fs = fs[(fs >= lo * (1 - 1e-12)) & (fs <= hi * (1 + 1e-12))]
        return float(np.max(self.displacement_m(fs)))

    def discontinuities(self, rtol: float = 1e-3) -> list[tuple[float, float]]:
        """Band edges where the displacement level jumps by more than ``rtol``: ``(f_hz, jump)``.

        In the swept simulation a level step is a step of the base displacement,
        which rings the payload mode (put band edges at the crossover frequency).
        """
        out = []
        for a, b in zip(self.bands, self.bands[1:]):
            f = b.f_lo_hz
            za = float(a.level_at(f)) / ((2 * math.pi * f) ** 2 if a.is_acceleration else 1.0)
            zb = float(b.level_si) / ((2 * math.pi * f) ** 2 if b.is_acceleration else 1.0)
            jump = zb / za - 1.0
            if abs(jump) > rtol:
                out.append((f, jump))
        return out

    def scaled(self, factor: float, name: str | None = None) -> SineSpec:
        """The spec with every level multiplied by ``factor > 0``."""
        if not is_number(factor) or not (factor > 0 and math.isfinite(factor)):
            raise SpecError(f"scale factor {factor!r} must be a number > 0 and finite")
        factor = float(factor)
        bands = tuple(Band(b.f_lo_hz, b.f_hi_hz, b.level_si * factor, b.is_acceleration,
                           b.slope) for b in self.bands)
        return SineSpec(bands, name=name or f"{self.name} x {factor:g}",
                        description=self.description)

    # --- the compiled excitation ------------------------------------------------
    def band_table(self) -> np.ndarray:
        """The tail of the ``EXC_SPEC_SWEEP`` descriptor: ``n, f_lo[n], f_hi[n], level[n],
        slope[n], is_accel[n]``."""
        n = len(self.bands)
        arr = np.empty(1 + 5 * n)
        arr[0] = n
        arr[1:1 + n] = [b.f_lo_hz for b in self.bands]
        arr[1 + n:1 + 2 * n] = [b.f_hi_hz for b in self.bands]
        arr[1 + 2 * n:1 + 3 * n] = [b.level_si for b in self.bands]
        arr[1 + 3 * n:1 + 4 * n] = [b.slope for b in self.bands]
        arr[1 + 4 * n:1 + 5 * n] = [1.0 if b.is_acceleration else 0.0 for b in self.bands]
        return arr

    # --- export ---------------------------------------------------------------
    def to_json(self) -> dict:
        """Bands in engineering units (g or mm), for ``--json`` and reports."""
        rows = []
        for b in self.bands:
            row = {"f_lo_hz": b.f_lo_hz, "f_hi_hz": b.f_hi_hz}
            if b.is_acceleration:
                row.update(level=m_s2_to_g(b.level_si), unit="g")
            else:
                row.update(level=m_to_mm(b.level_si), unit="mm")
            if b.slope:
                row["slope"] = b.slope
            rows.append(row)
        return {"name": self.name, "description": self.description, "bands": rows}

    def to_toml(self) -> str:
        """TOML text readable by :func:`load_spec` (constant bands only)."""
        if any(b.slope for b in self.bands):
            raise SpecError("a spec with ramped bands (a notched input) has no TOML form; "
                            "export it as a table instead")
        lines = [f"name = {_q(self.name)}", f"description = {_q(self.description)}", ""]
        for row in self.to_json()["bands"]:
            lines += ["[[band]]", f"f_lo_hz = {row['f_lo_hz']!r}", f"f_hi_hz = {row['f_hi_hz']!r}",
                      f"level = {row['level']!r}", f"unit = {_q(row['unit'])}", ""]
        return "\n".join(lines)

    def describe(self) -> str:
        """One line per band."""
        return "\n".join(b.describe() for b in self.bands)


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _shown(value) -> str:
    """A value as the user wrote it (a TOML boolean as ``true``), cut to one short line."""
    if isinstance(value, bool):
        return str(value).lower()
    try:
        text = " ".join(repr(value).split())
    except ValueError:  # an int too long to print
        return "<a very long integer>"
    return text if len(text) <= 60 else text[:57] + "..."


def _number(i: int, key: str, value) -> float:
    if not is_number(value):
        raise SpecError(f"{_band_name(i)}: {key} = {_shown(value)} is not a number")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        v = math.inf
    if not math.isfinite(v):
        raise SpecError(f"{_band_name(i)}: {key} = {v} must be finite")
    return v


def _make_band(i, f_lo, f_hi, level, unit) -> Band:
    f_lo = _number(i, "f_lo_hz", f_lo)
    f_hi = _number(i, "f_hi_hz", f_hi)
    level = _number(i, "level", level)
    if not isinstance(unit, str):
        raise SpecError(f"{_band_name(i)}: unit = {_shown(unit)} is not a string; allowed: "
                        f"{', '.join(UNITS)}")
    where = f"{_band_name(i)} ({f_lo:g}-{f_hi:g} Hz)"
    if unit not in UNITS:
        raise SpecError(f"{where}: unit {_key(unit)} is not known; allowed: {', '.join(UNITS)}")
    # the level is checked in the user's unit, so the message shows what was written
    if not level > 0:
        raise SpecError(f"{where}: level {level:g} {unit} must be > 0")
    value, is_acc = to_si(level, unit)
    if not math.isfinite(value):
        raise SpecError(f"{where}: level {level:g} {unit} is too large")
    return Band(f_lo, f_hi, value, is_acc)


def validate_bands(bands) -> None:
    """Refuse an empty, unsorted, overlapping, gapped or non-positive band table (one line)."""
    if len(bands) == 0:
        raise SpecError("sine spec has no bands")
    for i, b in enumerate(bands):
        where = f"{_band_name(i)} ({b.f_lo_hz:g}-{b.f_hi_hz:g} Hz)"
        for key in ("f_lo_hz", "f_hi_hz", "level_si", "slope"):
            v = getattr(b, key)
            if not math.isfinite(v):
                raise SpecError(f"{where}: {key} = {v} must be finite")
        if not b.f_lo_hz > 0:
            raise SpecError(f"{where}: f_lo_hz must be > 0 Hz")
        if not b.f_hi_hz > b.f_lo_hz:
            raise SpecError(f"{where}: f_hi_hz must be > f_lo_hz")
        if not b.level_si > 0:
            si = "m/s^2" if b.is_acceleration else "m"
            raise SpecError(f"{where}: level {b.level_si:g} {si} must be > 0")
        if i:
            prev = bands[i - 1]
            tol = EDGE_RTOL * b.f_lo_hz
            if b.f_lo_hz < prev.f_lo_hz:
                raise SpecError(f"{where}: bands are not sorted (starts below "
                                f"{_band_name(i - 1)} at {prev.f_lo_hz:g} Hz)")
            if b.f_lo_hz < prev.f_hi_hz - tol:
                raise SpecError(f"{where}: overlaps {_band_name(i - 1)} "
                                f"({prev.f_lo_hz:g}-{prev.f_hi_hz:g} Hz)")
            if b.f_lo_hz > prev.f_hi_hz + tol:
                raise SpecError(f"{where}: gap after {_band_name(i - 1)} (ends at "
                                f"{prev.f_hi_hz:g} Hz); bands must be contiguous")


def paper_spec(displacement_m: float = 1e-3, f_lo_hz: float = 20.0,
               f_hi_hz: float = 600.0) -> SineSpec:
    """The paper's input (Sec. 5.1): constant base displacement, 1 mm, at every frequency."""
    return SineSpec((Band(float(f_lo_hz), float(f_hi_hz), float(displacement_m), False),),
                    name="paper-1mm",
                    description=f"Sec. 5.1: constant base displacement "
                                f"{displacement_m * 1e3:g} mm (0-peak)")


def load_spec(path: str | Path) -> SineSpec:
    """Read a :class:`SineSpec` from TOML (``[[band]]`` tables; see the module docstring)."""
    from ..io import read_toml

    path = Path(path)
    data = read_toml(path, "sine spec file", SpecError)
    return spec_from_mapping(data, default_name=path.stem, source=str(path))


def _key(key) -> str:
    """A key or unit for a message, quoted (odd characters escaped, long ones cut)."""
    return f"'{key}'" if isinstance(key, str) and key.isprintable() and len(key) <= 40 \
        else _shown(key)


#: top-level keys of a sine spec TOML file
SPEC_KEYS = ("name", "description", "band")


def spec_from_mapping(data: dict, default_name: str = "spec", source: str = "spec") -> SineSpec:
    """A :class:`SineSpec` from the parsed TOML mapping.

    Top-level keys other than ``name``, ``description`` and ``[[band]]`` are refused
    (with the closest allowed key), as are a ``name`` or ``description`` that is not text.
    """
    if not isinstance(data, dict):
        raise SpecError(f"{source}: expected a table of name, description and [[band]]")
    for key in data:
        if key not in SPEC_KEYS:
            close = difflib.get_close_matches(str(key), SPEC_KEYS, n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise SpecError(f"{source}: unknown key {_key(key)}{hint} (allowed: name, "
                            f"description, [[band]])")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise SpecError(f"{source}: {key} = {_shown(data[key])} is not a string")
    rows = data.get("band")
    if not isinstance(rows, list) or not rows:
        raise SpecError(f"{source}: no [[band]] tables (each with f_lo_hz, f_hi_hz, level, "
                        f"unit)")
    allowed = ("f_lo_hz", "f_hi_hz", "level", "unit")
    bands = []
    for i, row in enumerate(rows):
        if not isinstance(row, dict):
            raise SpecError(f"{source}: {_band_name(i)} is not a table")
        missing = [k for k in ("f_lo_hz", "f_hi_hz", "level", "unit") if k not in row]
        if missing:
            raise SpecError(f"{source}: {_band_name(i)}: missing {', '.join(missing)}")
        unknown = [k for k in row if k not in allowed]
        if unknown:
            raise SpecError(f"{source}: {_band_name(i)}: unknown key {_key(unknown[0])} (allowed: "
                            f"{', '.join(sorted(allowed))})")
        try:
            bands.append(_make_band(i, row["f_lo_hz"], row["f_hi_hz"], row["level"],
                                    row["unit"]))
        except SpecError as exc:
            raise SpecError(f"{source}: {exc}") from None
    try:
        return SineSpec(tuple(bands), name=data.get("name", default_name),
                        description=data.get("description", ""))
    except SpecError as exc:
        raise SpecError(f"{source}: {exc}") from None
