"""Sine response of the joint between real structures: any named DOF, the joint, the force.

Beyond the paper. A stepped sine (:func:`clampband.analysis.stepping.stepped_sine`)
of :func:`clampband.structures.coupling.coupled_system` with any solver that takes
assembled systems. At every frequency, from the steady period: the
displacement and acceleration amplitudes (half peak-to-peak) of every DOF, the
acceleration transmissibility from the base (``a / (w^2 Z_H)``), the joint's
largest opening ``Z_R = 2 z_r``, the fraction of the period it is open, and
the interface force (the tension the shells carry around the whole ring,
``2 pi Rbar [(k_s/2)(z - u) - k_s z_r]``). Accelerations come from the
equations of motion at each sample (the time solver's compiled right-hand
side), not from differencing. A failed point is missing (NaN), flagged by its
status.

:func:`coupled_bending_sweep` does the same for the sector model between
structures (:func:`clampband.structures.coupling.coupled_bending_system`), with
the sector model's results (rocking, line loads, margins) of
:mod:`clampband.analysis.bending`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.excitation import PAPER_AMPLITUDE_M, amplitude_of, harmonic
from ..parameters import JointParameters
from ..solvers.base import Status, get_solver
from .bending import BendingResponse, BendingSweep, ThetaTimeMap
from .joint_margins import JointLimits, JointMargins, summary_lines
from .stepping import (
    DIRECTIONS,
    SteppedSweep,
    SteppedSweeps,
    amplitude_solver,
    announce_estimate,
    assembly_solver,
    check_sweep,
    stepped_sine,
)


@dataclass
class CoupledSweep(SteppedSweep):
    """One stepped sine in one direction: arrays over frequency (and DOF)."""

    direction: str
    freqs: np.ndarray
    base_amplitude_m: np.ndarray  # the base's displacement amplitude at each frequency
    status: list[str]
    period_multiple: np.ndarray
    displacement_m: np.ndarray  # (n_f, n) half peak-to-peak
    acceleration_m_s2: np.ndarray  # (n_f, n) half peak-to-peak
    output_displacement_m: np.ndarray  # (n_f, n_out): the outputs (recovered DOFs too)
    output_acceleration_m_s2: np.ndarray
    opening_max_m: np.ndarray  # Z_R
    open_fraction: np.ndarray
    interface_force_N: np.ndarray  # half peak-to-peak of the ring's tension
    line_load_max: np.ndarray = None  # N/m per 2 pi R0: the largest tension line load
    message: list = None  # the solver's message per frequency (why a point failed)


@dataclass
class CoupledResponse(SteppedSweeps):
    """Stepped-sine response of the coupled system, with the DOFs' names."""

    params: JointParameters
    dof_names: tuple[str, ...]
    outputs: tuple[str, ...]  # the DOFs the summary and the plot show
    amplitude_m: float  # Z_H at the first frequency (see each sweep's base_amplitude_m)
    method: str
    sweeps: list[CoupledSweep]

    def transmissibility(self, sweep: CoupledSweep, dof: str) -> np.ndarray:
        """``|a| / (w^2 Z_H)`` of the output ``dof`` at each frequency of ``sweep``."""
        i = self.outputs.index(dof)
        w = 2.0 * math.pi * sweep.freqs
        return sweep.output_acceleration_m_s2[:, i] / (w * w * sweep.base_amplitude_m)

    @property
    def limits(self) -> JointLimits:
        """The joint's static levels and small-displacement limits (N/m, m)."""
        return JointLimits.of(self.params)

    @property
    def eps(self) -> float | None:
        """The friction smoothing (m/s) the solver used, or None (the exact solver has none):
        the paper model's ``eps`` (the axial input)."""
        return self.params.eps if get_solver(self.method).smooths_friction else None

    def margins(self, sw: CoupledSweep) -> JointMargins:
        """The joint's margins of a sweep per frequency."""
        return self.limits.assess(sw.line_load_max, sw.opening_max_m)

    def capacity_lines(self) -> list[str]:
        """Where the sweeps lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        return summary_lines(self.limits, [(sw.direction, sw.freqs, self.margins(sw))
                                           for sw in self.sweeps])

    def to_json(self) -> dict:
        def listed(a):
            return [None if not math.isfinite(float(x)) else float(x) for x in np.ravel(a)]

        out = {"dof_names": list(self.dof_names), "outputs": list(self.outputs),
               "base_amplitude_m": self.amplitude_m, "method": self.method,
               "eps_m_per_s": self.eps, "capacity_limits": self.limits.to_json(),
               "sweeps": []}
        for sw in self.sweeps:
            d = {"direction": sw.direction, "frequency_hz": sw.freqs.tolist(),
                 "base_amplitude_m": sw.base_amplitude_m.tolist(),
                 "status": list(sw.status), "period_multiple": sw.period_multiples_listed(),
                 "opening_max_m": listed(sw.opening_max_m),
                 "open_fraction": listed(sw.open_fraction),
                 "interface_force_N": listed(sw.interface_force_N),
                 **self.margins(sw).to_json()}
            for i, name in enumerate(self.outputs):
                d[f"{name}.displacement_m"] = listed(sw.output_displacement_m[:, i])
                d[f"{name}.acceleration_m_s2"] = listed(sw.output_acceleration_m_s2[:, i])
                d[f"{name}.transmissibility"] = listed(self.transmissibility(sw, name))
            out["sweeps"].append(d)
        out["failed"] = self.failed_json()
        out["beyond_capacity_points"] = sum(int(self.margins(sw).beyond_capacity.sum())
                                            for sw in self.sweeps)
        out["beyond_small_displacement_points"] = sum(
            int(self.margins(sw).beyond_small_displacement.sum()) for sw in self.sweeps)
        return out

    def to_xarray(self):
        import xarray as xr

        parts = []
        for sw in self.sweeps:
            ds = xr.Dataset(
                {"status": sw.status_variable(),
                 "base_amplitude": ("frequency", sw.base_amplitude_m, {"units": "m"}),
                 "period_multiple": ("frequency", sw.period_multiples(), {
                     "units": "1", "long_name": "response period / excitation period "
                     "(NaN: no periodic steady state)"}),
                 "displacement": (("frequency", "dof"), sw.displacement_m, {
                     "units": "m", "long_name": "displacement amplitude (half p-p)"}),
                 "acceleration": (("frequency", "dof"), sw.acceleration_m_s2, {
                     "units": "m/s^2", "long_name": "acceleration amplitude (half p-p)"}),
                 "output_displacement": (("frequency", "output"), sw.output_displacement_m, {
                     "units": "m", "long_name": "displacement amplitude of the outputs"}),
                 "output_acceleration": (("frequency", "output"), sw.output_acceleration_m_s2,
                                         {"units": "m/s^2"}),
                 "opening_max": ("frequency", sw.opening_max_m, {
                     "units": "m", "long_name": "largest joint opening Z_R"}),
                 "open_fraction": ("frequency", sw.open_fraction, {"units": "1"}),
                 "interface_force": ("frequency", sw.interface_force_N, {
                     "units": "N", "long_name": "ring tension amplitude (half p-p)"}),
                 **self.margins(sw).data_vars(("frequency",))},
                coords={"frequency": ("frequency", sw.freqs, {"units": "Hz"}),
                        "dof": ("dof", np.array(self.dof_names, dtype=str)),
                        "output": ("output", np.array(self.outputs, dtype=str))})
            parts.append(ds.expand_dims(direction=[sw.direction]))
        ds = xr.concat(parts, dim="direction") if len(parts) > 1 else parts[0]
        ds.attrs.update({"base_amplitude_m": self.amplitude_m, "method": self.method,
                         **({} if self.eps is None else {"eps_m_per_s": self.eps}),
                         **self.limits.attrs(),
                         **{f"param_{k}": v for k, v in self.params.to_dict().items()}})
        return ds

    def plot(self, ax=None, path=None):
        """Acceleration transmissibility of the output DOFs against frequency."""
        from ..plotting.common import finish
        from ..plotting.coupled import plot_coupled_response

        return finish(plot_coupled_response(self, ax=ax), path)


def output_matrix(model, outputs, label: str = "output"
                  ) -> tuple[tuple[str, ...], np.ndarray]:
    """The output DOF names (default the model's) and their rows over the system's DOFs;
    an unknown name is refused, naming it (as ``label``) and the names allowed."""
    rows = model.output_rows()
    outs = tuple(outputs) or model.default_outputs()
    for o in outs:
        if o not in rows:
            shown = ", ".join(list(rows)[:12]) + (", ..." if len(rows) > 12 else "")
            raise InputError(f"{label} {o!r}: no DOF of that name; allowed: {shown}")
    return outs, np.array([rows[o] for o in outs])


def coupled_sweep(params: JointParameters, freqs, payload=None, adapter=None,
                  outputs=(), direction: str = "up", method: str = "time", options=None,
                  amplitude_m: float | None = None, contact=None,
                  progress: bool = False) -> CoupledResponse:
    """Stepped sine of the joint between ``payload`` and ``adapter`` structures.

    Parameters
    ----------
    params : the joint
    freqs : ascending frequencies (Hz)
    payload, adapter : structures (:class:`~clampband.structures.model.StructureModel`,
        file paths or built-in example names); see :func:`coupled_system`
    amplitude_m : the base's displacement amplitude (m), one or one per frequency (a sine
        spec's); default the paper's ``Z_H`` = 1 mm (Sec. 5.1)
    outputs : DOF names to report (``payload.<name>``; for a Craig-Bampton payload any
        recovered physical DOF too); default the payload's interface and its last physical DOF
    direction : ``up``, ``down`` or ``both``
    method : a solver that takes assembled systems
    """
    from ..progress import Progress
    from ..structures.coupling import coupled_system

    freqs = check_sweep(direction, freqs)
    cm = coupled_system(params, payload, adapter, contact)
    ms = cm.system
    names = ms.dof_names
    outs, R = output_matrix(cm, outputs)
    cls = assembly_solver(method, "coupled structures")
    amps = np.broadcast_to(np.asarray(PAPER_AMPLITUDE_M if amplitude_m is None
                                      else amplitude_m, float), freqs.shape).copy()
    if not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise InputError(f"amplitude = {amplitude_m!r} m; allowed: (0, inf) at every "
                         "frequency")
    solver = amplitude_solver(cls, ms, freqs, amps, options)
    announce_estimate(cls, ms, freqs.size * len(DIRECTIONS[direction]), "coupled sweep",
                      progress)
    amp_at = dict(zip(freqs.tolist(), amps.tolist()))
    n = ms.n_dofs
    ir = names.index("z_r")
    circumference = 2.0 * math.pi * params.R0  # the line loads' length (static convention)
    bar = Progress(freqs.size * len(DIRECTIONS[direction]), "coupled sweep", enabled=progress)
    sweeps = []
    for d in DIRECTIONS[direction]:
        fs = freqs if d == "up" else freqs[::-1]
        nf = fs.size
        disp, acc = np.full((nf, n), np.nan), np.full((nf, n), np.nan)
        odisp, oacc = np.full((nf, len(outs)), np.nan), np.full((nf, len(outs)), np.nan)
        zmax, fopen, force, pmax = (np.full(nf, np.nan) for _ in range(4))
        status, messages, k = [], [], np.zeros(nf, int)
        for i, ss in enumerate(stepped_sine(solver, fs)):
            Z = amp_at[float(fs[i])]
            status.append(ss.status.value)
            messages.append(ss.message or "")
            k[i] = ss.period_multiple
            if ss.ok:
                q = ss.x[:, :n]
                a = _accelerations(ms, ss, Z, float(fs[i]))
                disp[i] = 0.5 * np.ptp(q, axis=0)
                acc[i] = 0.5 * np.ptp(a, axis=0)
                odisp[i] = 0.5 * np.ptp(q @ R.T, axis=0)
                oacc[i] = 0.5 * np.ptp(a @ R.T, axis=0)
                zr = q[:, ir]
                zmax[i] = 2.0 * zr.max()
                fopen[i] = float((zr > 0.0).mean())
                p_line = _shell_line_load(cm, q, ss.t, Z, float(fs[i]))
                force[i] = 0.5 * circumference * np.ptp(p_line)
                pmax[i] = p_line.max()
            bar.update()
        sweeps.append(CoupledSweep(direction=d, freqs=fs,
                                   base_amplitude_m=np.array([amp_at[f] for f in fs.tolist()]),
                                   status=status, period_multiple=k,
                                   displacement_m=disp, acceleration_m_s2=acc,
                                   output_displacement_m=odisp, output_acceleration_m_s2=oacc,
                                   opening_max_m=zmax, open_fraction=fopen,
                                   interface_force_N=force, line_load_max=pmax,
                                   message=messages))
    bar.close()
    return CoupledResponse(params=params, dof_names=names, outputs=outs,
                           amplitude_m=float(amps[0]),
                           method=method, sweeps=sweeps)


@dataclass
class CoupledSteadyState:
    """One steady period of the joint between structures: every DOF over time."""

    params: JointParameters
    frequency_hz: float
    amplitude_m: float
    status: str
    message: str
    period_multiple: int
    t: np.ndarray  # s, one response period from phase 0
    q: np.ndarray  # (n_t, n) displacements of the system's DOFs (m)
    outputs: tuple[str, ...]
    output_q: np.ndarray  # (n_t, n_out) the outputs' displacements (recovered DOFs too)
    dof_names: tuple[str, ...]
    line_load_max: float = math.nan  # N/m per 2 pi R0: the largest tension line load
    opening_max: float = math.nan  # m, the largest Z_R

    def margins(self) -> JointMargins:
        """The joint's margins at this steady state (scalars)."""
        return JointLimits.of(self.params).assess(self.line_load_max, self.opening_max)

    def capacity_lines(self) -> list[str]:
        """The joint's load and margins in words, and where beyond its capacity."""
        m = self.margins()
        if not self.ok:
            return []
        return [f"joint: line load up to {self.line_load_max:.4g} N/m; margins to gap onset "
                f"{float(m.margin_gap_onset):.4g}, slip onset {float(m.margin_slip_onset):.4g},"
                f" slip-out {float(m.margin_slip_out):.4g} N/m"] + summary_lines(
                    m.limits, [("", [self.frequency_hz], m)])

    @property
    def ok(self) -> bool:
        return self.status == Status.PERIODIC.value

    def to_json(self) -> dict:
        amp = (0.5 * np.ptp(self.output_q, axis=0)).tolist() if self.ok else None
        return {"frequency_hz": self.frequency_hz, "status": self.status,
                "message": self.message, "period_multiple": self.period_multiple,
                "base_amplitude_m": self.amplitude_m, "outputs": list(self.outputs),
                "output_amplitude_m": amp,
                **{k: v[0] for k, v in self.margins().to_json().items()},
                "opening_max_m": None if not self.ok else self.opening_max,
                "capacity_limits": JointLimits.of(self.params).to_json()}

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"q": (("time", "dof"), self.q, {"units": "m", "long_name": "displacement"}),
             "output": (("time", "output_dof"), self.output_q, {"units": "m"})},
            coords={"time": ("time", self.t, {"units": "s"}),
                    "dof": ("dof", np.array(self.dof_names, dtype=str)),
                    "output_dof": ("output_dof", np.array(self.outputs, dtype=str))},
            attrs={"frequency_hz": self.frequency_hz, "status": self.status,
                   "period_multiple": self.period_multiple,
                   "base_amplitude_m": self.amplitude_m,
                   "line_load_max_N_per_m": self.line_load_max,
                   "opening_max_m": self.opening_max,
                   "beyond_capacity": int(self.margins().beyond_capacity),
                   "beyond_small_displacement": int(self.margins().beyond_small_displacement),
                   **JointLimits.of(self.params).attrs()})

    def plot(self, ax=None, path=None):
        """The outputs' displacements over the steady period (mm)."""
        from ..plotting.common import finish
        from ..plotting.coupled import plot_coupled_period

        return finish(plot_coupled_period(self, ax=ax), path)


