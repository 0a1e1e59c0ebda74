"""Every stable steady state at one excitation frequency, with its basin share.

The method follows the two mappers of Attractors.jl, made exact for a
non-smooth system whose periodic orbits can be shot:

1. **Discovery.** From the state at rest, from given seed states (e.g. the
   attractors of a neighbouring frequency) and from any sample that does not
   approach a known attractor, :meth:`OrbitModel.steady_state` settles the
   trajectory, guesses the period multiple ``k <= kmax`` from its return map,
   converges the orbit by Newton shooting and accepts it only if its Floquet
   multipliers are inside the unit circle. An attractor is thus an exact
   periodic orbit, not a recurrence on a grid.
2. **Proximity (basin shares).** Each initial state of a scrambled Sobol
   design over a box (:meth:`OrbitModel.box`) is followed by whole periods of
   the stroboscopic map until it stays within ``eps`` of one phase-0 point of
   a known orbit for ``hits`` consecutive periods, in consistent phase order;
   it then belongs to that attractor's basin. ``eps`` is a fraction of the
   box (scaled max-norm) and at most a quarter of the smallest distance
   between two known attractors, so that a sample is never assigned to the
   wrong one of two close orbits. A sample that neither approaches an
   attractor nor leads to a new one within ``max_periods`` is *not settled*
   (chaotic, quasi-periodic, a period above ``kmax``, or a very slow
   transient), and counted as such.

A period-``k`` orbit is one attractor whichever of its ``k`` phases it is met
at (its ``k`` phase-0 points are compared). Results are deterministic for a
given ``seed``: each sample's fate depends only on the sample and the
attractors known before the samples are followed; attractors found during
the proximity pass are merged in sample order.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..analysis.joint_margins import JointLimits, JointMargins
from ..errors import InputError, SolverError
from ..solvers.base import SteadyState
from .model import OrbitModel, poincare_points

#: scaled max-norm below which two orbits of the same period multiple are one attractor
SAME_ORBIT_TOL = 1e-5
#: z-value of the 95 % two-sided confidence interval of a basin share
Z95 = 1.959963984540054


def wilson_interval(count: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial share ``count / n`` (95 % by default).

    Better than the normal approximation for shares near 0 or 1 and for small
    ``n`` (it never leaves ``[0, 1]``).
    """
    if n <= 0:
        return (0.0, 1.0)
    p = count / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


