"""The parameter set of the clamp band joint system.

One frozen dataclass, :class:`JointParameters`, holds every quantity of the
paper's Table 1 plus the ones the paper leaves out. Each field carries its
paper symbol, SI unit, description, allowed range and source in
:data:`FIELDS`; code, TOML files and the CLI use the same symbols, so
``--set t0=0.02`` and ``JointParameters(t0=0.02)`` mean the same thing.

The wedge angle ``alpha`` is stored in **degrees** (as the paper states it);
every formula converts it to radians itself.

Values are numbers (Python or NumPy ints and floats, stored as floats);
booleans and strings are refused. Every refusal is one
:class:`ParameterError` line naming the parameter, its value and the allowed
range with its unit; a geometric constraint that fails names the parameter the
caller changed (``replace(t_s=0.7)`` blames ``t_s``, not ``R3``) and the
parameters it was held against.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import difflib
import functools
import math
from collections.abc import Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .validation import is_number


class ParameterError(InputError):
    """A parameter value outside its physical range (one-line message)."""


@dataclass(frozen=True)
class FieldInfo:
    """Metadata of one parameter: symbol, unit, meaning, range and source."""

    symbol: str
    unit: str
    description: str
    low: float
    high: float
    source: str
    low_inclusive: bool = False

    def range_text(self) -> str:
        lo = "[" if self.low_inclusive else "("
        hi = "inf)" if math.isinf(self.high) else f"{self.high:g})"
        return f"{lo}{self.low:g}, {hi}"


def _f(default, unit, description, low, high, source, low_inclusive=False):
    return field(
        default=default,
        metadata={
            "info": dict(
                unit=unit,
                description=description,
                low=low,
                high=high,
                source=source,
                low_inclusive=low_inclusive,
            )
        },
    )


INF = math.inf


@dataclass(frozen=True)
class JointParameters:
    """Parameters of the clamp band joint system (SI units, ``alpha`` in degrees).

    Defaults are the ``baseline`` preset: Table 1 of the paper (with the
    modulus read as 71.7 GPa, see docs/errata.md) plus the stated assumptions for the
    quantities the paper does not give (``R2``, ``R3``, ``t0``, ``S``).

    Examples
    --------
    >>> p = JointParameters(t0=0.025)
    >>> p.t0
    0.025
    >>> p.replace(S=30e3).S
    30000.0
    """

    # --- Table 1 -----------------------------------------------------------
    M: float = _f(2300.0, "kg", "payload mass", 0.0, INF, "Table 1")
    rho: float = _f(2700.0, "kg/m^3", "density of the ring material", 0.0, INF, "Table 1")
    alpha: float = _f(15.0, "deg", "wedge angle of the flanges", 0.0, 90.0, "Table 1")
    R1: float = _f(0.6075, "m", "outer radius of the flange (rotation centre C)", 0.0, INF,
                   "Table 1")
    R0: float = _f(0.594, "m", "radius of the middle surface of the cylindrical shell", 0.0,
                   INF, "Table 1")
    Rf0: float = _f(0.6026, "m", "radius of the V-segment wedge head on the flange", 0.0, INF,
                    "Table 1")
    Rb: float = _f(0.623, "m", "radius of the middle surface of the metal belt", 0.0, INF,
                   "Table 1")
    l_s: float = _f(0.4, "m", "length of the cylindrical shell", 0.0, INF, "Table 1")
    t_s: float = _f(0.008, "m", "thickness of the cylindrical shell", 0.0, INF, "Table 1")
    E: float = _f(71.7e9, "Pa", "elastic modulus of the ring material", 0.0, INF,
                  "Table 1 (printed 71.7 MPa; read as GPa, docs/errata.md)")
    nu: float = _f(0.33, "-", "Poisson's ratio of the ring material", 0.0, 0.5, "Table 1")
    mu: float = _f(0.125, "-", "friction coefficient between ring and V-segment", 0.0, INF,
                   "Table 1", low_inclusive=True)
    # --- missing from Table 1 (assumed; see docs/parameters.md) -------------
    R2: float = _f(0.600, "m", "radius where the flange's tapered part starts", 0.0, INF,
                   "assumed: 2.6 mm inside the wedge head Rf0, so the V-segment bears on "
                   "the taper only")
    R3: float = _f(0.585, "m", "inner radius of the flange", 0.0, INF,
                   "assumed: flange reaches 5 mm inside the shell's inner surface "
                   "(R0 - t_s/2 = 0.590 m)")
    t0: float = _f(0.020, "m", "axial thickness of one flange (rectangular part)", 0.0, INF,
                   "assumed: 20 mm, 2.5 t_s, typical of Marman interface rings of this size")
    S: float = _f(25e3, "N", "belt tension (preload)", 0.0, INF,
                  "Sec. 3.3 (S = 25 kN); Fig. 16 spans 10..40 kN")
    # --- dynamic model (the excitation, Z_H, is not the joint's: model.excitation) ----
    xi: float = _f(0.05, "-", "damping ratio of Eq. (21)", 0.0, 1.0, "Sec. 3.4",
                   low_inclusive=True)
    eps: float = _f(1e-4, "m/s", "velocity scale of the arc-tangent friction smoothing", 0.0,
                    INF, "assumed: Sec. 3.3 smooths sgn() without a value; 1e-4 m/s changes "
                    "the payload amplitude by at most 0.016 % against 1e-5 m/s (120 and 300 "
                    "Hz; reproduction report, convergence section)")
    damping_model: float = _f(0.0, "-", "damping model (a code, see DAMPING_MODELS): 0 paper "
                              "(Eq. (21): payload on its absolute velocity, c_r switching with "
                              "the contact state), 1 constant (c_r fixed at its closed value), "
                              "2 relative (payload on its velocity relative to the base, c_r "
                              "constant), 3 modal (the ratio xi on every joint-closed mode, on the "
                              "velocities relative to the base)",
                              0.0, 4.0,
                              "0: Eq. (21) as we read it (ERRATA); 1, 2: engineering "
                              "alternatives (docs/equations.md, damping models)",
                              low_inclusive=True)
    # --- the payload as a rigid body (the bending model, beyond the paper) ---------------
    I_cg: float = _f(1500.0, "kg m^2", "payload's moment of inertia about a lateral axis "
                     "through its centre of gravity (bending model)", 0.0, INF,
                     "assumed: radius of gyration 0.81 m for the 2300 kg payload, a "
                     "spacecraft about 2.5 m tall on a 1194 mm interface",
                     low_inclusive=True)
    h_cg: float = _f(1.25, "m", "height of the payload's centre of gravity above the "
                     "separation plane (bending model)", 0.0, INF,
                     "assumed: 1.25 m, within the usual launch-vehicle limits for a 2.3 t "
                     "spacecraft on a 1194 mm interface")
    eps_rocking: float = _f(1e-6, "m/s", "velocity scale of the arc-tangent friction "
                            "smoothing in the sector model under a lateral input (bending "
                            "model)", 0.0, INF,
                            "assumed: the axial eps is 12 % off there (a rocking sector "
                            "slides slowly); 1e-6 m/s moves the rocking amplitude by at most "
                            "0.6 % against 1e-7 m/s (8 and 16 sectors, 0.5 g, 20-80 Hz) in "
                            "the time of 1e-4 m/s (reproduction report, convergence section)")

    # ------------------------------------------------------------------------
    def __post_init__(self) -> None:
        for name in FIELDS:
            # numbers of any kind (NumPy scalars too) are stored as Python floats
            object.__setattr__(self, name, _number(name, getattr(self, name)))
        ctx = _REPLACING.get()
        if ctx is None:  # a direct construction: the caller changed what differs from defaults
            base = _DEFAULTS
            changed = tuple(n for n in FIELDS if getattr(self, n) != _DEFAULTS[n])
        else:
            changed, base = ctx
        validate(self, changed=changed, base=base)

    def replace(self, **changes: float) -> JointParameters:
        """A copy with some fields changed (validated).

        A value must be a number (Python or NumPy, not a bool or a string). When the
        changed set violates a geometric constraint the message blames a changed
        parameter first, e.g. ``replace(t_s=0.7)`` names ``t_s`` and its allowed range
        with the other parameters held.
        """
        unknown = [k for k in changes if k not in FIELDS]
        if unknown:
            raise ParameterError(unknown_symbol_message(unknown[0]))
        conv = {k: _number(k, v) for k, v in changes.items()}
        token = _REPLACING.set((tuple(conv), self.to_dict()))
        try:
            return dataclasses.replace(self, **conv)
        finally:
            _REPLACING.reset(token)

    def to_dict(self) -> dict[str, float]:
        """Field values by symbol (SI units, ``alpha`` in degrees)."""
        return {name: float(getattr(self, name)) for name in FIELDS}

    @property
    def alpha_rad(self) -> float:
        """Wedge angle in radians."""
        return math.radians(self.alpha)


#: the damping models by code (the parameter ``damping_model``)
DAMPING_MODELS = ("paper", "constant", "relative", "modal")


def damping_code(name: str) -> float:
    """The ``damping_model`` code of a damping model's name (an InputError otherwise)."""
    try:
        return float(DAMPING_MODELS.index(name))
    except ValueError:
        raise ParameterError(f"damping = {name!r} is not known; allowed: "
                             f"{', '.join(DAMPING_MODELS)}") from None


