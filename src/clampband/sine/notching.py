"""Notching: reduce the sine input where the payload or the joint would be overloaded.

Given response limits (payload acceleration, interface axial load, joint
opening), :func:`notch` finds at each frequency of a stepped-sine grid the
input scale factor ``s <= 1`` such that every limited response is within
its limit, ``q(s) = max_i response_i(s) / limit_i <= 1``, with ``q = 1``
(to ``tol``) wherever the full input would exceed a limit.

The joint makes the response depend on the level (it gaps, its stiffness
and damping change), so ``s`` is found by iterating on the nonlinear steady
state: a secant step on ``ln q`` against ``ln s`` (exact for a linear
system) inside a bracket ``[s_ok, s_over]`` that falls back to geometric
bisection. Each trial starts from the state carried from the previous
frequency (a stepped, notch-controlled test). Where the response jumps with
level (a fold of the joint's response) ``q = 1`` may not be reachable; the
largest admissible ``s`` is kept and the point is flagged ``"jump"``.

The notched input is returned as a :class:`~clampband.sine.spec.SineSpec`
whose bands join the grid points with power-law (log-log linear) ramps, so
the swept-sine simulation can be driven by it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..dynamics import DynamicSystem
from ..errors import InputError
from ..parameters import JointParameters
from ..progress import Progress
from .spec import G0_M_S2, Band, SineSpec, SpecError
from .stepped import (
    POINT_QUANTITIES,
    SineResponse,
    add_margins,
    default_grid,
    joint_capacities,
    point_response,
)

#: limit keys in TOML (engineering units) -> (response quantity, factor to SI)
LIMIT_KEYS = {
    "payload_g": ("payload_g", 1.0),
    "interface_force_kN": ("interface_force_N", 1e3),
    "interface_force_N": ("interface_force_N", 1.0),
    "zr_max_mm": ("zr_max_m", 1e-3),
    "zr_max_m": ("zr_max_m", 1.0),
}


class LimitsError(InputError):
    """A bad limits specification (one-line message)."""


@dataclass(frozen=True)
class Limits:
    """Response limits for notching (``None``: not limited).

    Attributes
    ----------
    payload_g : peak payload acceleration ``|z''|`` (g)
    interface_force_N : peak interface axial load ``|T|`` (N)
    zr_max_m : largest joint opening z_r (m); must be > 0 (0 would forbid the touching
        contact the exact solver resolves at picometre openings)
    """

    payload_g: float | None = None
    interface_force_N: float | None = None
    zr_max_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("payload_g", "interface_force_N", "zr_max_m"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise LimitsError(f"limit {name} = {v!r} must be a number > 0")
        if not self.active():
            raise LimitsError("no limits given (payload_g, interface_force_kN, zr_max_mm)")

    def active(self) -> dict[str, float]:
        """``{response quantity: limit}`` of the limits that are set (SI, g)."""
        return {k: float(getattr(self, k)) for k in ("payload_g", "interface_force_N",
                                                     "zr_max_m") if getattr(self, k) is not None}

    def ratio(self, pt) -> tuple[float, str]:
        """``max_i response_i / limit_i`` and the name of the limiting quantity."""
        best, name = -math.inf, ""
        for key, lim in self.active().items():
            v = getattr(pt, key)
            q = v / lim if math.isfinite(v) else math.inf
            if q > best:
                best, name = q, key
        return best, name

    def to_json(self) -> dict:
        return {k: v for k, v in self.active().items()}

    def describe(self) -> str:
        """The limits that are set, in words with engineering units."""
        words = {"payload_g": ("payload acceleration", 1.0, "g"),
                 "interface_force_N": ("interface load", 1e3, "kN"),
                 "zr_max_m": ("joint opening z_r", 1e-3, "mm")}
        return ", ".join(f"{words[k][0]} {v / words[k][1]:g} {words[k][2]}"
                         for k, v in self.active().items())


def load_limits(path: str | Path) -> Limits:
    """Read :class:`Limits` from TOML: ``payload_g``, ``interface_force_kN``, ``zr_max_mm``
    (or ``interface_force_N``, ``zr_max_m``), flat or under ``[limits]``."""
    import difflib

    from ..io import read_toml

    data = read_toml(path, "limits file", LimitsError)
    meta = ("name", "description")  # optional text beside the limits

    def k(key):  # a key for a one-line message
        return key if key.isprintable() and len(key) <= 40 else repr(key)[:60]

    for key, val in data.items():
        if isinstance(val, dict) and key != "limits":
            close = difflib.get_close_matches(key, ["limits"], n=1, cutoff=0.5)
            hint = "; did you mean [limits]?" if close else ""
            raise LimitsError(f"{path}: unknown section [{k(key)}]{hint} (allowed: [limits])")
        if key in meta and not isinstance(val, str):
            raise LimitsError(f"{path}: {key} = {repr(val)[:60]} is not a string")
    if "limits" in data:
        loose = [k for k in data if k not in ("limits", *meta)]
        if loose:
            raise LimitsError(f"{path}: key '{k(loose[0])}' is outside the [limits] table; put "
                              f"every limit under [limits], or write a flat file without it")
        data = data["limits"]
        if not isinstance(data, dict):
            raise LimitsError(f"{path}: 'limits' must be a table ([limits])")
    values: dict[str, float] = {}
    for key, val in data.items():
        if key in meta:
            continue
        if key not in LIMIT_KEYS:
            close = difflib.get_close_matches(key, list(LIMIT_KEYS), n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise LimitsError(f"{path}: unknown limit '{k(key)}'{hint} (allowed: "
                              f"{', '.join(LIMIT_KEYS)})")
        q, factor = LIMIT_KEYS[key]
        if q in values:
            raise LimitsError(f"{path}: limit on {q} given twice")
        if isinstance(val, bool) or not isinstance(val, int | float):
            shown = str(val).lower() if isinstance(val, bool) else repr(val)[:60]
            raise LimitsError(f"{path}: limit {key} = {shown} is not a number; allowed a "
                              f"number > 0")
        try:
            values[q] = float(val) * factor
        except OverflowError:  # an int beyond the float range
            raise LimitsError(f"{path}: limit {key} is too large") from None
    try:
        return Limits(**values)
    except LimitsError as exc:
        raise LimitsError(f"{path}: {exc}") from None


@dataclass
class Notch:
    """One notch: a contiguous frequency range where the input is reduced."""

    f_start_hz: float
    f_end_hz: float
    f_deepest_hz: float
    depth_factor: float  # smallest input / spec
    input_g_at_deepest: float
    limited_by: str  # response quantity that sets the deepest point

    @property
    def depth_dB(self) -> float:
        return 20.0 * math.log10(self.depth_factor)

    def to_json(self) -> dict:
        return {"f_start_hz": self.f_start_hz, "f_end_hz": self.f_end_hz,
                "f_deepest_hz": self.f_deepest_hz, "depth_factor": self.depth_factor,
                "depth_dB": self.depth_dB, "input_g_at_deepest": self.input_g_at_deepest,
                "limited_by": self.limited_by}


@dataclass
class NotchResult:
    """The notched input and the responses with and without it."""

    limits: Limits
    spec: SineSpec
    frequency_hz: np.ndarray  # ascending
    factor: np.ndarray  # notched input / spec input
    limited_by: np.ndarray  # per frequency: quantity at its limit ("" where not notched)
    flags: np.ndarray  # "", "jump" (limit not reachable continuously), "max_iter",
    # "not converged" (a steady state failed: factor and responses NaN)
    ratio: np.ndarray  # q = max response / limit at the notched input
    notched: SineResponse
    notches: list[Notch] = field(default_factory=list)
    iterations: int = 0
    wall_time_s: float = 0.0

    @property
    def notched_input_g(self) -> np.ndarray:
        return self.notched.data["input_g"]

    def notched_spec(self) -> SineSpec:
        """The notched input as a spec: power-law ramps between grid points.

        Frequencies whose notch factor is unknown (a steady state did not
        converge) are left out: the ramp joins their converged neighbours.
        """
        ok = np.isfinite(self.notched_input_g)
        return notched_spec(self.spec, self.frequency_hz[ok], self.notched_input_g[ok] * G0_M_S2)

    def n_failed(self) -> int:
        """Frequencies whose notch factor is unknown (a steady state did not converge)."""
        return int(np.sum(~np.isfinite(self.factor)))

    def to_json(self) -> dict:
        return {"limits": self.limits.to_json(), "frequency_hz": self.frequency_hz.tolist(),
                "notched_input_g": self.notched_input_g.tolist(),
                "notch_factor": self.factor.tolist(),
                "limited_by": [str(s) for s in self.limited_by],
                "flags": [str(s) for s in self.flags],
                "limit_ratio": self.ratio.tolist(),
                "notches": [n.to_json() for n in self.notches],
                "failed_points": self.n_failed(),
                "iterations": self.iterations, "wall_time_s": self.wall_time_s}

    def to_xarray(self):
        """The notched input and the response to it along ``frequency``, with units.

        ``notched_input_g``, ``notch_factor``, ``limit_ratio``, ``limited_by``,
        ``flags`` and the notched stepped response as ``notched_<quantity>``; the
        limits, the notches and the counts as attributes.
        """
        import xarray as xr

        from ..io import dumps
        from .stepped import quantity_variables

        data = {
            "notched_input_g": ("frequency", self.notched_input_g,
                                {"units": "g", "long_name": "notched input acceleration"}),
            "notch_factor": ("frequency", self.factor,
                             {"units": "1", "long_name": "notched input / spec input"}),
            "limit_ratio": ("frequency", self.ratio,
                            {"units": "1", "long_name": "largest response / its limit at the "
                                                        "notched input"}),
            "limited_by": ("frequency", np.asarray(self.limited_by, dtype=str),
                           {"long_name": "quantity at its limit (empty: not notched)"}),
            "flags": ("frequency", np.asarray(self.flags, dtype=str),
                      {"long_name": "jump, max_iter or not converged (empty: none)"}),
            **quantity_variables(self.notched, "stepped sine, notched input",
                                 prefix="notched_"),
        }
        attrs = {"spec_name": self.spec.name, "iterations": self.iterations,
                 "failed_points": self.n_failed(), "wall_time_s": self.wall_time_s,
                 **{f"limit_{k}": v for k, v in self.limits.active().items()},
                 "notches": dumps([n.to_json() for n in self.notches])}
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"})}, attrs=attrs)

    def plot(self, ax=None, path=None):
        """The spec input and the notched input against frequency, notches shaded.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.sine import plot_notch

        return finish(plot_notch(self, ax=ax), path)


