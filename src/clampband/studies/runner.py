"""The study runner: many parameter sets, one analysis each, one Dataset of features.

A :class:`Study` is a base parameter set and a base excitation, either a **grid**
(the outer product of values of any symbols of :data:`~clampband.parameters.FIELDS`,
or of the excitation's ``Z_H``, :data:`~clampband.model.excitation.EXCITATION_FIELDS`)
or a **sample** (N parameter sets, as UQ draws them), an analysis (``sweep``,
``static``, ``steady``; see :mod:`clampband.studies.features`) with its
settings, and a solver method. :func:`run_study` evaluates every case on a
backend (:mod:`clampband.studies.backends`), caches each result on disk
(:mod:`clampband.studies.cache`) and returns one ``xarray.Dataset`` indexed by
the study's parameters, with units of every feature in its attributes.

Beyond the paper, :func:`with_structures` puts a payload and/or an adapter
structure on the joint of every case (the ``sweep``, ``steady`` and ``branch``
analyses then run on :func:`clampband.structures.coupling.coupled_system`);
the structures' matrices are part of each case's description, so of its cache key.

Examples
--------
>>> from clampband.studies.runner import Study, run_study
>>> st = Study.grid_study({"S": [20e3, 30e3]}, analysis="static")
>>> ds = run_study(st, backend="serial", cache=False).dataset
>>> ds["slip_capacity_N"].dims
('S',)
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..model.excitation import (
    EXCITATION_FIELDS,
    HarmonicBase,
    check_amplitude,
    excitation_from,
    harmonic,
    split_symbols,
)
from ..parameters import (
    FIELDS,
    JointParameters,
    ParameterError,
    check_value,
    unknown_symbol_message,
)
from ..progress import Progress
from ..separation.settings import RELEASE_FIELDS
from .cache import CaseCache, case_key, default_dir
from .features import (
    FEATURES_VERSION,
    STATIC_WITH_STRUCTURES,
    UQ_FEATURES,
    StudyError,
    evaluate,
    feature_schema,
    nan_features,
    normalise_settings,
)

MAX_CASES = 200_000


# --- parsing -----------------------------------------------------------------------
def parse_values(symbol: str, text: str) -> np.ndarray:
    """``START:STOP:STEP`` (STOP included when on the grid), ``V1,V2,...`` or ``V``.

    Each value must lie in the parameter's range (:data:`~clampband.parameters.FIELDS`);
    the geometry of each case is checked when the case is built.
    """
    check_symbol(symbol)
    text = str(text).strip()
    shown = f"'{text}'" if text.isprintable() and len(text) <= 60 else repr(text)[:60]
    where = f"{symbol} = {shown}"
    if ":" in text:
        parts = text.split(":")
        try:
            start, stop, step = (float(v) for v in parts)
        except ValueError:
            raise StudyError(f"{where} is not START:STOP:STEP") from None
        if not all(map(math.isfinite, (start, stop, step))):
            raise StudyError(f"{where}: values must be finite")
        if step <= 0 or stop < start:
            raise StudyError(f"{where}: empty range (need START <= STOP and STEP > 0)")
        span = (stop - start) / step  # may overflow to inf for extreme values
        if not math.isfinite(span) or span + 1 > MAX_CASES:
            count = f"{int(span) + 1}" if math.isfinite(span) else "too many"
            raise StudyError(f"{where} gives {count} values; at most {MAX_CASES}")
        vals = start + step * np.arange(int(math.floor(span + 1e-9)) + 1)
    else:
        items = [v.strip() for v in text.split(",")]
        if len(items) > 1 and not items[-1]:
            items.pop()  # a trailing comma ends the list
        if any(items) and not all(items):  # "1,,2": a value left out
            raise StudyError(f"{where}: item {items.index('') + 1} is empty; use "
                             "START:STOP:STEP, V1,V2,... or a number")
        try:
            vals = np.array([float(v) for v in items if v])
        except ValueError:
            raise StudyError(f"{where} is not START:STOP:STEP, V1,V2,... or a number") \
                from None
        if vals.size == 0:
            raise StudyError(f"{where}: empty list of values")
        if not np.all(np.isfinite(vals)):
            raise StudyError(f"{where}: values must be finite")
    for v in (vals.min(), vals.max()):  # the range is an interval: its ends suffice
        if symbol in EXCITATION_FIELDS:
            check_amplitude(float(v), symbol)
        elif symbol in RELEASE_FIELDS:
            _check_release_value(symbol, float(v))
        else:
            check_value(symbol, float(v))
    return vals


def parse_grid_option(text: str) -> tuple[str, np.ndarray]:
    """``SYM=START:STOP:STEP`` (or ``SYM=V1,V2``) as given to ``--grid``."""
    if "=" not in text:
        raise StudyError(f"--grid expects SYM=START:STOP:STEP, got '{text}'")
    sym, _, vals = text.partition("=")
    sym = sym.strip()
    return sym, parse_values(sym, vals)


def symbol_info(symbol: str):
    """The :class:`~clampband.parameters.FieldInfo` of a joint parameter, of the
    excitation's ``Z_H`` or of a release setting (``release_time``, ``band_mass``, ...)."""
    check_symbol(symbol)
    return FIELDS.get(symbol) or EXCITATION_FIELDS.get(symbol) or RELEASE_FIELDS[symbol]