FIELDS: dict[str, FieldInfo] = {
    f.name: FieldInfo(symbol=f.name, **f.metadata["info"])
    for f in dataclasses.fields(JointParameters)
}

_DEFAULTS: dict[str, float] = {f.name: float(f.default)
                               for f in dataclasses.fields(JointParameters)}

_dataclass_init = JointParameters.__init__


@functools.wraps(_dataclass_init)
def _init(self, *args, **values) -> None:
    # an unknown symbol is a ParameterError naming it and the known ones (not the
    # dataclass's TypeError "unexpected keyword argument")
    unknown = [k for k in values if k not in FIELDS]
    if unknown:
        raise ParameterError(unknown_symbol_message(unknown[0]))
    _dataclass_init(self, *args, **values)


JointParameters.__init__ = _init

# (names changed by the caller, values before the change) while ``replace`` builds a copy
_REPLACING: ContextVar[tuple[tuple[str, ...], dict[str, float]] | None] = ContextVar(
    "clampband_replacing", default=None)

#: tables a parameter TOML file may carry besides the parameters themselves
TOML_TABLES = ("parameters", "provenance")


#: symbols that are not the joint's, and where they live
NOT_JOINT = {"Z_H": "Z_H (m) is the base excitation's amplitude, not a joint parameter: give "
                    "it to the analysis (excitation=HarmonicBase(Z_H), or an amplitude in m), "
                    "or --set Z_H=... on the command line"}


