"""Uncertainty propagation and global sensitivity (Sobol) of study features.

Inputs and their distributions come from a TOML file (as the shipped ``examples/uq.toml``)::

    seed = 1
    [inputs.S]
    distribution = "normal"      # mean, std
    mean = 25e3
    std = 2.5e3
    [inputs.mu]
    distribution = "uniform"     # low, high
    low = 0.10
    high = 0.15
    [inputs.t0]
    distribution = "lognormal"   # median, sigma (of the natural log)
    median = 0.020
    sigma = 0.05

With SALib installed (extra ``uq``), the samples are Saltelli's design
(``SALib.sample.sobol``, first and total order indices, ``N (D + 2)``
cases for ``N`` base samples and ``D`` inputs) and :func:`sobol_indices`
gives first-order ``S1`` and total ``ST`` indices with their 95 % confidence
half-widths. Without SALib the samples are plain Monte Carlo (``N`` cases)
and only the feature distributions are reported.

Distribution parameters are checked: positive spreads, ``low < high``, and a
support that keeps the parameter set valid (``mean +/- 5 std``, the uniform
ends, ``median exp(+/- 5 sigma)`` are each validated against the base set).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.excitation import EXCITATION_FIELDS, check_amplitude
from ..parameters import JointParameters, ParameterError
from .features import UQ_FEATURES, StudyError
from .runner import Study, check_symbol, symbol_info

KINDS = {"normal": ("mean", "std"), "uniform": ("low", "high"),
         "lognormal": ("median", "sigma")}

DEFAULT_INPUTS_TOML = """\
# Uncertain inputs of 'clampband study uq' (SI units, alpha in degrees).
seed = 1

[inputs.S]            # belt preload: assembly scatter of +/- 10 % (1 sigma)
distribution = "normal"
mean = 25e3
std = 2.5e3

[inputs.mu]           # friction coefficient ring / V-segment
distribution = "uniform"
low = 0.10
high = 0.15

[inputs.alpha]        # wedge angle, machining tolerance
distribution = "normal"
mean = 15.0
std = 0.5

[inputs.t0]           # flange thickness (not in Table 1: a wide spread)
distribution = "lognormal"
median = 0.020
sigma = 0.1
"""

UQ_SETTINGS = {"f_min": 40.0, "f_max": 400.0, "step": 5.0, "refine_step": 0.5,
               "direction": "up"}


@dataclass(frozen=True)
class Distribution:
    """One uncertain input."""

    symbol: str
    kind: str
    a: float  # mean | low | median
    b: float  # std | high | sigma

    def support(self) -> tuple[float, float]:
        """The range that must keep the parameter set valid."""
        if self.kind == "normal":
            return self.a - 5 * self.b, self.a + 5 * self.b
        if self.kind == "uniform":
            return self.a, self.b
        return self.a * math.exp(-5 * self.b), self.a * math.exp(5 * self.b)

    def salib(self) -> tuple[str, list[float]]:
        """SALib's name and bounds for this distribution."""
        if self.kind == "normal":
            return "norm", [self.a, self.b]
        if self.kind == "uniform":
            return "unif", [self.a, self.b]
        return "lognorm", [math.log(self.a), self.b]

    def ppf(self, q: np.ndarray) -> np.ndarray:
        """Quantiles (used for plain Monte Carlo)."""
        from scipy import stats

        if self.kind == "normal":
            return stats.norm.ppf(q, self.a, self.b)
        if self.kind == "uniform":
            return self.a + q * (self.b - self.a)
        return self.a * np.exp(self.b * stats.norm.ppf(q))


