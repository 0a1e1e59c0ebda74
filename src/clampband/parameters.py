"""The parameter set of the clamp band joint system.

One frozen dataclass, :class:`JointParameters`, holds every quantity of the
paper's Table 1 plus the ones the paper leaves out. Each field carries its
paper symbol, SI unit, description, allowed range and source in
:data:`FIELDS`; code, TOML files and the CLI use the same symbols, so
``--set t0=0.02`` and ``JointParameters(t0=0.02)`` mean the same thing.

The wedge angle ``alpha`` is stored in **degrees** (as the paper states it);
every formula converts it to radians itself.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError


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
    modulus read as 71.7 GPa, see ERRATA) plus the stated assumptions for the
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
                  "Table 1 (printed 71.7 MPa; read as GPa, ERRATA)")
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
    # --- dynamic model and excitation ---------------------------------------
    xi: float = _f(0.05, "-", "damping ratio of Eq. (21)", 0.0, 1.0, "Sec. 3.4",
                   low_inclusive=True)
    Z_H: float = _f(1e-3, "m", "amplitude of the base displacement excitation", 0.0, INF,
                    "Sec. 5.1")
    eps: float = _f(1e-4, "m/s", "velocity scale of the arc-tangent friction smoothing", 0.0,
                    INF, "assumed: Sec. 3.3 smooths sgn() without a value; 1e-4 m/s is "
                    "converged to 0.2 % in amplitude (eps -> 1e-5, tests and report)")

    # ------------------------------------------------------------------------
    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: float) -> JointParameters:
        """A copy with some fields changed (validated)."""
        unknown = [k for k in changes if k not in FIELDS]
        if unknown:
            raise ParameterError(unknown_symbol_message(unknown[0]))
        return dataclasses.replace(self, **{k: float(v) for k, v in changes.items()})

    def to_dict(self) -> dict[str, float]:
        """Field values by symbol (SI units, ``alpha`` in degrees)."""
        return {name: float(getattr(self, name)) for name in FIELDS}

    @property
    def alpha_rad(self) -> float:
        """Wedge angle in radians."""
        return math.radians(self.alpha)


FIELDS: dict[str, FieldInfo] = {
    f.name: FieldInfo(symbol=f.name, **f.metadata["info"])
    for f in dataclasses.fields(JointParameters)
}


def unknown_symbol_message(name: str) -> str:
    """One-line message for an unknown parameter symbol, with the closest name."""
    close = difflib.get_close_matches(name, list(FIELDS), n=1, cutoff=0.0)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return f"unknown parameter '{name}'{hint} (known: {', '.join(FIELDS)})"


def _check_range(name: str, value: float) -> None:
    info = FIELDS[name]
    if not isinstance(value, int | float) or isinstance(value, bool):
        raise ParameterError(f"parameter {name} = {value!r} is not a number")
    if not math.isfinite(value):
        raise ParameterError(f"parameter {name} = {value} must be finite, allowed "
                             f"{info.range_text()} {info.unit}")
    ok_low = value >= info.low if info.low_inclusive else value > info.low
    if not ok_low or value >= info.high:
        raise ParameterError(
            f"parameter {name} = {value:g} {info.unit} is outside the allowed range "
            f"{info.range_text()} ({info.description})"
        )


def validate(p: JointParameters) -> None:
    """Refuse a non-physical parameter set with a one-line :class:`ParameterError`.

    Checks each field's range, then the geometry: radii in order
    ``R3 < R2 < Rf0 < R1 < Rb``, the shell wall within the flange
    (``R3 <= R0 - t_s/2`` and ``R0 + t_s/2 <= R2``: the shell joins the flange's
    rectangular part, Fig. 2), a flange not wedged to
    nothing (``t_f > 0`` and ``t(R1) > 0``), a modulus that is not given in MPa
    by mistake, and a wedge angle above the self-locking limit ``arctan(mu)``.
    """
    for name in FIELDS:
        _check_range(name, getattr(p, name))
    if p.E < 1e9:
        raise ParameterError(
            f"parameter E = {p.E:g} Pa is below 1e9 Pa: an elastic modulus in MPa given "
            f"for GPa? (Table 1 prints 71.7 MPa for 71.7 GPa; allowed [1e9, inf) Pa)"
        )
    order = [("R3", p.R3), ("R2", p.R2), ("Rf0", p.Rf0), ("R1", p.R1), ("Rb", p.Rb)]
    for (n1, v1), (n2, v2) in zip(order, order[1:]):
        if not v1 < v2:
            raise ParameterError(
                f"radii out of order: {n1} = {v1:g} m must be < {n2} = {v2:g} m "
                f"(required R3 < R2 < Rf0 < R1 < Rb)"
            )
    if p.R3 > p.R0 - p.t_s / 2:
        raise ParameterError(
            f"parameter R3 = {p.R3:g} m: the shell (R0 - t_s/2 = {p.R0 - p.t_s / 2:g} m) "
            f"must sit on the flange, allowed R3 <= R0 - t_s/2"
        )
    if p.R0 + p.t_s / 2 > p.R2:
        raise ParameterError(
            f"parameter R2 = {p.R2:g} m: the shell (outer surface R0 + t_s/2 = "
            f"{p.R0 + p.t_s / 2:g} m) must join the flange's rectangular part, "
            f"allowed R2 >= R0 + t_s/2"
        )
    taper = 2.0 * math.tan(math.radians(p.alpha) / 2.0)
    t_f = p.t0 - (p.Rf0 - p.R2) * taper
    if t_f <= 0:
        raise ParameterError(
            f"parameter t0 = {p.t0:g} m: the wedge thins the flange to nothing at Rf0 "
            f"(t_f = {t_f:g} m); allowed t0 > {(p.Rf0 - p.R2) * taper:g} m"
        )
    t_edge = p.t0 - (p.R1 - p.R2) * taper
    if t_edge <= 0:
        raise ParameterError(
            f"parameter t0 = {p.t0:g} m: the taper closes before the outer edge R1 "
            f"(t(R1) = {t_edge:g} m); allowed t0 > {(p.R1 - p.R2) * taper:g} m"
        )
    lock = math.degrees(math.atan(p.mu))
    if p.alpha <= lock:
        raise ParameterError(
            f"parameter alpha = {p.alpha:g} deg is at or below the self-locking angle "
            f"arctan(mu) = {lock:.3f} deg: Eq. (18)'s denominator sin(a) - mu cos(a) changes "
            f"sign; allowed ({lock:.3f}, 90) deg"
        )


def from_mapping(values: dict[str, Any], base: JointParameters | None = None) -> JointParameters:
    """A parameter set from ``{symbol: value}``, starting from ``base`` (baseline)."""
    base = base or JointParameters()
    for name in values:
        if name not in FIELDS:
            raise ParameterError(unknown_symbol_message(name))
    conv = {}
    for name, value in values.items():
        try:
            conv[name] = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {name} = {value!r} is not a number") from None
    return base.replace(**conv)


def parse_assignment(text: str) -> tuple[str, float]:
    """Parse ``SYM=VALUE`` (as given to ``--set``)."""
    if "=" not in text:
        raise ParameterError(f"--set expects SYMBOL=VALUE, got '{text}'")
    name, _, value = text.partition("=")
    name = name.strip()
    if name not in FIELDS:
        raise ParameterError(unknown_symbol_message(name))
    try:
        return name, float(value)
    except ValueError:
        raise ParameterError(f"parameter {name} = '{value}' is not a number") from None


def load_toml(path: str | Path, base: JointParameters | None = None) -> JointParameters:
    """Read a parameter set from TOML: a flat table, or one under ``[parameters]``."""
    from .io import read_toml

    data = read_toml(path, "parameter file", ParameterError)
    values = data.get("parameters", data)
    values = {k: v for k, v in values.items() if not isinstance(v, dict)}
    return from_mapping(values, base)


def save_toml(p: JointParameters, path: str | Path, provenance: str | None = None) -> None:
    """Write a parameter set as TOML (with units as comments in a header)."""
    import tomli_w

    doc: dict[str, Any] = {}
    if provenance:
        doc["provenance"] = {"text": provenance}
    doc["parameters"] = p.to_dict()
    Path(path).write_text(tomli_w.dumps(doc))