@dataclass
class Attractor:
    """A stable periodic orbit at one frequency.

    Attributes
    ----------
    frequency_hz : excitation frequency (Hz)
    period_multiple : k, the orbit's period is k / f
    points : its states at phase 0 of each of its k periods, shape (k, dim)
    steady_state : the converged orbit (samples over k periods, multipliers)
    amplitude, mean : half peak-to-peak and mean of the response component (SI)
    floquet_max_abs : largest Floquet multiplier modulus (< 1: stable)
    describe : all quantities of :meth:`OrbitModel.describe` (e.g. ``zr_min``, ``zr_max``)
    basin_count, basin_fraction, basin_ci : samples that end on it, their share, and
        its 95 % Wilson interval
    found_by : "rest", "seed" or "sample"
    line_load_max, opening_max, rotation_max : the joint's largest tension line load
        (N/m, per unit length of ``2 pi R0``), opening ``Z_R`` (m) and rocking rotation
        (rad; None without one) over the orbit (:meth:`OrbitModel.joint_loads`)
    limits : the joint's levels they are compared with (None: the model has no joint)
    """

    frequency_hz: float
    period_multiple: int
    points: np.ndarray
    steady_state: SteadyState
    amplitude: float
    mean: float
    floquet_max_abs: float
    describe: dict
    stable: bool = True
    basin_count: int = 0
    basin_fraction: float = 0.0
    basin_ci: tuple[float, float] = (0.0, 1.0)
    found_by: str = "sample"
    line_load_max: float = math.nan
    opening_max: float = math.nan
    rotation_max: float | None = None
    limits: JointLimits | None = None

    @classmethod
    def from_steady_state(cls, model: OrbitModel, ss: SteadyState, found_by: str) -> Attractor:
        d = model.describe_steady_state(ss)
        a = cls(frequency_hz=float(ss.frequency_hz), period_multiple=int(ss.period_multiple),
                points=poincare_points(ss), steady_state=ss, amplitude=d["amplitude"],
                mean=d["mean"], floquet_max_abs=float(ss.floquet_max_abs),
                describe=d, stable=bool(ss.stable), found_by=found_by)
        a.limits = model_limits(model)
        loads = getattr(model, "joint_loads", lambda _ss: None)(ss)
        if a.limits is not None and loads is not None:
            p, z, rot = loads
            a.line_load_max, a.opening_max = float(p), float(z)
            a.rotation_max = None if rot is None else float(rot)
        return a

    @property
    def multipliers(self) -> np.ndarray:
        return np.asarray(self.steady_state.extra.get("multipliers", []), complex)

    def distance(self, x: np.ndarray, scale: np.ndarray) -> float:
        """Scaled max-norm distance of a state from the nearest of the orbit's phase-0 points."""
        return float(np.min(np.max(np.abs(self.points - x) / scale, axis=1)))

    def same_as(self, other: Attractor, scale: np.ndarray, tol: float = SAME_ORBIT_TOL) -> bool:
        return (self.period_multiple == other.period_multiple
                and self.distance(other.points[0], scale) < tol)

    def margins(self) -> JointMargins | None:
        """The joint's margins and flags at this orbit (scalars; None without a joint)."""
        if self.limits is None:
            return None
        return self.limits.assess(self.line_load_max, self.opening_max, self.rotation_max)

    def capacity_json(self) -> dict:
        """The joint's loads, margins (N/m) and flags at this orbit (empty without a
        joint; None for a number not computed)."""
        m = self.margins()
        if m is None:
            return {}
        out = {k: v[0] for k, v in m.to_json().items()}
        out["opening_max_m"] = _finite_or_none(self.opening_max)
        if self.rotation_max is not None:
            out["rotation_max_rad"] = _finite_or_none(self.rotation_max)
        return out

    def capacity_text(self, line_load: bool = True) -> str:
        """The line load (with ``line_load``) and the margin to slip-out in words, and the
        flags (``""`` without a joint)."""
        m = self.margins()
        if m is None or not math.isfinite(self.line_load_max):
            return ""
        text = f"line load max {self.line_load_max:.4g} N/m, " if line_load else ""
        text += f"slip-out margin {float(m.margin_slip_out):.4g} N/m"
        flags = [t for t, f in (("BEYOND CAPACITY", m.beyond_capacity),
                                ("beyond small displacements", m.beyond_small_displacement))
                 if bool(f)]
        return text + (f" ({', '.join(flags)})" if flags else "")

    def to_json(self, model: OrbitModel | None = None) -> dict:
        unit = model.state_units[model.response] if model is not None else "m"
        suffix = {"m": "_m", "rad": "_rad"}.get(unit, "")
        out = {"period_multiple": self.period_multiple,
               f"amplitude{suffix}": self.amplitude, f"mean{suffix}": self.mean}
        for key in ("zr_min", "zr_max"):
            if key in self.describe:
                out[f"{key}_m"] = self.describe[key]
        # a model's further outputs carry their units in their names (e.g. rocking_deg)
        out.update({k: v for k, v in self.describe.items()
                    if k not in ("amplitude", "mean", "zr_min", "zr_max")})
        out.update(self.capacity_json())
        out.update({"stable": self.stable, "floquet_max_abs": self.floquet_max_abs,
                    "basin_fraction": self.basin_fraction, "basin_ci": list(self.basin_ci),
                    "basin_count": self.basin_count, "found_by": self.found_by,
                    "state_at_phase0": [float(v) for v in self.points[0]]})
        return out


def _finite_or_none(v):
    return None if v is None or not math.isfinite(v) else float(v)


def model_limits(model) -> JointLimits | None:
    """:meth:`OrbitModel.joint_limits` of ``model`` (None for a model without it)."""
    f = getattr(model, "joint_limits", None)
    return None if f is None else f()


def attractor_margins(limits: JointLimits | None, attractors, shape=None
                      ) -> JointMargins | None:
    """The margins of ``attractors`` (a flat list, ``None`` entries: no attractor, NaN),
    reshaped to ``shape`` (default: one per attractor); None without ``limits``."""
    if limits is None:
        return None
    A = list(attractors)
    shape = (len(A),) if shape is None else tuple(shape)

    def col(name):
        return np.array([math.nan if a is None or getattr(a, name) is None
                         else getattr(a, name) for a in A], float).reshape(shape)

    rotating = any(a is not None and a.rotation_max is not None for a in A)
    return limits.assess(col("line_load_max"), col("opening_max"),
                         col("rotation_max") if rotating else None)