def unknown_symbol_message(name: str) -> str:
    """One-line message for an unknown parameter symbol, with the closest name."""
    if name in NOT_JOINT:
        return NOT_JOINT[name]
    close = difflib.get_close_matches(str(name), list(FIELDS), n=1, cutoff=0.0)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return f"unknown parameter {_short(str(name))}{hint} (known: {', '.join(FIELDS)})"


def _fmt(value: float) -> str:
    """A value as the user would write it (shortest repr, no float noise)."""
    return f"{value:.10g}"


def _with_unit(name: str, value: float) -> str:
    unit = FIELDS[name].unit
    return f"{name} = {_fmt(value)}" + ("" if unit == "-" else f" {unit}")


def _unit(name: str) -> str:
    unit = FIELDS[name].unit
    return "" if unit == "-" else f" {unit}"


def _allowed(name: str) -> str:
    info = FIELDS[name]
    return f"allowed {info.range_text()}{_unit(name)} ({info.description})"


def _alpha_hint(name: str, value: float) -> str:
    """A hint when a refused wedge angle looks like radians."""
    if name == "alpha" and 0.0 < value <= math.pi / 2 + 0.05:
        return (f"; alpha is in degrees, {_fmt(value)} looks like radians "
                f"(= {math.degrees(value):.3g} deg)")
    return ""