def parse_inputs(source: str | Path | None = None, base: JointParameters | None = None
                 ) -> tuple[list[Distribution], int]:
    """Distributions and seed from a TOML file (or text); None: the built-in defaults."""
    import tomllib

    base = base or JointParameters()
    if source is None:
        text, where = DEFAULT_INPUTS_TOML, "built-in inputs"
    elif isinstance(source, Path) or (isinstance(source, str) and "\n" not in source):
        path = Path(source)
        try:
            text, where = path.read_text(), f"'{path}'"
        except FileNotFoundError:
            raise StudyError(f"UQ inputs file '{path}' does not exist") from None
    else:
        text, where = source, "UQ inputs"
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{where} is not valid TOML: {exc}") from None
    seed = doc.get("seed", 1)
    if not isinstance(seed, int) or seed < 0:
        raise StudyError(f"{where}: seed must be a non-negative integer")
    table = doc.get("inputs")
    if not isinstance(table, dict) or not table:
        raise StudyError(f"{where}: no [inputs.SYMBOL] tables")
    out = []
    for sym, spec in table.items():
        check_symbol(sym)
        if not isinstance(spec, dict):
            raise StudyError(f"{where}: inputs.{sym} must be a table")
        kind = spec.get("distribution")
        if kind not in KINDS:
            raise StudyError(f"{where}: inputs.{sym}.distribution = {kind!r}; allowed "
                             f"{', '.join(KINDS)}")
        names = KINDS[kind]
        extra = sorted(set(spec) - {"distribution", *names})
        if extra:
            raise StudyError(f"{where}: inputs.{sym}: unknown key '{extra[0]}' for a {kind} "
                             f"distribution (keys: {', '.join(names)})")
        try:
            a, b = (float(spec[n]) for n in names)
        except KeyError as exc:
            raise StudyError(f"{where}: inputs.{sym} ({kind}) needs '{exc.args[0]}'") from None
        except (TypeError, ValueError):
            raise StudyError(f"{where}: inputs.{sym}: {', '.join(names)} must be numbers") \
                from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise StudyError(f"{where}: inputs.{sym}: values must be finite")
        if kind == "normal" and b <= 0:
            raise StudyError(f"{where}: inputs.{sym}: std = {b:g} must be > 0")
        if kind == "uniform" and not a < b:
            raise StudyError(f"{where}: inputs.{sym}: low = {a:g} must be < high = {b:g}")
        if kind == "lognormal" and (a <= 0 or b <= 0):
            raise StudyError(f"{where}: inputs.{sym}: median and sigma must be > 0")
        d = Distribution(sym, kind, a, b)
        for v in d.support():
            try:
                if sym in EXCITATION_FIELDS:  # the excitation's amplitude, not the joint's
                    check_amplitude(v, sym)
                else:
                    base.replace(**{sym: v})
            except ParameterError as exc:
                lo, hi = d.support()
                unit = symbol_info(sym).unit
                raise StudyError(
                    f"{where}: inputs.{sym} ({kind}, support checked {lo:g}..{hi:g} "
                    f"{unit}) leaves the valid range: {exc}") from None
        out.append(d)
    return out, seed


def have_salib() -> bool:
    try:
        import SALib  # noqa: F401
    except ImportError:
        return False
    return True


def problem(dists: list[Distribution]) -> dict:
    """The SALib problem dictionary."""
    return {"num_vars": len(dists), "names": [d.symbol for d in dists],
            "bounds": [d.salib()[1] for d in dists], "dists": [d.salib()[0] for d in dists]}


def draw(dists: list[Distribution], n: int, seed: int = 1, sobol: bool | None = None
         ) -> tuple[np.ndarray, bool]:
    """Samples ``(rows, D)``: Saltelli's design with SALib (``sobol``), else Monte Carlo."""
    if not isinstance(n, int | np.integer) or n <= 0:
        raise StudyError(f"samples = {n}: must be a positive integer")
    sobol = have_salib() if sobol is None else sobol
    if sobol:
        import warnings

        from SALib.sample import sobol as sobol_sample

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # N not a power of 2: still valid, less balanced
            X = sobol_sample.sample(problem(dists), int(n), calc_second_order=False,
                                    seed=seed)
        return np.asarray(X, float), True
    rng = np.random.default_rng(seed)
    q = rng.random((int(n), len(dists)))
    return np.column_stack([d.ppf(q[:, j]) for j, d in enumerate(dists)]), False


