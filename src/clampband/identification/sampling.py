"""Bayesian sampling of a model's unknowns: priors, the ensemble sampler, the chain.

Independent of the physical model: the likelihood is any ``log_prob(theta) -> float``
of a parameter vector, the priors are the small frozen classes below, and the sampler
is emcee's affine-invariant ensemble sampler (:class:`emcee.EnsembleSampler`, stretch
move), run in the physical parameters (the priors' densities are in them, so no
Jacobian enters; a proposal outside a prior's support gets ``-inf`` without calling
the likelihood).

- priors: :class:`Uniform`, :class:`Normal` (optionally truncated), :class:`LogNormal`,
  :class:`LogUniform`; :class:`Unknown` (name, unit, prior) and
  :class:`Parameterisation` (the ordered unknowns: log-prior, support, prior draws, the
  maps to and from the unit cube); :func:`priors_from_toml` reads them from TOML;
- :func:`sample_posterior`: the sampler, from a small ball around a point estimate,
  the walkers evaluated through an ordered ``map`` (threads, processes, a cluster);
- :class:`Chain`: the samples after burn-in, their summary, correlation and
  diagnostics (autocorrelation time, effective sample size, :func:`split_rhat`), and
  an xarray Dataset of them;
- :func:`predictive_bands`: quantiles of a model output over posterior draws.
"""

from __future__ import annotations

import abc
import contextlib
import json
import logging
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar

import emcee
import numpy as np
from scipy import special

from ..errors import InputError

#: outcome of one posterior evaluation: the likelihood gave a finite value, it failed
#: (NaN, an infinity or a FloatingPointError), or the prior was zero (not called)
_OK, _FAILED, _OUTSIDE = 0, 1, 2

#: the default start ball: this fraction of each prior's width (``Prior.width``)
START_FRACTION = 1e-3

#: emcee's rule of thumb: a chain longer than this many autocorrelation times
TAU_MULTIPLE = 50

_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
_CENTRAL = (special.ndtr(-3.0), special.ndtr(3.0))  # the +/- 3 sd interval: 99.73 %


# --- priors ------------------------------------------------------------------------------

def _who(kind: str, name: str) -> str:
    return f"{kind} prior of '{name}'" if name else f"{kind} prior"