def check_symbol(symbol: str) -> None:
    """A joint parameter's symbol, the excitation's (``Z_H``) or a release setting's (the
    ``release`` analysis), else one line."""
    if symbol not in FIELDS and symbol not in EXCITATION_FIELDS \
            and symbol not in RELEASE_FIELDS:
        raise ParameterError(unknown_symbol_message(symbol))


def _check_release_value(symbol: str, v: float) -> None:
    from ..errors import InputError
    from ..separation.settings import ReleaseSettings

    try:
        ReleaseSettings().replace(**{symbol: v})
    except InputError as exc:
        raise StudyError(str(exc)) from None


def _check_release_symbols(values: dict, analysis: str) -> None:
    """A release setting varies only in the ``release`` analysis, within its range."""
    bad = [s for s in values if s in RELEASE_FIELDS]
    if bad and analysis != "release":
        raise StudyError(f"{bad[0]} is a release setting; allowed with the release analysis "
                         f"only (this study's: {analysis})")
    for sym in bad:
        for v in (values[sym].min(), values[sym].max()):
            _check_release_value(sym, float(v))


# --- method ------------------------------------------------------------------------
_AUTO_METHOD: str | None = None
_AUTO_REASON = ""


def auto_method_reason() -> str:
    """Why ``auto`` chose its method in this process (empty before the first call)."""
    return _AUTO_REASON


def resolve_method(method: str = "auto") -> str:
    """A concrete solver name; ``auto``: ``exact`` if it is registered and agrees with
    ``time`` on a spot check (amplitude within 1 % and the same period at 60, 122 and
    240 Hz on the baseline), else ``time``. The check runs once per process."""
    global _AUTO_METHOD, _AUTO_REASON
    from ..solvers.base import REGISTRY, get_solver

    if method != "auto":
        get_solver(method)  # ValueError on an unknown name
        return method
    if _AUTO_METHOD is not None:
        return _AUTO_METHOD
    choice, reason = "time", "exact solver not registered"
    try:
        exact = get_solver("exact")
        if "exact" in REGISTRY:
            from ..dynamics import DynamicSystem

            system = DynamicSystem.from_params(JointParameters())
            timed = get_solver("time")
            choice, reason = "exact", "exact agrees with time at 60, 122, 240 Hz"
            for f in (60.0, 122.0, 240.0):
                a, b = exact(system).solve(f), timed(system).solve(f)
                amp = [0.5 * float(np.ptp(x.x[:, 0])) if len(x.x) else np.nan for x in (a, b)]
                if not (a.ok and b.ok and a.period_multiple == b.period_multiple
                        and abs(amp[0] - amp[1]) <= 0.01 * abs(amp[1])):
                    choice = "time"
                    reason = (f"exact disagrees with time at {f:g} Hz (amplitude {amp[0]:.4g} "
                              f"vs {amp[1]:.4g} m, period {a.period_multiple} vs "
                              f"{b.period_multiple})")
                    break
    except Exception as exc:  # noqa: BLE001 - any failure of the optional solver: use "time"
        choice = "time"
        reason = f"exact solver failed: {type(exc).__name__}: {str(exc)[:120]}"
    _AUTO_REASON = reason
    _AUTO_METHOD = choice
    return choice


def _method_for(analysis: str, method: str) -> str:
    """The study's solver method; the release has its own integrator (no spot check)."""
    if analysis == "release":
        return "release"
    return resolve_method(method)


