"""Universal file (UFF) dataset 58 FRFs, read and written with :mod:`pyuff`; and the
``--data FILE[@LEVEL[,DIRECTION]]`` argument that names any test-data file (``LEVEL``
a base acceleration, ``0.5g``, or a base displacement, ``1mm``).

A record is read when it is a dataset 58 of function type 4 (FRF) or 5
(transmissibility) over frequency (abscissa data type 18, or 0 = unknown):

- acceleration / acceleration (ordinate data types 12 / 12), or function type 5:
  ``kind = "transmissibility"``; acceleration / force (12 / 13): ``"accelerance"``;
- complex ordinate (data type 5 or 6): ``has_phase``; real (2 or 4): magnitude only;
- ``key=value`` tokens in the ID lines: ``level=0.5g`` (or ``0.5 g``, ``4.9m/s2``,
  ``4.9 m/s^2``) for a sweep at constant base acceleration, or ``displacement=1mm``
  (or ``1 mm``, ``0.001m``) for one at constant base displacement (not both),
  ``direction=up|down``, ``channel=NAME`` (``channel="A B"`` with spaces); without
  ``channel=``, the channel is the response node and direction, ``101+Z``.

Other datasets (151, 164, ...) and other function types (coherence, spectra) are
skipped; a time record (function type 1) is refused.
"""

from __future__ import annotations

import os
import re
import warnings
from collections import Counter
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..io import atomic_write
from ._files import check_file, output_frfs
from .csv_io import read_csv
from .measured import (
    MeasuredFRF,
    check_direction,
    given_input,
    merged_direction,
    merged_input,
    parse_displacement,
    parse_input,
    parse_level,
    same_level,
    select,
    show,
)
from .netcdf_io import read_netcdf

ACCELERATION, FORCE, FREQUENCY = 12, 13, 18
#: UFF specific data types that are motion (displacement, velocity, acceleration)
MOTION = (8, 11, 12)
#: names of the UFF specific data types in messages
DATA_TYPES = {0: "unknown", 1: "general", 2: "stress", 3: "strain", 5: "temperature",
              6: "heat flux", 8: "displacement", 9: "reaction force", 11: "velocity",
              12: "acceleration", 13: "excitation force", 15: "pressure", 16: "mass",
              17: "time", 18: "frequency", 19: "rpm", 20: "order"}
#: response direction codes of record 6
AXES = {1: "X", 2: "Y", 3: "Z", 4: "RX", 5: "RY", 6: "RZ"}
_AXIS_CODES = {v: k for k, v in AXES.items()}
UFF_SUFFIXES = (".uff", ".unv", ".uf")
SUFFIXES = UFF_SUFFIXES + (".csv", ".nc")

_KEY = re.compile(r"(?<![\w.])(level|displacement|direction|channel)\s*=\s*",
                  re.IGNORECASE)
_UNIT = re.compile(r"(g|m/s\^?2|m/s²)[,;]?", re.IGNORECASE)
_LENGTH_UNIT = re.compile(r"(mm|m)[,;]?", re.IGNORECASE)
_NUMBER = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)(e[-+]?\d+)?", re.IGNORECASE)
_CHANNEL = re.compile(r"(\d+)([+-])(X|Y|Z|RX|RY|RZ)")


def _pyuff():
    # pyuff before 2.5.7 sets warnings.simplefilter("default") on import: undo that
    with warnings.catch_warnings():
        import pyuff
    return pyuff


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def channel_name(node: int, direction: int) -> str:
    """The channel of a response node and direction code as test labs name it:
    ``101+Z`` (``-3``: ``101-Z``; 0, a scalar: ``101``)."""
    axis = AXES.get(abs(int(direction)))
    if int(direction) == 0:
        return f"{node}"
    if axis is None:
        return f"{node}:{direction}"
    return f"{node}{'-' if direction < 0 else '+'}{axis}"