def _real(value, what: str, who: str, *, infinite: bool = False) -> float:
    """``value`` as a float, else a one-line InputError naming ``who`` and ``what``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{who}: {what} {value!r} is not a number")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not infinite):
        raise InputError(f"{who}: {what} {v:g} is not finite (allowed: a finite number)")
    return v


def _result(x: np.ndarray, values: np.ndarray):
    """A float for a scalar ``x``, else the array ``values``."""
    return float(values) if np.ndim(x) == 0 else values


class Prior(abc.ABC):
    """The interface of every prior: a density of one unknown in physical units.

    Subclasses are frozen dataclasses with ``logpdf(x)`` (``-inf`` outside the
    support), ``cdf(x)``, ``ppf(u)``, ``sample(rng, n)``, ``bounds`` (the support,
    possibly infinite), ``width`` and ``describe()``. ``name`` (keyword, optional)
    names the unknown in error messages and in :class:`Parameterisation`.
    """

    kind: ClassVar[str] = "prior"
    name: str

    @property
    @abc.abstractmethod
    def bounds(self) -> tuple[float, float]:
        """``(low, high)``: the support (``-inf``/``inf`` where unbounded)."""

    @property
    def width(self) -> float:
        """``high - low`` where both bounds are finite, else the width of the central
        99.73 % interval (the +/- 3 sd of a normal); scales the sampler's start ball."""
        lo, hi = self.bounds
        if math.isfinite(lo) and math.isfinite(hi):
            return hi - lo
        return float(self.ppf(_CENTRAL[1]) - self.ppf(_CENTRAL[0]))

    @abc.abstractmethod
    def logpdf(self, x):
        """The log density at ``x`` (a float or an array), ``-inf`` outside the support."""

    @abc.abstractmethod
    def cdf(self, x):
        """The cumulative probability at ``x``."""

    @abc.abstractmethod
    def ppf(self, u):
        """The quantile at probability ``u`` in [0, 1] (the inverse of :meth:`cdf`)."""

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` independent draws (inverse-CDF sampling with ``rng``)."""
        return np.asarray(self.ppf(rng.uniform(size=int(n))), dtype=float)

    @abc.abstractmethod
    def describe(self) -> str:
        """One line: the kind and its numbers, e.g. ``uniform(0.29, 0.31)``."""

    def named(self, name: str) -> Prior:
        """The same prior naming the unknown ``name``."""
        return replace(self, name=name)


def _check_interval(low: float, high: float, who: str) -> None:
    if not low < high:
        raise InputError(f"{who}: low {low:g} must be below high {high:g} "
                         f"(allowed: low < high)")


def _checked_reals(prior: Prior, names: Sequence[str], *, infinite: Sequence[str] = (),
                   positive: Sequence[str] = ()) -> str:
    """Set the fields ``names`` of the frozen ``prior`` to floats (:func:`_real`).

    Parameters
    ----------
    prior : Prior
        A frozen dataclass, in its ``__post_init__``.
    names : sequence of str
        The fields, checked in this order.
    infinite : sequence of str
        Those of ``names`` that may be infinite (a truncation bound).
    positive : sequence of str
        Those that must be ``> 0``, checked after all are numbers.

    Returns
    -------
    str
        The ``who`` that names the prior in its messages (:func:`_who`).
    """
    who = _who(prior.kind, prior.name)
    for n in names:
        object.__setattr__(prior, n, _real(getattr(prior, n), n, who, infinite=n in infinite))
    for n in positive:
        value = getattr(prior, n)
        if value <= 0.0:
            raise InputError(f"{who}: {n} {value:g} must be positive (allowed: {n} > 0)")
    return who


@dataclass(frozen=True)
class _Interval(Prior):
    """The fields, checks and support of a density on ``[low, high]`` (both finite):
    the common part of :class:`Uniform` and :class:`LogUniform`."""

    low: float
    high: float
    name: str = field(default="", kw_only=True, compare=False)

    def __post_init__(self):
        who = _checked_reals(self, ("low", "high"))
        self._check_low(who)
        _check_interval(self.low, self.high, who)

    def _check_low(self, who: str) -> None:
        """A subclass's own condition on ``low`` (before ``low < high`` is checked)."""

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.low, self.high)

    def _inside(self, x: np.ndarray) -> np.ndarray:
        return (x >= self.low) & (x <= self.high)


@dataclass(frozen=True)
class Uniform(_Interval):
    """Uniform density on ``[low, high]`` (both finite)."""

    kind: ClassVar[str] = "uniform"

    def logpdf(self, x):
        x = np.asarray(x, dtype=float)
        return _result(x, np.where(self._inside(x), -math.log(self.high - self.low), -np.inf))

    def cdf(self, x):
        x = np.asarray(x, dtype=float)
        return _result(x, np.clip((x - self.low) / (self.high - self.low), 0.0, 1.0))

    def ppf(self, u):
        u = np.asarray(u, dtype=float)
        return _result(u, self.low + u * (self.high - self.low))

    def describe(self) -> str:
        return f"uniform({self.low:g}, {self.high:g})"


@dataclass(frozen=True)
class LogUniform(_Interval):
    """Log-uniform (Jeffreys) density ``1 / (x log(high / low))`` on ``[low, high]``,
    ``0 < low < high`` finite: uniform in ``log x``."""

    kind: ClassVar[str] = "loguniform"

    def _check_low(self, who: str) -> None:
        if self.low <= 0.0:
            raise InputError(f"{who}: low {self.low:g} must be positive (allowed: 0 < low "
                             f"< high)")

    def logpdf(self, x):
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = -np.log(x) - math.log(math.log(self.high / self.low))
        return _result(x, np.where(self._inside(x), v, -np.inf))

    def cdf(self, x):
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.log(x / self.low) / math.log(self.high / self.low)
        return _result(x, np.clip(np.nan_to_num(u, nan=0.0), 0.0, 1.0))

    def ppf(self, u):
        u = np.asarray(u, dtype=float)
        return _result(u, self.low * (self.high / self.low) ** u)

    def describe(self) -> str:
        return f"loguniform({self.low:g}, {self.high:g})"


@dataclass(frozen=True)
class Normal(Prior):
    """Normal density of ``mean`` and ``sd``, truncated to ``[low, high]`` (renormalised)
    when either is finite; untruncated by default."""

    mean: float
    sd: float
    low: float = -math.inf
    high: float = math.inf
    name: str = field(default="", kw_only=True, compare=False)
    kind: ClassVar[str] = "normal"

    def __post_init__(self):
        who = _checked_reals(self, ("mean", "sd", "low", "high"), infinite=("low", "high"),
                             positive=("sd",))
        _check_interval(self.low, self.high, who)
        if not self._mass() > 0.0:
            raise InputError(f"{who}: the truncation [{self.low:g}, {self.high:g}] holds no "
                             f"probability of normal({self.mean:g}, {self.sd:g}) (allowed: "
                             f"an interval within about 37 sd of the mean)")

    @property
    def truncated(self) -> bool:
        """Whether either bound is finite."""
        return math.isfinite(self.low) or math.isfinite(self.high)

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.low, self.high)

    def _z(self, x):
        return (x - self.mean) / self.sd

    def _upper_tail(self) -> bool:
        # above the mean, work with the upper tail (1 - ndtr loses the digits there)
        return self._z(self.low) > 0.0

    def _mass(self) -> float:
        a, b = self._z(self.low), self._z(self.high)
        if self._upper_tail():
            return float(special.ndtr(-a) - special.ndtr(-b))
        return float(special.ndtr(b) - special.ndtr(a))

    def logpdf(self, x):
        x = np.asarray(x, dtype=float)
        z = self._z(x)
        v = -0.5 * z * z - math.log(self.sd) - _LOG_SQRT_2PI - math.log(self._mass())
        inside = (x >= self.low) & (x <= self.high)
        return _result(x, np.where(inside, v, -np.inf))

    def cdf(self, x):
        x = np.clip(np.asarray(x, dtype=float), self.low, self.high)
        z, a = self._z(x), self._z(self.low)
        if self._upper_tail():
            u = (special.ndtr(-a) - special.ndtr(-z)) / self._mass()
        else:
            u = (special.ndtr(z) - special.ndtr(a)) / self._mass()
        return _result(x, np.clip(u, 0.0, 1.0))

    def ppf(self, u):
        u = np.asarray(u, dtype=float)
        a = self._z(self.low)
        if self._upper_tail():
            z = -special.ndtri(special.ndtr(-a) - u * self._mass())
        else:
            z = special.ndtri(special.ndtr(a) + u * self._mass())
        return _result(u, np.clip(self.mean + self.sd * z, self.low, self.high))

    def describe(self) -> str:
        text = f"normal(mean={self.mean:g}, sd={self.sd:g})"
        if self.truncated:
            text += f" truncated to [{self.low:g}, {self.high:g}]"
        return text


@dataclass(frozen=True)
class LogNormal(Prior):
    """Log-normal density: ``log x`` normal of mean ``log(median)`` and sd ``sigma_log``
    (support ``x > 0``)."""

    median: float
    sigma_log: float
    name: str = field(default="", kw_only=True, compare=False)
    kind: ClassVar[str] = "lognormal"

    def __post_init__(self):
        _checked_reals(self, ("median", "sigma_log"), positive=("median", "sigma_log"))

    @property
    def bounds(self) -> tuple[float, float]:
        return (0.0, math.inf)

    def _z(self, x):
        with np.errstate(divide="ignore", invalid="ignore"):
            return (np.log(x) - math.log(self.median)) / self.sigma_log

    def logpdf(self, x):
        x = np.asarray(x, dtype=float)
        z = self._z(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = -0.5 * z * z - np.log(x) - math.log(self.sigma_log) - _LOG_SQRT_2PI
        return _result(x, np.where(x > 0.0, v, -np.inf))

    def cdf(self, x):
        x = np.asarray(x, dtype=float)
        u = special.ndtr(self._z(np.where(x > 0.0, x, 0.0)))
        return _result(x, np.where(x > 0.0, u, 0.0))

    def ppf(self, u):
        u = np.asarray(u, dtype=float)
        return _result(u, self.median * np.exp(self.sigma_log * special.ndtri(u)))

    def describe(self) -> str:
        return f"lognormal(median={self.median:g}, sigma_log={self.sigma_log:g})"


#: the prior kinds of :func:`priors_from_toml`: class, required keys, optional keys
PRIOR_KINDS: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (Uniform, (), ("low", "high")),
    "loguniform": (LogUniform, (), ("low", "high")),
    "normal": (Normal, ("mean", "sd"), ("low", "high")),
    "lognormal": (LogNormal, ("median", "sigma_log"), ()),
}


# --- unknowns ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Unknown:
    """One unknown: its ``name``, ``unit`` (text, e.g. ``"m"``; ``""`` when none) and
    ``prior`` (renamed to ``name`` so that its messages name it)."""

    name: str
    unit: str
    prior: Prior

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"unknown name {self.name!r}: expected a non-empty text")
        if not isinstance(self.unit, str):
            raise InputError(f"unit of '{self.name}' {self.unit!r}: expected a text")
        if not isinstance(self.prior, Prior):
            raise InputError(f"prior of '{self.name}' {self.prior!r}: expected one of "
                             f"{', '.join(k.__name__ for k, _, _ in PRIOR_KINDS.values())}")
        if self.prior.name != self.name:
            object.__setattr__(self, "prior", self.prior.named(self.name))


@dataclass(frozen=True)
class Parameterisation:
    """The ordered unknowns of a model, and the maps of their parameter vector.

    The sampler runs in the physical parameters ``theta`` (the priors' own units);
    :meth:`to_unit` and :meth:`from_unit` map them to and from the unit cube through
    each prior's CDF (uniform on the cube under the prior), for prior draws and for
    samplers that want a unit cube.

    Parameters
    ----------
    unknowns : sequence of Unknown
        At least one, distinct names.
    """

    unknowns: tuple[Unknown, ...]

    def __post_init__(self):
        unknowns = tuple(self.unknowns)
        if not unknowns:
            raise InputError("unknowns: none given (allowed: at least one)")
        seen: set[str] = set()
        for u in unknowns:
            if not isinstance(u, Unknown):
                raise InputError(f"unknowns: {u!r} is not an Unknown(name, unit, prior)")
            if u.name in seen:
                raise InputError(f"unknowns: '{u.name}' given twice (allowed: distinct names)")
            seen.add(u.name)
        object.__setattr__(self, "unknowns", unknowns)

    @classmethod
    def from_priors(cls, priors, units: Mapping[str, str] | Sequence[str] | None = None):
        """From named priors: a mapping ``name -> Prior`` or a sequence of priors whose
        ``name`` is set (as :func:`priors_from_toml` returns); ``units`` by name or in
        order (``""`` where missing)."""
        if isinstance(priors, Mapping):
            pairs = list(priors.items())
        else:
            pairs = [(p.name if isinstance(p, Prior) else "", p) for p in priors]
        for i, (name, p) in enumerate(pairs):
            if not name:
                raise InputError(f"prior {i} ({p!r}): has no name (give Prior(..., name=...) "
                                 f"or a mapping name -> prior)")
        if units is None:
            unit_of = dict.fromkeys((n for n, _ in pairs), "")
        elif isinstance(units, Mapping):
            unit_of = {n: units.get(n, "") for n, _ in pairs}
        else:
            unit_of = dict(zip((n for n, _ in pairs), units))
        return cls(tuple(Unknown(n, unit_of.get(n, ""), p) for n, p in pairs))

    def __len__(self) -> int:
        return len(self.unknowns)

    @property
    def ndim(self) -> int:
        """The number of unknowns."""
        return len(self.unknowns)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(u.name for u in self.unknowns)

    @property
    def units(self) -> tuple[str, ...]:
        return tuple(u.unit for u in self.unknowns)

    @property
    def priors(self) -> tuple[Prior, ...]:
        return tuple(u.prior for u in self.unknowns)

    @property
    def lower(self) -> np.ndarray:
        """The lower bounds of the supports (``-inf`` where unbounded)."""
        return np.array([p.bounds[0] for p in self.priors])

    @property
    def upper(self) -> np.ndarray:
        """The upper bounds of the supports (``inf`` where unbounded)."""
        return np.array([p.bounds[1] for p in self.priors])

    @property
    def widths(self) -> np.ndarray:
        """Each prior's :attr:`Prior.width`."""
        return np.array([p.width for p in self.priors])

    def log_prior(self, theta) -> float:
        """The joint log prior density (the priors are independent), ``-inf`` outside."""
        total = 0.0
        for p, x in zip(self.priors, np.asarray(theta, dtype=float)):
            total += p.logpdf(x)
            if total == -math.inf:
                break
        return float(total)

    def sample_prior(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, ndim)`` independent draws of the priors."""
        return np.column_stack([p.sample(rng, n) for p in self.priors])

    def to_unit(self, theta) -> np.ndarray:
        """``theta`` (``(..., ndim)``) to the unit cube: each prior's CDF."""
        theta = np.asarray(theta, dtype=float)
        return np.stack([p.cdf(theta[..., i]) for i, p in enumerate(self.priors)], axis=-1)

    def from_unit(self, u) -> np.ndarray:
        """The unit cube (``(..., ndim)``) to ``theta``: each prior's quantile function."""
        u = np.asarray(u, dtype=float)
        return np.stack([np.asarray(p.ppf(u[..., i])) for i, p in enumerate(self.priors)],
                        axis=-1)

    def check_point(self, theta, what: str = "start") -> np.ndarray:
        """``theta`` as a float vector of the unknowns, inside every prior's support,
        else a one-line InputError naming ``what``, the unknown, its value and range."""
        try:
            x = np.asarray(theta, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"{what} {theta!r}: expected {self.ndim} numbers "
                             f"({', '.join(self.names)})") from None
        if x.size != self.ndim:
            raise InputError(f"{what}: {x.size} values for {self.ndim} unknowns "
                             f"({', '.join(self.names)})")
        for u, v in zip(self.unknowns, x):
            lo, hi = u.prior.bounds
            if not math.isfinite(v) or u.prior.logpdf(v) == -math.inf:
                raise InputError(f"{what}: {u.name} = {v:g} is outside its prior "
                                 f"{u.prior.describe()} (allowed [{lo:g}, {hi:g}])")
        return x

    def describe(self) -> list[str]:
        """One line per unknown: ``name [unit]: prior``."""
        return [f"{u.name}" + (f" [{u.unit}]" if u.unit else "") + f": {u.prior.describe()}"
                for u in self.unknowns]


def _as_parameterisation(priors) -> Parameterisation:
    if isinstance(priors, Parameterisation):
        return priors
    if isinstance(priors, Mapping):
        return Parameterisation.from_priors(priors)
    items = tuple(priors)
    if items and all(isinstance(u, Unknown) for u in items):
        return Parameterisation(items)
    return Parameterisation.from_priors(items)


def priors_from_toml(mapping: Mapping | None, names: Sequence[str],
                     default_bounds: Mapping[str, tuple[float, float]]) -> tuple[Prior, ...]:
    """The priors of ``names`` from a parsed TOML table, in the order of ``names``.

    Parameters
    ----------
    mapping : dict or None
        ``{name: {"prior": kind, ...}}``, e.g. ``{"R2": {"prior": "uniform", "low": 0.29,
        "high": 0.31}, "xi": {"prior": "lognormal", "median": 0.05, "sigma_log": 0.5}}``.
        The kinds and their keys: ``uniform`` and ``loguniform`` (``low``, ``high``;
        either missing is taken from ``default_bounds``), ``normal`` (``mean``, ``sd``;
        optional ``low``, ``high``: truncation), ``lognormal`` (``median``,
        ``sigma_log``). ``prior`` defaults to ``uniform``.
    names : sequence of str
        The unknowns; those without an entry get ``Uniform(*default_bounds[name])``.
    default_bounds : mapping name -> (low, high)

    Returns
    -------
    tuple of Prior
        One per name, each named (``prior.name``).

    Raises
    ------
    InputError
        One line: an entry for an unknown not in ``names``, an unknown kind or key
        (listing the allowed ones), a missing or non-numeric value, a bad prior.
    """
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, Mapping):
        raise InputError(f"priors {mapping!r}: expected a table of unknowns "
                         f"({', '.join(names)})")
    extra = [k for k in mapping if k not in names]
    if extra:
        raise InputError(f"priors: '{extra[0]}' is not an unknown here (allowed "
                         f"{', '.join(names)})")
    return tuple(_prior_entry(n, mapping.get(n), default_bounds) for n in names)


def _prior_entry(name: str, entry, default_bounds: Mapping) -> Prior:
    """One unknown's prior from its TOML entry (None: uniform within the default bounds)."""
    if entry is None:
        entry = {}
    if not isinstance(entry, Mapping):
        raise InputError(f"prior of '{name}' {entry!r}: expected a table like "
                         f"{{prior = \"uniform\", low = ..., high = ...}}")
    kind = entry.get("prior", "uniform")
    if not isinstance(kind, str) or kind.strip().lower() not in PRIOR_KINDS:
        raise InputError(f"prior of '{name}': unknown kind {kind!r} (allowed "
                         f"{', '.join(PRIOR_KINDS)})")
    kind = kind.strip().lower()
    cls, required, optional = PRIOR_KINDS[kind]
    allowed = ("prior", *required, *optional)
    for key in entry:
        if key not in allowed:
            raise InputError(f"{kind} prior of '{name}': unknown key '{key}' (allowed "
                             f"{', '.join(allowed)})")
    for key in required:
        if key not in entry:
            raise InputError(f"{kind} prior of '{name}': '{key}' missing (needs "
                             f"{', '.join(required)})")
    values = {k: entry[k] for k in (*required, *optional) if k in entry}
    if cls in (Uniform, LogUniform) and not {"low", "high"} <= set(values):
        bounds = default_bounds.get(name)
        if bounds is None:
            raise InputError(f"{kind} prior of '{name}': no low/high given and no default "
                             f"bounds for it (give low and high)")
        values = {"low": bounds[0], "high": bounds[1], **values}
    return cls(**values, name=name)


# --- the sampler -------------------------------------------------------------------------

class _LogPosterior:
    """``theta -> (log prior + log likelihood, outcome)``; the likelihood is called only
    where the prior is positive, and its failures (NaN, infinities, FloatingPointError)
    give ``-inf`` with outcome ``_FAILED``. Picklable when ``log_prob`` is."""

    def __init__(self, log_prob: Callable, parameterisation: Parameterisation):
        self.log_prob = log_prob
        self.parameterisation = parameterisation

    def __call__(self, theta) -> tuple[float, int]:
        theta = np.array(theta, dtype=float)
        lp = self.parameterisation.log_prior(theta)
        if not lp > -math.inf:
            return -math.inf, _OUTSIDE
        try:
            ll = float(np.asarray(self.log_prob(theta), dtype=float).item())
        except FloatingPointError:
            return -math.inf, _FAILED
        if not math.isfinite(ll):
            return -math.inf, _FAILED
        return lp + ll, _OK


class _MapPool:
    """The ``pool`` emcee is given: its ``map`` evaluates the walkers with ``map_fn``
    and keeps count of the likelihood's calls and failures (here, in the caller's
    process, whatever process ``map_fn`` runs them in)."""

    def __init__(self, map_fn: Callable):
        self.map_fn = map_fn
        self.n_calls = 0
        self.n_failed = 0

    def map(self, fn, points) -> list[float]:
        points = list(points)
        results = list(self.map_fn(fn, points))
        if len(results) != len(points):
            raise InputError(f"map_fn: {len(results)} results for {len(points)} points "
                             f"(allowed: one per point, in order, like map)")
        outcome = np.array([r[1] for r in results], dtype=int)
        self.n_calls += int(np.count_nonzero(outcome != _OUTSIDE))
        self.n_failed += int(np.count_nonzero(outcome == _FAILED))
        return [r[0] for r in results]


def _integer(value, name: str, minimum: int, why: str = "") -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{name} {value!r}: expected an integer >= {minimum}{why}")
    if value < minimum:
        raise InputError(f"{name} {value}: at least {minimum}{why}")
    return int(value)


def _check_settings(ndim: int, walkers, steps, burn, thin) -> tuple[int, int, int | None, int]:
    walkers = _integer(walkers, "walkers", 2 * ndim,
                       f" (twice the {ndim} unknowns, as emcee's ensemble needs)")
    steps = _integer(steps, "steps", 1)
    if burn is not None:
        burn = _integer(burn, "burn", 0)
        if burn >= steps:
            raise InputError(f"burn {burn}: must be below steps {steps} (allowed 0 to "
                             f"{steps - 1})")
    thin = _integer(thin, "thin", 1)
    return walkers, steps, burn, thin


def initial_ball(par: Parameterisation, start: np.ndarray, walkers: int,
                 rng: np.random.Generator, start_scale=None, start_cov=None) -> np.ndarray:
    """``(walkers, ndim)`` starting points: a Gaussian ball around ``start``.

    The ball's sd is ``start_scale`` per unknown (default :data:`START_FRACTION` of each
    prior's :attr:`Prior.width`), or its covariance is ``start_cov``. Points outside a
    prior's bounds are reflected at the bound, then clipped into it (so that walkers stay
    distinct near a bound).
    """
    ndim = par.ndim
    z = rng.standard_normal((walkers, ndim))
    if start_cov is not None:
        if start_scale is not None:
            raise InputError("start_scale and start_cov: give one of them, not both")
        cov = np.asarray(start_cov, dtype=float)
        if cov.shape != (ndim, ndim) or not np.all(np.isfinite(cov)):
            raise InputError(f"start_cov: expected a finite {ndim} x {ndim} covariance, got "
                             f"shape {cov.shape}")
        try:
            chol = np.linalg.cholesky(0.5 * (cov + cov.T))
        except np.linalg.LinAlgError:
            raise InputError("start_cov: not positive definite (allowed: a covariance "
                             "with positive variances)") from None
        points = start + z @ chol.T
    else:
        scale = (START_FRACTION * par.widths if start_scale is None
                 else np.asarray(start_scale, dtype=float))
        scale = np.broadcast_to(scale, (ndim,)) if scale.ndim == 0 else scale
        if scale.shape != (ndim,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise InputError(f"start_scale {np.asarray(start_scale).tolist()!r}: expected "
                             f"{ndim} positive finite sd (one per unknown)")
        points = start + z * scale
    return _inside(points, par.lower, par.upper)


def _inside(points: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``points`` reflected at the bounds they cross, then clipped into them."""
    with np.errstate(invalid="ignore"):
        points = np.where(points < lower, 2.0 * lower - points, points)
        points = np.where(points > upper, 2.0 * upper - points, points)
    return np.clip(points, lower, upper)


def _seeds(seed) -> tuple[np.random.Generator, np.random.RandomState]:
    """The start ball's generator and emcee's (a legacy RandomState), from one seed."""
    ball, moves = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(ball), np.random.RandomState(moves.generate_state(1)[0])


def sample_posterior(log_prob: Callable, priors, start, *, walkers: int = 32,
                     steps: int = 2000, burn: int | None = None, thin: int = 1, seed=0,
                     map_fn: Callable | None = None, progress: Callable | None = None,
                     start_scale=None, start_cov=None) -> Chain:
    """Sample the posterior ``prior(theta) * exp(log_prob(theta))`` with emcee.

    Parameters
    ----------
    log_prob : callable
        ``log_prob(theta) -> float``: the log-likelihood of the parameter vector
        ``theta`` (in the order of ``priors``). Called only inside the priors' supports.
        NaN, an infinity or a ``FloatingPointError`` count as a failure
        (:attr:`Chain.n_failed`) and as ``-inf``. Must be picklable if ``map_fn``
        runs it in other processes.
    priors : Parameterisation, sequence of Unknown, sequence of named Prior, or mapping
        name -> Prior
        The unknowns and their (independent) priors; the log-prior is added here.
    start : sequence of float
        The point estimate (e.g. the least-squares fit), inside the priors' supports.
    walkers : int
        The ensemble's size, at least twice the number of unknowns (emcee's rule).
    steps : int
        Steps of every walker (``walkers * steps`` likelihood evaluations at most).
    burn : int or None
        Steps dropped at the start. None: twice the largest integrated autocorrelation
        time estimated on the whole chain, capped at half the steps.
    thin : int
        Keep every ``thin``-th step after burn-in.
    seed : int or None
        Seeds the start ball and emcee's moves (the same seed, the same chain).
    map_fn : callable or None
        An ordered ``map_fn(fn, iterable) -> list`` evaluating the walkers (threads,
        processes, a cluster); default the builtin ``map``.
    progress : callable or None
        ``progress(done_steps, total_steps)`` after every step.
    start_scale : float or sequence of float, optional
        The start ball's sd per unknown; default :data:`START_FRACTION` of each prior's
        width (:attr:`Prior.width`).
    start_cov : array (ndim, ndim), optional
        The start ball's covariance instead (e.g. the fit's Laplace covariance).

    Returns
    -------
    Chain

    Raises
    ------
    InputError
        A bad setting (one line naming it, its value and the allowed range), ``start``
        outside the priors, or a likelihood that fails at every starting walker.
    """
    par = _as_parameterisation(priors)
    walkers, steps, burn, thin = _check_settings(par.ndim, walkers, steps, burn, thin)
    if not callable(log_prob):
        raise InputError(f"log_prob {log_prob!r}: expected a callable theta -> float")
    for name, fn in (("map_fn", map_fn), ("progress", progress)):
        if fn is not None and not callable(fn):
            raise InputError(f"{name} {fn!r}: expected a callable or None")
    theta0 = par.check_point(start, "start")
    rng_ball, rng_moves = _seeds(seed)
    p0 = initial_ball(par, theta0, walkers, rng_ball, start_scale, start_cov)
    pool = _MapPool(map if map_fn is None else map_fn)
    posterior = _LogPosterior(log_prob, par)
    lp0 = np.asarray(pool.map(posterior, p0), dtype=float)
    if not np.any(np.isfinite(lp0)):
        raise InputError(f"start {theta0.tolist()}: the log-likelihood failed (NaN, "
                         f"-inf or an error) at all {walkers} walkers started around it; "
                         f"start where the model gives a finite likelihood")
    sampler = emcee.EnsembleSampler(walkers, par.ndim, posterior, pool=pool)
    sampler.random_state = rng_moves.get_state()
    for i, _ in enumerate(sampler.sample(emcee.State(p0, log_prob=lp0), iterations=steps)):
        if progress is not None:
            progress(i + 1, steps)
    samples, logp = sampler.get_chain(), sampler.get_log_prob()
    if burn is None:
        burn = default_burn(samples)
    return Chain(names=par.names, units=par.units, samples=samples[burn::thin].copy(),
                 log_prob=logp[burn::thin].copy(),
                 acceptance_fraction=np.asarray(sampler.acceptance_fraction, dtype=float),
                 n_failed=pool.n_failed, burn=burn, thin=thin, n_calls=pool.n_calls,
                 steps_run=steps)


# --- diagnostics -------------------------------------------------------------------------

@contextlib.contextmanager
def _quiet_emcee():
    """emcee's autocorrelation warning off (the diagnostics say it), numpy's too."""
    logger = logging.getLogger("emcee.autocorr")
    disabled = logger.disabled
    logger.disabled = True
    try:
        with np.errstate(divide="ignore", invalid="ignore"):
            yield
    finally:
        logger.disabled = disabled


def autocorr_time(samples) -> np.ndarray:
    """The integrated autocorrelation time (steps) per parameter of ``samples``
    ``(steps, walkers, ndim)``: emcee's estimate (``integrated_time(quiet=True)``, over
    the walkers' mean autocorrelation); NaN for a parameter that never moved."""
    x = np.asarray(samples, dtype=float)
    with _quiet_emcee():
        tau = emcee.autocorr.integrated_time(x, quiet=True)
    tau = np.asarray(tau, dtype=float)
    return np.where(np.isfinite(tau) & (tau > 0), tau, np.nan)


def default_burn(samples) -> int:
    """The default burn-in of a whole chain ``(steps, walkers, ndim)``: twice the largest
    autocorrelation time (:func:`autocorr_time`), capped at half the steps."""
    steps = np.shape(samples)[0]
    tau = autocorr_time(samples)
    cap = steps // 2
    if not np.any(np.isfinite(tau)):
        return cap
    return int(min(math.ceil(2.0 * np.nanmax(tau)), cap))


def split_rhat(samples) -> np.ndarray:
    """The split-R-hat of each parameter, every walker taken as one chain.

    Each walker's ``n`` steps are split into halves of ``m = n // 2`` (the middle step
    dropped when ``n`` is odd), giving ``M = 2 * walkers`` chains; with the chains'
    means ``mean_j`` and variances ``s_j^2`` (``ddof=1``)::

        W = mean_j s_j^2                  (within-chain variance)
        B = m * var_j(mean_j, ddof=1)     (between-chain variance)
        var_plus = (m - 1) / m * W + B / m
        R-hat = sqrt(var_plus / W)

    (Gelman et al., Bayesian Data Analysis, 3rd ed., §11.4). Near 1 when the walkers
    sample the same distribution, above 1.1 or so when they do not. The walkers of an
    ensemble sampler are not independent chains (their moves use each other), so this is
    a heuristic check alongside the autocorrelation time.

    Parameters
    ----------
    samples : array (steps, walkers, ndim) or (steps, walkers)
        At least 4 steps and one walker.

    Returns
    -------
    ndarray (ndim,)
        NaN for a parameter that never moved (``W = B = 0``), inf when the chains are
        each constant at different values.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim == 2:
        x = x[..., None]
    if x.ndim != 3 or x.shape[0] < 4 or x.shape[1] < 1:
        raise InputError(f"split R-hat: samples of shape {x.shape}: expected (steps, "
                         f"walkers, ndim) with at least 4 steps")
    m = x.shape[0] // 2
    chains = np.concatenate([x[:m], x[x.shape[0] - m:]], axis=1)
    w = chains.var(axis=0, ddof=1).mean(axis=0)
    b = m * chains.mean(axis=0).var(axis=0, ddof=1)
    var_plus = (m - 1) / m * w + b / m
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(var_plus / w)


# --- the chain ---------------------------------------------------------------------------

@dataclass
class Chain:
    """The posterior samples of :func:`sample_posterior`, after burn-in and thinning.

    Attributes
    ----------
    names, units : tuple of str
        The unknowns, in the order of the parameter axis.
    samples : ndarray (steps_kept, walkers, ndim)
    log_prob : ndarray (steps_kept, walkers)
        The log posterior (prior + likelihood) of the samples.
    acceptance_fraction : ndarray (walkers,)
        Per walker, over all the steps run.
    n_failed : int
        Likelihood evaluations that failed (NaN, an infinity or a FloatingPointError),
        not counting the proposals the priors rejected.
    burn, thin : int
        The steps dropped at the start; every ``thin``-th step kept after them.
    n_calls : int
        Likelihood evaluations in all.
    steps_run : int
        Steps of every walker, before burn-in and thinning.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    samples: np.ndarray
    log_prob: np.ndarray
    acceptance_fraction: np.ndarray
    n_failed: int
    burn: int
    thin: int
    n_calls: int = 0
    steps_run: int = 0

    @property
    def ndim(self) -> int:
        return self.samples.shape[2]

    @property
    def walkers(self) -> int:
        return self.samples.shape[1]

    def flat(self) -> np.ndarray:
        """``(steps_kept * walkers, ndim)``: the samples of all walkers, step by step."""
        return self.samples.reshape(-1, self.ndim)

    def map_point(self) -> np.ndarray:
        """The sample of the largest log posterior."""
        return self.flat()[int(np.argmax(self.log_prob.reshape(-1)))]

    def summary(self, intervals: tuple[float, float] = (0.05, 0.95)) -> list[dict]:
        """Per parameter: ``name``, ``unit``, ``median``, ``mean``, ``sd``, ``low`` and
        ``high`` (the quantiles ``intervals``) and ``map`` (the sample of the largest log
        posterior)."""
        lo, hi = (float(q) for q in intervals)
        if not 0.0 <= lo < hi <= 1.0:
            raise InputError(f"intervals ({lo:g}, {hi:g}): expected 0 <= low < high <= 1")
        flat = self.flat()
        ql, qm, qh = np.quantile(flat, [lo, 0.5, hi], axis=0)
        mean, sd = flat.mean(axis=0), flat.std(axis=0, ddof=1 if len(flat) > 1 else 0)
        best = self.map_point()
        return [{"name": n, "unit": u, "median": float(qm[i]), "mean": float(mean[i]),
                 "sd": float(sd[i]), "low": float(ql[i]), "high": float(qh[i]),
                 "map": float(best[i])} for i, (n, u) in enumerate(zip(self.names, self.units))]

    def correlation(self) -> np.ndarray:
        """``(ndim, ndim)``: the posterior correlation matrix of the samples."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.atleast_2d(np.corrcoef(self.flat(), rowvar=False))

    def diagnostics(self) -> dict:
        """The sampler's convergence diagnostics, on the kept samples.

        Returns
        -------
        dict
            ``tau`` (ndarray, the integrated autocorrelation time per parameter, in kept
            steps, :func:`autocorr_time`), ``ess`` (``steps_kept * walkers / tau``),
            ``rhat`` (:func:`split_rhat`; NaN below 4 kept steps), ``acceptance_fraction``
            (the walkers' mean), ``steps_kept``, ``walkers``, ``n_failed``,
            ``converged`` (bool: the kept chain is longer than 50 tau for every
            parameter, emcee's rule of thumb) and ``note`` (one line: why not, or the
            margin).
        """
        n, w = self.samples.shape[:2]
        tau = autocorr_time(self.samples)
        with np.errstate(divide="ignore", invalid="ignore"):
            ess = n * w / tau
        rhat = split_rhat(self.samples) if n >= 4 else np.full(self.ndim, np.nan)
        converged, note = self._converged(n, tau)
        return {"tau": tau, "ess": ess, "rhat": rhat,
                "acceptance_fraction": float(np.mean(self.acceptance_fraction)),
                "steps_kept": int(n), "walkers": int(w), "n_failed": int(self.n_failed),
                "converged": converged, "note": note}

    def _converged(self, n: int, tau: np.ndarray) -> tuple[bool, str]:
        bad = [name for name, t in zip(self.names, tau) if not np.isfinite(t)]
        if bad:
            return False, (f"no autocorrelation time for {', '.join(bad)} (a parameter that "
                           f"never moved: too few accepted steps)")
        i = int(np.argmax(tau))
        need = TAU_MULTIPLE * tau[i]
        if n > need:
            return True, ""
        return False, (f"{n} kept steps are fewer than {TAU_MULTIPLE} autocorrelation times "
                       f"of {self.names[i]} ({TAU_MULTIPLE} x {tau[i]:.3g} = {need:.0f}): "
                       f"run longer")

    def to_xarray(self):
        """An xarray Dataset of the chain.

        Dims ``step`` (the step index in the whole run), ``walker`` and ``parameter``;
        variables ``samples``, ``log_prob``, ``acceptance_fraction`` and the per-parameter
        diagnostics ``autocorr_time``, ``ess``, ``rhat``; coordinate ``unit`` along
        ``parameter``; attrs the scalar diagnostics (``converged`` as 0/1, NetCDF has no
        booleans), ``burn``, ``thin``, ``n_failed``, ``n_calls``, ``steps_run`` and
        ``units`` (JSON text ``{name: unit}``).
        """
        import xarray as xr

        d = self.diagnostics()
        n, w = self.samples.shape[:2]
        pdim = ("parameter",)
        data = {
            "samples": (("step", "walker", "parameter"), self.samples,
                        {"long_name": "posterior samples"}),
            "log_prob": (("step", "walker"), self.log_prob,
                         {"long_name": "log posterior (prior + likelihood)"}),
            "acceptance_fraction": (("walker",), self.acceptance_fraction,
                                    {"long_name": "acceptance fraction per walker"}),
            "autocorr_time": (pdim, d["tau"], {"units": "steps",
                                               "long_name": "integrated autocorrelation time"}),
            "ess": (pdim, d["ess"], {"long_name": "effective sample size"}),
            "rhat": (pdim, d["rhat"], {"long_name": "split R-hat over walkers"}),
        }
        coords = {"step": self.burn + self.thin * np.arange(n), "walker": np.arange(w),
                  "parameter": list(self.names), "unit": (pdim, list(self.units))}
        attrs = {"sampler": f"emcee {emcee.__version__} EnsembleSampler (stretch move)",
                 "burn": int(self.burn), "thin": int(self.thin),
                 "n_failed": int(self.n_failed), "n_calls": int(self.n_calls),
                 "steps_run": int(self.steps_run),
                 "acceptance_fraction_mean": d["acceptance_fraction"],
                 "converged": int(d["converged"]), "note": d["note"],
                 "units": json.dumps(dict(zip(self.names, self.units)))}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    @classmethod
    def from_xarray(cls, ds) -> Chain:
        """The chain of a Dataset of :meth:`to_xarray` (e.g. read back from NetCDF)."""
        steps = np.asarray(ds["step"])
        thin = int(ds.attrs.get("thin", 1))
        return cls(names=tuple(str(p) for p in np.asarray(ds["parameter"])),
                   units=tuple(str(u) for u in np.asarray(ds["unit"])),
                   samples=np.asarray(ds["samples"], dtype=float),
                   log_prob=np.asarray(ds["log_prob"], dtype=float),
                   acceptance_fraction=np.asarray(ds["acceptance_fraction"], dtype=float),
                   n_failed=int(ds.attrs.get("n_failed", 0)),
                   burn=int(ds.attrs.get("burn", steps[0] if steps.size else 0)), thin=thin,
                   n_calls=int(ds.attrs.get("n_calls", 0)),
                   steps_run=int(ds.attrs.get("steps_run", 0)))


# --- predictive bands --------------------------------------------------------------------

@dataclass(frozen=True)
class PredictiveBands:
    """Quantiles of a model output over posterior draws.

    Attributes
    ----------
    levels : tuple of float
        The probabilities of the quantiles.
    quantiles : ndarray (len(levels), n_outputs)
        The quantiles of every output over the draws, NaN ignored (NaN where every draw
        was NaN).
    n_draws : int
    n_nan : int
        Draws whose output had a NaN.
    """

    levels: tuple[float, ...]
    quantiles: np.ndarray
    n_draws: int
    n_nan: int

    def band(self, level: float) -> np.ndarray:
        """The quantile at probability ``level`` (one of :attr:`levels`)."""
        for i, q in enumerate(self.levels):
            if math.isclose(q, level, rel_tol=0.0, abs_tol=1e-12):
                return self.quantiles[i]
        raise InputError(f"level {level:g}: not among the quantiles "
                         f"{', '.join(f'{q:g}' for q in self.levels)}")


def predictive_bands(draws_fn: Callable, flat_samples, n_draws: int = 50,
                     quantiles: Sequence[float] = (0.05, 0.5, 0.95), seed=0,
                     map_fn: Callable | None = None) -> PredictiveBands:
    """Quantiles of ``draws_fn(theta)`` over ``n_draws`` random posterior samples.

    Parameters
    ----------
    draws_fn : callable
        ``draws_fn(theta) -> 1-D array``, the same length for every ``theta``.
    flat_samples : array (n, ndim)
        Posterior samples (:meth:`Chain.flat`); drawn without replacement when
        ``n_draws <= n``, else with.
    n_draws : int
    quantiles : sequence of float
        Probabilities in [0, 1].
    seed : int or None
        Seeds the choice of the samples.
    map_fn : callable or None
        An ordered ``map_fn(fn, iterable) -> list`` evaluating the draws (in parallel);
        default the builtin ``map``.

    Returns
    -------
    PredictiveBands
        ``np.nanquantile`` of the outputs along the draws, and the number of draws whose
        output had a NaN.
    """
    flat = np.asarray(flat_samples, dtype=float)
    if flat.ndim == 1:
        flat = flat[:, None]
    if flat.ndim != 2 or flat.shape[0] < 1:
        raise InputError(f"flat_samples of shape {flat.shape}: expected (n, ndim), n >= 1")
    n_draws = _integer(n_draws, "n_draws", 1)
    levels = tuple(float(q) for q in np.atleast_1d(quantiles))
    if not levels or not all(0.0 <= q <= 1.0 for q in levels):
        raise InputError(f"quantiles {list(levels)}: expected probabilities in [0, 1]")
    rng = np.random.default_rng(seed)
    idx = rng.choice(flat.shape[0], size=n_draws, replace=n_draws > flat.shape[0])
    outputs = list((map if map_fn is None else map_fn)(draws_fn, list(flat[idx])))
    values = _stack_outputs(outputs, n_draws)
    n_nan = int(np.count_nonzero(np.isnan(values).any(axis=1)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns give NaN
        q = np.nanquantile(values, levels, axis=0)
    return PredictiveBands(levels=levels, quantiles=np.atleast_2d(q), n_draws=n_draws,
                           n_nan=n_nan)


def _stack_outputs(outputs: list, n_draws: int) -> np.ndarray:
    if len(outputs) != n_draws:
        raise InputError(f"map_fn: {len(outputs)} results for {n_draws} draws (allowed: one "
                         f"per draw, in order, like map)")
    arrays = [np.asarray(o, dtype=float) for o in outputs]
    shapes = {a.shape for a in arrays}
    if len(shapes) != 1 or arrays[0].ndim != 1:
        raise InputError(f"draws_fn: returned shapes {sorted(shapes)}; expected 1-D arrays "
                         f"of one length")
    return np.stack(arrays)