def margin_data_vars(m: JointMargins, dims: tuple[str, ...]) -> dict:
    """The margins' xarray variables over ``dims`` with the opening and (if any) the
    rotation."""
    out = m.data_vars(dims)
    out["opening_max"] = (dims, np.asarray(m.opening_max, float),
                          {"units": "m", "long_name": "largest joint opening Z_R"})
    if m.rotation_max is not None:
        out["rotation_max"] = (dims, np.asarray(m.rotation_max, float),
                               {"units": "rad", "long_name": "largest rocking rotation |phi|"})
    return out


def capacity_summary(limits: JointLimits, m: JointMargins, where) -> list[str]:
    """Text lines naming the attractors beyond the joint's capacity and beyond the
    small-displacement range (none if none is). ``where(mask)`` says where the attractors
    of a mask over ``m``'s points lie (e.g. ``"#0, #2"`` or ``"100-140 Hz"``)."""
    lines = []
    total = int(np.sum(np.isfinite(m.line_load_max)))
    cap = np.asarray(m.beyond_capacity, bool)
    if cap.any():
        worst = float(np.nanmax(np.asarray(m.line_load_max)[cap]))
        lines.append(f"beyond the joint's capacity: {int(cap.sum())} of {total} attractors "
                     f"({where(cap)}), line load up to {worst:.4g} N/m, above the slip-out "
                     f"level {limits.slip_out_N_per_m:.4g} N/m, where the V-segment slides "
                     "out and the model no longer holds")
    sd = np.asarray(m.beyond_small_displacement, bool)
    if sd.any():
        named = []
        if np.any(m.beyond_opening):
            named.append(f"opening above {limits.opening_limit_m:.4g} m (the V-segment "
                         "leaves the flank)")
        if np.any(m.beyond_rotation):
            named.append(f"rotation above {limits.rotation_limit_rad:g} rad (small angles)")
        lines.append(f"beyond the small-displacement range: {int(sd.sum())} of {total} "
                     f"attractors ({where(sd)}): {' and '.join(named)}")
    return lines