def id_tokens(lines, where: str) -> dict:
    """The ``level`` (g), ``displacement`` (m), ``direction`` and ``channel`` found in
    the ID lines (those there).

    The same key twice with different values, or both a level and a displacement, is a
    one-line InputError.
    """
    found: dict = {}
    for line in lines:
        line = str(line or "")
        for m in _KEY.finditer(line):
            key, rest = m.group(1).lower(), line[m.end():]
            if rest.startswith('"'):
                end = rest.find('"', 1)
                text = rest[1:end] if end > 0 else rest[1:]
            else:
                words = rest.split()
                text = words[0] if words else ""
                unit = {"level": _UNIT, "displacement": _LENGTH_UNIT}.get(key)
                if unit is not None and len(words) > 1 and _NUMBER.fullmatch(text) \
                        and unit.fullmatch(words[1]):
                    text += words[1]  # level=0.5 g, displacement=1 mm
                text = text.rstrip(",;")
            if key == "level":
                value = parse_level(text, where)
            elif key == "displacement":
                value = parse_displacement(text, where)
            elif key == "direction":
                value = check_direction(text, where)
            else:
                value = text
                if not value:
                    raise InputError(f"{where}: 'channel=' without a name in its ID lines")
            numeric = key in ("level", "displacement")
            if key in found and not (same_level(found[key], value) if numeric
                                     else found[key] == value):
                raise InputError(f"{where}: two different {key} tokens in its ID lines "
                                 f"({found[key]!r} and {value!r})")
            found.setdefault(key, value)
    if "level" in found and "displacement" in found:
        raise InputError(f"{where}: both a level and a displacement token in its ID lines "
                         f"(level={found['level']!r}g, displacement={found['displacement']!r}m):"
                         " a sweep is at constant acceleration or at constant displacement, "
                         "remove one")
    return found


def _kind(func_type: int, num: int, den: int, where: str) -> str:
    if func_type == 5 and (num == den == 0 or (num == den and num in MOTION)):
        return "transmissibility"
    if func_type == 4 and (num, den) == (ACCELERATION, ACCELERATION):
        return "transmissibility"
    if func_type == 4 and (num, den) == (ACCELERATION, FORCE):
        return "accelerance"
    raise InputError(f"{where} is function type {func_type} of {DATA_TYPES.get(num, num)} / "
                     f"{DATA_TYPES.get(den, den)} (ordinate data types {num} / {den}): "
                     "clampband reads acceleration / acceleration (transmissibility) or "
                     "acceleration / force (accelerance)")


def _record_frf(rec: dict, where: str, level_g, displacement_m,
                direction) -> MeasuredFRF | None:
    """The FRF of one dataset 58, None for a function type that is skipped."""
    func_type = int(rec.get("func_type", 0))
    if func_type == 1:
        raise InputError(f"{where} is time data (function type 1); clampband reads FRFs "
                         "(function type 4 or 5): export the FRFs of the sine test")
    if func_type not in (4, 5):
        return None
    abscissa = int(rec.get("abscissa_spec_data_type", 0))
    if abscissa not in (0, FREQUENCY):
        raise InputError(f"{where}: abscissa data type {abscissa} "
                         f"({DATA_TYPES.get(abscissa, 'unknown')}); clampband reads FRFs over "
                         "frequency (abscissa data type 18)")
    kind = _kind(func_type, int(rec.get("ordinate_spec_data_type", 0)),
                 int(rec.get("orddenom_spec_data_type", 0)), where)
    has_phase = int(rec.get("ord_data_type", 0)) in (5, 6)
    data = np.asarray(rec["data"])
    if not has_phase:
        data = data.real
    tokens = id_tokens([rec.get(f"id{k}", "") for k in range(1, 6)], where)
    level, disp = merged_input(tokens.get("level"), tokens.get("displacement"), level_g,
                               displacement_m, where)
    if level is None and disp is None:
        raise InputError(f"{where} has no input level: put 'level=0.5g' (or "
                         "'displacement=1mm') in one of its ID lines or give it after the "
                         "file name (--data FILE@0.5g or FILE@1mm)")
    direction = merged_direction(tokens.get("direction"), direction, where)
    channel = tokens.get("channel") or channel_name(int(rec.get("rsp_node", 0)),
                                                    int(rec.get("rsp_dir", 0)))
    return MeasuredFRF(np.asarray(rec["x"], float), data, level, direction, channel,
                       has_phase=has_phase, kind=kind, source=where, displacement_m=disp)