def _short(value: Any) -> str:
    """``repr(value)``, cut to one short line."""
    try:
        text = repr(value)
    except ValueError:  # an int too long to print
        return "<a very long integer>"
    text = " ".join(text.split())
    return text if len(text) <= 60 else text[:57] + "..."


def _number(name: str, value: Any) -> float:
    """``value`` of parameter ``name`` as a finite float in the field's range."""
    info = FIELDS[name]
    if type(value) is float:  # the common case, without the slower ABC check
        v = value
    elif not is_number(value):
        kind = " (a boolean)" if isinstance(value, bool | np.bool_) else ""
        raise ParameterError(f"parameter {name} = {_short(value)}{kind} is not a number; "
                             f"{_allowed(name)}")
    else:
        try:
            v = float(value)
        except OverflowError:  # an int beyond the float range
            v = math.inf if value > 0 else -math.inf
    if not math.isfinite(v):
        raise ParameterError(f"parameter {name} = {v} must be finite; {_allowed(name)}")
    ok_low = v >= info.low if info.low_inclusive else v > info.low
    if not ok_low or v >= info.high:
        raise ParameterError(
            f"parameter {_with_unit(name, v)} is outside the allowed range "
            f"{info.range_text()}{_unit(name)} ({info.description}){_alpha_hint(name, v)}"
        )
    return v


def check_value(name: str, value: Any) -> float:
    """``value`` of parameter ``name`` as a float, checked against its own range only.

    For values given before the rest of the set is known (a study's grid); the
    geometry is checked when the set is built. One-line :class:`ParameterError`.

    Examples
    --------
    >>> check_value("alpha", 15)
    15.0
    """
    if name not in FIELDS:
        raise ParameterError(unknown_symbol_message(name))
    return _number(name, value)


# --- geometric constraints ---------------------------------------------------------
# Each constraint couples several parameters. ``bound(name, v)`` gives the bound it
# puts on one of them with the others held: ``(side, value, strict)``, side "lo" or
# "hi", or None when it gives none. A failure blames the parameter the caller changed.

def _taper(alpha_deg: float) -> float:
    return 2.0 * math.tan(math.radians(alpha_deg) / 2.0)


@dataclass(frozen=True)
class _Constraint:
    names: tuple[str, ...]
    ok: Any  # v -> bool
    text: Any  # v -> str (why it failed, one clause)
    bound: Any  # (name, v) -> (side, value, strict) | None


def _order(a: str, b: str) -> _Constraint:
    return _Constraint(
        (a, b), lambda v: v[a] < v[b],
        lambda v: (f"the radii are out of order ({a} = {_fmt(v[a])} m must be < {b} = "
                   f"{_fmt(v[b])} m; required R3 < R2 < Rf0 < R1 < Rb)"),
        lambda n, v: ("hi", v[b], True) if n == a else ("lo", v[a], True))


def _wall_in_bound(n, v):
    return {"R3": ("hi", v["R0"] - v["t_s"] / 2, False),
            "R0": ("lo", v["R3"] + v["t_s"] / 2, False),
            "t_s": ("hi", 2.0 * (v["R0"] - v["R3"]), False)}[n]


def _wall_out_bound(n, v):
    return {"R2": ("lo", v["R0"] + v["t_s"] / 2, False),
            "R0": ("hi", v["R2"] - v["t_s"] / 2, False),
            "t_s": ("hi", 2.0 * (v["R2"] - v["R0"]), False)}[n]