@dataclass
class AttractorSet:
    """The attractors found at one frequency, with the samples' fates.

    ``labels[i]`` is the index in ``attractors`` of the attractor that sample
    ``i`` (initial state ``initial_states[i]``) ends on, or -1 if it did not
    settle. ``attractors`` are sorted by amplitude, largest first.
    """

    frequency_hz: float
    samples: int
    kmax: int
    seed: int | None
    attractors: list[Attractor]
    labels: np.ndarray
    initial_states: np.ndarray
    box_centre: np.ndarray
    box_half_width: np.ndarray
    not_settled_reasons: dict = field(default_factory=dict)
    from_rest: int | None = None  # index of the attractor reached from rest (None: none)
    wall_time_s: float = 0.0
    state_names: tuple = ()
    state_units: tuple = ()  # of the model's states (empty: displacements m, "d*" m/s)
    response: int = 0  # the component whose amplitude orders the attractors
    limits: JointLimits | None = None  # the joint's levels (None: the model has no joint)

    @property
    def response_unit(self) -> str:
        """Unit of ``amplitude`` and ``mean`` (the response component's)."""
        return self.state_units[self.response] if self.state_units else "m"

    @property
    def not_settled(self) -> int:
        return int(np.sum(self.labels < 0))

    def largest(self) -> Attractor | None:
        """The stable response of largest amplitude (the worst case), or None."""
        return self.attractors[0] if self.attractors else None

    def margins(self) -> JointMargins | None:
        """The joint's margins and flags of the attractors (along ``attractor``; None
        without a joint)."""
        return attractor_margins(self.limits, self.attractors)

    def capacity_lines(self) -> list[str]:
        """Which attractors lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if none does)."""
        m = self.margins()
        if m is None:
            return []
        return capacity_summary(self.limits, m, lambda mask: ", ".join(
            f"#{i}" for i in np.nonzero(mask)[0]))

    def to_xarray(self):
        """The attractors along ``attractor`` (largest first) and the samples' fates along
        ``sample``, with units."""
        import xarray as xr

        A = self.attractors
        names = list(self.state_names) or [f"x{i}" for i in range(self.initial_states.shape[1])]
        ds = xr.Dataset(
            {"period_multiple": ("attractor", np.array([a.period_multiple for a in A], int),
                                 {"units": "1"}),
             "amplitude": ("attractor", np.array([a.amplitude for a in A], float),
                           {"long_name": "half peak-to-peak of the response component"}),
             "mean": ("attractor", np.array([a.mean for a in A], float)),
             "floquet_max_abs": ("attractor", np.array([a.floquet_max_abs for a in A], float),
                                 {"units": "1"}),
             "basin_fraction": ("attractor", np.array([a.basin_fraction for a in A], float),
                                {"units": "1"}),
             "basin_ci_low": ("attractor", np.array([a.basin_ci[0] for a in A], float),
                              {"units": "1", "long_name": "95 % Wilson interval"}),
             "basin_ci_high": ("attractor", np.array([a.basin_ci[1] for a in A], float),
                               {"units": "1"}),
             "state_at_phase0": (("attractor", "state"),
                                 np.array([a.points[0] for a in A], float).reshape(len(A),
                                                                                   len(names)),
                                 {"units": "per state, see state_units"}),
             "initial_state": (("sample", "state"), self.initial_states,
                               {"units": "per state, see state_units"}),
             "label": ("sample", self.labels.astype(np.int32),
                       {"units": "1",
                        "long_name": "attractor index of the sample, -1: not settled"})},
            coords={"attractor": np.arange(len(A)), "sample": np.arange(self.samples),
                    "state": names},
            attrs={"frequency_hz": self.frequency_hz, "samples": self.samples,
                   "kmax": self.kmax, "seed": -1 if self.seed is None else self.seed,
                   "not_settled": self.not_settled,
                   "from_rest": -1 if self.from_rest is None else self.from_rest})
        for v in ("amplitude", "mean"):
            ds[v].attrs["units"] = self.response_unit
        units = list(self.state_units) if len(self.state_units) == len(names) else [
            "m/s" if n.startswith("d") or n == "v" else "m" for n in names]
        ds["state_units"] = ("state", np.array(units, str))
        # a model's further outputs of every attractor (their units in their names)
        extra = [k for k in (A[0].describe if A else {})
                 if k not in ("amplitude", "mean") and all(
                     isinstance(a.describe.get(k), int | float) for a in A)]
        for k in extra:
            ds[k] = ("attractor", np.array([a.describe[k] for a in A], float),
                     {"units": _unit_of(k)})
        m = self.margins()
        if m is not None:
            for k, v in margin_data_vars(m, ("attractor",)).items():
                ds[k] = v
            ds.attrs.update(self.limits.attrs())
        return ds

    def plot(self, ax=None, path=None):
        """Each attractor's orbit in the (response, its velocity) plane, labelled with k,
        amplitude and basin share. Returns the figure; saves it given ``path``."""
        from ..plotting.attractors import plot_attractor_set
        from ..plotting.common import finish

        return finish(plot_attractor_set(self, ax=ax), path)

    def to_json(self, model: OrbitModel | None = None) -> dict:
        out = {"frequency_hz": self.frequency_hz, "samples": self.samples,
               "not_settled": self.not_settled,
               "not_settled_share": self.not_settled / self.samples if self.samples else 0.0,
               "not_settled_reasons": dict(self.not_settled_reasons),
               "kmax": self.kmax, "seed": self.seed,
               "from_rest": self.from_rest,
               "box": {"centre": self.box_centre.tolist(),
                       "half_width": self.box_half_width.tolist(),
                       "state": list(self.state_names)},
               "attractors": [a.to_json(model) for a in self.attractors],
               "wall_time_s": self.wall_time_s}
        m = self.margins()
        if m is not None:
            out["capacity_limits"] = self.limits.to_json()
            out["beyond_capacity_attractors"] = np.nonzero(m.beyond_capacity)[0].tolist()
            out["beyond_small_displacement_attractors"] = np.nonzero(
                m.beyond_small_displacement)[0].tolist()
        return out


# --- the search -----------------------------------------------------------------------

#: the unit of a model's further output, from the end of its name
_SUFFIX_UNITS = (("_N_per_m", "N/m"), ("_Nm", "N m"), ("_deg", "deg"), ("_rad", "rad"),
                 ("_m", "m"), ("_sector", "1"), ("zr_min", "m"), ("zr_max", "m"))


def _unit_of(name: str) -> str:
    return next((u for s, u in _SUFFIX_UNITS if name.endswith(s)), "1")