def read_uff(path, level_g: float | None = None, direction: str | None = None, *,
             displacement_m: float | None = None) -> list[MeasuredFRF]:
    """The FRFs of a universal file (``.uff``, ``.unv``), one per dataset 58 record.

    Other datasets and function types are skipped (see :mod:`clampband.testdata.uff`).

    Parameters
    ----------
    path : str or path-like
        The universal file, ASCII or binary (as :mod:`pyuff` reads it).
    level_g : float or None
        Base acceleration amplitude (g 0-peak) of the records without a ``level=`` or
        ``displacement=`` token; a record's own level must agree with it (and a record
        with a displacement token is refused).
    direction : str or None
        ``"up"`` or ``"down"`` for the records without a ``direction=`` token (else
        ``"unknown"``); a record's own token must agree with it.
    displacement_m : float or None
        Base displacement amplitude (m 0-peak) of the records without a level or
        displacement token (a constant-displacement sweep), as ``level_g``; not both.

    Returns
    -------
    list of MeasuredFRF
        In file order; ``source`` is ``"<path> record N"``, N counting every record of
        the file from 1.

    Raises
    ------
    clampband.errors.InputError
        One line: no such file, not readable by pyuff, a time record, an FRF of other
        quantities, a record without a level, a level or direction in conflict, both a
        level and a displacement, or no FRF record at all.
    """
    path = Path(path)
    check_file(path)
    given_level, given_disp, given_dir = given_input(level_g, displacement_m, direction,
                                                     str(path))
    pyuff = _pyuff()
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exceptions
        raise InputError(f"{path} cannot be read as a universal file: {_one_line(exc)}") \
            from None
    out, skipped = [], Counter()
    for i, set_type in enumerate(types):
        where = f"{path} record {i + 1}"
        if set_type != 58:
            skipped[f"dataset {set_type}"] += 1
            continue
        try:
            rec = uff.read_sets(i)
        except Exception as exc:  # pyuff raises bare Exceptions
            raise InputError(f"{where} cannot be read as dataset 58: {_one_line(exc)}") \
                from None
        frf = _record_frf(rec, where, given_level, given_disp, given_dir)
        if frf is None:
            skipped[f"dataset 58 function type {int(rec.get('func_type', 0))}"] += 1
        else:
            out.append(frf)
    if not out:
        found = ", ".join(f"{n} x {what}" for what, n in skipped.items()) or "no UFF record"
        raise InputError(f"{path}: no FRF (dataset 58, function type 4 or 5) in it "
                         f"(found: {found})")
    return out


def _id_text(text: str) -> str:
    """One ID line: single spaces, ASCII, at most 80 characters, ``NONE`` when empty."""
    text = " ".join(str(text).split()).encode("ascii", "replace").decode("ascii")
    return text[:80] or "NONE"


def _node_dir(channel: str, i: int) -> tuple[int, int]:
    m = _CHANNEL.fullmatch(channel)
    if m:
        code = _AXIS_CODES[m.group(3)]
        return int(m.group(1)), code if m.group(2) == "+" else -code
    if channel.isdigit():
        return int(channel), 0
    return i + 1, 3


def _uff_frequencies(fr: MeasuredFRF) -> None:
    """Refuse frequencies that the E13.5 abscissa of UFF 58 would merge."""
    kept = np.array([float(f"{v:13.5e}") for v in fr.frequency_hz])
    same = np.flatnonzero(np.diff(kept) <= 0)
    if same.size:
        a, b = fr.frequency_hz[same[0]], fr.frequency_hz[same[0] + 1]
        raise InputError(f"{fr.label()}: {show(a)} and {show(b)} Hz are the same to the 6 "
                         "significant digits of a UFF 58 abscissa: write a .nc or .csv file")


