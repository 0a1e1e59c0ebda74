"""Calibration of the parameters the paper does not give, to the numbers it reports.

Unknowns (default ``R2``, ``R3``, ``t0`` and an effective shell length
``l_s``; ERRATA "Missing from Table 1" and "Known inconsistency") are fitted
by bounded least squares (:func:`scipy.optimize.least_squares`, trust region
reflective, 2-point finite-difference Jacobian) to target features (default:
the paper's 242 Hz linear resonance, 130 Hz primary resonance, the
superharmonic peak near 66 Hz, the subharmonic peak near 254 Hz and jumps
near 412 and 463 Hz).

Each residual is ``(model - target) / (tol * target)``: a target is **met**
when ``|residual| <= 1`` (default ``tol`` 2 %). A jump target is matched to
the nearest model jump (up or down sweep) within ``window`` (default 5 %) of
it; a missing feature (no jump there, no superharmonic bump) gives a fixed
penalty residual, flat in the parameters, so it does not steer the fit.

Bounds come from the geometry (:func:`geometry_bounds`): the shell wall must
sit on the flange's rectangular part (``R3 <= R0 - t_s/2`` and
``R0 + t_s/2 <= R2``), the taper must start inside the wedge head
(``R2 < Rf0``), ``t0`` between one and five shell thicknesses, and
``l_s`` between a quarter and twice Table 1's 0.4 m.

Cost: each evaluation is one ``sweep`` analysis (coarse 5 Hz grid, both
directions, 0.5 Hz local refinement, see :mod:`clampband.studies.features`); a fit takes a few
dozen evaluations. When the targets cannot all be met, :func:`calibrate`
tells which conflict: it refits leaving each target out in turn (a target
whose removal lets all the others be met conflicts with them) and refits
each unmet target alone (one that cannot be met even alone is out of the
model's reach within the bounds). It does not force a match.
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..parameters import FIELDS, JointParameters, ParameterError
from .features import StudyError, normalise_settings, sweep_features
from .runner import check_symbol, resolve_method

PENALTY = 10.0  # residual of a target whose feature the model does not show

CALIBRATION_SWEEP = {"f_min": 40.0, "f_max": 520.0, "step": 5.0, "refine_step": 0.5,
                     "direction": "both"}


@dataclass(frozen=True)
class Target:
    """A feature value to match: ``feature`` of :func:`.features.sweep_features`, or
    ``"jump"`` (nearest jump of either sweep direction within ``window``)."""

    name: str
    feature: str
    value: float
    tol: float = 0.02
    window: float = 0.05

    def model_value(self, feats: dict) -> float:
        if self.feature == "jump":
            # with ``branch_folds`` the folds of every stable branch count as jumps too
            jumps = [j for j in list(feats["jumps_up_hz"]) + list(feats["jumps_down_hz"])
                     + list(feats.get("branch_folds_hz", []))
                     if math.isfinite(j) and abs(j - self.value) <= self.window * self.value]
            return min(jumps, key=lambda j: abs(j - self.value)) if jumps else float("nan")
        return float(feats[self.feature])

    def residual(self, feats: dict) -> float:
        v = self.model_value(feats)
        if not math.isfinite(v):
            return PENALTY
        return (v - self.value) / (self.tol * self.value)


PAPER_TARGETS = (
    Target("linear_resonance", "linear_resonance_hz", 242.0),
    Target("primary_resonance", "resonance_hz", 130.0),
    Target("superharmonic_peak", "superharmonic_hz", 66.0),
    Target("subharmonic_peak", "subharmonic_peak_hz", 254.0),
    Target("jump_412", "jump", 412.0),
    Target("jump_463", "jump", 463.0),
)

DEFAULT_UNKNOWNS = ("R2", "R3", "t0", "l_s")

#: the attractor diagram of ``calibrate(branch_folds=True)``: a band around the jump targets
BRANCH_FOLDS = {"step": 4.0, "samples": 16, "kmax": 6}


def stable_ends(branches, kinds=("fold", "period_doubling", "neimark_sacker")) -> list[dict]:
    """Where a stepped sine along the stable part of a branch leaves it.

    Every special point of ``kinds`` at which a branch's stability changes (stable
    on one side, unstable on the other), as ``{"frequency_hz", "kind",
    "period_multiple", "direction", "amplitude_m", "branch"}``; ``direction`` is
    ``"up"`` when the stable side lies below (a sweep up on it jumps off there),
    else ``"down"``. The same point met on two branches (one branch continued from
    two attractors) is listed once; sorted by frequency.
    """
    out: list[dict] = []
    for ib, b in enumerate(branches):
        n = len(b.value)
        for p in b.special:
            if p.kind not in kinds or n < 2 or not p.confirmed:
                continue  # (a branch point or a balance's artefact: no jump there)
            # the stability change nearest the located point (its index may be off by
            # one or two: the point is located between the tested ones)
            st = np.asarray(b.stable, bool)
            i0 = int(np.clip(p.index, 0, n - 2))
            near = [j for j in range(max(i0 - 3, 0), min(i0 + 4, n - 1)) if st[j] != st[j + 1]]
            if not near:  # e.g. a fold between two unstable parts
                continue
            i = min(near, key=lambda j: abs(j - i0))
            before = bool(st[i])
            side = float(b.value[i] if before else b.value[i + 1])
            e = {"frequency_hz": float(p.value), "kind": p.kind,
                 "period_multiple": int(b.period_multiple),
                 "direction": "up" if side < p.value else "down",
                 "amplitude_m": float(b.amplitude[i if before else i + 1]), "branch": ib}
            if not any(o["kind"] == e["kind"] and o["period_multiple"] == e["period_multiple"]
                       and abs(o["frequency_hz"] - e["frequency_hz"]) <= 1e-4 * e["frequency_hz"]
                       for o in out):
                out.append(e)
    return sorted(out, key=lambda e: e["frequency_hz"])


def stable_branch_folds(params: JointParameters, f_lo: float, f_hi: float, step: float = 4.0,
                 samples: int = 16, kmax: int = 6) -> tuple[list[float], object]:
    """Folds that end a stable part of any branch between ``f_lo`` and ``f_hi`` (Hz).

    Every attractor on the grid ``f_lo..f_hi`` (``step``) is found
    (:func:`clampband.attractors.diagram.attractor_diagram`, ``samples`` per
    frequency, ``k <= kmax``) and every branch through them is continued within
    the band. Returns the fold frequencies (:func:`stable_ends`) and the diagram.
    """
    from ..attractors import JointModel
    from ..attractors.diagram import attractor_diagram

    grid = np.arange(f_lo, f_hi + 1e-9 * f_hi, step)
    d = attractor_diagram(JointModel(params), grid, samples=samples, kmax=kmax,
                          continue_branches=True)
    folds = [e["frequency_hz"] for e in stable_ends(d.branches, kinds=("fold",))
             if f_lo <= e["frequency_hz"] <= f_hi]
    return folds, d


def geometry_bounds(base: JointParameters) -> dict[str, tuple[float, float]]:
    """Bounds of the unknowns that keep the geometry valid (see the module docstring)."""
    wall_in = base.R0 - base.t_s / 2
    wall_out = base.R0 + base.t_s / 2
    return {
        "R3": (wall_in - 0.030, wall_in),
        "R2": (wall_out, base.Rf0 - 0.0005),
        "t0": (base.t_s, 5.0 * base.t_s),
        "l_s": (0.1, 0.8),
        "S": (10e3, 40e3),
        "alpha": (10.0, 20.0),
        "mu": (0.05, 0.2),
    }


def parse_target(text: str) -> Target:
    """``NAME=VALUE`` with NAME a paper target, a sweep feature or ``jump`` (repeatable)."""
    if "=" not in text:
        raise StudyError(f"--target expects NAME=VALUE, got '{text}'")
    name, _, val = text.partition("=")
    name = name.strip()
    try:
        value = float(val)
    except ValueError:
        raise StudyError(f"--target {name}: '{val}' is not a number") from None
    if not (value > 0 and math.isfinite(value)):
        raise StudyError(f"--target {name} = {value}: must be > 0 and finite")
    known = {t.name: t for t in PAPER_TARGETS}
    if name in known:
        return Target(name, known[name].feature, value)
    if name == "jump":
        return Target(f"jump_{value:g}", "jump", value)
    feats = ("resonance_hz", "resonance_amplitude_m", "superharmonic_hz", "subharmonic_peak_hz",
             "subharmonic_start_hz", "subharmonic_end_hz", "linear_resonance_hz",
             "linear_resonance_paper_hz", "gap_max_m")
    if name in feats:
        return Target(name, name, value)
    raise StudyError(f"unknown target '{name}'; allowed: {', '.join(list(known) + ['jump'])}"
                     f" or a feature ({', '.join(feats)})")


@dataclass
class CalibrationResult:
    """The fitted values, per-target residuals, correlations and conflicts."""

    unknowns: list[str]
    bounds: dict[str, tuple[float, float]]
    start: dict[str, float]
    fitted: dict[str, float]
    params: JointParameters
    targets: list[Target]
    achieved: dict[str, float]
    residuals: dict[str, float]
    met: dict[str, bool]
    correlations: np.ndarray
    singular_values: np.ndarray
    evaluations: int
    method: str
    settings: dict
    conflicts: list[str] = field(default_factory=list)
    unreachable: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def all_met(self) -> bool:
        return all(self.met.values())

    def to_json(self) -> dict:
        return {
            "unknowns": self.unknowns,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "start": self.start,
            "fitted": self.fitted,
            "targets": [{"name": t.name, "feature": t.feature, "target": t.value,
                         "tolerance_rel": t.tol, "achieved": self.achieved[t.name],
                         "residual_rel": _rel(self.achieved[t.name], t.value),
                         "met": self.met[t.name]} for t in self.targets],
            "all_targets_met": self.all_met,
            "correlations": self.correlations.tolist(),
            "singular_values": self.singular_values.tolist(),
            "conflicts": self.conflicts,
            "unreachable": self.unreachable,
            "notes": self.notes,
            "evaluations": self.evaluations,
            "method": self.method,
            "wall_time_s": self.wall_time_s,
            **self.extra,
        }

    def to_xarray(self):
        """Targets along ``target``, unknowns along ``unknown``, with units.

        ``target_value``, ``achieved``, ``residual_rel``, ``tolerance_rel``, ``met``;
        ``fitted``, ``start``, ``lower_bound``, ``upper_bound``; ``correlations``
        (unknown x unknown) and ``singular_values``; the fitted parameter set as
        ``param_*`` attributes.
        """
        import xarray as xr

        def common(units, where):  # one units attribute per variable: the shared unit
            return units[0] if len(set(units)) == 1 else f"per row, see {where}"

        tu = [_target_units(t.feature) for t in self.targets]
        uu = [FIELDS[k].unit for k in self.unknowns]
        T = self.targets
        U = self.unknowns

        def tv(values, units, long_name):
            return ("target", np.asarray(values, float), {"units": units,
                                                          "long_name": long_name})

        def uv(values, long_name):
            return ("unknown", np.asarray(values, float), {"units": common(uu, "unknown_units"),
                                                           "long_name": long_name})

        data = {
            "target_value": tv([t.value for t in T], common(tu, "target_units"),
                               "value to match"),
            "achieved": tv([self.achieved[t.name] for t in T], common(tu, "target_units"),
                           "model value at the fit (NaN: the model does not show it)"),
            "residual_rel": tv([_rel(self.achieved[t.name], t.value) for t in T], "1",
                               "(achieved - target) / target"),
            "tolerance_rel": tv([t.tol for t in T], "1", "relative tolerance"),
            "met": ("target", np.array([bool(self.met[t.name]) for t in T])),
            "target_units": ("target", np.array(tu, dtype=str)),
            "target_feature": ("target", np.array([t.feature for t in T], dtype=str)),
            "fitted": uv([self.fitted[k] for k in U], "fitted value"),
            "start": uv([self.start[k] for k in U], "start of the fit"),
            "lower_bound": uv([self.bounds[k][0] for k in U], "lower bound"),
            "upper_bound": uv([self.bounds[k][1] for k in U], "upper bound"),
            "unknown_units": ("unknown", np.array(uu, dtype=str)),
            "correlations": (("unknown", "unknown_b"), np.asarray(self.correlations, float),
                             {"units": "1", "long_name": "correlations of the fitted "
                                                         "unknowns"}),
            "singular_values": ("singular", np.asarray(self.singular_values, float),
                                {"units": "1", "long_name": "singular values of the scaled "
                                                            "Jacobian"}),
        }
        attrs = {"method": self.method, "evaluations": self.evaluations,
                 "all_targets_met": int(self.all_met), "wall_time_s": self.wall_time_s,
                 "conflicts": "; ".join(self.conflicts), "unreachable": "; ".join(
                     self.unreachable), "notes": "; ".join(self.notes),
                 **{f"param_{k}": v for k, v in self.params.to_dict().items()}}
        return xr.Dataset(data, coords={"target": [t.name for t in T], "unknown": U,
                                        "unknown_b": U}, attrs=attrs)

    def plot(self, ax=None, path=None):
        """Each target's residual in units of its tolerance (within +-1: met).

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.studies import plot_calibration

        return finish(plot_calibration(self, ax=ax), path)

    def provenance(self) -> dict:
        """The provenance table written with the preset."""
        return {
            "text": ("Calibrated by 'clampband calibrate' (clampband.studies.calibration): "
                     "bounded least squares of the unknowns to the paper's reported "
                     "frequencies. See the targets table: a target not met is reported, "
                     "not forced. The linear_resonance feature is Eq. (24) as printed "
                     "(k_s/2), so the fitted l_s is an effective shell length (ERRATA, "
                     "'Known inconsistency'); linear_resonance_paper_hz (k_s) is reported "
                     "beside it."),
            "linear_resonance_paper_hz": _finite_or(self.extra.get(
                "linear_resonance_paper_hz", float("nan"))),
            "gap_at_zero_load_m": _finite_or(self.extra.get("gap_at_zero_load_m",
                                                            float("nan"))),
            "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "method": self.method,
            "sweep_settings": str(self.settings),
            "branch_folds": str(self.extra.get("branch_folds", "no")),
            "unknowns": self.unknowns,
            "evaluations": self.evaluations,
            "all_targets_met": self.all_met,
            "conflicts": self.conflicts or ["none"],
            "unreachable": self.unreachable or ["none"],
            "notes": self.notes or ["none"],
            "fitted": {k: {"value": v, "start": self.start[k], "low": self.bounds[k][0],
                           "high": self.bounds[k][1], "unit": FIELDS[k].unit}
                       for k, v in self.fitted.items()},
            "targets": {t.name: {"feature": t.feature, "target": t.value,
                                 "achieved": _finite_or(self.achieved[t.name]),
                                 "residual_rel": _finite_or(_rel(self.achieved[t.name],
                                                                 t.value)),
                                 "tolerance_rel": t.tol, "met": self.met[t.name]}
                        for t in self.targets},
            "correlations": {f"{a}-{b}": float(self.correlations[i, j])
                             for i, a in enumerate(self.unknowns)
                             for j, b in enumerate(self.unknowns) if j > i},
        }

    def save_preset(self, path: str | Path) -> Path:
        """Write the fitted parameter set as a preset TOML with its provenance."""
        import tomli_w

        from ..io import atomic_write

        doc = {"provenance": self.provenance(), "parameters": self.params.to_dict()}
        return atomic_write(path, lambda tmp: tmp.write_text(tomli_w.dumps(doc)))