def sobol_states(centre: np.ndarray, half: np.ndarray, n: int, seed: int | None) -> np.ndarray:
    """``n`` initial states of a scrambled Sobol design over the box ``centre +- half``."""
    import warnings

    from scipy.stats import qmc

    sob = qmc.Sobol(d=len(centre), scramble=True, seed=seed)
    with warnings.catch_warnings():  # n not a power of 2: balance slightly off, still fine
        warnings.simplefilter("ignore", UserWarning)
        u = sob.random(n)
    return centre + half * (2.0 * u - 1.0)


def _insert(known: list[Attractor], a: Attractor, scale) -> int:
    """Index of ``a`` in ``known`` (appended when new)."""
    for i, b in enumerate(known):
        if b.same_as(a, scale):
            return i
    known.append(a)
    return len(known) - 1


def _eps(known: list[Attractor], scale, eps: float) -> float:
    """Proximity radius: ``eps``, at most a quarter of the closest distance of two attractors."""
    e = eps
    for i, a in enumerate(known):
        for b in known[i + 1:]:
            d = min(a.distance(p, scale) for p in b.points)
            e = min(e, 0.25 * d)
    return e


@dataclass
class _Fate:
    label: int = -1  # index into known + local (local ones offset by len(known))
    local: list = field(default_factory=list)
    reason: str = ""


def _match(starts, pts, owner, phase, scale, eps, hits, kinds):
    """First index ``i`` where ``starts[i..i+hits-1]`` follow one orbit's points in phase order."""
    d = np.max(np.abs(starts[:, None, :] - pts[None, :, :]) / scale, axis=2)  # (n, m)
    near = d < eps
    for i in range(len(starts) - hits + 1):
        for j in np.nonzero(near[i])[0]:
            o, ph, k = owner[j], phase[j], kinds[owner[j]]
            ok = True
            for h in range(1, hits):
                jj = np.nonzero((owner == o) & (phase == (ph + h) % k))[0][0]
                if not near[i + h, jj]:
                    ok = False
                    break
            if ok:
                return int(o)
    return -1


def _follow(model, f, x0, known, scale, eps, kmax, hits, chunk, max_periods, max_discoveries):
    """The fate of one initial state (see the module docstring)."""
    fate = _Fate()
    orbits = list(known)
    x = np.array(x0, float)
    done = 0
    discoveries = 0
    while done < max_periods:
        n = min(chunk, max_periods - done)
        try:
            starts = model.periods(f, x, n)
        except SolverError as exc:
            fate.reason = type(exc).__name__ if not str(exc) else str(exc).split(":")[0][:60]
            return fate
        if not np.all(np.isfinite(starts)):
            fate.reason = "diverged"
            return fate
        lab, e = -1, eps
        if orbits:  # none known yet (rest did not settle): nothing to approach, discover
            pts = np.concatenate([a.points for a in orbits])
            owner = np.concatenate([np.full(a.period_multiple, i)
                                    for i, a in enumerate(orbits)])
            phase = np.concatenate([np.arange(a.period_multiple) for a in orbits])
            kinds = np.array([a.period_multiple for a in orbits])
            e = _eps(orbits, scale, eps) if len(orbits) > len(known) else eps
            lab = _match(starts, pts, owner, phase, scale, e, hits, kinds)
        if lab >= 0:
            fate.label = lab
            return fate
        x = starts[-1]
        done += n
        # discover only where the trajectory has settled onto something unknown (it
        # recurs after k <= kmax periods), or once half-way as a last resort
        recurs = any(np.max(np.abs(starts[-1] - starts[-1 - k]) / scale) < 0.1 * e
                     for k in range(1, min(kmax, n) + 1))
        halfway = done >= max_periods // 2 and discoveries == 0
        if (recurs or halfway) and discoveries < max_discoveries and done < max_periods:
            discoveries += 1
            ss = model.steady_state(f, x, kmax)
            if ss.ok:
                a = Attractor.from_steady_state(model, ss, "sample")
                if not any(b.same_as(a, scale) for b in orbits):
                    orbits.append(a)
                    fate.local.append(a)
    fate.reason = f"no attractor approached within {max_periods} periods"
    return fate


#: the keywords of :func:`find_attractors` beyond ``samples``, ``kmax`` and ``seed``
SEARCH_OPTIONS = ("seed_states", "box", "eps", "hits", "chunk", "max_periods",
                  "max_discoveries", "workers", "initial_states", "progress")