def coupled_steady_state(params: JointParameters, frequency_hz: float, payload=None,
                         adapter=None, outputs=(), method: str = "time", options=None,
                         amplitude_m: float | None = None) -> CoupledSteadyState:
    """The steady state from rest at one frequency of the joint between structures."""
    from ..structures.coupling import coupled_system

    f = float(frequency_hz)
    if not (math.isfinite(f) and f > 0):
        raise InputError(f"frequency = {frequency_hz!r} Hz; allowed: (0, inf)")
    cm = coupled_system(params, payload, adapter)
    rows = cm.output_rows()
    outs = tuple(outputs) or cm.default_outputs()
    for o in outs:
        if o not in rows:
            raise InputError(f"output {o!r}: no DOF of that name; allowed: "
                             + ", ".join(list(rows)[:12]))
    cls = assembly_solver(method, "coupled structures")
    Z = amplitude_of(amplitude_m)
    ss = cls(cm.system, Z, **(options or {})).solve(f)
    n = cm.system.n_dofs
    q = ss.x[:, :n] if ss.ok else np.zeros((0, n))
    R = np.array([rows[o] for o in outs])
    pmax = zmax = math.nan
    if ss.ok:
        pmax = float(_shell_line_load(cm, q, ss.t, Z, f).max())
        zmax = float(2.0 * q[:, cm.system.dof_names.index("z_r")].max())
    return CoupledSteadyState(params=params, frequency_hz=f, amplitude_m=Z,
                              status=ss.status.value, message=ss.message,
                              period_multiple=ss.period_multiple,
                              t=ss.t if ss.ok else np.zeros(0), q=q, outputs=outs,
                              output_q=q @ R.T, dof_names=cm.system.dof_names,
                              line_load_max=pmax, opening_max=zmax)