def _target_units(feature: str) -> str:
    """Units of a target's feature, from its name (jumps and ``*_hz``: Hz)."""
    if feature == "jump" or feature.endswith("_hz"):
        return "Hz"
    return "m" if feature.endswith("_m") else "N" if feature.endswith("_N") else "1"


def _rel(a, b):
    return (a - b) / b if math.isfinite(a) else float("nan")


def _finite_or(v, default="not shown by the model"):
    return v if isinstance(v, float) and math.isfinite(v) else default


class _Objective:
    """Residuals in normalised coordinates ``u in [1, 2]`` (memoised evaluations)."""

    def __init__(self, base, unknowns, bounds, targets, method, settings, folds=None):
        self.base, self.unknowns, self.bounds = base, unknowns, bounds
        self.targets, self.method, self.settings = targets, method, settings
        self.folds = folds  # None, or the band and settings of branch_folds
        self.memo: dict[tuple, dict] = {}

    def params(self, u) -> JointParameters:
        vals = {k: self.bounds[k][0] + (float(ui) - 1.0) * (self.bounds[k][1] - self.bounds[k][0])
                for k, ui in zip(self.unknowns, u)}
        return self.base.replace(**vals)

    def features(self, u) -> dict | None:
        key = tuple(round(float(x), 12) for x in u)
        if key not in self.memo:
            try:
                p = self.params(u)
                feats = sweep_features(p, self.method, self.settings)
                if self.folds is not None:
                    feats = {**feats, "branch_folds_hz": stable_branch_folds(p, **self.folds)[0]}
                self.memo[key] = feats
            except ParameterError:
                self.memo[key] = None
        return self.memo[key]

    def residuals(self, u, targets=None) -> np.ndarray:
        feats = self.features(u)
        targets = self.targets if targets is None else targets
        if feats is None:
            return np.full(len(targets), PENALTY)
        return np.array([t.residual(feats) for t in targets])

    def u_of(self, values: dict) -> np.ndarray:
        return np.array([1.0 + (values[k] - self.bounds[k][0])
                         / (self.bounds[k][1] - self.bounds[k][0]) for k in self.unknowns])