def _record(pyuff, fr: MeasuredFRF, i: int, description: str) -> dict:
    channel = fr.channel
    if not channel.isascii() or not channel.isprintable() or '"' in channel:
        raise InputError(f"channel {channel!r}: a UFF ID line takes printable ASCII "
                         "without '\"'")
    if len(fr.frequency_hz) < 2:
        raise InputError(f"{fr.label()}: a UFF 58 record needs at least 2 frequencies, "
                         f"it has {len(fr.frequency_hz)}")
    _uff_frequencies(fr)
    quoted = f'"{channel}"' if any(c.isspace() or c in ",;" for c in channel) else channel
    level = f"level={fr.level_g!r}g" if fr.displacement_m is None \
        else f"displacement={fr.displacement_m!r}m"
    id2 = f"{level} direction={fr.direction} channel={quoted}"
    if len(id2) > 80:
        raise InputError(f"channel {channel!r}: too long for a UFF ID line of 80 characters")
    node, code = _node_dir(channel, i)
    accelerance = fr.kind == "accelerance"
    data = fr.response.astype(complex) if fr.has_phase else fr.response.astype(float)
    return pyuff.prepare_58(
        binary=0, id1=_id_text(description), id2=id2, id3="NONE",
        id4=_id_text(fr.source),
        id5=("accelerance: acceleration / force" if accelerance
             else "transmissibility: payload / base acceleration"),
        func_type=4, rsp_node=node, rsp_dir=code, ref_node=0, ref_dir=3,
        ord_data_type=6 if fr.has_phase else 4, abscissa_spacing=0,
        abscissa_spec_data_type=FREQUENCY, abscissa_axis_units_lab="Hz",
        ordinate_spec_data_type=ACCELERATION,
        ordinate_axis_units_lab="m/s^2" if accelerance else "g",
        orddenom_spec_data_type=FORCE if accelerance else ACCELERATION,
        orddenom_axis_units_lab="N" if accelerance else "g",
        data=data, x=np.array(fr.frequency_hz, dtype=float))


def _set_transmissibility(path: Path, flags: list[bool]) -> None:
    """Function type 5 in record 6 of the records flagged (pyuff writes 4 at most)."""
    lines = path.read_text(encoding="ascii").split("\n")
    starts = [i for i in range(len(lines) - 7)
              if lines[i] == "    -1" and lines[i + 1].startswith("    58")]
    if len(starts) != len(flags):
        raise OSError(f"pyuff wrote {len(starts)} records for {len(flags)} FRFs")
    for start, flag in zip(starts, flags):
        line = lines[start + 7]
        if not line.startswith("    4"):
            raise OSError(f"unexpected record 6 line from pyuff: {line[:30]!r}")
        if flag:
            lines[start + 7] = "    5" + line[5:]
    path.write_text("\n".join(lines), encoding="ascii")


def write_uff(path, frfs, *, description: str = "clampband model") -> Path:
    """Write FRFs as a universal file, one dataset 58 record each (ASCII, double
    precision ordinates, uneven abscissa).

    Record 6: function type 5 (transmissibility) or 4 (accelerance), the response node
    and direction from a channel named like ``101+Z`` (else node N, +Z); records 8-10:
    frequency (18), acceleration (12) over acceleration (12) or force (13). ID lines:
    1 ``description``, 2 ``level=<g>g direction=<dir> channel=<name>`` (a sweep at
    constant displacement: ``displacement=<m>m`` instead of ``level=``), 4 the FRF's
    ``source``, 5 what the ordinate is.

    Precision: the abscissa keeps 6 significant digits (E13.5, the UFF 58 format),
    the ordinate 12 (E20.11); the level (or displacement) is written exactly. Frequencies that would
    merge at 6 digits are refused.

    The file is written under a temporary name in the same folder and renamed at the
    end: an error leaves no partial file.

    Parameters
    ----------
    path : str or path-like
        The ``.uff`` file; its folder must exist.
    frfs : iterable of MeasuredFRF
    description : str
        ID line 1 of every record.

    Returns
    -------
    pathlib.Path
    """
    path, frfs = output_frfs(path, frfs, "write_uff")
    pyuff = _pyuff()
    records = [_record(pyuff, fr, i, description) for i, fr in enumerate(frfs)]
    flags = [fr.kind == "transmissibility" for fr in frfs]

    def write(tmp: Path) -> None:
        try:
            pyuff.UFF(str(tmp)).write_sets(records, mode="overwrite")
        except Exception as exc:  # pyuff turns every error into a bare Exception
            raise OSError(f"pyuff could not write '{path}': {_one_line(exc)}") from exc
        _set_transmissibility(tmp, flags)

    return atomic_write(path, write)