def _shell_line_load(cm, q, t, Z: float, f: float) -> np.ndarray:
    """The shells' tension line load (N/m, per unit length of ``2 pi R0``, the static
    levels' convention) over a steady period under the base sine ``Z sin(2 pi f t)``: the
    joint block's rows (:class:`~clampband.model.band_block.BandBlock`)."""
    return cm.band.line_loads(q, Z * np.sin(2.0 * math.pi * f * np.asarray(t, float)))[:, 0]


# --- the sector model between structures (bending) --------------------------------------

def _accelerations(ms, ss, Z: float, f: float) -> np.ndarray:
    """``q''`` at every sample of a steady period under the base sine ``Z sin(2 pi f t)``,
    from the equations of motion (:meth:`MechanicalSystem.accelerations`)."""
    w = 2.0 * math.pi * f
    t = np.asarray(ss.t, float)
    return ms.accelerations(ss.x, Z * np.sin(w * t), Z * w * np.cos(w * t),
                            -Z * w * w * np.sin(w * t))


@dataclass
class CoupledBendingSweep(BendingSweep):
    """One stepped sine of the coupled sector model, with the outputs' amplitudes."""

    output_displacement_m: np.ndarray = None  # (n_f, n_out) half peak-to-peak
    output_acceleration_m_s2: np.ndarray = None