def _wedge(edge: str) -> _Constraint:
    """The flange keeps a positive thickness out to ``edge`` (Rf0 or R1)."""
    def thick(v):
        return v["t0"] - (v[edge] - v["R2"]) * _taper(v["alpha"])

    def bound(n, v):
        tp, run = _taper(v["alpha"]), v[edge] - v["R2"]
        if n == "t0":
            return ("lo", run * tp, True)
        if n == edge:
            return ("hi", v["R2"] + v["t0"] / tp, True)
        if n == "R2":
            return ("lo", v[edge] - v["t0"] / tp, True)
        if run <= 0:
            return None
        return ("hi", math.degrees(2.0 * math.atan(v["t0"] / (2.0 * run))), True)

    where = "the wedge head Rf0" if edge == "Rf0" else "the outer edge R1"
    sym = "t_f" if edge == "Rf0" else "t(R1)"
    return _Constraint(
        ("t0", "R2", edge, "alpha"), lambda v: thick(v) > 0,
        lambda v: (f"the taper thins the flange to nothing at {where} ({sym} = t0 - "
                   f"({edge} - R2) 2 tan(alpha/2) = {thick(v):.4g} m, must be > 0)"),
        bound)


def _lock_bound(n, v):
    if n == "alpha":
        return ("lo", math.degrees(math.atan(v["mu"])), True)
    return ("hi", math.tan(math.radians(v["alpha"])), True)


_CONSTRAINTS: tuple[_Constraint, ...] = (
    _order("R3", "R2"), _order("R2", "Rf0"), _order("Rf0", "R1"), _order("R1", "Rb"),
    _Constraint(("R3", "t_s", "R0"), lambda v: v["R3"] <= v["R0"] - v["t_s"] / 2,
                lambda v: (f"the shell wall must sit on the flange (inner surface "
                           f"R0 - t_s/2 = {v['R0'] - v['t_s'] / 2:.6g} m, required "
                           f"R3 <= R0 - t_s/2)"),
                _wall_in_bound),
    _Constraint(("R2", "t_s", "R0"), lambda v: v["R0"] + v["t_s"] / 2 <= v["R2"],
                lambda v: (f"the shell wall must join the flange's rectangular part (outer "
                           f"surface R0 + t_s/2 = {v['R0'] + v['t_s'] / 2:.6g} m, required "
                           f"R0 + t_s/2 <= R2)"),
                _wall_out_bound),
    _wedge("Rf0"),
    _wedge("R1"),
    _Constraint(("alpha", "mu"), lambda v: v["alpha"] > math.degrees(math.atan(v["mu"])),
                lambda v: (f"the wedge angle must exceed the self-locking angle arctan(mu) = "
                           f"{math.degrees(math.atan(v['mu'])):.3f} deg (Eq. (18)'s "
                           f"denominator sin(a) - mu cos(a) changes sign)"),
                _lock_bound),
)


def _failures(v: dict[str, float]) -> list[_Constraint]:
    return [c for c in _CONSTRAINTS if not c.ok(v)]


def _interval(name: str, v: dict[str, float]):
    """The allowed interval of ``name`` with the others held: lo, lo_strict, hi, hi_strict,
    and the other parameters of the constraints that set it."""
    info = FIELDS[name]
    lo, lo_s, hi, hi_s = info.low, not info.low_inclusive, info.high, True
    lo_by: tuple[str, ...] = ()
    hi_by: tuple[str, ...] = ()
    for c in _CONSTRAINTS:
        if name not in c.names:
            continue
        b = c.bound(name, v)
        if b is None:
            continue
        side, val, strict = b
        others = tuple(n for n in c.names if n != name)
        if side == "lo" and (val > lo or (val == lo and strict)):
            lo, lo_s, lo_by = val, strict, others
        elif side == "hi" and (val < hi or (val == hi and strict)):
            hi, hi_s, hi_by = val, strict, others
    empty = lo > hi or (lo == hi and (lo_s or hi_s))
    return lo, lo_s, hi, hi_s, (*lo_by, *hi_by), empty


def _blame(failed: list[_Constraint], v: dict[str, float], changed, base) -> str:
    """The parameter to name first: a changed one whose old value fixes every failure,
    else the changed one in most failed constraints, else the first of the first failure."""
    involved = {n for c in failed for n in c.names}
    cands = [n for n in changed if n in involved]
    for n in cands:
        if base is not None and n in base and not _failures({**v, n: base[n]}):
            return n
    cands.sort(key=lambda n: -sum(n in c.names for c in failed))
    for n in cands + list(failed[0].names):
        if not _interval(n, v)[5]:
            return n
    return failed[0].names[0]