def notched_spec(spec: SineSpec, freqs_hz, accel_m_s2) -> SineSpec:
    """A spec through ``(f_j, a_j)`` (Hz, m/s^2), log-log linear between the points."""
    f = np.asarray(freqs_hz, float)
    a = np.asarray(accel_m_s2, float)
    if f.size < 2:
        raise SpecError("a notched spec needs at least two frequencies")
    bands = []
    for j in range(f.size - 1):
        slope = math.log(a[j + 1] / a[j]) / math.log(f[j + 1] / f[j])
        bands.append(Band(float(f[j]), float(f[j + 1]), float(a[j]), True, slope))
    return SineSpec(tuple(bands), name=f"{spec.name} (notched)",
                    description=f"notched from: {spec.description}")


def _solve_factor(system, f, Z, x0, limits, method, settings, tol, max_iter):
    """Largest input factor in (0, 1] with ``q <= 1`` (``q = 1`` within ``tol`` if limited).

    A steady state that does not converge on the way leaves the factor unknown:
    ``(nan, that point, nan, "", "not converged", n)``.
    """
    pt = point_response(system, f, Z, x0, method, settings)
    q, name = limits.ratio(pt)
    n = 1
    if not pt.converged:
        return float("nan"), pt, float("nan"), "", "not converged", n
    if q <= 1.0:
        return 1.0, pt, q, "", "", n
    s_ok, pt_ok, q_ok = 0.0, None, 0.0
    s_over, q_over = 1.0, q
    s, qs = 1.0, q
    flag = ""
    while n < max_iter:
        # secant on ln q vs ln s from the latest point and a bracket end (linear: exponent 1)
        if pt_ok is not None and s_ok > 0 and q_ok > 0 and q_over > q_ok:
            expo = math.log(q_over / q_ok) / math.log(s_over / s_ok)
            expo = min(max(expo, 0.2), 5.0)
        else:
            expo = 1.0
        s_new = s * ((1.0 - 0.5 * tol) / qs) ** (1.0 / expo)  # aim inside [1 - tol, 1]
        lo = s_ok if s_ok > 0 else s_over * 1e-6
        if not (lo < s_new < s_over) or (s_ok > 0 and s_over / s_ok < 1.0 + 1e-9):
            s_new = math.sqrt(lo * s_over)
        pt_new = point_response(system, f, Z * s_new, x0, method, settings)
        q_new, name_new = limits.ratio(pt_new)
        n += 1
        if not pt_new.converged:
            return float("nan"), pt_new, float("nan"), "", "not converged", n
        s, qs = s_new, q_new
        if q_new <= 1.0:
            s_ok, pt_ok, q_ok, name = s_new, pt_new, q_new, name_new
            if q_new >= 1.0 - tol:
                break
        else:
            s_over, q_over = s_new, q_new
        if s_ok > 0 and s_over / s_ok - 1.0 < 1e-4:
            flag = "jump"  # bracket closed across a discontinuity of q(s)
            break
    else:
        flag = "max_iter"
    if pt_ok is None:
        s_ok = 1e-6 * s_over
        pt_ok = point_response(system, f, Z * s_ok, x0, method, settings)
        q_ok, name = limits.ratio(pt_ok)
        flag = flag or "max_iter"
        if not pt_ok.converged:
            return float("nan"), pt_ok, float("nan"), "", "not converged", n + 1
    return s_ok, pt_ok, q_ok, name, flag, n