#: memory a search holds per initial state (bytes; measured, rounded up): its task in the
#: thread pool, its fate and its label, beside the state itself
BYTES_PER_SAMPLE = 2048
#: and per component of the state: 8 bytes each in the design, its temporaries and the
#: states kept with the result
BYTES_PER_COMPONENT = 64
#: what each further frequency of a diagram keeps per sample: its state and its label
KEPT_BYTES_PER_COMPONENT = 8


def search_memory_bytes(samples: int, dim: int, frequencies: int = 1) -> float:
    """Estimated peak memory (bytes) of searches of ``samples`` states of ``dim``
    components at ``frequencies`` frequencies (one search at a time, each result kept)."""
    one = samples * (BYTES_PER_SAMPLE + BYTES_PER_COMPONENT * dim)
    kept = (frequencies - 1) * samples * KEPT_BYTES_PER_COMPONENT * (dim + 1)
    return float(one + kept)


def check_search_memory(samples: int, dim: int, frequencies: int = 1,
                        what: str = "samples", unit: str = "samples") -> None:
    """Refuse a search whose states would not fit in memory, before allocating them (one
    line: ``what``, the estimate, the available memory, the largest size that fits, in
    ``unit``)."""
    from .. import resources as R

    need = search_memory_bytes(samples, dim, frequencies)
    room = R.available_memory()
    if need <= R.USABLE_FRACTION * room:
        return
    fit = int(R.USABLE_FRACTION * room // (need / samples))
    where = f" per frequency ({frequencies} frequencies)" if frequencies > 1 else ""
    R.check_memory(what, need, f"allowed: at most about {fit} {unit}{where} here")


def check_search_arguments(samples, kmax, eps=None, max_periods=None, *, seed=0, dim=4,
                           frequencies=1, names=None):
    """Check a search's size and seed before running it (one-line InputError).

    Parameters
    ----------
    samples, kmax, eps, max_periods
        As :func:`find_attractors` (``eps``, ``max_periods``: None, not checked).
    seed : int or None
        The design's seed: None or an integer >= 0.
    dim, frequencies : int
        Components of the state and frequencies searched, for the memory estimate.
    names : dict, optional
        How the message names ``samples``, ``kmax`` and ``seed`` (e.g. ``--samples``).
    """
    names = {"samples": "samples", "kmax": "kmax", "seed": "seed", **(names or {})}
    samples = V.integer(names["samples"], samples, 1)
    kmax = V.integer(names["kmax"], kmax, 1, 64)
    V.seed(names["seed"], seed)
    if eps is not None:
        eps = V.number("eps", eps, 0.0, 1.0, high_inclusive=True)
    if max_periods is not None:
        max_periods = V.integer("max_periods", max_periods, 1)
    check_search_memory(samples, dim, frequencies, f"{names['samples']} = {samples}")
    return samples, kmax, eps, max_periods


def find_attractors(model: OrbitModel, frequency_hz: float, samples: int = 256, kmax: int = 6,
                    seed: int | None = 0, seed_states=None, box=None, eps: float = 1e-2,
                    hits: int = 3, chunk: int = 20, max_periods: int = 2000,
                    max_discoveries: int = 2, workers: int | None = None,
                    initial_states: np.ndarray | None = None,
                    progress=None) -> AttractorSet:
    """Every stable periodic response at ``frequency_hz`` that the samples reach.

    Parameters
    ----------
    model : OrbitModel
        E.g. :class:`~clampband.attractors.model.JointModel`.
    frequency_hz : float
        Excitation frequency (Hz), > 0.
    samples : int
        Initial states of the scrambled Sobol design over the box (>= 1).
    kmax : int
        Largest period multiple looked for (>= 1).
    seed : int or None
        Seed of the scrambling (same seed, same result).
    seed_states : array (m, dim), optional
        Further states to discover attractors from (not counted as samples),
        e.g. the phase-0 points of the attractors of a neighbouring frequency.
    box : (centre, half_width), optional
        The box of initial states (default :meth:`OrbitModel.box`).
    eps : float
        Proximity radius in the box-scaled max-norm (see the module docstring).
    hits : int
        Consecutive periods within ``eps`` needed to assign a sample.
    chunk, max_periods, max_discoveries : int
        Periods integrated between checks; the bound of a sample's trajectory;
        how many times a sample that approaches no known attractor starts a
        discovery (``steady_state``) from where it is.
    workers : int, optional
        Threads (default: the CPU count, when the model releases the GIL).
    initial_states : array (n, dim), optional
        Use these initial states instead of the Sobol design (``samples`` is then ``n``).
    progress : optional
        Counts the samples followed (anything with ``update()``, e.g. a
        :class:`~clampband.progress.Progress`); a long search is not silent.

    Returns
    -------
    AttractorSet
    """
    t0 = time.perf_counter()
    f = model.check_frequency(frequency_hz)
    if initial_states is not None:
        X = np.asarray(initial_states, float)
        if X.ndim != 2 or X.shape[1] != model.n or not np.all(np.isfinite(X)):
            raise InputError(f"initial_states: expected finite states of shape (n, {model.n})")
        samples = len(X)
    samples, kmax, eps, max_periods = check_search_arguments(samples, kmax, eps, max_periods,
                                                             seed=seed, dim=model.n)
    hits = V.integer("hits", hits, 1, 100)
    chunk = V.integer("chunk", chunk, hits, 100000)
    max_discoveries = V.integer("max_discoveries", max_discoveries, 0)

    rest = model.steady_state(f, model.rest_state(), kmax)
    if box is None:
        box = model.box(f, rest if rest.ok else None)
    centre, half = (np.asarray(b, float) for b in box)
    if half.shape != (model.n,) or not np.all(half > 0):
        raise InputError(f"box half-widths {half.tolist()}: need {model.n} values > 0")
    scale = half
    if initial_states is None:
        X = sobol_states(centre, half, samples, seed)

    known: list[Attractor] = []
    from_rest = None
    if rest.ok:
        from_rest = _insert(known, Attractor.from_steady_state(model, rest, "rest"), scale)
    seeds = np.empty((0, model.n))
    if seed_states is not None and np.size(seed_states):  # (none: no attractor before)
        seeds = np.atleast_2d(np.asarray(seed_states, float))
        if seeds.ndim != 2 or seeds.shape[1] != model.n or not np.all(np.isfinite(seeds)):
            raise InputError(f"seed_states: expected finite states of shape (m, {model.n})")
    for xs in seeds:
        ss = model.steady_state(f, xs, kmax)
        if ss.ok:
            _insert(known, Attractor.from_steady_state(model, ss, "seed"), scale)
    eps0 = _eps(known, scale, eps)

    def run(x):
        fate = _follow(model, f, x, known, scale, eps0, kmax, hits, chunk, max_periods,
                       max_discoveries)
        if progress is not None:
            progress.update()
        return fate

    n_workers = workers or (_cpu_count() if model.releases_gil() else 1)
    if n_workers > 1 and samples > 1:
        with ThreadPoolExecutor(n_workers) as ex:
            fates = list(ex.map(run, X))
    else:
        fates = [run(x) for x in X]

    merged = list(known)
    raw = np.empty(samples, int)
    reasons: dict[str, int] = {}
    for i, fate in enumerate(fates):
        local_index = [_insert(merged, a, scale) for a in fate.local]
        if fate.label < 0:
            raw[i] = -1
            reasons[fate.reason] = reasons.get(fate.reason, 0) + 1
        elif fate.label < len(known):
            raw[i] = fate.label
        else:
            raw[i] = local_index[fate.label - len(known)]
    order = sorted(range(len(merged)), key=lambda i: -merged[i].amplitude)
    new_index = {old: new for new, old in enumerate(order)}
    labels = np.array([new_index[r] if r >= 0 else -1 for r in raw], int)
    attractors = [merged[i] for i in order]
    for i, a in enumerate(attractors):
        a.basin_count = int(np.sum(labels == i))
        a.basin_fraction = a.basin_count / samples
        a.basin_ci = wilson_interval(a.basin_count, samples)
    return AttractorSet(
        frequency_hz=f, samples=samples, kmax=kmax, seed=seed, attractors=attractors,
        labels=labels, initial_states=X, box_centre=centre, box_half_width=half,
        not_settled_reasons=reasons,
        from_rest=None if from_rest is None else new_index[from_rest],
        wall_time_s=time.perf_counter() - t0, state_names=tuple(model.state_names),
        state_units=tuple(model.state_units), response=int(model.response),
        limits=model_limits(model))


def _cpu_count() -> int:
    import os

    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (not Linux)
        return max(1, os.cpu_count() or 1)