@dataclass
class CoupledBendingResponse(BendingResponse):
    """Stepped-sine response of the sector model between structures: the sector model's
    results (the rocking angle is the payload's interface rotation, ``-rot``) and the
    outputs at named DOFs."""

    outputs: tuple = ()
    interface_dofs: dict = field(default_factory=dict)
    dof_names: tuple = ()

    def transmissibility(self, sweep, dof: str) -> np.ndarray:
        """``|a| / (w^2 S)`` of output ``dof`` (``S`` the base sine's amplitude)."""
        i = self.outputs.index(dof)
        w = 2.0 * math.pi * sweep.freqs
        return sweep.output_acceleration_m_s2[:, i] / (w * w * sweep.amplitude_m)

    def to_json(self) -> dict:
        out = super().to_json()
        out.update({"outputs": list(self.outputs), "dof_names": list(self.dof_names),
                    "interface_dofs": dict(self.interface_dofs)})
        for sw, d in zip(self.sweeps, out["sweeps"]):
            for i, name in enumerate(self.outputs):
                for key, arr in (("displacement_m", sw.output_displacement_m[:, i]),
                                 ("acceleration_m_s2", sw.output_acceleration_m_s2[:, i]),
                                 ("transmissibility", self.transmissibility(sw, name))):
                    d[f"{name}.{key}"] = [None if not math.isfinite(float(x)) else float(x)
                                          for x in arr]
        return out

    def to_xarray(self):
        import xarray as xr

        ds = super().to_xarray()
        dirs = [sw.direction for sw in self.sweeps]
        extra = {}
        for key, attr, units in (("output_displacement", "output_displacement_m", "m"),
                                 ("output_acceleration", "output_acceleration_m_s2",
                                  "m/s^2")):
            parts = [xr.DataArray(getattr(sw, attr), dims=("frequency", "output"),
                                  coords={"frequency": sw.freqs}) for sw in self.sweeps]
            da = (xr.concat(parts, dim="direction").assign_coords(direction=dirs)
                  if len(parts) > 1 else parts[0].expand_dims(direction=dirs))
            da.attrs = {"units": units, "long_name": f"{key.replace('_', ' ')} amplitude of "
                        "the outputs (half p-p)"}
            extra[key] = da
        ds = ds.assign(extra).assign_coords(output=("output", np.array(self.outputs,
                                                                        dtype=str)))
        ds.attrs["interface_dofs"] = ", ".join(f"{k}={v}" for k, v in
                                               self.interface_dofs.items() if v)
        return ds


