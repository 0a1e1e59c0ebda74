"""Test-data FRFs as CSV: one row per frequency, one FRF per (channel, level, direction).

A header row of column names (any case) comes first; ``#`` comment lines and blank
lines are skipped anywhere. Columns (comma-separated):

- ``frequency_hz`` (required);
- the response: ``real`` and ``imag``, or ``magnitude`` with an optional ``phase_deg``
  (degrees, ``e^{+i w t}``; an empty cell: no phase on that row);
- optional ``level_g`` or ``level_m_s2`` (base acceleration amplitude, 0-peak),
  ``displacement_m`` (base displacement amplitude, 0-peak, m: a sweep at constant
  displacement; a row gives a level or a displacement, not both), ``direction``
  (``up``, ``down``, ``unknown``), ``channel`` (default ``response``), ``kind``
  (``transmissibility``, the default, or ``accelerance``).

Rows are grouped into one :class:`~clampband.testdata.measured.MeasuredFRF` per
(channel, level or displacement, direction, kind), in the order the groups first appear.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import atomic_write
from ._files import check_file, output_frfs
from .measured import G0_M_S2, KINDS, MeasuredFRF, given_input, merged_direction, merged_input

COLUMNS = ("frequency_hz", "real", "imag", "magnitude", "phase_deg", "level_g", "level_m_s2",
           "displacement_m", "direction", "channel", "kind")
#: the channel of rows without one
DEFAULT_CHANNEL = "response"


def _header(row: list[str], where: str) -> dict[str, int]:
    names = [c.strip().lower() for c in row]
    cols: dict[str, int] = {}
    for i, name in enumerate(names):
        if name not in COLUMNS:
            hint = " (columns are separated by commas)" if any(c in name for c in ";\t") \
                else ""
            raise InputError(f"{where}: unknown column '{row[i].strip()}'{hint} (columns: "
                             f"{', '.join(COLUMNS)})")
        if name in cols:
            raise InputError(f"{where}: column '{name}' appears twice")
        cols[name] = i
    if "frequency_hz" not in cols:
        raise InputError(f"{where}: missing column 'frequency_hz' (the header row names "
                         f"the columns: {', '.join(COLUMNS)})")
    polar, cartesian = "magnitude" in cols, "real" in cols or "imag" in cols
    if polar and cartesian:
        raise InputError(f"{where}: give the response as real,imag or as "
                         "magnitude[,phase_deg], not both")
    if cartesian and not ("real" in cols and "imag" in cols):
        missing = "imag" if "real" in cols else "real"
        raise InputError(f"{where}: missing column '{missing}' (real and imag go together)")
    if not polar and not cartesian:
        raise InputError(f"{where}: missing the response columns: real,imag or "
                         "magnitude[,phase_deg]")
    if "phase_deg" in cols and not polar:
        raise InputError(f"{where}: column 'phase_deg' without 'magnitude'")
    if "level_g" in cols and "level_m_s2" in cols:
        raise InputError(f"{where}: give level_g or level_m_s2, not both")
    return cols


class _Row:
    """The cells of one data row, by column name."""

    def __init__(self, cells: list[str], cols: dict[str, int], where: str):
        if len(cells) > len(cols):
            raise InputError(f"{where}: {len(cells)} cells for {len(cols)} columns")
        self.cells = {name: cells[i].strip() if i < len(cells) else ""
                      for name, i in cols.items()}
        self.where = where

    def text(self, name: str) -> str | None:
        value = self.cells.get(name, "")
        return value or None

    def number(self, name: str, required: bool = True) -> float | None:
        value = self.cells.get(name, "")
        if not value and not required:
            return None
        try:
            x = float(value)
        except ValueError:
            raise InputError(f"{self.where}: {name} = '{value}' is not a number") from None
        if not math.isfinite(x):
            raise InputError(f"{self.where}: {name} = '{value}' is not a finite number")
        return x


def _lines(text: str, numbers: list[int]):
    """The lines that are not comments nor blank; ``numbers[0]`` is the last one's number."""
    for n, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        numbers[0] = n
        yield line


