"""The joint's capacity along the report's dynamic results (beyond the paper).

Eq. (22) holds while the V-segment stays on the flanges. Each dynamic figure the report
reproduces (Fig. 12 steady states, the Fig. 13 sweeps, the Fig. 14 jump in time, the
Fig. 15 and 16 studies) is put against the joint's static levels
(:mod:`clampband.analysis.joint_margins`): its largest line load, its smallest margin to
slip-out, and where its points lie beyond the joint's capacity (above slip-out, where the
model no longer holds) or beyond the small-displacement range.

Pure functions: the points of each result (:class:`Points`), one row of numbers per
figure (:class:`CapacityRow`), and the words of the row, of each figure's note, of its
summary-table finding and of the section's sentence, each computed from the row's numbers
(:func:`row_cells`, :func:`row_verdict`, :func:`note_line`, :func:`finding_words`,
:func:`capacity_sentence`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..analysis.joint_margins import JointLimits, JointMargins, frequency_ranges
from ..errors import InputError
from ..parameters import JointParameters

#: the section's key (its anchor in the page)
KEY = "capacity"
TITLE = "The joint's capacity along the dynamic results (beyond the paper)"
#: the words of the two verdicts (the tests and the summary table read them)
BEYOND = "beyond the joint's capacity"
WITHIN = "within the joint's capacity"
SMALL = "beyond the small-displacement range"


@dataclass(frozen=True)
class Points:
    """The assessed points of one part of a result (a sweep direction, a study case...).

    Every array has one entry per point. ``names`` name the points in the where-texts;
    with ``grid`` (the points' values on a sweep grid, in order) consecutive points are
    shown as ranges (``"100-140 Hz"``) in ``unit``.
    """

    label: str
    names: tuple[str, ...]
    line_load: np.ndarray  # N/m, per unit length of 2 pi R0 (NaN: no steady state)
    slip_out: np.ndarray  # N/m, the slip-out level of the point's parameter set
    opening: np.ndarray  # m, largest Z_R (NaN: not known)
    opening_limit: np.ndarray  # m
    beyond_capacity: np.ndarray  # bool
    beyond_small: np.ndarray  # bool
    grid: np.ndarray | None = None
    unit: str = "Hz"

    @property
    def margin(self) -> np.ndarray:
        """The margin to slip-out of each point (N/m; negative: beyond capacity)."""
        return self.slip_out - self.line_load

    def where(self, mask) -> str:
        """The points of ``mask`` in words: ranges on a grid, else their names."""
        m = np.asarray(mask, bool).ravel()
        if not m.any():
            return ""
        if self.grid is None:
            return ", ".join(n for n, b in zip(self.names, m) if b)
        return value_ranges(self.grid, m, self.unit)


def points(margins, names=None, label: str = "", grid=None, unit: str = "Hz") -> Points:
    """:class:`Points` of one :class:`~clampband.analysis.joint_margins.JointMargins`
    (1-D) or of a list of them (each with its own limits, e.g. one per study case),
    in order. ``names`` default to the ``grid`` values with ``unit``."""
    ms = [margins] if isinstance(margins, JointMargins) else list(margins)

    def flat(m: JointMargins, a) -> np.ndarray:
        n = np.size(m.line_load_max)
        return (np.full(n, np.nan) if a is None
                else np.broadcast_to(np.asarray(a, float), np.shape(m.line_load_max)).ravel())

    load = np.concatenate([np.ravel(np.asarray(m.line_load_max, float)) for m in ms])
    n_each = [np.size(m.line_load_max) for m in ms]
    slip = np.concatenate([np.full(n, m.limits.slip_out_N_per_m) for m, n in zip(ms, n_each)])
    zlim = np.concatenate([np.full(n, m.limits.opening_limit_m) for m, n in zip(ms, n_each)])
    opening = np.concatenate([flat(m, m.opening_max) for m in ms])
    cap = np.concatenate([np.ravel(m.beyond_capacity) for m in ms]).astype(bool)
    small = np.concatenate([np.ravel(m.beyond_small_displacement) for m in ms]).astype(bool)
    g = None if grid is None else np.asarray(grid, float).ravel()
    if names is None:
        names = [f"{v:g} {unit}".strip() for v in (g if g is not None else range(load.size))]
    names = tuple(str(n) for n in names)
    if len(names) != load.size or (g is not None and g.size != load.size):
        raise InputError(f"points: {load.size} points, {len(names)} names"
                         + ("" if g is None else f", {g.size} grid values"))
    return Points(label, names, load, slip, opening, zlim, cap, small, g, unit)


def value_ranges(values, mask, unit: str = "Hz") -> str:
    """Runs of consecutive True points of ``mask`` (:func:`frequency_ranges`, any unit)."""
    return frequency_ranges(values, mask, unit).strip()


def _where(parts, attr: str) -> str:
    """The where-texts of ``parts`` for the flag ``attr``, parts with the same text merged
    (``"up, down: 100-140 Hz"``)."""
    groups: dict[str, list[str]] = {}
    for p in parts:
        w = p.where(getattr(p, attr))
        if w:
            groups.setdefault(w, []).append(p.label)
    out = []
    for w, labels in groups.items():
        named = join_labels([lb for lb in labels if lb])
        out.append(f"{named}: {w}" if named else w)
    return "; ".join(out)


def join_labels(labels) -> str:
    """Labels joined, ``"S = 10 kN", "S = 20 kN"`` as ``"S = 10, 20 kN"``."""
    labels = list(labels)
    parts = [re.fullmatch(r"(.*= )(\S+)( .*)?", lb) for lb in labels]
    if len(labels) > 1 and all(parts) and len({(m[1], m[3]) for m in parts}) == 1:
        return f"{parts[0][1]}{', '.join(m[2] for m in parts)}{parts[0][3] or ''}"
    return ", ".join(labels)


@dataclass(frozen=True)
class CapacityRow:
    """One figure against the joint's capacity: the numbers of its table row."""

    figure: str  # "Fig. 13"
    key: str  # the figure's section key
    what: str  # which results: "sweeps up and down, 5 Hz steps"
    n_points: int  # points with a steady state (a finite line load)
    line_load_max: float  # N/m, the largest (NaN: no point)
    ratio_max: float  # the largest line load / slip-out level of a point
    margin_min: float  # N/m, the smallest margin to slip-out
    slip_out_min: float  # N/m, the slip-out levels of the points (one, or a range)
    slip_out_max: float
    opening_max: float  # m, the largest opening (NaN: none known)
    opening_limit_min: float  # m
    opening_limit_max: float
    n_beyond: int  # points beyond capacity
    where_beyond: str
    n_small: int  # points beyond the small-displacement range
    where_small: str

    @classmethod
    def of(cls, figure: str, key: str, what: str, parts) -> CapacityRow:
        """The row of a figure's :class:`Points` ``parts``."""
        parts = list(parts)

        def cat(attr):
            a = [np.ravel(getattr(p, attr)) for p in parts]
            return np.concatenate(a) if a else np.zeros(0)

        load, slip, zlim = cat("line_load"), cat("slip_out"), cat("opening_limit")
        ok = np.isfinite(load)
        z = cat("opening")
        zok = ok & np.isfinite(z)

        levels = ok if ok.any() else np.isfinite(slip)  # no point: the levels still shown

        def top(a, mask, fn):
            return float(fn(a[mask])) if np.any(mask) else math.nan

        return cls(figure=figure, key=key, what=what, n_points=int(ok.sum()),
                   line_load_max=top(load, ok, np.max),
                   ratio_max=top(load / slip, ok, np.max),
                   margin_min=top(slip - load, ok, np.min),
                   slip_out_min=top(slip, levels, np.min),
                   slip_out_max=top(slip, levels, np.max),
                   opening_max=top(z, zok, np.max),
                   opening_limit_min=top(zlim, zok, np.min),
                   opening_limit_max=top(zlim, zok, np.max),
                   n_beyond=int(cat("beyond_capacity").astype(bool).sum()),
                   where_beyond=_where(parts, "beyond_capacity"),
                   n_small=int(cat("beyond_small").astype(bool).sum()),
                   where_small=_where(parts, "beyond_small"))

    @property
    def beyond(self) -> bool:
        """True if a point lies above its slip-out level."""
        return self.n_beyond > 0

    def to_json(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in self.__dict__.items()}


# --- the words, each from the row's numbers ---------------------------------------------

def _kN(v: float) -> str:
    return f"{v / 1e3:.4g}" if math.isfinite(v) else "-"


def _span(lo: float, hi: float, fmt) -> str:
    """One value, or a range when the points' levels differ (study cases)."""
    if not math.isfinite(lo):
        return "-"
    return fmt(lo) if abs(hi - lo) <= 1e-9 * max(abs(hi), 1.0) else f"{fmt(lo)}-{fmt(hi)}"


def mm(v: float) -> str:
    """A length in m as mm for a table, '-' where there is none (no steady state)."""
    return f"{v * 1e3:.4g}" if math.isfinite(v) else "-"


def row_verdict(r: CapacityRow) -> str:
    """The row's verdict in words: beyond or within the joint's capacity, and beyond the
    small-displacement range where it is."""
    if r.n_points == 0:
        return "no steady state to assess"
    if r.beyond:
        text = (f"{BEYOND} at {r.n_beyond} of {r.n_points} points (line load up to "
                f"{r.ratio_max:.3g} x the slip-out level): the V-segment slides out, the "
                "model no longer holds there")
    else:
        text = f"{WITHIN} (smallest margin to slip-out {_kN(r.margin_min)} kN/m)"
    if r.n_small:
        text += f"; {SMALL} at {r.n_small} of {r.n_points} points"
    return text


def row_cells(r: CapacityRow) -> tuple[str, ...]:
    """The table row of ``r`` (see :data:`HEADER`)."""
    def counted(n, where):
        return "none" if n == 0 else f"{n} of {r.n_points}: {where}"

    return (f"{r.figure}: {r.what}", str(r.n_points), _kN(r.line_load_max),
            _span(r.slip_out_min, r.slip_out_max, _kN),
            "-" if not math.isfinite(r.margin_min) else f"{r.margin_min / 1e3:+.4g}",
            counted(r.n_beyond, r.where_beyond),
            f"{mm(r.opening_max)} / {_span(r.opening_limit_min, r.opening_limit_max, mm)}",
            counted(r.n_small, r.where_small), row_verdict(r))


HEADER = ["figure: results", "points", "largest line load (kN/m)", "slip-out level (kN/m)",
          "smallest margin to slip-out (kN/m)", "beyond capacity (points: where)",
          "largest opening / limit (mm)", "beyond small displacements (points: where)",
          "verdict"]


def note_line(r: CapacityRow) -> str:
    """One line for the figure's own section: its load against the slip-out level."""
    if r.n_points == 0:
        return "Joint capacity: no steady state to assess."
    level = _span(r.slip_out_min, r.slip_out_max, _kN)
    if r.beyond:
        text = (f"Joint capacity: {BEYOND} at {r.n_beyond} of {r.n_points} points "
                f"({r.where_beyond}); line load up to {_kN(r.line_load_max)} kN/m against "
                f"the slip-out level {level} kN/m, where the V-segment slides out and the "
                "model's assumption no longer holds")
    else:
        text = (f"Joint capacity: {WITHIN}; line load up to {_kN(r.line_load_max)} kN/m "
                f"against the slip-out level {level} kN/m")
    if r.n_small:
        text += f"; {SMALL} at {r.n_small} of {r.n_points} points ({r.where_small})"
    return text + "."


def finding_words(r: CapacityRow) -> tuple[str, str]:
    """The summary table's ``(ours, verdict)`` of a row."""
    if r.n_points == 0:
        return "no steady state", "not assessed"
    return (f"line load up to {_kN(r.line_load_max)} kN/m, margin to slip-out "
            f"{r.margin_min / 1e3:+.4g} kN/m",
            "beyond capacity" if r.beyond else "within capacity")


def capacity_sentence(rows, missing=()) -> str:
    """Which figures lie beyond the joint's capacity, from the rows' numbers; ``missing``:
    the figures without results in this run."""
    rows = list(rows)
    out = []
    beyond = [r for r in rows if r.beyond]
    within = [r for r in rows if not r.beyond and r.n_points]
    if beyond:
        out.append("Beyond the joint's capacity (a line load above the slip-out level, where "
                   "the V-segment slides off the flanges and the model's assumption that it "
                   "stays on no longer holds): " + "; ".join(
                       f"{r.figure} ({r.n_beyond} of {r.n_points} points, up to "
                       f"{r.ratio_max:.3g} x the slip-out level)" for r in beyond) + ".")
    else:
        out.append("No figure of this run lies beyond the joint's capacity.")
    if within:
        out.append("Within it: " + "; ".join(
            f"{r.figure} (smallest margin {_kN(r.margin_min)} kN/m)" for r in within) + ".")
    small = [r for r in rows if r.n_small]
    if small:
        out.append("Beyond the small-displacement range: " + "; ".join(
            f"{r.figure} ({r.n_small} of {r.n_points} points)" for r in small) + ".")
    empty = [r.figure for r in rows if not r.n_points] + list(missing)
    if empty:
        out.append("Not assessed (no result in this run): " + ", ".join(empty) + ".")
    return " ".join(out)


def levels_rows(limits: JointLimits, R0: float) -> list[tuple[str, str, str, str]]:
    """The levels and limits of the section's first table: (level, value, total, meaning)."""
    c = 2.0 * math.pi * R0
    return [("gap onset", f"{limits.gap_onset_N_per_m / 1e3:.4g} kN/m",
             f"{limits.gap_onset_N_per_m * c / 1e3:.4g} kN",
             "the contact pressure between the rings vanishes"),
            ("slip onset", f"{limits.slip_onset_N_per_m / 1e3:.4g} kN/m",
             f"{limits.slip_onset_N_per_m * c / 1e3:.4g} kN",
             "the wedge slips and the joint opens (Eq. (18))"),
            ("slip-out", f"{limits.slip_out_N_per_m / 1e3:.4g} kN/m",
             f"{limits.slip_out_N_per_m * c / 1e3:.4g} kN",
             "T_max / (2 pi R0): the V-segment slides off the flanges; beyond it the "
             "model's assumption no longer holds"),
            ("opening limit", f"{limits.opening_limit_m * 1e3:.4g} mm", "-",
             "2 (R1 - Rf0) tan(alpha): the V-segment's wedge head reaches the flange's "
             "outer edge (our small-displacement limit)"),
            ("rotation limit", f"{limits.rotation_limit_rad:g} rad", "-",
             "the payload's rocking (sector model only; the axial figures do not rotate)")]


# --- the points of each figure's results ------------------------------------------------

def steady_points(responses) -> Points:
    """Fig. 12: steady states (each with ``.margins()`` and ``.summary.frequency_hz``)."""
    rs = list(responses)
    return points([r.margins() for r in rs],
                  names=[f"{r.summary.frequency_hz:g} Hz" for r in rs])


def sweep_points(frf) -> list[Points]:
    """Fig. 13: each sweep direction of a :class:`~clampband.analysis.frf.FrequencyResponse`
    on its ascending grid."""
    return [points(frf.margins(sw.direction), label=sw.direction, grid=frf.frequency_hz)
            for sw in frf.sweeps()]


def jump_points(sim) -> Points:
    """Fig. 14: the segments f1 -> f2 -> f1 of a jump simulation."""
    loads, openings = sim.segment_loads()
    n = len(sim.schedule)
    names = [f"{f:g} Hz" + (" (first)" if i == 0 and n > 2 else
                            " (back)" if i == n - 1 and n > 2 else "")
             for i, (f, _d) in enumerate(sim.schedule)]
    return points(JointLimits.of(sim.params).assess(loads, openings), names=names)


def study_limits(params: JointParameters, name: str, values) -> list[JointLimits]:
    """The limits of each case of a one-parameter study (``params`` with ``name`` set)."""
    return [JointLimits.of(params.replace(**{name: float(v)})) for v in values]


def wedge_points(ds, params: JointParameters) -> Points:
    """Fig. 15: each wedge angle's largest line load over its up sweep
    (``tension_max_N / (2 pi R0)``) and largest gap, with that angle's levels."""
    alphas = ds["alpha"].values
    loads = ds["tension_max_N"].values / (2.0 * math.pi * params.R0)
    gaps = ds["gap_max_m"].values
    ms = [lim.assess(p, z) for lim, p, z in zip(study_limits(params, "alpha", alphas),
                                                loads, gaps)]
    return points(ms, label="alpha", grid=alphas, unit="deg",
                  names=[f"{a:g} deg" for a in alphas])


def preload_points(ds, params: JointParameters) -> list[Points]:
    """Fig. 16: per preload, the steady states at the study's frequencies, with that
    preload's levels."""
    S = ds["S"].values
    f = ds["frequency"].values
    load = ds["tension_max_N"].transpose("S", "frequency").values / (2.0 * math.pi * params.R0)
    gap = ds["gap_max_m"].transpose("S", "frequency").values
    out = []
    for lim, s, p, z in zip(study_limits(params, "S", S), S, load, gap):
        out.append(points(lim.assess(p, z), label=f"S = {s / 1e3:g} kN",
                          names=[f"{v:g} Hz" for v in f]))
    return out