def _fit(obj: _Objective, u0, targets, max_nfev, diff_step):
    from scipy.optimize import least_squares

    return least_squares(lambda u: obj.residuals(u, targets), u0, bounds=(1.0, 2.0),
                         method="trf", diff_step=diff_step, max_nfev=max_nfev, x_scale=1.0,
                         xtol=1e-4, ftol=1e-4, gtol=1e-6)


def _met(r) -> np.ndarray:
    return np.abs(np.asarray(r)) <= 1.0 + 1e-9


def calibrate(targets=PAPER_TARGETS, unknowns=DEFAULT_UNKNOWNS,
              base: JointParameters | None = None, bounds: dict | None = None,
              settings: dict | None = None, method: str = "auto", max_nfev: int = 25,
              starts: int = 2, diff_step: float = 0.02, explain: bool = True,
              sub_nfev: int = 8, log=None, branch_folds: bool | dict = False,
              start: dict | None = None) -> CalibrationResult:
    """Fit ``unknowns`` to ``targets`` by bounded least squares (see the module docstring).

    Parameters
    ----------
    targets : :class:`Target` objects
    unknowns : parameter symbols to fit
    base : the parameter set the others come from (default: baseline)
    bounds : ``{symbol: (low, high)}`` overriding :func:`geometry_bounds`
    settings : ``sweep`` analysis settings (default :data:`CALIBRATION_SWEEP`)
    method : solver (``auto``: exact if it agrees with time)
    max_nfev : residual evaluations per fit (finite-difference Jacobians not counted)
    starts : starting points: the base values (clipped into the bounds), then the
        centre of the box, then corners of a fixed design
    diff_step : finite-difference step, relative, in normalised ``[1, 2]`` coordinates
    explain : when not every target is met, refit without each target and each unmet
        target alone to tell conflicts from unreachable targets
    sub_nfev : evaluations of each of those refits
    log : callable receiving progress lines (or None)
    branch_folds : also match each jump target to the folds of every stable branch,
        not only to the jumps of the from-rest sweeps: each evaluation then adds
        :func:`stable_branch_folds` on the band from the lowest jump target minus its
        window to the highest plus its window (True: :data:`BRANCH_FOLDS`; a dict
        overrides its ``step``, ``samples``, ``kmax``)
    start : starting values of some unknowns (default: those of ``base``)
    """
    import time

    t_start = time.perf_counter()
    base = base or JointParameters()
    unknowns = list(unknowns)
    targets = list(targets)
    if not unknowns:
        raise StudyError("calibration needs at least one unknown parameter")
    if not targets:
        raise StudyError("calibration needs at least one target")
    if len(set(t.name for t in targets)) != len(targets):
        raise StudyError("calibration targets must have distinct names")
    for k in unknowns:
        check_symbol(k)
    if max_nfev < 1 or starts < 1:
        raise StudyError("max_nfev and starts must be >= 1")
    b = {**geometry_bounds(base), **(bounds or {})}
    for k in unknowns:
        if k not in b:
            raise StudyError(f"no bounds for unknown '{k}'; give them")
        lo, hi = b[k]
        if not lo < hi:
            raise StudyError(f"bounds of {k}: ({lo}, {hi}) is empty")
    bnds = {k: (float(b[k][0]), float(b[k][1])) for k in unknowns}
    method = resolve_method(method)
    sweep = normalise_settings("sweep", {**CALIBRATION_SWEEP, **(settings or {})})
    folds = None
    if branch_folds:
        jt = [t for t in targets if t.feature == "jump"]
        if not jt:
            raise StudyError("branch_folds: no jump target to match folds to")
        extra = branch_folds if isinstance(branch_folds, dict) else {}
        unknown = set(extra) - set(BRANCH_FOLDS)
        if unknown:
            raise StudyError(f"branch_folds: unknown setting(s) {', '.join(sorted(unknown))}; "
                             f"allowed: {', '.join(BRANCH_FOLDS)}")
        folds = {**BRANCH_FOLDS, **extra,
                 "f_lo": min(t.value * (1 - t.window) for t in jt),
                 "f_hi": max(t.value * (1 + t.window) for t in jt)}
    obj = _Objective(base, unknowns, bnds, targets, method, sweep, folds)
    say = log or (lambda s: None)

    given = start or {}
    start_vals = {k: min(max(float(given.get(k, getattr(base, k))), bnds[k][0]), bnds[k][1])
                  for k in unknowns}
    u_starts = [np.clip(obj.u_of(start_vals), 1.0, 2.0)]
    design = (0.5, 0.25, 0.75)
    for j in range(1, starts):  # the box centre, then a fixed spread of points
        u_starts.append(np.array([1.0 + (0.5 if j == 1 else design[(j + i) % 3])
                                  for i in range(len(unknowns))]))
    best = None
    for j, u0 in enumerate(u_starts):
        res = _fit(obj, u0, targets, max_nfev, diff_step)
        say(f"start {j + 1}/{len(u_starts)}: cost {res.cost:.4g} after {res.nfev} evaluations")
        if best is None or res.cost < best.cost:
            best = res
    conflicts, unreachable, notes = [], [], []
    if explain and not _met(best.fun).all():
        best = _explain(obj, best, targets, max_nfev, sub_nfev, diff_step, conflicts,
                        unreachable, notes, say)
    u = best.x
    feats = obj.features(u)
    achieved = {t.name: (t.model_value(feats) if feats else float("nan")) for t in targets}
    r = obj.residuals(u)
    met = {t.name: bool(m) for t, m in zip(targets, _met(r))}
    J = np.asarray(best.jac, float)
    scale = np.array([bnds[k][1] - bnds[k][0] for k in unknowns])
    Jp = J / scale  # d residual / d parameter (physical units)
    sv = np.linalg.svd(J, compute_uv=False) if J.size else np.array([])
    cov = np.linalg.pinv(Jp.T @ Jp)
    d = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(d, d)
    corr[~np.isfinite(corr)] = np.nan
    fitted = {k: float(getattr(obj.params(u), k)) for k in unknowns}
    for k in unknowns:
        lo, hi = bnds[k]
        gap = min(fitted[k] - lo, hi - fitted[k])
        if gap < 0.05 * (hi - lo):
            notes.append(f"{k} = {fitted[k]:.6g} is {'at' if gap < 1e-3 * (hi - lo) else 'near'}"
                         f" its bound [{lo:.6g}, {hi:.6g}]")
    if sv.size and (sv[-1] < 1e-6 * max(sv[0], 1e-300)):
        notes.append("the Jacobian is rank deficient: some unknowns are not identifiable "
                     "from these targets (correlations are then from a pseudo-inverse)")
    if feats:
        jumps = sorted({round(j, 2) for j in list(feats["jumps_up_hz"])
                        + list(feats["jumps_down_hz"]) if math.isfinite(j)})
        notes.append("jumps of the fitted set (Hz): " + (", ".join(f"{j:g}" for j in jumps)
                                                          or "none"))
        if "branch_folds_hz" in feats:
            notes.append("folds of stable branches of the fitted set (Hz): "
                         + (", ".join(f"{j:.2f}" for j in feats["branch_folds_hz"]) or "none"))
    from ..static import zero_load_state

    extra = {"linear_resonance_paper_hz": float(feats["linear_resonance_paper_hz"])
             if feats else float("nan"),
             "gap_at_zero_load_m": float(zero_load_state(obj.params(u))),
             # a jump target matched the folds of every stable branch too, or jumps only
             "branch_folds": str(folds) if folds else "no"}
    return CalibrationResult(
        extra=extra,
        unknowns=unknowns, bounds=bnds, start=start_vals, fitted=fitted,
        params=obj.params(u), targets=targets, achieved=achieved,
        residuals={t.name: float(x) for t, x in zip(targets, r)}, met=met,
        correlations=corr, singular_values=sv, evaluations=len(obj.memo), method=method,
        settings=sweep, conflicts=conflicts, unreachable=unreachable, notes=notes,
        wall_time_s=time.perf_counter() - t_start)