def _read_text(path: Path) -> str:
    check_file(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not UTF-8 text (offset {exc.start}); save it as "
                         "UTF-8") from None
    except OSError as exc:
        raise InputError(f"{path} cannot be read: {exc.strerror or exc}") from None


def _row_values(row: _Row, level_g, displacement_m, direction) -> tuple:
    """``(key, frequency, response, has_phase)`` of one row; key = (channel, level,
    displacement, direction, kind)."""
    f = row.number("frequency_hz")
    if "real" in row.cells:
        value, has_phase = complex(row.number("real"), row.number("imag")), True
    else:
        mag, phase = row.number("magnitude"), row.number("phase_deg", required=False)
        has_phase = phase is not None
        value = mag * np.exp(1j * math.radians(phase)) if has_phase else mag
    own = row.number("level_g", required=False)
    if own is None and (a := row.number("level_m_s2", required=False)) is not None:
        own = a / G0_M_S2
    if own is not None and own <= 0:
        name = "level_g" if "level_g" in row.cells else "level_m_s2"
        raise InputError(f"{row.where}: {name} = '{row.cells[name]}' must be > 0 "
                         "(base acceleration amplitude, 0-peak)")
    disp = row.number("displacement_m", required=False)
    if disp is not None and disp <= 0:
        raise InputError(f"{row.where}: displacement_m = '{row.cells['displacement_m']}' must "
                         "be > 0 (base displacement amplitude, m 0-peak)")
    if own is not None and disp is not None:
        name = "level_g" if row.text("level_g") else "level_m_s2"
        raise InputError(f"{row.where}: {name} and displacement_m both given: a row is at "
                         "constant acceleration or at constant displacement, leave one "
                         "empty")
    level, disp = merged_input(own, disp, level_g, displacement_m, row.where)
    if level is None and disp is None:
        raise InputError(f"{row.where} has no input level: add a level_g (or displacement_m) "
                         "column or give it after the file name (--data FILE@0.5g or "
                         "FILE@1mm)")
    sweep = merged_direction(row.text("direction"), direction, row.where)
    kind = (row.text("kind") or "transmissibility").lower()
    if kind not in KINDS:
        raise InputError(f"{row.where}: kind = '{row.cells['kind']}' must be one of "
                         f"{', '.join(KINDS)}")
    channel = row.text("channel") or DEFAULT_CHANNEL
    return (channel, level, disp, sweep, kind), f, value, has_phase


def read_csv(path, level_g: float | None = None, direction: str | None = None, *,
             displacement_m: float | None = None) -> list[MeasuredFRF]:
    """The FRFs of a CSV file (the columns in :mod:`clampband.testdata.csv_io`).

    Parameters
    ----------
    path : str or path-like
        The ``.csv`` file (UTF-8, a byte-order mark allowed).
    level_g : float or None
        Base acceleration amplitude (g 0-peak) of the rows without a level or
        displacement; a row's own level must agree with it (a row with a displacement
        is refused).
    direction : str or None
        Sweep direction of the rows without one (else ``"unknown"``); a row's own must
        agree with it.
    displacement_m : float or None
        Base displacement amplitude (m 0-peak) of the rows without a level or
        displacement, as ``level_g``; not both.

    Returns
    -------
    list of MeasuredFRF
        One per (channel, level or displacement, direction, kind), in order of first
        appearance;
        ``source`` is ``"<path> rows A-B"`` (line numbers of the file).

    Raises
    ------
    clampband.errors.InputError
        One line naming the file, the row (its line number) and the column.
    """
    path = Path(path)
    text = _read_text(path)
    given_level, given_disp, given_dir = given_input(level_g, displacement_m, direction,
                                                     str(path))
    numbers = [0]
    reader = csv.reader(_lines(text, numbers))
    try:
        header = next(reader)
    except StopIteration:
        raise InputError(f"{path}: empty (expected a header row, then one row per "
                         "frequency)") from None
    except csv.Error as exc:
        raise InputError(f"{path} row {numbers[0]}: {exc}") from None
    cols = _header(header, f"{path} row {numbers[0]}")
    groups: dict[tuple, dict] = {}
    while True:
        try:
            cells = next(reader)
        except StopIteration:
            break
        except csv.Error as exc:
            raise InputError(f"{path} row {numbers[0]}: {exc}") from None
        where = f"{path} row {numbers[0]}"
        key, f, value, has_phase = _row_values(_Row(cells, cols, where), given_level,
                                               given_disp, given_dir)
        g = groups.setdefault(key, {"f": [], "h": [], "phase": has_phase, "rows": []})
        if g["phase"] != has_phase:
            raise InputError(f"{where}: phase_deg is {'given' if has_phase else 'empty'} "
                             f"here but not on row {g['rows'][0]} of the same FRF")
        g["f"].append(f)
        g["h"].append(value)
        g["rows"].append(numbers[0])
    if not groups:
        raise InputError(f"{path}: no data rows after the header")
    out = []
    for (channel, level, disp, sweep, kind), g in groups.items():
        a, b = g["rows"][0], g["rows"][-1]
        source = f"{path} row {a}" if a == b else f"{path} rows {a}-{b}"
        out.append(MeasuredFRF(np.array(g["f"]), np.array(g["h"]), level, sweep, channel,
                               has_phase=g["phase"], kind=kind, source=source,
                               displacement_m=disp))
    return out