# --- the study ---------------------------------------------------------------------
@dataclass
class Study:
    """A set of cases: parameter sets, one analysis each.

    Use :meth:`grid_study` or :meth:`sample_study` to build one.

    Attributes
    ----------
    base : the parameter set the cases modify
    analysis : ``sweep``, ``static`` or ``steady``
    settings : the analysis settings (normalised: defaults filled in)
    method : solver method (concrete; ``auto`` is resolved at construction)
    grid : ``{symbol: values}`` of a grid study (outer product, in this order)
    samples : ``{symbol: values}`` of a sample study (all of length N)
    name : a label kept in the Dataset attributes
    structures : ``{"payload": StructureModel | None, "adapter": ...}`` on the joint of
        every case, or None (the paper's rigid payload and base); see
        :func:`with_structures`
    excitation : the base excitation the cases modify (a grid or sample over ``Z_H``
        changes it; default the paper's 1 mm)
    """

    base: JointParameters
    analysis: str
    settings: dict
    method: str
    grid: dict[str, np.ndarray] | None = None
    samples: dict[str, np.ndarray] | None = None
    name: str = "study"
    attrs: dict = field(default_factory=dict)
    structures: dict | None = None
    excitation: HarmonicBase = field(default_factory=harmonic)

    @classmethod
    def grid_study(cls, grid: dict, analysis: str = "sweep", settings: dict | None = None,
                   base: JointParameters | None = None, method: str = "auto",
                   name: str = "grid", excitation=None) -> Study:
        """The outer product of ``grid`` values (``{symbol: values}``)."""
        if not grid:
            raise StudyError("a grid study needs at least one parameter to vary")
        g = {}
        for sym, vals in grid.items():
            check_symbol(sym)
            v = np.atleast_1d(np.asarray(vals, dtype=float))
            if v.size == 0:
                raise StudyError(f"grid {sym}: empty list of values")
            if len(np.unique(v)) != v.size:
                raise StudyError(f"grid {sym}: repeated values")
            g[sym] = v
        _check_release_symbols(g, analysis)
        n = int(np.prod([v.size for v in g.values()]))
        if n > MAX_CASES:
            raise StudyError(f"the grid has {n} cases; at most {MAX_CASES}")
        st = cls(base or JointParameters(), analysis, normalise_settings(analysis, settings),
                 _method_for(analysis, method), grid=g, name=name, excitation=harmonic(excitation))
        st.parameter_sets()  # refuse invalid combinations now, with a one-line message
        return st

    @classmethod
    def sample_study(cls, samples: dict, analysis: str = "sweep",
                     settings: dict | None = None, base: JointParameters | None = None,
                     method: str = "auto", name: str = "sample", excitation=None) -> Study:
        """N parameter sets given column-wise (``{symbol: N values}``), dimension ``sample``."""
        if not samples:
            raise StudyError("a sample study needs at least one parameter")
        cols = {}
        for sym, vals in samples.items():
            check_symbol(sym)
            cols[sym] = np.atleast_1d(np.asarray(vals, dtype=float))
        _check_release_symbols(cols, analysis)
        sizes = {v.size for v in cols.values()}
        if len(sizes) != 1 or 0 in sizes:
            raise StudyError("sample columns must all have the same, non-zero length")
        st = cls(base or JointParameters(), analysis, normalise_settings(analysis, settings),
                 _method_for(analysis, method), samples=cols, name=name,
                 excitation=harmonic(excitation))
        st.parameter_sets()
        return st

    # -- cases --------------------------------------------------------------
    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(self.grid) if self.grid is not None else ("sample",)

    @property
    def shape(self) -> tuple[int, ...]:
        if self.grid is not None:
            return tuple(v.size for v in self.grid.values())
        return (next(iter(self.samples.values())).size,)

    def overrides(self) -> list[dict[str, float]]:
        """The changed symbols of every case, in C order of :attr:`shape`."""
        if self.grid is not None:
            syms = list(self.grid)
            mesh = np.meshgrid(*self.grid.values(), indexing="ij")
            flat = [m.ravel() for m in mesh]
            return [{s: float(flat[j][i]) for j, s in enumerate(syms)}
                    for i in range(flat[0].size)]
        n = self.shape[0]
        return [{s: float(v[i]) for s, v in self.samples.items()} for i in range(n)]

    def cases(self) -> list[tuple[JointParameters, HarmonicBase]]:
        """``(parameter set, excitation)`` of every case, in C order of :attr:`shape`."""
        out = []
        for ov in self.overrides():
            joint, moved = split_symbols({k: v for k, v in ov.items()
                                          if k not in RELEASE_FIELDS})
            try:
                out.append((self.base.replace(**joint), excitation_from(moved, self.excitation)))
            except ParameterError as exc:
                where = ", ".join(f"{k}={v:g}" for k, v in ov.items())
                raise ParameterError(f"case {where}: {exc}") from None
        return out

    def parameter_sets(self) -> list[JointParameters]:
        """The parameter set of every case (its excitation: :meth:`cases`)."""
        return [p for p, _ in self.cases()]

    def descriptions(self) -> list[dict]:
        """What decides each case's result (hashed into its cache key): with structures,
        their matrices too (:func:`structure_record`)."""
        extra = {}
        if self.structures:
            extra["structures"] = {role: structure_record(s)
                                   for role, s in self.structures.items() if s is not None}
        return [{"params": p.to_dict(), "excitation": {"Z_H": e.amplitude_m},
                 "analysis": self.analysis, "settings": st, "method": self.method,
                 "features_version": FEATURES_VERSION, **extra}
                for (p, e), st in zip(self.cases(), self.case_settings())]

    def case_settings(self) -> list[dict]:
        """The analysis settings of every case: the study's, with the case's release
        settings (``release_time``, ``band_mass``, ...) when it varies them."""
        out = []
        for ov in self.overrides():
            moved = {k: v for k, v in ov.items() if k in RELEASE_FIELDS}
            out.append({**self.settings, **moved} if moved else self.settings)
        return out

    def __len__(self) -> int:
        return int(np.prod(self.shape))