def check_coupled_bending(params: JointParameters, payload=None, adapter=None,
                          sectors: int = 8, input_axes: str = "lateral", outputs=(),
                          acceleration_g: float | None = None) -> None:
    """Check the inputs of :func:`coupled_bending_sweep` (an InputError naming the bad one);
    cheap (the model is built, nothing compiled), so the command line checks first."""
    from ..structures.coupling import coupled_bending_system
    from .bending import check_acceleration

    model = coupled_bending_system(params, payload, adapter, sectors, input_axes)
    output_matrix(model, outputs, "--output")
    check_acceleration(acceleration_g)


def coupled_bending_sweep(params: JointParameters, freqs, payload=None, adapter=None,
                          sectors: int = 8, input_axes: str = "lateral", outputs=(),
                          amplitude_m=None, acceleration_g: float | None = None,
                          direction: str = "up", method: str = "time",
                          direction_deg: float = 0.0, options=None, payload_dofs=None,
                          adapter_dofs=None, progress: bool = False):
    """Stepped sine of the sector model between a payload and an adapter structure.

    :func:`clampband.structures.coupling.coupled_bending_system` swept as
    :func:`clampband.analysis.bending.bending_sweep` sweeps the sector model: per
    frequency the payload's interface axial amplitude and rocking angle (``-rot``), the
    line load, opening and margins of every sector, and, as :func:`coupled_sweep`, the
    displacement and acceleration amplitudes of the ``outputs`` (default the payload's
    interface and its last physical DOF) with their transmissibility from the base sine.

    Parameters
    ----------
    params : the joint
    freqs : ascending frequencies (Hz)
    payload, adapter : structures, files or example names (default the rigid rocking
        payload, which gives :func:`~clampband.analysis.bending.bending_sweep`)
    sectors, input_axes, direction_deg : see :func:`coupled_bending_system`
    amplitude_m : the base sine's displacement amplitude (m), one or one per frequency;
        default the paper's ``Z_H`` = 1 mm; or ``acceleration_g``, a constant acceleration (g)
    direction : ``up``, ``down`` or ``both``
    method : a solver that takes assembled systems
    """
    from ..capacity import JointStatics
    from ..progress import Progress
    from ..structures.coupling import coupled_bending_system
    from .bending import _amplitudes

    Sweep, Response = CoupledBendingSweep, CoupledBendingResponse
    freqs = check_sweep(direction, freqs)
    model = coupled_bending_system(params, payload, adapter, sectors, input_axes,
                                   direction_deg, None, payload_dofs, adapter_dofs)
    ms = model.system
    outs, R = output_matrix(model, outputs)
    cls = assembly_solver(method, "coupled structures")
    cls.check_options(options)
    if amplitude_m is None and acceleration_g is None:
        amplitude_m = PAPER_AMPLITUDE_M
    amps = _amplitudes(freqs, amplitude_m, acceleration_g)
    levels = JointStatics(params).levels.as_dict()
    axial = 0.0 if input_axes == "lateral" else 1.0
    n, N = ms.n_dofs, model.sectors
    cos = np.cos(model.theta - model.direction_rad)
    dL = 2.0 * math.pi * params.R0 / N
    solver = amplitude_solver(cls, ms, freqs, amps, options)
    announce_estimate(cls, ms, freqs.size * len(DIRECTIONS[direction]),
                      "coupled bending sweep", progress)
    bar = Progress(freqs.size * len(DIRECTIONS[direction]), "coupled bending sweep",
                   enabled=progress)
    sweeps, maps = [], []
    for d in DIRECTIONS[direction]:
        order = np.arange(freqs.size) if d == "up" else np.arange(freqs.size)[::-1]
        fs, A = freqs[order], amps[order]
        nf = fs.size
        r1 = {k: np.full(nf, np.nan) for k in ("z", "rock", "mom")}
        r2 = {k: np.full((nf, N), np.nan) for k in ("pmax", "pmin", "zmax", "open")}
        odisp, oacc = np.full((nf, len(outs)), np.nan), np.full((nf, len(outs)), np.nan)
        status, messages, k = [], [], np.zeros(nf, int)
        best = (-1.0, None)
        for i, ss in enumerate(stepped_sine(solver, fs)):
            status.append(ss.status.value)
            messages.append(ss.message or "")
            k[i] = ss.period_multiple
            if ss.ok:
                q = ss.x[:, :n]
                s = A[i] * np.sin(2.0 * math.pi * fs[i] * ss.t)
                p = model.line_loads(q, axial * s)
                Z = model.openings(q)
                r1["z"][i] = 0.5 * np.ptp(q[:, model.interface])
                r1["rock"][i] = math.degrees(0.5 * np.ptp(model.rocking(q)))
                mom = dL * params.R0 * (p * cos).sum(axis=1)
                r1["mom"][i] = 0.5 * np.ptp(mom)
                r2["pmax"][i], r2["pmin"][i] = p.max(axis=0), p.min(axis=0)
                r2["zmax"][i], r2["open"][i] = Z.max(axis=0), (Z > 0.0).mean(axis=0)
                a = _accelerations(ms, ss, float(A[i]), float(fs[i]))
                odisp[i] = 0.5 * np.ptp(q @ R.T, axis=0)
                oacc[i] = 0.5 * np.ptp(a @ R.T, axis=0)
                if r1["rock"][i] > best[0]:
                    best = (r1["rock"][i], ThetaTimeMap(float(fs[i]), d, ss.t.copy(),
                                                        model.theta, p, Z))
            bar.update()
        sweeps.append(Sweep(direction=d, freqs=fs, amplitude_m=A, status=status,
                            period_multiple=k, z_amplitude_m=r1["z"], rocking_deg=r1["rock"],
                            moment_amplitude_Nm=r1["mom"], line_load_max=r2["pmax"],
                            line_load_min=r2["pmin"], opening_max=r2["zmax"],
                            open_fraction=r2["open"], output_displacement_m=odisp,
                            output_acceleration_m_s2=oacc, message=messages))
        if best[1] is not None:
            maps.append(best[1])
    bar.close()
    return Response(params=params, sectors=N, input_axes=input_axes, theta=model.theta,
                    method=method, sweeps=sweeps, levels=levels, maps=maps,
                    acceleration_g=acceleration_g, outputs=outs,
                    interface_dofs=dict(model.interface_dofs or {}),
                    dof_names=ms.dof_names)