def _explain(obj, best, targets, max_nfev, sub_nfev, diff_step, conflicts, unreachable, notes,
             say):
    """Tell conflicting from unreachable targets (and adopt a better fit if one turns up).

    1. Each unmet target alone, started from the evaluated point closest to it
       (for a feature the fit never showed, the corners of the box are
       evaluated first): met alone or unreachable within the bounds.
    2. For each target met alone, a fit of all targets started there; adopted
       if it meets more targets (or as many at a lower cost), so the answer does
       not hinge on the first starting points. (The cost alone would prefer a
       set that shows every feature badly to one that meets most targets and
       lacks one, because a missing feature costs a fixed penalty.)
    3. Leave-one-out fits from the final best point: a target whose removal
       lets all the others be met conflicts with them.
    """
    import itertools

    met = _met(best.fun)
    feats = obj.features(best.x)
    if any(not m and not math.isfinite(t.model_value(feats) if feats else float("nan"))
           for t, m in zip(targets, met)):
        for corner in itertools.product((1.0, 2.0), repeat=len(obj.unknowns)):
            obj.features(np.array(corner))
    alone_at = {}
    for t, m in zip(targets, met):
        if m:
            continue
        seen = [np.array(k) for k, f in obj.memo.items()
                if f is not None and math.isfinite(t.model_value(f))]
        u0 = min(seen, key=lambda k: abs(t.residual(obj.memo[tuple(k)]))) if seen else best.x
        sub = _fit(obj, u0, [t], sub_nfev, diff_step)
        alone = bool(_met(obj.residuals(sub.x, [t]))[0])
        say(f"{t.name} alone: {'met' if alone else 'not met'}")
        if alone:
            alone_at[t.name] = sub.x
            pa = obj.params(sub.x)
            fa = obj.features(sub.x)
            notes.append(f"{t.name} is met alone ({t.model_value(fa):.5g}) at "
                         + ", ".join(f"{k} = {getattr(pa, k):.5g}" for k in obj.unknowns))
            continue
        if not seen:
            what = (f"none of the {len(obj.memo)} parameter sets evaluated, the "
                    f"{2 ** len(obj.unknowns)} corners of the bounds box included, shows this "
                    f"feature" + (f" within {t.window:.0%} of {t.value:g}"
                                  if t.feature == "jump" else ""))
        else:
            fa = obj.features(sub.x)
            what = f"best alone {t.model_value(fa) if fa else float('nan'):.5g} vs {t.value:g}"
        unreachable.append(f"{t.name}: cannot be met even alone within the bounds ({what})")
    for name, ua in alone_at.items():
        res = _fit(obj, ua, targets, max_nfev, diff_step)
        left = [t.name for t, m in zip(targets, _met(res.fun)) if not m]
        say(f"all targets from where {name} is met alone: cost {res.cost:.4g}, unmet: "
            f"{', '.join(left) or 'none'}")
        n_new, n_best = int(_met(res.fun).sum()), int(_met(best.fun).sum())
        if (n_new, -res.cost) > (n_best, -best.cost):
            notes.append(f"adopted the fit started where {name} is met alone ({n_new} targets "
                         f"met, cost {res.cost:.4g}; before {n_best}, {best.cost:.4g})")
            best = res
        else:
            notes.append(f"a fit of all targets started where {name} is met alone meets "
                         f"{n_new} targets (cost {res.cost:.4g}; unmet {', '.join(left)}); "
                         f"kept the fit meeting {n_best}")
        if left and name in left:
            conflicts.append(f"{name} can be met alone, but a fit of all targets started "
                             f"where it is met ends with {', '.join(left)} unmet")
    if _met(best.fun).all():
        conflicts.clear()
        return best
    for t, m in zip(targets, _met(best.fun)):
        if len(targets) < 2:
            break
        others = [s for s in targets if s is not t]
        sub = _fit(obj, best.x, others, sub_nfev, diff_step)
        ok = _met(obj.residuals(sub.x, others))
        say(f"without {t.name}: {int(ok.sum())}/{len(others)} of the others met")
        if ok.all() and not m:
            conflicts.append(f"{t.name} conflicts with the others: without it all the other "
                             f"targets are met, with it they cannot all be")
    return best


def preset_path() -> Path:
    """The shipped ``paper-calibrated`` preset (read by the report).

    :func:`calibrate` and ``clampband calibrate`` never write it on their own: the
    command writes only the file ``--out`` names.
    """
    from .. import presets

    return presets.path("paper-calibrated")