def case_status(features: dict) -> str:
    """``"ok"``, or ``"partial: ..."`` when some of the case's steady states did not converge.

    A partial case's features are read from its converged points only.
    """
    n_failed = int(features.get("n_failed_points", 0) or 0)
    if n_failed:
        n = int(features.get("n_points", 0) or 0)
        return (f"partial: {n_failed} of {n} steady states did not converge (left out of "
                f"the features)")
    return "ok"


def evaluate_case(description: dict) -> dict:
    """Run one case (on whatever backend): ``{"status": "ok"|"partial: ..."|message, ...}``.

    A failure of the case itself (a solver error, an invalid parameter set) is
    part of its result (NaN features, the message as status), so a study never
    stops on one bad case.
    """
    from ..errors import InputError
    from ..solvers.base import SolverError

    analysis, settings = description["analysis"], description["settings"]
    try:
        p = JointParameters(**description["params"])
        structures = {role: structure_from_record(r)
                      for role, r in description.get("structures", {}).items()}
        exc = HarmonicBase(description["excitation"]["Z_H"])
        feats = evaluate(p, analysis, description["method"], settings, structures or None,
                         excitation=exc)
        status = case_status(feats)
    except (SolverError, InputError, FloatingPointError, np.linalg.LinAlgError) as exc:
        # InputError (ParameterError among them): a case's parameter set that the
        # structures or the joint refuse (e.g. damping_model = modal with structures)
        feats = nan_features(analysis, settings)
        status = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    return {"status": status, "features": feats}