def notch(params: JointParameters | DynamicSystem, spec: SineSpec, limits: Limits,
          freqs=None, direction: str = "up", method: str = "exact",
          settings: dict | None = None, tol: float = 0.005, max_iter: int = 40,
          progress: bool = False) -> NotchResult:
    """The notched input that keeps every limited response within its limit.

    Parameters
    ----------
    params : JointParameters or DynamicSystem
    spec : SineSpec
        The un-notched input.
    limits : Limits
    freqs : array, optional
        Stepped-sine grid (Hz); default :func:`~clampband.sine.stepped.default_grid`.
    direction : ``"up"`` or ``"down"``: order of the stepped, notch-controlled test
    method : steady-state solver (``"exact"``)
    tol : float
        Where notched, the limiting response ends within ``[1 - tol, 1]`` of its limit.
    max_iter : steady states per frequency at most

    Returns
    -------
    NotchResult
    """
    if direction not in ("up", "down"):
        raise InputError(f"direction = '{direction}'; allowed: up, down")
    if not (0 < tol < 0.5):
        raise InputError(f"tol = {tol} must be in (0, 0.5)")
    system = params if isinstance(params, DynamicSystem) else DynamicSystem.from_params(params)
    f = default_grid(spec) if freqs is None else np.sort(np.asarray(freqs, float))
    order = f if direction == "up" else f[::-1]
    Z = spec.displacement_m(order)
    t0 = time.perf_counter()
    x0 = None
    rows = []
    total = 0
    with Progress(f.size, "notching", enabled=progress) as bar:
        for fi, zi in zip(order, Z):
            s, pt, q, name, flag, n = _solve_factor(system, float(fi), float(zi), x0, limits,
                                                     method, settings, tol, max_iter)
            total += n
            rows.append((s, pt, q, name, flag))
            x0 = pt.x0 if np.all(np.isfinite(pt.x0)) else None
            bar.update(1)
    idx = np.argsort(order)
    rows = [rows[i] for i in idx]
    factor = np.array([r[0] for r in rows])
    pts = [r[1] for r in rows]
    arr = {name: np.array([getattr(p, name) for p in pts], float)
           for name in POINT_QUANTITIES}
    arr["input_g"][~np.isfinite(factor)] = np.nan  # the notched level is not known there
    caps = joint_capacities(system)
    resp = SineResponse("stepped", direction, f, add_margins(arr, caps), caps,
                        status=np.array([p.status for p in pts]),
                        messages=np.array([p.message for p in pts]),
                        attrs={"method": method, "spec": spec.name + " (notched)"},
                        wall_time_s=time.perf_counter() - t0)
    limited = np.array([r[3] if r[0] < 1.0 else "" for r in rows])
    res = NotchResult(limits=limits, spec=spec, frequency_hz=f, factor=factor,
                      limited_by=limited, flags=np.array([r[4] for r in rows]),
                      ratio=np.array([r[2] for r in rows]), notched=resp,
                      iterations=total, wall_time_s=time.perf_counter() - t0)
    res.notches = find_notches(f, factor, arr["input_g"], limited)
    return res


def find_notches(freqs, factor, input_g, limited_by, threshold: float = 1e-3) -> list[Notch]:
    """Contiguous ranges where ``factor < 1 - threshold``, with their deepest point."""
    below = np.asarray(factor) < 1.0 - threshold
    out = []
    i = 0
    n = below.size
    while i < n:
        if not below[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and below[j + 1]:
            j += 1
        k = i + int(np.argmin(factor[i:j + 1]))
        out.append(Notch(f_start_hz=float(freqs[i]), f_end_hz=float(freqs[j]),
                         f_deepest_hz=float(freqs[k]), depth_factor=float(factor[k]),
                         input_g_at_deepest=float(input_g[k]),
                         limited_by=str(limited_by[k])))
        i = j + 1
    return out
