"""Readers for CalculiX 2.20 output: the ``.dat`` print file and the ASCII ``.frd``.

No maintained Python reader covers these (meshio does not read ``.frd``;
``ccx2paraview`` needs VTK), so this module is a small parser tested on the
formats ccx 2.20 writes:

``.dat``
    blocks opened by a header line ``<what> (<columns>) for set <NAME> and
    time <t>`` (node and element prints; ``TOTALS=ONLY`` gives one unlabelled
    row), ``contact stress (...) for all contact elements and time <t>``, and
    the contact statistics of ``*CONTACT PRINT, SLAVE=, MASTER=`` with ``CF``::

        statistics for slave set A, master set B and time t
          total surface force (fx,fy,fz) and moment about the origin (mx,my,mz)
          center of gravity and mean normal
          moment about the center of gravity(mx,my,mz)
          area,  normal force (+ = tension) and shear force (size)

    each followed by one row of numbers.

``.frd``
    fixed-width ASCII: node block ``2C`` (``-1`` records), result blocks
    ``-4  NAME`` with ``-1`` records per node, ``-3`` ends a block; each
    result block is preceded by a ``1PSTEP``/``100CL`` header carrying the time.

All values are as CalculiX prints them: for axisymmetric elements, forces
are those on a 2-degree slice (multiply by 180 for the full circumference).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError

_HEADER = re.compile(
    r"^\s*(?P<what>[a-z][a-z ]*?)\s*\((?P<cols>[^)]*)\)\s*for\s+"
    r"(?:set\s+(?P<set>\S+)|all contact elements)\s+and time\s+(?P<time>\S+)\s*$")
_STATS = re.compile(r"^\s*statistics for slave set (?P<slave>\S+), master set (?P<master>\S+)"
                    r" and time\s+(?P<time>\S+)\s*$")
_STATS_KEYS = (
    ("total surface force", "force_moment"),
    ("center of gravity and mean normal", "centroid_normal"),
    ("moment about the center of gravity", "moment_cg"),
    ("area,  normal force", "area_normal_shear"),
    ("area, normal force", "area_normal_shear"),
)


@dataclass
class DatBlock:
    """One printed block: ``what`` (e.g. ``"displacements"``), set name, time, rows."""

    what: str
    set: str | None
    time: float
    rows: list[list[float]] = field(default_factory=list)


@dataclass
class ContactStats:
    """``CF`` statistics of one contact pair at one time (2-degree slice values).

    ``force_moment``: ``(fx, fy, fz, mx, my, mz)``, the force the master surface
    exerts on the slave surface and its moment about the origin;
    ``area_normal_shear``: contact area, normal force (+ = tension), shear size.
    """

    slave: str
    master: str
    time: float
    force_moment: np.ndarray | None = None
    centroid_normal: np.ndarray | None = None
    moment_cg: np.ndarray | None = None
    area_normal_shear: np.ndarray | None = None


def same_time(a: float, b: float) -> bool:
    """Equal step times as CalculiX prints them: the ``.sta`` file keeps 6 significant
    digits (0.116667E+01) where the ``.dat`` keeps 7, so an increment of 1/6 matches
    only within a relative 1e-5."""
    return abs(a - b) <= 1e-5 * max(1.0, abs(a), abs(b))


@dataclass
class DatFile:
    """Everything of a ``.dat`` file, in file order."""

    blocks: list[DatBlock]
    contact: list[ContactStats]

    def times(self) -> list[float]:
        """Distinct output times, in order."""
        seen: list[float] = []
        for t in [b.time for b in self.blocks] + [c.time for c in self.contact]:
            if not seen or all(abs(t - s) > 1e-12 for s in seen):
                seen.append(t)
        return sorted(seen)

    def block(self, what: str, set_name: str | None, time: float) -> DatBlock | None:
        """The last block of that kind at ``time`` (a tiny closing increment can repeat
        the printed time; the later block is the converged end of the step)."""
        for b in reversed(self.blocks):
            if b.what == what and b.set == set_name and same_time(b.time, time):
                return b
        return None

    def stats(self, slave: str, time: float) -> ContactStats | None:
        """The last contact statistics of ``slave`` at ``time``."""
        for c in reversed(self.contact):
            if c.slave == slave and same_time(c.time, time):
                return c
        return None


def _numbers(line: str) -> list[float] | None:
    parts = line.split()
    if not parts:
        return None
    try:
        return [float(x) for x in parts]
    except ValueError:
        return None


def parse_dat(path: str | Path) -> DatFile:
    """Parse a CalculiX ``.dat`` file (see module text for the recognised blocks).

    Raises
    ------
    ValueError
        On a data line that is neither a header nor numbers (truncated file).
    """
    blocks: list[DatBlock] = []
    contact: list[ContactStats] = []
    cur_block: DatBlock | None = None
    cur_stats: ContactStats | None = None
    stats_key: str | None = None
    text = Path(path).read_text(errors="replace")
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        m = _STATS.match(line)
        if m:
            cur_block = None
            cur_stats = ContactStats(m["slave"], m["master"], float(m["time"]))
            contact.append(cur_stats)
            stats_key = None
            continue
        m = _HEADER.match(line)
        if m:
            cur_stats = None
            cur_block = DatBlock(m["what"].strip(), m["set"], float(m["time"]))
            blocks.append(cur_block)
            continue
        if cur_stats is not None:
            low = line.strip()
            key = next((k for prefix, k in _STATS_KEYS if low.startswith(prefix)), None)
            if key:
                stats_key = key
                continue
            nums = _numbers(line)
            if nums is None or stats_key is None:
                raise InputError(f"{path}:{lineno}: unexpected line in contact statistics: "
                                 f"{line.strip()[:60]!r}")
            setattr(cur_stats, stats_key, np.array(nums))
            stats_key = None
            continue
        if cur_block is not None:
            nums = _numbers(line)
            if nums is None:
                raise InputError(f"{path}:{lineno}: unexpected line in block "
                                 f"'{cur_block.what}': {line.strip()[:60]!r}")
            cur_block.rows.append(nums)
            continue
        raise InputError(f"{path}:{lineno}: data outside any block: {line.strip()[:60]!r}")
    return DatFile(blocks=blocks, contact=contact)


@dataclass
class FrdResult:
    """One nodal result block of an ``.frd`` file."""

    name: str
    time: float
    step: int
    components: list[str]
    values: dict[int, np.ndarray]


@dataclass
class FrdFile:
    nodes: dict[int, np.ndarray]
    results: list[FrdResult]

    def last(self, name: str) -> FrdResult | None:
        hits = [r for r in self.results if r.name == name]
        return hits[-1] if hits else None


def _fixed_floats(s: str, width: int = 12) -> list[float]:
    return [float(s[i:i + width]) for i in range(0, len(s.rstrip()), width)
            if s[i:i + width].strip()]


def parse_frd(path: str | Path) -> FrdFile:
    """Parse an ASCII CalculiX ``.frd`` file: node coordinates and nodal results.

    Fixed-width records: ``-1`` node lines are ``' -1'`` + 10-character node
    number + 12-character values (the ccx default short format).
    """
    nodes: dict[int, np.ndarray] = {}
    results: list[FrdResult] = []
    lines = Path(path).read_text(errors="replace").splitlines()
    i = 0
    time = 0.0
    step = 0
    while i < len(lines):
        ln = lines[i]
        tag = ln.split()[0] if ln.strip() else ""
        if tag == "2C":
            i += 1
            while i < len(lines) and not lines[i].startswith(" -3"):
                rec = lines[i]
                if rec.startswith(" -1"):
                    nodes[int(rec[3:13])] = np.array(_fixed_floats(rec[13:]))
                i += 1
        elif tag == "100CL":
            # '100CL', set number, time, number of nodes, ..., step number
            parts = ln.split()
            try:
                time = float(parts[2])
                step = int(parts[-1])
            except (IndexError, ValueError):
                pass
        elif ln.startswith(" -4"):
            name = ln[3:].split()[0]
            comps = []
            i += 1
            while i < len(lines) and lines[i].startswith(" -5"):
                comps.append(lines[i][3:].split()[0])
                i += 1
            values: dict[int, np.ndarray] = {}
            while i < len(lines) and not lines[i].startswith(" -3"):
                rec = lines[i]
                if rec.startswith(" -1"):
                    values[int(rec[3:13])] = np.array(_fixed_floats(rec[13:]))
                i += 1
            results.append(FrdResult(name, time, step, comps, values))
        i += 1
    return FrdFile(nodes=nodes, results=results)