def _write_rows(frfs: list[MeasuredFRF]) -> str:
    phases = {fr.has_phase for fr in frfs}
    cartesian, polar_phase = phases == {True}, len(phases) > 1
    response = ["real", "imag"] if cartesian else ["magnitude"] + (["phase_deg"]
                                                                   if polar_phase else [])
    buf = io.StringIO()
    buf.write("# clampband test data: H = payload / base acceleration (e^{+i w t}), or "
              "acceleration / force (1/kg) for kind accelerance\n")
    levels = [c for c, on in (("level_g", any(fr.level_g is not None for fr in frfs)),
                              ("displacement_m",
                               any(fr.displacement_m is not None for fr in frfs))) if on]
    if "level_g" in levels:
        buf.write("# level_g = base acceleration amplitude, g 0-peak (g = 9.80665 m/s^2)\n")
    if "displacement_m" in levels:
        buf.write("# displacement_m = base displacement amplitude, m 0-peak (a sweep at "
                  "constant displacement)\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["frequency_hz", *response, *levels, "direction", "channel", "kind"])
    for fr in frfs:
        tail = [("" if getattr(fr, c) is None else repr(getattr(fr, c))) for c in levels]
        tail += [fr.direction, fr.channel, fr.kind]
        for f, h, mag, ph in zip(fr.frequency_hz, fr.response, fr.magnitude, fr.phase_deg):
            if cartesian:
                cells = [repr(float(h.real)), repr(float(h.imag))]
            else:
                cells = [repr(float(mag))]
                if polar_phase:
                    cells.append(repr(float(ph)) if fr.has_phase else "")
            w.writerow([repr(float(f)), *cells, *tail])
    return buf.getvalue()


def write_csv(path, frfs) -> Path:
    """Write FRFs as CSV (the columns in :mod:`clampband.testdata.csv_io`).

    ``real,imag`` when every FRF has phase (exact to float64), ``magnitude`` when none
    has, ``magnitude,phase_deg`` (empty phase for the magnitude-only ones) for a mix.
    Written under a temporary name in the same folder and renamed at the end.

    Parameters
    ----------
    path : str or path-like
        The ``.csv`` file; its folder must exist.
    frfs : iterable of MeasuredFRF
        At most one per (channel, level or displacement, direction, kind): those make
        the FRFs of the file. A column ``level_g`` when one of them is at constant
        acceleration, ``displacement_m`` when one is at constant displacement (the cell
        of the other empty).

    Returns
    -------
    pathlib.Path
    """
    path, frfs = output_frfs(path, frfs, "write_csv")
    seen = set()
    for fr in frfs:
        key = (fr.channel, fr.level_g, fr.displacement_m, fr.direction, fr.kind)
        if key in seen:
            raise InputError(f"write_csv '{path}': two FRFs of {fr.label()} ({fr.kind}); a "
                             "CSV file holds one per channel, level, direction and kind")
        seen.add(key)
    text = _write_rows(frfs)
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