def _geometry_message(failed: list[_Constraint], v: dict[str, float], changed, base) -> str:
    name = _blame(failed, v, changed, base)
    first = next(c for c in failed if name in c.names)
    lo, lo_s, hi, hi_s, by, empty = _interval(name, v)
    others = [n for n in FIELDS if n != name and (n in by or n in first.names)]
    held = ", ".join(_with_unit(n, v[n]) for n in others)
    head = f"parameter {_with_unit(name, v[name])}: {first.text(v)}"
    if empty:
        return (f"{head}; no value of {name} is allowed with {held}: change one of "
                f"{', '.join(others)}")
    lt_lo, lt_hi = ("<" if lo_s else "<="), ("<" if hi_s else "<=")
    if math.isfinite(lo) and math.isfinite(hi):
        rng = f"{lo:.6g} {lt_lo} {name} {lt_hi} {hi:.6g}"
    elif math.isfinite(hi):
        rng = f"{name} {lt_hi} {hi:.6g}"
    else:
        rng = f"{name} {'>' if lo_s else '>='} {lo:.6g}"
    return f"{head}; allowed {rng}{_unit(name)} with {held}{_alpha_hint(name, v[name])}"


def validate(p: JointParameters, changed=(), base: dict[str, float] | None = None) -> None:
    """Refuse a non-physical parameter set with a one-line :class:`ParameterError`.

    Checks each field's range, then the geometry: radii in order
    ``R3 < R2 < Rf0 < R1 < Rb``, the shell wall within the flange
    (``R3 <= R0 - t_s/2`` and ``R0 + t_s/2 <= R2``: the shell joins the flange's
    rectangular part, Fig. 2), a flange not wedged to
    nothing (``t_f > 0`` and ``t(R1) > 0``), a modulus that is not given in MPa
    by mistake, and a wedge angle above the self-locking limit ``arctan(mu)``.

    Parameters
    ----------
    p : the parameter set
    changed : symbols the caller changed (in order); a failed geometric constraint
        names the first of them that is involved (``t_s``, not ``R3``, for ``t_s = 0.7``)
    base : the values before the change (a changed symbol whose old value satisfies
        every constraint is the one to blame)
    """
    for name in FIELDS:
        _number(name, getattr(p, name))
    if p.damping_model not in (0.0, 1.0, 2.0, 3.0):
        codes = ", ".join(f"{i} ({n})" for i, n in enumerate(DAMPING_MODELS))
        raise ParameterError(f"parameter damping_model = {_fmt(p.damping_model)} is not a "
                             f"model code; allowed: {codes}")
    if p.E < 1e9:
        raise ParameterError(
            f"parameter E = {p.E:g} Pa is below 1e9 Pa: an elastic modulus in MPa given "
            f"for GPa? (Table 1 prints 71.7 MPa for 71.7 GPa; allowed [1e9, inf) Pa)"
        )
    v = {name: float(getattr(p, name)) for name in FIELDS}
    failed = _failures(v)
    if failed:
        raise ParameterError(_geometry_message(failed, v, tuple(changed), base))


def from_mapping(values: Mapping[str, Any],
                 base: JointParameters | None = None) -> JointParameters:
    """A parameter set from ``{symbol: value}``, starting from ``base`` (baseline).

    Values must be numbers (Python or NumPy; not bools or strings).
    """
    if not isinstance(values, Mapping):
        raise ParameterError(f"parameter values = {_short(values)}: expected a mapping of "
                             f"symbols to numbers")
    base = base or JointParameters()
    for name in values:
        if not isinstance(name, str) or name not in FIELDS:
            raise ParameterError(unknown_symbol_message(name))
    return base.replace(**dict(values))


