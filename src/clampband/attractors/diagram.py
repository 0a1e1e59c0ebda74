"""The whole bifurcation diagram over a frequency range: every attractor, every branch.

Like ``global_continuation`` of Attractors.jl, attractors are searched on a
frequency grid and carried from one grid frequency to the next; unlike a
recurrence method, each one is an exact orbit, so its branch can then be
*continued* (pseudo-arclength shooting continuation,
:mod:`clampband.analysis.continuation`) through folds, period doublings and
its unstable parts.

1. **Search** (:func:`clampband.attractors.search.find_attractors`) at each
   grid frequency, ascending, with the phase-0 points of the previous
   frequency's attractors as seeds; then a descending pass that re-seeds each
   frequency from the next higher one (an attractor found only at the top of
   its range is carried down). Attractors added by seeds alone carry basin
   share 0 of the samples (their basin is smaller than the design resolves).
2. **Continuation** of every attractor that no branch continued so far passes
   through (same period multiple, state within :data:`ON_BRANCH_TOL` of the box
   scale at a frequency within one grid step): both directions, until the
   branch leaves the range, closes on itself (an isolated branch, ``closed``),
   runs into a branch already continued (``joined``), or the corrector fails.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..analysis.continuation import (
    Branch,
    ContinuationSettings,
    confirmed_points,
    continue_branch,
    mark_branch_points,
)
from ..analysis.joint_margins import JointLimits, JointMargins, frequency_ranges
from ..errors import InputError
from .model import OrbitModel
from .search import (
    SEARCH_OPTIONS,
    Attractor,
    AttractorSet,
    attractor_margins,
    capacity_summary,
    check_search_arguments,
    find_attractors,
    margin_data_vars,
    wilson_interval,
)

#: a state within this share of the box (scaled max-norm) is on a branch
ON_BRANCH_TOL = 0.05
#: a branch has closed when it comes back within this many median steps of its start
#: (at any of the start orbit's phases), after it had been ARM_STEPS median steps away
CLOSE_FACTOR = 1.5
ARM_STEPS = 20
#: a period-k branch (k > 1) ends where its orbit is period-1 to this scaled distance
RECONNECT_TOL = 0.02


@dataclass
class AttractorDiagram:
    """Attractors per grid frequency and the continued branches through them."""

    frequencies_hz: np.ndarray
    sets: list[AttractorSet]
    branches: list[Branch] = field(default_factory=list)
    folds_hz: list[float] = field(default_factory=list)
    period_doublings_hz: list[float] = field(default_factory=list)
    neimark_sacker_hz: list[float] = field(default_factory=list)
    samples: int = 0
    kmax: int = 0
    seed: int | None = 0
    wall_time_s: float = 0.0
    search_time_s: float = 0.0
    continuation_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)

    def largest_amplitude(self) -> np.ndarray:
        """Largest stable response amplitude per grid frequency (NaN: none found)."""
        return np.array([s.attractors[0].amplitude if s.attractors else math.nan
                         for s in self.sets])

    def from_rest_amplitude(self) -> np.ndarray:
        """Amplitude of the response reached from rest per grid frequency (NaN: none)."""
        return np.array([s.attractors[s.from_rest].amplitude if s.from_rest is not None
                         else math.nan for s in self.sets])

    @property
    def limits(self) -> JointLimits | None:
        """The joint's levels the attractors are compared with (None: no joint)."""
        return next((s.limits for s in self.sets if getattr(s, "limits", None) is not None),
                    None)

    def margins(self) -> JointMargins | None:
        """The joint's margins and flags of the attractors along (frequency, slot), as
        :meth:`to_xarray` (NaN and False in a slot without an attractor); None without a
        joint."""
        n = max([len(s.attractors) for s in self.sets] + [1])
        flat = [s.attractors[j] if j < len(s.attractors) else None
                for s in self.sets for j in range(n)]
        return attractor_margins(self.limits, flat, (len(self.sets), n))

    def largest_line_load(self) -> np.ndarray:
        """The largest tension line load of any attractor per grid frequency (N/m, per
        unit length of ``2 pi R0``; NaN: none found or no joint)."""
        return _row_max(None if self.limits is None else self.margins().line_load_max,
                        len(self.sets))

    def largest_opening(self) -> np.ndarray:
        """The largest opening ``Z_R`` of any attractor per grid frequency (m; NaN: none)."""
        return _row_max(None if self.limits is None else self.margins().opening_max,
                        len(self.sets))

    def slip_out_margin(self, period_multiple: int | None = None) -> tuple[float, float]:
        """``(margin N/m, frequency Hz)``: the smallest margin to slip-out of the attractors
        (of ``period_multiple`` if given) and where; ``(nan, nan)`` if none."""
        m = self.margins()
        if m is None:
            return math.nan, math.nan
        k = np.array([[a.period_multiple for a in s.attractors]
                      + [0] * (m.line_load_max.shape[1] - len(s.attractors))
                      for s in self.sets]).reshape(m.line_load_max.shape)
        margin = np.where(np.isfinite(m.margin_slip_out) & (
            (k == period_multiple) if period_multiple is not None else (k > 0)),
            m.margin_slip_out, np.nan)
        if not np.any(np.isfinite(margin)):
            return math.nan, math.nan
        i, _ = np.unravel_index(int(np.nanargmin(margin)), margin.shape)
        return float(np.nanmin(margin)), float(self.frequencies_hz[i])

    def capacity_lines(self) -> list[str]:
        """Where attractors lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        m = self.margins()
        if m is None:
            return []
        return capacity_summary(self.limits, m, lambda mask: frequency_ranges(
            self.frequencies_hz, np.asarray(mask).any(axis=1)))

    def coexisting(self) -> list[tuple[float, int]]:
        """``(frequency, number of stable responses)`` where there is more than one."""
        return [(float(f), len(s.attractors)) for f, s in zip(self.frequencies_hz, self.sets)
                if len(s.attractors) > 1]

    def _suffix(self) -> str:
        return {"m": "_m", "rad": "_rad"}.get(self.response_unit, "")

    def branch_summary(self) -> list[dict]:
        out = []
        for i, b in enumerate(self.branches):
            st = b.value[b.stable] if len(b.value) else np.array([])
            out.append({
                "branch": i, "period_multiple": b.period_multiple,
                "frequency_span_hz": [float(b.value.min()), float(b.value.max())]
                if len(b.value) else None,
                "stable_span_hz": [float(st.min()), float(st.max())] if len(st) else None,
                f"max_amplitude{self._suffix()}": float(np.nanmax(b.amplitude))
                if len(b.value) else None,
                "points": len(b.value), "end_reason": b.end_reason,
                "closed": bool(b.extra.get("closed", False)),
                "folds_hz": b.points("fold"),
                "period_doublings_hz": b.points("period_doubling"),
                "neimark_sacker_hz": b.points("neimark_sacker")})
        return out

    @property
    def response_unit(self) -> str:
        """Unit of the attractors' and branches' amplitudes (the response component's)."""
        return getattr(self.sets[0], "response_unit", "m") if self.sets else "m"

    def to_json(self, model: OrbitModel | None = None) -> dict:
        u = {"m": "_m", "rad": "_rad"}.get(self.response_unit, "")
        out = {"frequency_hz": self.frequencies_hz.tolist(), "samples": self.samples,
               "kmax": self.kmax, "seed": self.seed,
               "branches": self.branch_summary(),
               "folds_hz": list(self.folds_hz),
               "period_doublings_hz": list(self.period_doublings_hz),
               "neimark_sacker_hz": list(self.neimark_sacker_hz),
               "coexisting": [{"frequency_hz": f, "stable_responses": n}
                              for f, n in self.coexisting()],
               f"largest_amplitude{u}": _nan_none(self.largest_amplitude()),
               f"from_rest_amplitude{u}": _nan_none(self.from_rest_amplitude())}
        m = self.margins()
        if m is not None:
            # per grid frequency, the attractor most loaded; each attractor's own margins
            # are in per_frequency
            out["capacity_limits"] = self.limits.to_json()
            out["largest_line_load_max_N_per_m"] = _nan_none(self.largest_line_load())
            out["largest_opening_max_m"] = _nan_none(self.largest_opening())
            out["beyond_capacity_hz"] = [float(f) for f, b in zip(
                self.frequencies_hz, m.beyond_capacity.any(axis=1)) if b]
            out["beyond_small_displacement_hz"] = [float(f) for f, b in zip(
                self.frequencies_hz, m.beyond_small_displacement.any(axis=1)) if b]
        out.update({"per_frequency": [s.to_json(model) for s in self.sets],
                    "wall_time_s": self.wall_time_s, "search_time_s": self.search_time_s,
                    "continuation_time_s": self.continuation_time_s,
                    "notes": list(self.notes)})
        return out

    def to_xarray(self):
        """Attractors along (frequency, slot) and branch points along ``point``, with units."""
        import xarray as xr

        n = max([len(s.attractors) for s in self.sets] + [1])
        unit = self.response_unit
        shape = (len(self.sets), n)
        amp, mean, share, lo, hi, fl = (np.full(shape, np.nan) for _ in range(6))
        kk = np.zeros(shape, np.int16)
        for i, s in enumerate(self.sets):
            for j, a in enumerate(s.attractors):
                amp[i, j], mean[i, j], share[i, j] = a.amplitude, a.mean, a.basin_fraction
                lo[i, j], hi[i, j] = a.basin_ci
                fl[i, j], kk[i, j] = a.floquet_max_abs, a.period_multiple
        rows = [(i, b, j) for i, b in enumerate(self.branches) for j in range(len(b.value))]
        dims = ("frequency", "slot")
        ds = xr.Dataset(
            {"amplitude": (dims, amp, {"units": unit, "long_name": "attractor amplitude "
                                       "(half peak-to-peak of the response component), "
                                       "largest first"}),
             "mean": (dims, mean, {"units": unit}),
             "period_multiple": (dims, kk, {"units": "1",
                                            "long_name": "k (0: no attractor in this slot)"}),
             "basin_fraction": (dims, share, {"units": "1"}),
             "basin_ci_low": (dims, lo, {"units": "1", "long_name": "95 % Wilson interval"}),
             "basin_ci_high": (dims, hi, {"units": "1"}),
             "floquet_max_abs": (dims, fl, {"units": "1"}),
             "not_settled": ("frequency", np.array([s.not_settled for s in self.sets]),
                             {"units": "1", "long_name": "samples that reached no attractor"}),
             "from_rest_amplitude": ("frequency", self.from_rest_amplitude(),
                                     {"units": unit}),
             "largest_amplitude": ("frequency", self.largest_amplitude(), {"units": unit}),
             "branch_frequency": ("point", np.array([b.value[j] for _, b, j in rows]),
                                  {"units": "Hz"}),
             "branch_amplitude": ("point", np.array([b.amplitude[j] for _, b, j in rows]),
                                  {"units": unit}),
             "branch_stable": ("point", np.array([bool(b.stable[j]) for _, b, j in rows], bool)),
             "branch": ("point", np.array([i for i, _, _ in rows], np.int32),
                        {"units": "1", "long_name": "branch index"}),
             "branch_period_multiple": ("point", np.array([b.period_multiple
                                                           for _, b, _ in rows], np.int16),
                                        {"units": "1"})},
            coords={"frequency": ("frequency", self.frequencies_hz, {"units": "Hz"}),
                    "slot": np.arange(n)},
            attrs={"samples": self.samples, "kmax": self.kmax,
                   "seed": -1 if self.seed is None else self.seed,
                   "folds_hz": np.array(self.folds_hz, float),
                   "period_doublings_hz": np.array(self.period_doublings_hz, float),
                   "wall_time_s": self.wall_time_s})
        m = self.margins()
        if m is not None:
            for k, v in margin_data_vars(m, dims).items():
                ds[k] = v
            ds.attrs.update(self.limits.attrs())
        return ds

    def plot(self, ax=None, path=None, sweep=None, log=True):
        """Branches (stable solid, unstable dashed), attractors as dots sized by basin share,
        ``sweep`` (a from-rest :class:`~clampband.analysis.frf.FrequencyResponse`) on top.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given and
        returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.attractors import plot_diagram
        from ..plotting.common import finish

        return finish(plot_diagram(self, ax=ax, sweep=sweep, log=log), path)


def _nan_none(a):
    return [None if not math.isfinite(v) else float(v) for v in a]


def _row_max(a, n: int) -> np.ndarray:
    """The largest finite value of each row of ``a`` (NaN for a row without one, or all
    NaN for ``a`` None)."""
    if a is None:
        return np.full(n, math.nan)
    a = np.asarray(a, float)
    ok = np.isfinite(a)
    return np.where(ok.any(axis=1), np.max(np.where(ok, a, -np.inf), axis=1), math.nan)


def _on_branch(a: Attractor, b: Branch, scale_of) -> bool:
    """True if ``a`` lies on ``b``: the branch's state interpolated at ``a``'s frequency,
    on any segment that brackets it (a branch may pass a frequency several times, e.g.
    around a fold), is within :data:`ON_BRANCH_TOL` of one of ``a``'s phases."""
    if b.period_multiple != a.period_multiple or len(b.value) < 2:
        return False
    f = a.frequency_hz
    v = b.value
    X = b.extra["states"]
    sc = scale_of(f)
    lo, hi = np.minimum(v[:-1], v[1:]), np.maximum(v[:-1], v[1:])
    for i in np.nonzero((lo <= f) & (f <= hi))[0]:
        w = 0.0 if hi[i] == lo[i] else (f - v[i]) / (v[i + 1] - v[i])
        if a.distance(X[i] + w * (X[i + 1] - X[i]), sc) < ON_BRANCH_TOL:
            return True
    return False


def _join(back: Branch, fwd: Branch) -> Branch:
    """One branch from the two directions of a continuation (``back`` reversed first)."""
    def cat(a, b):
        return np.concatenate([a[::-1], b[1:]]) if len(a) else b

    n_back = len(back.value)
    special = list(back.special) + list(fwd.special)
    return Branch(
        parameter=fwd.parameter, period_multiple=fwd.period_multiple,
        lam=cat(back.lam, fwd.lam), value=cat(back.value, fwd.value),
        y=np.concatenate([back.y[::-1], fwd.y[1:]]) if n_back else fwd.y,
        amplitude=cat(back.amplitude, fwd.amplitude), stable=cat(back.stable, fwd.stable),
        floquet_max_abs=cat(back.floquet_max_abs, fwd.floquet_max_abs),
        multipliers=(back.multipliers[::-1] + fwd.multipliers[1:]) if n_back
        else fwd.multipliers,
        special=sorted(special, key=lambda p: p.value), method=fwd.method,
        end_reason=f"{back.end_reason}; {fwd.end_reason}" if n_back else fwd.end_reason,
        wall_time_s=back.wall_time_s + fwd.wall_time_s,
        extra={"stepped_over_hz": back.extra.get("stepped_over_hz", [])
               + fwd.extra.get("stepped_over_hz", [])})


def continue_attractor(model: OrbitModel, a: Attractor, f_range, others: list[Branch],
                       settings: ContinuationSettings | None = None) -> Branch:
    """The branch of attractor ``a``, continued both ways in frequency (see the module doc)."""
    from ..analysis.branches import default_settings

    pb = model.continuation_problem(a.period_multiple)
    cs = settings or default_settings("shooting")
    y0 = a.points[0] / pb.scale
    lam0 = pb.scaled(a.frequency_hz)
    bounds = (pb.scaled(f_range[0]), pb.scaled(f_range[1]))
    # the orbit at the start, at each of its k phases: around an isolated branch the
    # continued phase-0 state may come back as another phase of the same orbit
    starts = np.column_stack([a.points / pb.scale, np.full(a.period_multiple, lam0)])
    state = {"far": False, "prev": np.concatenate([y0, [lam0]]), "steps": []}
    sub0 = pb.monitor(y0, lam0).get("subharmonic_norm") if a.period_multiple > 1 else None

    def stop(y, lam, info):
        u = np.concatenate([y, [lam]])
        step = float(np.max(np.abs(u - state["prev"])))
        state["prev"] = u
        state["steps"].append(step)
        d = float(np.min(np.max(np.abs(starts - u), axis=1)))
        typical = float(np.median(state["steps"]))  # a hop over a corner is no measure
        if d > ARM_STEPS * typical:
            state["far"] = True
        if state["far"] and d < CLOSE_FACTOR * typical:
            return "closed on itself"
        sub = info.get("subharmonic_norm")
        if sub0 is not None and sub is not None and sub < min(RECONNECT_TOL, 0.5 * sub0):
            # the period-k orbit has become a period-1 orbit (a period doubling or
            # tripling undone): the rest is the period-1 branch, continued on its own
            return "reconnected with the period-1 branch"
        for i, ob in enumerate(others):
            if ob.period_multiple != a.period_multiple or not len(ob.lam):
                continue
            U = np.column_stack([ob.y, ob.lam])
            if float(np.min(np.max(np.abs(U - u), axis=1))) < 0.5 * cs.ds:
                return f"joined branch {ob.extra.get('id', i)}"
        return ""

    fwd = continue_branch(pb, y0, lam0, bounds, cs, +1, stop=stop, method="shooting")
    if fwd.end_reason == "closed on itself":
        b = fwd
        b.extra["closed"] = True
    else:
        state.update(far=False, prev=np.concatenate([y0, [lam0]]), steps=[])
        back = continue_branch(pb, y0, lam0, bounds, cs, -1, stop=stop, method="shooting")
        b = _join(back, fwd)
        b.extra["closed"] = back.end_reason == "closed on itself"
    b.extra["states"] = b.y * pb.scale
    b.extra["from_attractor_hz"] = a.frequency_hz
    return b


def attractor_diagram(model: OrbitModel, freqs, samples: int = 64, kmax: int = 6,
                      seed: int | None = 0, continue_branches: bool = True,
                      settings: ContinuationSettings | None = None, progress=None,
                      workers: int | None = None, **search) -> AttractorDiagram:
    """Every attractor on the grid ``freqs`` (Hz) and, by default, every branch through them.

    Parameters
    ----------
    model : OrbitModel
    freqs : grid frequencies (Hz, > 0; sorted here)
    samples, kmax, seed : per grid frequency, as :func:`find_attractors`
    continue_branches : continue every distinct branch (module docstring)
    settings : continuation step control (default: the shooting settings of
        :func:`clampband.analysis.branches.default_settings`)
    progress : a :class:`clampband.progress.Progress`-like object with ``update(n)``
    workers : threads of each search
    **search : further keywords of :func:`find_attractors` (``eps``, ``max_periods``, ...)

    Returns
    -------
    AttractorDiagram
    """
    t0 = time.perf_counter()
    F = np.sort(V.frequencies("freqs", freqs))
    if len(F) < 1:
        raise InputError("freqs: need at least one frequency")
    samples, kmax, _, _ = check_search_arguments(samples, kmax, seed=seed, dim=model.n,
                                                 frequencies=len(F))
    # the search's own keywords (seed_states: the previous frequency's, set here)
    V.options("attractor search", search, [k for k in SEARCH_OPTIONS if k != "seed_states"]
              + ["continue_branches", "settings", "progress", "workers"])
    sets: list[AttractorSet] = []
    prev = None
    for f in F:
        seeds = None if prev is None else np.array([a.points[0] for a in prev.attractors])
        s = find_attractors(model, f, samples, kmax, seed, seed_states=seeds,
                            workers=workers, **search)
        sets.append(s)
        prev = s
        if progress is not None:
            progress.update(1)
    # carry attractors down: seed each frequency from the next higher one
    for i in range(len(F) - 2, -1, -1):
        s, above = sets[i], sets[i + 1]
        scale = s.box_half_width
        for a in above.attractors:
            ss = model.steady_state(F[i], a.points[0], kmax)
            if not ss.ok:
                continue
            b = Attractor.from_steady_state(model, ss, "seed")
            if any(x.same_as(b, scale) for x in s.attractors):
                continue
            old = list(s.attractors)
            b.basin_ci = wilson_interval(0, s.samples)
            s.attractors.append(b)
            s.attractors.sort(key=lambda x: -x.amplitude)
            index = {id(x): j for j, x in enumerate(s.attractors)}
            s.labels = np.array([index[id(old[lab])] if lab >= 0 else -1
                                 for lab in s.labels], int)
            if s.from_rest is not None:
                s.from_rest = index[id(old[s.from_rest])]
    t_search = time.perf_counter() - t0
    diagram = AttractorDiagram(frequencies_hz=F, sets=sets, samples=samples, kmax=kmax,
                               seed=seed, search_time_s=t_search)
    if continue_branches:
        _continue_all(model, diagram, settings)
    bs = diagram.branches
    mark_branch_points(bs)
    diagram.folds_hz = confirmed_points(bs, "fold")
    diagram.period_doublings_hz = confirmed_points(bs, "period_doubling")
    diagram.neimark_sacker_hz = confirmed_points(bs, "neimark_sacker")
    diagram.continuation_time_s = time.perf_counter() - t0 - t_search
    diagram.wall_time_s = time.perf_counter() - t0
    return diagram


def _continue_all(model, diagram: AttractorDiagram, settings):
    F = diagram.frequencies_hz
    f_range = (float(F[0]), float(F[-1])) if len(F) > 1 else (F[0] - 1.0, F[0] + 1.0)
    boxes = {float(f): s.box_half_width for f, s in zip(F, diagram.sets)}

    def scale_of(f):
        return boxes[float(f)]

    for f, s in zip(F, diagram.sets):
        for a in s.attractors:
            if any(_on_branch(a, b, scale_of) for b in diagram.branches):
                continue
            try:
                b = continue_attractor(model, a, f_range, diagram.branches, settings)
            except Exception as exc:  # noqa: BLE001  (a failed continuation is a note)
                diagram.notes.append(f"continuation from the period-{a.period_multiple} "
                                     f"attractor at {f:g} Hz failed: {exc}")
                continue
            b.extra["id"] = len(diagram.branches)
            diagram.branches.append(b)
