"""Sine response of the joint under bending: lateral, axial or combined base input.

Beyond the paper. A stepped sine (:func:`clampband.analysis.stepping.stepped_sine`)
of the sector model (:func:`clampband.model.bending.bending_system`) with any
solver that takes assembled systems. At every frequency, from the steady
period: the payload's axial amplitude and rocking angle, the line load and
opening of every sector over the period, the bending moment at the interface,
and the margins of each sector to gap onset and slip onset (the static levels
of :mod:`clampband.capacity`; a negative margin is a level exceeded at some
instant of the period). A failed point is missing (NaN) and flagged by its status.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.bending import smoothing_eps
from ..model.excitation import PAPER_AMPLITUDE_M
from ..parameters import JointParameters
from ..solvers.base import get_solver
from .joint_margins import JointLimits, JointMargins, summary_lines
from .stepping import (
    DIRECTIONS,
    SteppedSweep,
    SteppedSweeps,
    amplitude_solver,
    assembly_solver,
    check_sweep,
    stepped_sine,
)

G0 = 9.80665  # standard gravity (m/s^2), for accelerations given in g


@dataclass
class BendingSweep(SteppedSweep):
    """One stepped sine of the sector model in one direction (arrays over frequency)."""

    direction: str
    freqs: np.ndarray  # Hz, in the order stepped
    amplitude_m: np.ndarray  # the base input's displacement amplitude (m) at each frequency
    status: list[str]
    period_multiple: np.ndarray
    z_amplitude_m: np.ndarray  # payload axial, half peak-to-peak
    rocking_deg: np.ndarray  # payload rocking, half peak-to-peak
    moment_amplitude_Nm: np.ndarray  # interface bending moment, half peak-to-peak
    line_load_max: np.ndarray  # (n_f, N) N/m, the largest tension line load per sector
    line_load_min: np.ndarray  # (n_f, N) N/m
    opening_max: np.ndarray  # (n_f, N) m, the largest Z_R per sector
    open_fraction: np.ndarray  # (n_f, N) the fraction of the period each sector is open
    message: list = None  # the solver's message per frequency (why a point failed)


@dataclass
class ThetaTimeMap:
    """Line load and opening over the angle and one response period, at one frequency."""

    frequency_hz: float
    direction: str
    t: np.ndarray  # s
    theta: np.ndarray  # rad
    line_load: np.ndarray  # (n_t, N) N/m
    opening: np.ndarray  # (n_t, N) m


@dataclass
class BendingResponse(SteppedSweeps):
    """Stepped-sine response of the sector model: per direction, per frequency, per sector."""

    params: JointParameters
    sectors: int
    input_axes: str
    theta: np.ndarray
    method: str
    sweeps: list[BendingSweep]
    levels: dict  # the sector's static levels (N/m): gap_onset, slip_onset, ultimate
    maps: list[ThetaTimeMap] = field(default_factory=list)
    acceleration_g: float | None = None

    @property
    def eps(self) -> float | None:
        """The friction smoothing (m/s) the solver used, or None (the exact solver has none).

        The sector model's own default where the parameters keep the axial one
        (:func:`clampband.model.bending.smoothing_eps`)."""
        if not get_solver(self.method).smooths_friction:
            return None
        return smoothing_eps(self.params, self.input_axes)

    def rocking_peak(self, direction: str = "up") -> tuple[float, float]:
        """``(frequency_hz, rocking_deg)`` of the largest converged rocking amplitude."""
        sw = next(s for s in self.sweeps if s.direction == direction)
        r = np.where(sw.converged, sw.rocking_deg, -np.inf)
        i = int(np.argmax(r))
        return float(sw.freqs[i]), float(sw.rocking_deg[i])

    def to_json(self) -> dict:
        def listed(a):
            return [None if not math.isfinite(float(x)) else float(x) for x in np.ravel(a)]

        out = {"sectors": self.sectors, "input": self.input_axes, "method": self.method,
               "eps_m_per_s": self.eps, "theta_deg": np.degrees(self.theta).tolist(),
               "levels_N_per_m": dict(self.levels), "acceleration_g": self.acceleration_g,
               "capacity_limits": self.limits.to_json(), "sweeps": []}
        for sw in self.sweeps:
            out["sweeps"].append({
                "direction": sw.direction, "frequency_hz": sw.freqs.tolist(),
                "status": list(sw.status), "period_multiple": sw.period_multiples_listed(),
                "base_amplitude_m": sw.amplitude_m.tolist(),
                "z_amplitude_m": listed(sw.z_amplitude_m),
                "rocking_deg": listed(sw.rocking_deg),
                "moment_amplitude_Nm": listed(sw.moment_amplitude_Nm),
                "opening_max_m": listed(np.max(sw.opening_max, axis=1)),
                **self.margins(sw).to_json(),
            })
        out["failed"] = self.failed_json()
        out["beyond_capacity_points"] = sum(int(self.margins(sw).beyond_capacity.sum())
                                            for sw in self.sweeps)
        out["beyond_small_displacement_points"] = sum(
            int(self.margins(sw).beyond_small_displacement.sum()) for sw in self.sweeps)
        return out

    @property
    def limits(self) -> JointLimits:
        """The joint's static levels and small-displacement limits (N/m, m, rad)."""
        return JointLimits.of(self.params)

    def margins(self, sw: BendingSweep) -> JointMargins:
        """The joint's margins of a sweep per frequency (the most loaded sector; the
        rotation is the rocking amplitude)."""
        with np.errstate(invalid="ignore"):
            pmax = np.max(sw.line_load_max, axis=1)
            zmax = np.max(sw.opening_max, axis=1)
        return self.limits.assess(pmax, zmax, np.radians(sw.rocking_deg))

    def capacity_lines(self) -> list[str]:
        """Where the sweeps lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        return summary_lines(self.limits, [(sw.direction, sw.freqs, self.margins(sw))
                                           for sw in self.sweeps])

    def to_xarray(self):
        import xarray as xr

        out = []
        for sw in self.sweeps:
            f = ("frequency", sw.freqs)
            ds = xr.Dataset(
                {"status": sw.status_variable(),
                 "period_multiple": ("frequency", sw.period_multiples(), {
                     "units": "1", "long_name": "response period / excitation period "
                     "(NaN: no periodic steady state)"}),
                 "base_amplitude": ("frequency", sw.amplitude_m, {"units": "m"}),
                 "z_amplitude": ("frequency", sw.z_amplitude_m, {
                     "units": "m", "long_name": "payload axial amplitude (half p-p)"}),
                 "rocking": ("frequency", sw.rocking_deg, {
                     "units": "deg", "long_name": "payload rocking amplitude (half p-p)"}),
                 "moment_amplitude": ("frequency", sw.moment_amplitude_Nm, {
                     "units": "N m", "long_name": "interface bending moment (half p-p)"}),
                 "line_load_max": (("frequency", "sector"), sw.line_load_max, {
                     "units": "N/m", "long_name": "largest tension line load in the period"}),
                 "line_load_min": (("frequency", "sector"), sw.line_load_min, {"units": "N/m"}),
                 "opening_max": (("frequency", "sector"), sw.opening_max, {
                     "units": "m", "long_name": "largest Z_R in the period"}),
                 "open_fraction": (("frequency", "sector"), sw.open_fraction, {
                     "units": "1", "long_name": "fraction of the period open"}),
                 **{k: v for k, v in self.margins(sw).data_vars(("frequency",)).items()
                    if k != "line_load_max"}},  # the per-sector one is above
                coords={"frequency": f, "theta": ("sector", np.degrees(self.theta),
                                                  {"units": "deg"})})
            out.append(ds.expand_dims(direction=[sw.direction]))
        ds = xr.concat(out, dim="direction") if len(out) > 1 else out[0]
        ds.attrs.update({"sectors": self.sectors, "input": self.input_axes,
                         "method": self.method,
                         **({} if self.eps is None else {"eps_m_per_s": self.eps}),
                         **{f"{k}_N_per_m": v for k, v in self.levels.items()},
                         **self.limits.attrs(),
                         **{f"param_{k}": v for k, v in self.params.to_dict().items()}})
        return ds

    def plot(self, ax=None, path=None):
        """Rocking amplitude against frequency (and the axial amplitude when excited)."""
        from ..plotting.bending import plot_bending_response
        from ..plotting.common import finish

        return finish(plot_bending_response(self, ax=ax), path)

    def plot_map(self, index: int = 0, ax=None, path=None):
        """The theta-t map of the line load at the rocking peak (``maps[index]``)."""
        from ..plotting.bending import plot_theta_time
        from ..plotting.common import finish

        if not self.maps:
            raise InputError("no theta-t map: no converged point")
        return finish(plot_theta_time(self.maps[index], self.levels, ax=ax), path)


def check_acceleration(acceleration_g) -> float | None:
    """``acceleration_g`` (g) as a float > 0, or None; an InputError otherwise."""
    if acceleration_g is None:
        return None
    ok = isinstance(acceleration_g, int | float | np.floating) and \
        not isinstance(acceleration_g, bool)
    a = float(acceleration_g) if ok else math.nan
    if not math.isfinite(a) or a <= 0.0:
        raise InputError(f"acceleration = {acceleration_g!r} g; allowed: (0, inf)")
    return a


def _amplitudes(freqs, amplitude_m, acceleration_g) -> np.ndarray:
    if acceleration_g is not None:
        if amplitude_m is not None:
            raise InputError("give the base amplitude or the acceleration, not both")
        return check_acceleration(acceleration_g) * G0 / (2.0 * math.pi * freqs) ** 2
    a = np.broadcast_to(np.asarray(amplitude_m, float), freqs.shape).copy()
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise InputError(f"amplitude = {amplitude_m!r} m; allowed: (0, inf) at every "
                         "frequency")
    return a


def bending_sweep(params: JointParameters, freqs, sectors: int = 16,
                  input_axes: str = "lateral", amplitude_m: float | None = None,
                  acceleration_g: float | None = None, direction: str = "up",
                  method: str = "time", direction_deg: float = 0.0, options=None,
                  progress: bool = False) -> BendingResponse:
    """Stepped sine of the sector model.

    Parameters
    ----------
    params : the joint and the payload (``M``, ``I_cg``, ``h_cg``)
    freqs : frequencies (Hz), ascending; stepped up, down or both ways
    sectors : N (1: axisymmetric, axial input only; else >= 3)
    input_axes : ``lateral``, ``axial`` or ``both`` (see :func:`bending_system`)
    amplitude_m : the base's displacement amplitude (m), one or one per frequency (a sine
        spec's); default the paper's ``Z_H`` = 1 mm (Sec. 5.1)
    acceleration_g : instead, a constant base acceleration amplitude (g): the displacement
        amplitude ``a / (2 pi f)^2`` at each frequency
    direction : ``up``, ``down`` or ``both``
    method : a solver that takes assembled systems (``time`` today)
    direction_deg : the plane of bending from sector 1 (deg)
    options : the solver's options (the time solver's ``extrapolate`` defaults to True
        here, and its ``scheme`` to ``rodas4`` with more than one sector)
    progress : a progress bar on stderr
    """
    from ..capacity import JointStatics
    from ..model.bending import bending_system
    from ..progress import Progress

    freqs = check_sweep(direction, freqs)
    model = bending_system(params, sectors, input_axes, direction_deg)
    cls = assembly_solver(method, "the sector model")
    cls.check_options(options)
    if "extrapolate" in cls.OPTIONS:  # the rocking decays slowly: extrapolate the return map
        options = {"extrapolate": True, **(options or {})}
    if "scheme" in cls.OPTIONS and model.sectors > 1:
        # the sectors' closures ring the flanges: RODAS4 takes 2.5-2.9x fewer steps there
        # (benchmarks/bending.py; N = 1 stays ode23s, Eq. (22)'s own scheme, so that it
        # gives Eq. (22) bit for bit)
        options = {"scheme": "rodas4", **options}
    if amplitude_m is None and acceleration_g is None:
        amplitude_m = PAPER_AMPLITUDE_M
    amps = _amplitudes(freqs, amplitude_m, acceleration_g)
    levels = JointStatics(params).levels.as_dict()
    axial = 0.0 if input_axes == "lateral" else 1.0
    n = model.system.n_dofs
    cos = np.cos(model.theta - model.direction_rad)
    dL = 2.0 * math.pi * params.R0 / model.sectors
    rock = model.system.dof_names.index("phi") if "phi" in model.system.dof_names else None
    total = freqs.size * len(DIRECTIONS[direction])
    bar = Progress(total, "bending sweep", enabled=progress)
    sweeps, maps = [], []
    solver = amplitude_solver(cls, model.system, freqs, amps, options)
    for d in DIRECTIONS[direction]:
        order = np.arange(freqs.size) if d == "up" else np.arange(freqs.size)[::-1]
        fs, A = freqs[order], amps[order]
        rows = _empty(fs.size, model.sectors)
        best = (-1.0, None)
        for i, ss in enumerate(stepped_sine(solver, fs)):
            rows["status"].append(ss.status.value)
            rows["message"].append(ss.message or "")
            rows["k"][i] = ss.period_multiple
            if ss.ok:
                q = ss.x[:, :n]
                zH = axial * A[i] * np.sin(2.0 * math.pi * fs[i] * ss.t)
                p = model.line_loads(q, zH)
                Z = model.openings(q)
                half = 0.5 * (q.max(axis=0) - q.min(axis=0))
                rows["z"][i] = half[0]
                rows["rock"][i] = math.degrees(half[rock]) if rock is not None else 0.0
                mom = dL * params.R0 * (p * cos).sum(axis=1)
                rows["mom"][i] = 0.5 * (mom.max() - mom.min())
                rows["pmax"][i], rows["pmin"][i] = p.max(axis=0), p.min(axis=0)
                rows["zmax"][i] = Z.max(axis=0)
                rows["open"][i] = (Z > 0.0).mean(axis=0)
                if rows["rock"][i] > best[0]:
                    best = (rows["rock"][i], ThetaTimeMap(float(fs[i]), d, ss.t.copy(),
                                                          model.theta, p, Z))
            bar.update()
        sweeps.append(BendingSweep(direction=d, freqs=fs, amplitude_m=A, status=rows["status"],
                                   period_multiple=rows["k"], z_amplitude_m=rows["z"],
                                   rocking_deg=rows["rock"], moment_amplitude_Nm=rows["mom"],
                                   line_load_max=rows["pmax"], line_load_min=rows["pmin"],
                                   opening_max=rows["zmax"], open_fraction=rows["open"],
                                   message=rows["message"]))
        if best[1] is not None:
            maps.append(best[1])
    bar.close()
    return BendingResponse(params=params, sectors=model.sectors, input_axes=input_axes,
                           theta=model.theta, method=method, sweeps=sweeps, levels=levels,
                           maps=maps, acceleration_g=acceleration_g)


def _empty(nf: int, N: int) -> dict:
    nan1, nan2 = np.full(nf, np.nan), np.full((nf, N), np.nan)
    return {"status": [], "message": [], "k": np.zeros(nf, int), "z": nan1.copy(),
            "rock": nan1.copy(),
            "mom": nan1.copy(), "pmax": nan2.copy(), "pmin": nan2.copy(),
            "zmax": nan2.copy(), "open": nan2.copy()}


@dataclass
class RockingLevels:
    """The rocking resonance against the lateral input level (softening as sectors gap)."""

    params: JointParameters
    sectors: int
    levels_g: np.ndarray
    peak_hz: np.ndarray  # the frequency of the largest rocking amplitude (up sweep), Hz
    peak_deg: np.ndarray  # that amplitude (deg); NaN where no point converged
    linear_hz: float  # the joint-closed rocking frequency (closed form)
    step_hz: float  # the grid step: the peak is known to it
    responses: list[BendingResponse]

    def to_json(self) -> dict:
        def listed(a):
            return [None if not math.isfinite(x) else float(x) for x in a]

        return {"sectors": self.sectors, "levels_g": self.levels_g.tolist(),
                "rocking_peak_hz": listed(self.peak_hz), "rocking_peak_deg": listed(
                    self.peak_deg), "linear_rocking_hz": self.linear_hz,
                "grid_step_hz": self.step_hz}

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"peak_frequency": ("level", self.peak_hz, {"units": "Hz", "long_name":
                                "frequency of the largest rocking amplitude (up sweep)"}),
             "peak_rocking": ("level", self.peak_deg, {"units": "deg"})},
            coords={"level": ("level", self.levels_g, {"units": "g", "long_name":
                              "lateral base acceleration amplitude"})},
            attrs={"sectors": self.sectors, "linear_rocking_hz": self.linear_hz,
                   "grid_step_hz": self.step_hz})

    def plot(self, ax=None, path=None):
        """Rocking peak frequency against level, with the joint-closed frequency."""
        from ..plotting.bending import plot_rocking_levels
        from ..plotting.common import finish

        return finish(plot_rocking_levels(self, ax=ax), path)


def rocking_vs_level(params: JointParameters, levels_g, freqs, sectors: int = 8,
                     method: str = "time", options=None, progress: bool = False
                     ) -> RockingLevels:
    """Up-sweep lateral stepped sines at constant base accelerations ``levels_g`` (g).

    The peak is the grid point of the largest converged rocking amplitude (the
    frequency grid's step bounds its accuracy; a softening peak is where the up
    sweep jumps down).
    """
    from ..model.bending import linear_rocking_frequency_hz

    levels = np.atleast_1d(np.asarray(levels_g, float))
    if levels.ndim != 1 or levels.size == 0 or not np.all(np.isfinite(levels)) \
            or np.any(levels <= 0):
        raise InputError("levels: expected one or more accelerations > 0 (g)")
    freqs = np.asarray(freqs, float)
    resp, pk_f, pk_a = [], [], []
    for a in levels:
        r = bending_sweep(params, freqs, sectors, "lateral", acceleration_g=float(a),
                          direction="up", method=method, options=options, progress=progress)
        resp.append(r)
        if r.sweeps[0].converged.any():
            f, d = r.rocking_peak("up")
        else:
            f, d = math.nan, math.nan
        pk_f.append(f)
        pk_a.append(d)
    step = float(np.max(np.diff(freqs))) if freqs.size > 1 else math.nan
    return RockingLevels(params=params, sectors=resp[0].sectors, levels_g=levels,
                         peak_hz=np.array(pk_f), peak_deg=np.array(pk_a),
                         linear_hz=linear_rocking_frequency_hz(params), step_hz=step,
                         responses=resp)