def uq_study(dists: list[Distribution], n: int, seed: int = 1,
             base: JointParameters | None = None, settings: dict | None = None,
             method: str = "auto", sobol: bool | None = None, excitation=None) -> Study:
    """A ``sweep`` sample study over the drawn inputs (attribute ``sobol_design``)."""
    X, is_sobol = draw(dists, n, seed, sobol)
    st = Study.sample_study({d.symbol: X[:, j] for j, d in enumerate(dists)}, "sweep",
                            {**UQ_SETTINGS, **(settings or {})}, base=base, method=method,
                            name="uq", excitation=excitation)
    st.attrs.update({"sobol_design": int(is_sobol), "base_samples": int(n), "seed": int(seed),
                     "inputs": ";".join(f"{d.symbol}:{d.kind}({d.a:g},{d.b:g})"
                                        for d in dists)})
    return st


def sobol_indices(ds, dists: list[Distribution], features=UQ_FEATURES) -> dict:
    """``{feature: {"S1", "S1_conf", "ST", "ST_conf"} (lists per input) | {"skipped"}}``."""
    from SALib.analyze import sobol as sobol_analyze

    out = {}
    for name in features:
        y = np.asarray(ds[name].values, float)
        if not np.all(np.isfinite(y)):
            out[name] = {"skipped": f"{int(np.sum(~np.isfinite(y)))} samples without this "
                                    f"feature"}
            continue
        if np.ptp(y) == 0:
            out[name] = {"skipped": "constant over the samples"}
            continue
        r = sobol_analyze.analyze(problem(dists), y, calc_second_order=False,
                                  print_to_console=False, seed=1)
        out[name] = {k: np.asarray(r[k]).tolist() for k in ("S1", "S1_conf", "ST", "ST_conf")}
    return out


def summarise(ds, dists, features=UQ_FEATURES, sobol: bool = True) -> tuple[object, dict]:
    """The sample Dataset with statistics and Sobol indices added, and a JSON summary."""
    import xarray as xr

    stats = {}
    for name in features:
        y = np.asarray(ds[name].values, float)
        fin = y[np.isfinite(y)]
        stats[name] = {
            "units": ds[name].attrs.get("units", ""), "n": int(fin.size),
            "mean": float(np.mean(fin)) if fin.size else float("nan"),
            "std": float(np.std(fin, ddof=1)) if fin.size > 1 else float("nan"),
            **{f"p{q}": float(np.percentile(fin, q)) if fin.size else float("nan")
               for q in (5, 50, 95)}}
    summary = {"inputs": [{"symbol": d.symbol, "distribution": d.kind, "a": d.a, "b": d.b}
                          for d in dists],
               "samples": int(ds.sizes["sample"]), "features": stats}
    out = ds.copy()
    if sobol and bool(ds.attrs.get("sobol_design", 0)):
        idx = sobol_indices(ds, dists, features)
        summary["sobol"] = idx
        names = [d.symbol for d in dists]
        for key in ("S1", "ST", "S1_conf", "ST_conf"):
            arr = np.full((len(features), len(names)), np.nan)
            for i, f in enumerate(features):
                if key in idx[f]:
                    arr[i] = idx[f][key]
            long = {"S1": "first-order Sobol index", "ST": "total Sobol index",
                    "S1_conf": "95 % confidence half-width of S1",
                    "ST_conf": "95 % confidence half-width of ST"}[key]
            out[f"sobol_{key}"] = xr.DataArray(arr, dims=("feature", "input"),
                                               attrs={"units": "1", "long_name": long})
        out = out.assign_coords(feature=("feature", list(features)),
                                input=("input", names))
    else:
        summary["sobol"] = None
        summary["note"] = ("Sobol indices need SALib (pip install 'clampband[uq]') and a "
                           "Saltelli design")
    return out, summary