def parse_assignment(text: str, extra: Mapping[str, FieldInfo] | None = None
                     ) -> tuple[str, float]:
    """Parse ``SYM=VALUE`` (as given to ``--set``); the range is checked by ``replace``.

    ``extra``: symbols accepted besides the joint's (the excitation's ``Z_H``), by symbol.
    """
    extra = extra or {}
    if not isinstance(text, str) or "=" not in text:
        raise ParameterError(f"--set expects SYMBOL=VALUE, got {_short(text)}")
    name, _, value = text.partition("=")
    name = name.strip()
    if not name:
        raise ParameterError(f"--set expects SYMBOL=VALUE, got {_short(text)} (no symbol)")
    if name not in FIELDS and name not in extra:
        raise ParameterError(unknown_symbol_message(name))
    try:
        return name, float(value.strip())
    except ValueError:
        info = extra.get(name)
        allowed = (_allowed(name) if info is None else
                   f"allowed {info.range_text()} {info.unit} ({info.description})")
        raise ParameterError(f"parameter {name} = {_short(value.strip())} is not a number; "
                             f"{allowed}") from None


def _toml_kind(value: Any) -> str:
    """What a TOML value is, for a message (``true (a boolean)``)."""
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"{_short(value)} (a string)"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, _dt.date | _dt.time):
        return f"{value.isoformat()} (a date/time)"
    return _short(value)


def _key(key: str) -> str:
    """A TOML key for a message (a key with odd characters is quoted and cut)."""
    return key if key.isprintable() and len(key) <= 40 else _short(key)


def load_toml(path: str | Path, base: JointParameters | None = None) -> JointParameters:
    """Read a parameter set from TOML: a flat table, or one under ``[parameters]``.

    Beside ``[parameters]`` a file may carry a ``[provenance]`` table (written by
    :func:`save_toml` and by calibration; not read). Refused, with a one-line
    message naming the file: any other table (``[parameter]``: "did you mean
    [parameters]?"), a key outside ``[parameters]`` when that table is present,
    an unknown symbol, and a value that is not a number (booleans, strings,
    arrays, dates).
    """
    from .io import read_toml

    data = read_toml(path, "parameter file", ParameterError)
    where = f"parameter file '{path}'"
    for key, value in data.items():
        if isinstance(value, dict) and key not in TOML_TABLES:
            close = difflib.get_close_matches(key, TOML_TABLES, n=1, cutoff=0.5)
            hint = f"; did you mean [{close[0]}]?" if close else ""
            raise ParameterError(f"{where}: unknown section [{_key(key)}]{hint} (allowed: "
                                 f"{', '.join(f'[{t}]' for t in TOML_TABLES)})")
    if "parameters" in data:
        values = data["parameters"]
        if not isinstance(values, dict):
            raise ParameterError(f"{where}: 'parameters' = {_toml_kind(values)} must be a "
                                 f"table ([parameters])")
        loose = [k for k, v in data.items() if k not in TOML_TABLES]
        if loose:
            raise ParameterError(
                f"{where}: key '{_key(loose[0])}' is outside the [parameters] table; put every "
                f"parameter under [parameters], or write a flat file without that table")
    else:
        values = {k: v for k, v in data.items() if k not in TOML_TABLES}
    for key, value in values.items():
        if key not in FIELDS:
            raise ParameterError(f"{where}: {unknown_symbol_message(key)}")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{where}: parameter {key} = {_toml_kind(value)} is not a "
                                 f"number; {_allowed(key)}")
    try:
        return from_mapping(values, base)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def save_toml(p: JointParameters, path: str | Path, provenance: str | None = None) -> None:
    """Write a parameter set as TOML (with units as comments in a header)."""
    import tomli_w

    doc: dict[str, Any] = {}
    if provenance:
        doc["provenance"] = {"text": provenance}
    doc["parameters"] = p.to_dict()
    Path(path).write_text(tomli_w.dumps(doc))


def check_joint_parameters(name: str, value) -> JointParameters:
    """``value`` if it is a :class:`JointParameters`, else a one-line :class:`InputError`."""
    if not isinstance(value, JointParameters):
        raise InputError(f"{name} = {_short(value)} is not a JointParameters (make one with "
                         f"clampband.JointParameters(...) or clampband.presets.get(name))")
    return value