def coupled_branches(params: JointParameters, f_from: float, f_to: float, method: str = "hbm",
                     harmonics: int | None = None, follow_subharmonics: bool = True,
                     payload=None, adapter=None, hill_modes: int | None = 4,
                     stability: str = "auto", excitation=None):
    """Continued branches of the joint between ``payload`` and ``adapter`` structures.

    ``hbm``: harmonic balance with the linear DOFs condensed, Hill's stability on a
    Craig-Bampton reduction to the joint and ``hill_modes`` modes (None, or as many as the
    linear DOFs: the full system), or with ``stability="monodromy"`` the exact one-period
    map of the whole system (``hill_modes`` then unused); ``shooting``: the exact return
    map of the coupled system (its monodromy gives the stability). The amplitude is the
    payload's interface; ``excitation`` the base's (a HarmonicBase or an amplitude in m,
    default the paper's 1 mm).
    """
    from ..structures.coupling import coupled_system
    from .branches import frequency_response_branches

    if method not in ("hbm", "shooting"):
        raise InputError(f"method = '{method}'; allowed: hbm, shooting")
    cm = coupled_system(params, payload, adapter)
    if method == "shooting":
        return frequency_response_branches(None, f_from, f_to, "shooting",
                                           follow_subharmonics=follow_subharmonics,
                                           system=cm.system, excitation=harmonic(excitation))
    n_lin = cm.system.n_dofs - cm.system.n_joints
    if (hill_modes is not None and hill_modes >= n_lin) or stability == "monodromy":
        hill_modes = None  # as many modes as linear DOFs: Hill on the full system
    return frequency_response_branches(None, f_from, f_to, "hbm", harmonics,
                                       follow_subharmonics=follow_subharmonics,
                                       system=cm.system, excitation=harmonic(excitation),
                                       condense=True, hill_modes=hill_modes,
                                       stability_method=stability)