# --- running -----------------------------------------------------------------------
@dataclass
class StudyResult:
    """A study's Dataset and how it was obtained."""

    dataset: object  # xarray.Dataset
    n_cases: int
    n_cached: int
    n_computed: int
    n_corrupted: int
    n_failed: int
    backend: str
    wall_time_s: float
    n_partial: int = 0  # cases with some steady states that did not converge

    def summary(self) -> dict:
        return {"cases": self.n_cases, "cases_cached": self.n_cached,
                "cases_computed": self.n_computed, "cache_entries_corrupted": self.n_corrupted,
                "cases_failed": self.n_failed, "cases_partial": self.n_partial,
                "backend": self.backend, "wall_time_s": self.wall_time_s}

    @property
    def complete(self) -> bool:
        """True when every case is "ok" (none failed, none partial)."""
        return self.n_failed == 0 and self.n_partial == 0

    def to_xarray(self):
        """The study's Dataset (features with units, indexed by the study's parameters or
        by ``sample``), with the run's counts as ``run_*`` attributes."""
        ds = self.dataset.copy()
        ds.attrs.update({f"run_{k}": v for k, v in self.summary().items()})
        return ds

    def plot(self, ax=None, path=None):
        """The study's figure: Fig. 15 for a wedge study, Fig. 16 for a preload study,
        feature histograms for a UQ study, else the main feature against the first
        parameter (also what is drawn into ``ax`` when given).

        Saves to ``path`` when given (.png, .svg, .pdf) and returns the
        :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.studies import plot_study

        return finish(plot_study(self.dataset, ax=ax, uq_features=UQ_FEATURES), path)


def _backend_of(backend):
    from .backends import DaskBackend, SerialBackend, make_backend

    if backend is None or backend == "local":
        return make_backend(), True
    if backend == "serial":
        return SerialBackend(), True
    if isinstance(backend, str):
        return DaskBackend(address=backend), True
    return backend, False


def run_study(study: Study, backend=None, cache: str | Path | bool | None = None,
              progress: bool = False) -> StudyResult:
    """Evaluate every case of ``study`` and gather the features in one Dataset.

    Parameters
    ----------
    study : the :class:`Study`
    backend : ``None``/``"local"`` (local Dask cluster, all cores), ``"serial"``, a
        scheduler address ``"tcp://HOST:PORT"``, or a backend object (not closed here)
    cache : folder of the case cache; ``None``/``True``: :func:`~.cache.default_dir`;
        ``False``: no cache
    progress : show a progress bar (cases done, time left) on stderr

    Returns
    -------
    StudyResult
        ``.dataset`` is indexed by the study's parameters (a grid) or by
        ``sample``; it does not depend on the backend nor on the cache.
    """
    t0 = time.perf_counter()
    descs = study.descriptions()
    keys = [case_key(d) for d in descs]
    store = None
    if cache is not False:
        store = CaseCache(default_dir() if cache in (None, True) else cache)
    results: list[dict | None] = [None] * len(descs)
    if store is not None:
        for i, k in enumerate(keys):
            results[i] = store.load(k)
    todo = [i for i, r in enumerate(results) if r is None]
    # identical cases (a repeated grid value) are computed once
    first: dict[str, int] = {}
    for i in todo:
        first.setdefault(keys[i], i)
    unique = sorted(first.values())
    n_cached = len(descs) - len(todo)
    bar = Progress(len(descs), study.name, enabled=progress, unit="case", initial=n_cached)
    backend_name = "none (all cached)"
    if unique:
        be, owned = _backend_of(backend)
        backend_name = be.describe()
        try:
            for j, res in be.map_unordered(evaluate_case, [descs[i] for i in unique],
                                           [keys[i] for i in unique]):
                i = unique[j]
                if store is not None:
                    store.store(keys[i], res, _stored_description(descs[i]))
                for m in todo:
                    if keys[m] == keys[i]:
                        results[m] = res
                        bar.update(1)
        finally:
            if owned:
                be.close()
            bar.close()
    else:
        bar.close()
    ds = assemble(study, results)
    n_partial = sum(1 for r in results if r["status"].startswith("partial"))
    n_failed = sum(1 for r in results if r["status"] != "ok") - n_partial
    return StudyResult(ds, len(descs), n_cached, len(unique),
                       len(store.corrupted) if store else 0, n_failed, backend_name,
                       time.perf_counter() - t0, n_partial)


# --- structures on the joint (beyond the paper) -----------------------------------------
def structure_record(s) -> dict:
    """A :class:`~clampband.structures.model.StructureModel` as a JSON-able dict (exact:
    floats round-trip through the canonical JSON of the cache keys)."""
    def mat(a):
        return None if a is None else np.asarray(a, float).tolist()

    return {"name": s.name, "M": mat(s.M), "K": mat(s.K), "C": mat(s.C),
            "modal_damping": [float(z) for z in s.modal_damping],
            "interface": list(s.interface), "base": list(s.base),
            "dof_names": list(s.dof_names), "recovery": mat(s.recovery),
            "recovery_names": list(s.recovery_names),
            **({"axial": list(s.axial)} if s.axial else {})}


def structure_from_record(r: dict):
    """The structure of a :func:`structure_record`."""
    from ..structures.model import StructureModel

    return StructureModel(M=r["M"], K=r["K"], C=r["C"], modal_damping=tuple(r["modal_damping"]),
                          interface=tuple(r["interface"]), base=tuple(r["base"]),
                          dof_names=tuple(r["dof_names"]), name=r["name"],
                          recovery=r["recovery"], recovery_names=tuple(r["recovery_names"]),
                          axial=tuple(r.get("axial", ())))


def _digest(record: dict) -> str:
    return case_key(record)


def _stored_description(desc: dict) -> dict:
    """The description kept beside a cached result: the structures by name and digest
    only (their matrices are in the key already)."""
    if "structures" not in desc:
        return desc
    return {**desc, "structures": {role: {"name": r["name"], "sha256": _digest(r)}
                                   for role, r in desc["structures"].items()}}


def with_structures(study: Study, payload=None, adapter=None) -> Study:
    """``study`` with a payload and/or an adapter structure on the joint of every case.

    ``payload``, ``adapter``: :class:`~clampband.structures.model.StructureModel`, a file
    or a built-in example name (see :func:`clampband.structures.files.load_structure`).
    The ``sweep``, ``steady`` and ``branch`` (harmonic balance) analyses take them; the
    ``static`` analysis (the joint's own load cycle) and the sweep's worst-case search
    (the paper's model) do not, nor a grid over ``M`` with a payload structure (whose
    own mass replaces it): each refused with one line. The coupled system of the base
    parameter set is built once here, so bad structures are refused before any case runs.
    """
    from ..solvers.base import get_solver
    from ..structures.coupling import coupled_system
    from ..structures.files import load_structure

    if payload is None and adapter is None:
        return study
    if study.analysis == "static":
        raise StudyError(STATIC_WITH_STRUCTURES)
    if study.settings.get("worst_case"):
        raise StudyError("sweep setting worst_case searches the paper's model only; not with "
                         "--payload/--adapter")
    if study.analysis != "branch" and not get_solver(study.method).takes_assemblies:
        raise StudyError(f"method '{study.method}' does not take structures "
                         "(--payload/--adapter)")
    structures = {"payload": None if payload is None else load_structure(payload),
                  "adapter": None if adapter is None else load_structure(adapter)}
    varied = study.grid or study.samples or {}
    if payload is not None and "M" in varied:
        raise StudyError("M (the rigid payload's mass) is not used with --payload: the "
                         "structure's own mass replaces it; vary another parameter")
    coupled_system(study.base, structures["payload"], structures["adapter"])
    attrs = dict(study.attrs)
    for role, s in structures.items():
        if s is not None:
            attrs[role] = s.name
            attrs[f"{role}_sha256"] = _digest(structure_record(s))
    return replace(study, structures=structures, attrs=attrs)


def _attr(v):
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, dict | list | tuple):
        return json.dumps(v, sort_keys=True)
    return v


def assemble(study: Study, results: list[dict]):
    """One Dataset from the case results (in C order of the study's shape)."""
    import xarray as xr

    schema = feature_schema(study.analysis, study.settings)
    shape = study.shape
    dims = study.dims
    data = {}
    for name, meta in schema.items():
        extra = tuple(d[0] for d in meta["dims"])
        eshape = tuple(len(d[1]) for d in meta["dims"])
        arr = np.array([np.asarray(r["features"][name], dtype=float) for r in results])
        arr = arr.reshape(shape + eshape)
        data[name] = (dims + extra, arr, {"units": meta["units"],
                                          "long_name": meta["long_name"]})
    data["status"] = (dims, np.array([r["status"] for r in results], dtype=str).reshape(shape),
                      {"long_name": "case status ('ok', 'partial: ...' or the error)"})
    coords = {}
    for meta in schema.values():
        for dname, dvals, dattrs in meta["dims"]:
            coords[dname] = (dname, np.asarray(dvals), dattrs)
    if study.grid is not None:
        for sym, vals in study.grid.items():
            info = symbol_info(sym)
            coords[sym] = (sym, vals, {"units": info.unit, "long_name": info.description})
    else:
        coords["sample"] = ("sample", np.arange(shape[0]))
        for sym, vals in study.samples.items():
            info = symbol_info(sym)
            coords[sym] = ("sample", vals, {"units": info.unit, "long_name": info.description})
    attrs = {"study": study.name, "analysis": study.analysis, "method": study.method,
             "settings": json.dumps(study.settings, sort_keys=True),
             "features_version": FEATURES_VERSION,
             "varied": ",".join(study.grid or study.samples),
             **{f"param_{k}": v for k, v in study.base.to_dict().items()},
             "excitation_Z_H_m": study.excitation.amplitude_m,
             **{k: _attr(v) for k, v in study.attrs.items()}}
    return xr.Dataset(data, coords=coords, attrs=attrs)