class DataArgument(NamedTuple):
    """A ``--data FILE[@LEVEL[,DIRECTION]]`` argument, parsed (:func:`parse_data_argument`)."""

    #: the file
    path: Path
    #: the base acceleration amplitude given after ``@`` (g 0-peak), or None
    level_g: float | None = None
    #: the base displacement amplitude given after ``@`` (m 0-peak), or None
    displacement_m: float | None = None
    #: the sweep direction given after ``@``, or None
    direction: str | None = None


def parse_data_argument(text) -> DataArgument:
    """``FILE[@LEVEL[,DIRECTION]]`` as ``DataArgument(path, level_g, displacement_m,
    direction)`` (the ones not given None).

    ``test.uff``, ``low.uff@0.2g``, ``low.uff@1.96m/s2,up``, ``low.uff@0.2g,down``,
    ``low.uff@up``, or at constant base displacement ``sweep.uff@1mm`` or
    ``sweep.uff@0.001m,up``. The level needs its unit: g or m/s2 / m/s^2 (a base
    acceleration, returned in g as ``level_g``) or mm or m (a base displacement,
    returned in m as ``displacement_m``). A text that names an existing file is that
    file, ``@`` and all; a text whose part after the last ``@`` is not a level and
    whose part before it is no file is taken whole as the path.

    Raises
    ------
    clampband.errors.InputError
        The part after ``@`` is not a level (with unit) and direction while the part
        before it is a file.
    """
    if isinstance(text, os.PathLike):
        return DataArgument(Path(text))
    text = str(text)
    if os.path.isfile(text) or "@" not in text:
        return DataArgument(Path(text))
    name, spec = text.rsplit("@", 1)
    try:
        level, disp, direction = _level_direction(spec, text)
    except InputError:
        if os.path.isfile(name):
            raise
        return DataArgument(Path(text))
    return DataArgument(Path(name), level, disp, direction)


def _level_direction(spec: str, text: str) -> tuple[float | None, float | None, str | None]:
    parts = [p.strip() for p in spec.split(",")]
    where = f"--data '{text}'"
    if len(parts) == 1 and parts[0].lower() in ("up", "down", "unknown"):
        return None, None, parts[0].lower()
    if len(parts) > 2 or not parts[0]:
        raise InputError(f"{where}: expected FILE@LEVEL[,DIRECTION], e.g. test.uff@0.5g, "
                         "test.uff@4.9m/s2,up or test.uff@1mm,up")
    level, disp = parse_input(parts[0], where)
    direction = check_direction(parts[1], where) if len(parts) == 2 else None
    return level, disp, direction


def read_data(text_or_path, channel: str | None = None) -> list[MeasuredFRF]:
    """The FRFs of one test-data file named as ``--data`` takes it, of one channel.

    ``FILE[@LEVEL[,DIRECTION]]`` (:func:`parse_data_argument`; ``LEVEL`` a base
    acceleration, ``0.5g``, or a base displacement, ``1mm``); the format from the
    suffix: ``.uff``, ``.unv``, ``.uf`` (:func:`read_uff`), ``.csv``
    (:func:`~clampband.testdata.csv_io.read_csv`), ``.nc``
    (:func:`~clampband.testdata.netcdf_io.read_netcdf`). Then
    :func:`~clampband.testdata.measured.select` of ``channel``.

    Raises
    ------
    clampband.errors.InputError
        One line: an unknown suffix (the known ones listed), no such file, bad data,
        several channels without ``channel``, or no FRF of ``channel``.
    """
    path, level, disp, direction = parse_data_argument(text_or_path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"test data '{path}': unknown format '{suffix or '(none)'}' "
                         f"(allowed {', '.join(SUFFIXES)})")
    check_file(path)
    if suffix in UFF_SUFFIXES:
        frfs = read_uff(path, level, direction, displacement_m=disp)
    elif suffix == ".csv":
        frfs = read_csv(path, level, direction, displacement_m=disp)
    else:
        frfs = read_netcdf(path, level, direction, displacement_m=disp)
    return select(frfs, channel)
