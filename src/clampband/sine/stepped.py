"""Stepped-sine response of the joint system to a sine specification.

At each frequency of a grid the steady state of Eq. (22) is computed with
the base displacement amplitude the spec prescribes there,
``Z_H = spec.displacement_m(f)``, starting from the previous frequency's
state (stepped sine: jumps and up/down hysteresis appear as in a test).
The default solver is ``"exact"`` (set-valued friction, ~1 ms per point).

Outputs are in the units of a test report (SI inside, converted at the edges):

* payload acceleration ``z''`` (peak of ``|z''|`` over the steady period, g),
  and its fundamental (the component at the excitation frequency, g);
* interface axial load ``T = 2 pi Rbar p``, ``p = k_s ((z - z_H)/2 - z_r)`` (the
  payload's inertia and damping force, ``-(M z'' + c 2 pi Rbar z')``: see
  :func:`~clampband.coefficients.dynamic_circumference`)
  (Eqs. (5), (12)), tension positive (N);
* joint opening ``z_r`` (largest over the period, m);
* margins: ``slip_margin_N = T_max - max T`` with ``T_max`` the slip-out capacity
  (ERRATA closed form), and ``gap_margin_N = T_gap - max T`` with ``T_gap``
  the tension at which the rings' contact force vanishes (static Eq. (23),
  closed joint, frictionless wedge force); ``gapping`` when ``z_r`` exceeds
  :data:`GAP_TOLERANCE_M`;
* the joint's margins per unit length (:mod:`clampband.analysis.joint_margins`): the
  largest tension line load ``max T / (2 pi R0)`` (the static convention,
  :func:`~clampband.coefficients.static_line_load`) against gap onset, slip onset and
  slip-out, and the flags ``beyond_capacity`` (above slip-out: the V-segment slides out)
  and ``beyond_small_displacement`` (the opening ``Z_R = 2 z_r`` above the flank limit).
  The levels in N above are the same ones times ``2 pi R0`` (:class:`JointCapacities`);
* amplification ``payload_g / input_g``;
* transmissibility ``|A_out / A_in|`` and its phase ``phase_deg``: the payload
  acceleration's component at the excitation frequency over the base acceleration's
  (complex amplitudes, ``e^{+i w t}``), as a test's tracking filter measures it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import validation as V
from ..analysis import stepping
from ..analysis.harmonics import fundamental
from ..analysis.joint_margins import JointLimits, JointMargins, frequency_ranges, summary_lines
from ..analysis.stepping import carried_state
from ..coefficients import dynamic_circumference, static_line_load
from ..dynamics import DynamicSystem
from ..errors import InputError
from ..parameters import JointParameters, check_joint_parameters
from ..progress import Progress
from ..solvers.base import Status, get_solver
from .spec import G0_M_S2, SineSpec

GAP_TOLERANCE_M = 1e-9
"""Opening ``z_r`` above which the joint counts as gapped (m).

The exact solver's stick phases at ``z_r = 0`` sit at picometre openings
(see :mod:`clampband.solvers.exact`); 1 nm separates those from a real gap.
"""

#: the names of the per-frequency response arrays, with their units
QUANTITIES = {
    "input_g": "g",
    "payload_g": "g",
    "payload_fundamental_g": "g",
    "amplification": "1",
    "transmissibility": "1",
    "phase_deg": "deg",
    "interface_force_N": "N",
    "tension_max_N": "N",
    "compression_max_N": "N",
    "zr_max_m": "m",
    "slip_margin_N": "N",
    "gap_margin_N": "N",
}

LONG_NAMES = {
    "input_g": "base acceleration amplitude of the input (0-peak)",
    "payload_g": "payload acceleration, peak of |z''|",
    "payload_fundamental_g": "payload acceleration, component at the excitation frequency",
    "amplification": "payload_g / input_g",
    "transmissibility": "|A_out / A_in|, the payload acceleration's component at the "
                        "excitation frequency over the base acceleration's (a test's "
                        "tracking-filter FRF)",
    "phase_deg": "phase of A_out / A_in (complex amplitudes, e^{+i w t}), in (-180, 180]",
    "interface_force_N": "interface axial load, peak of |T|, "
                         "T = 2 pi Rbar k_s ((z - z_H)/2 - z_r)",
    "tension_max_N": "largest interface tension max(T)",
    "compression_max_N": "largest interface compression max(-T)",
    "zr_max_m": "largest joint opening z_r (> 0: gap)",
    "slip_margin_N": "slip-out capacity T_max minus max(T) (negative: the V-segment "
                     "slides out)",
    "gap_margin_N": "gap-onset tension minus max(T)",
}


@dataclass(frozen=True)
class JointCapacities:
    """Load limits of the joint from its parameters (N): the static levels of
    :class:`~clampband.analysis.joint_margins.JointLimits` (N/m, per unit length of
    ``2 pi R0``) times ``2 pi R0``, and the rest opening."""

    params: JointParameters = field(repr=False)
    rest_zr_m: float  # z_r at rest after preloading (< 0: closed with contact pressure)

    @property
    def limits(self) -> JointLimits:
        """The static levels (N/m) and small-displacement limits of the joint."""
        return JointLimits.of(self.params)

    @property
    def circumference_m(self) -> float:
        """``2 pi R0`` (m): the length the static levels are per unit of."""
        return 2.0 * math.pi * self.params.R0

    @property
    def slip_capacity_N(self) -> float:
        """``T_max``: the slip-out tension (ERRATA closed form of Eq. (18))."""
        return self.limits.slip_out_N_per_m * self.circumference_m

    @property
    def slip_onset_N(self) -> float:
        """The tension at which the wedge slips and the joint opens."""
        return self.limits.slip_onset_N_per_m * self.circumference_m

    @property
    def gap_onset_N(self) -> float:
        """The tension at which the rings' contact force vanishes."""
        return self.limits.gap_onset_N_per_m * self.circumference_m

    def line_load(self, tension_N):
        """The line load (N/m, per unit length of ``2 pi R0``) of a total interface
        tension ``T`` (N): ``T / (2 pi Rbar)`` is Eq. (22)'s, put into the static
        convention by :func:`~clampband.coefficients.static_line_load`."""
        return static_line_load(self.params, np.asarray(tension_N, float)
                                / dynamic_circumference(self.params))

    def to_json(self) -> dict:
        return {"slip_capacity_N": self.slip_capacity_N, "slip_onset_N": self.slip_onset_N,
                "gap_onset_N": self.gap_onset_N, "rest_zr_m": self.rest_zr_m}

    def describe(self) -> str:
        """The levels and limits in words, with units."""
        lim = self.limits
        return (f"joint: gap onset {lim.gap_onset_N_per_m / 1e3:.4g} kN/m "
                f"(tension {self.gap_onset_N / 1e3:.4g} kN), slip onset "
                f"{lim.slip_onset_N_per_m / 1e3:.4g} kN/m ({self.slip_onset_N / 1e3:.4g} kN), "
                f"slip-out {lim.slip_out_N_per_m / 1e3:.4g} kN/m (T_max "
                f"{self.slip_capacity_N / 1e3:.4g} kN), per unit length of 2 pi R0 = "
                f"{self.circumference_m:.4g} m; rest z_r {self.rest_zr_m * 1e3:.3g} mm; "
                f"small displacements up to Z_R {lim.opening_limit_m * 1e3:.4g} mm")


def joint_capacities(system: DynamicSystem) -> JointCapacities:
    """Slip-out, slip-onset and gap-onset tensions and rest opening of the joint.

    The levels are those of :class:`~clampband.analysis.joint_margins.JointLimits`
    (:class:`clampband.capacity.JointStatics`, Eq. (23)) times ``2 pi R0``.
    """
    return JointCapacities(params=system.params, rest_zr_m=float(system.rest[1]))


def verdict(freqs, values, threshold: float, worst: str, scale: float, unit: str,
            crossed: str, never: str) -> str:
    """``"<extreme> <unit> at <f> Hz (<verdict>)"``, the verdict read from the numbers shown.

    ``worst = "min"``: the smallest of ``values`` is shown, and the points at or below
    ``threshold`` are the crossed ones (a margin); ``"max"``: the largest, crossed above
    ``threshold``. The verdict is ``never`` when no point is crossed, else ``crossed``
    and the frequencies. ``values / scale`` is shown in ``unit``; NaN points are left out.
    """
    f = np.asarray(freqs, float)
    a = np.asarray(values, float)
    ok = np.isfinite(a)
    if not ok.any():
        return "n/a (no converged point)"
    i = int(np.nanargmin(a) if worst == "min" else np.nanargmax(a))
    with np.errstate(invalid="ignore"):
        bad = ok & ((a <= threshold) if worst == "min" else (a > threshold))
    said = never if not bad.any() else f"{crossed} {frequency_ranges(f, bad)}"
    return f"{a[i] / scale:.4g} {unit} at {f[i]:.4g} Hz ({said})"


def payload_acceleration(system: DynamicSystem, x, zh, zhd) -> np.ndarray:
    """``z''`` of Eq. (22) (m/s^2) at states ``x`` (n, 4), base displacements ``zh`` and
    velocities ``zhd`` (these enter with the relative and modal damping models only): the
    payload's row of the equations of motion (it holds no joint force)."""
    return system.assembly.accelerations(x, zh, zhd, dofs=(0,))[:, 0]


def interface_force(system: DynamicSystem, x, zh) -> np.ndarray:
    """Interface axial load ``T = 2 pi Rbar k_s ((z - z_H)/2 - z_r)`` (N, tension positive).

    The shell's tension per unit length of Eq. (22) times the length the payload is
    spread over, so that ``T = -(M z'' + c 2 pi Rbar z')`` (the payload's own equation;
    :func:`~clampband.coefficients.dynamic_circumference`); computed as the joint block's
    line load (per unit length of ``2 pi R0``) times ``2 pi R0``, the same total force.
    """
    p_line = system.band.line_loads(np.asarray(x, float)[:, :2], zh)[:, 0]
    return 2.0 * math.pi * system.params.R0 * p_line


@dataclass
class PointResponse:
    """Response quantities of one steady state (SI, accelerations in g)."""

    frequency_hz: float
    input_g: float
    payload_g: float
    payload_fundamental_g: float
    interface_force_N: float
    tension_max_N: float
    compression_max_N: float
    zr_max_m: float
    status: str
    period_multiple: int
    x0: np.ndarray
    message: str = ""
    transmissibility: float = float("nan")  # |A_out / A_in| at the excitation frequency
    phase_deg: float = float("nan")  # its phase (deg), e^{+i w t} convention

    @property
    def amplification(self) -> float:
        return self.payload_g / self.input_g

    @property
    def converged(self) -> bool:
        """True for a converged periodic steady state (else every response value is NaN)."""
        return self.status == Status.PERIODIC.value


def point_response(system: DynamicSystem, frequency_hz: float, displacement_m: float,
                   x0=None, method: str = "exact", settings: dict | None = None
                   ) -> PointResponse:
    """Steady-state response at one frequency and base displacement amplitude (m).

    A point that did not converge keeps its status and message, NaN for every
    response quantity, and the state to carry on from (``x0``, NaN if none).
    """
    sysz = system.with_amplitude(displacement_m)
    ss = get_solver(method)(sysz, **(settings or {})).solve(float(frequency_hz), x0)
    return response_of(sysz, frequency_hz, displacement_m, ss)


def response_of(sysz: DynamicSystem, frequency_hz: float, displacement_m: float, ss
                ) -> PointResponse:
    """Response quantities of a steady state ``ss`` of ``sysz`` (base amplitude
    ``displacement_m``), as :func:`point_response` gives them."""
    w = 2.0 * math.pi * frequency_hz
    inp = displacement_m * w * w / G0_M_S2
    if not ss.ok or len(ss.x) == 0 or not np.all(np.isfinite(ss.x)):
        nan = float("nan")
        carry = carried_state(ss)
        return PointResponse(frequency_hz, inp, nan, nan, nan, nan, nan, nan, ss.status.value,
                             0, np.full(4, np.nan) if carry is None else carry,
                             ss.message or "solver returned no finite period")
    zh = displacement_m * np.sin(w * ss.t)
    acc = payload_acceleration(sysz, ss.x, zh, displacement_m * w * np.cos(w * ss.t))
    T = interface_force(sysz, ss.x, zh)
    line = payload_line(ss, w)
    fund = abs(line)
    h = transmissibility_of(line, displacement_m, w)
    return PointResponse(
        frequency_hz=float(frequency_hz), input_g=inp,
        payload_g=float(np.max(np.abs(acc))) / G0_M_S2, payload_fundamental_g=fund / G0_M_S2,
        interface_force_N=float(np.max(np.abs(T))), tension_max_N=float(np.max(T)),
        compression_max_N=float(np.max(-T)), zr_max_m=float(np.max(ss.x[:, 1])),
        status=ss.status.value, period_multiple=int(ss.period_multiple), x0=ss.x0.copy(),
        message=ss.message, transmissibility=float(abs(h)),
        phase_deg=float(np.degrees(np.angle(h))))


def payload_line(ss, w: float) -> complex:
    """The payload acceleration's complex amplitude at the excitation frequency (m/s^2;
    signal ``Re(A e^{i w t})``) of a steady state ``ss``: ``-w^2`` times its displacement's
    (:func:`~..analysis.harmonics.fundamental` of ``z``).

    The two are equal for a periodic displacement with a continuous velocity, and the
    displacement's samples give it far more accurately: the acceleration jumps at each
    contact switch, so its FFT line converges as ``1/n`` with the samples per period,
    the displacement's as ``1/n^3`` (measured on the baseline, 80-220 Hz at 1 and 4 g:
    1e-4 against 2e-9 at 256 samples, 5e-3 against 5e-6 at 32, each against 4096).
    """
    return -w * w * fundamental(np.asarray(ss.x)[:, 0], max(int(ss.period_multiple), 1))


def transmissibility_of(line: complex, displacement_m: float, w: float) -> complex:
    """``A_out / A_in``: the payload acceleration's complex amplitude at the excitation
    frequency ``line`` (signal ``Re(A e^{i w t})``, :func:`~..analysis.harmonics.fundamental`)
    over the base acceleration's; ``-Z w^2 sin(w t)`` has the amplitude ``i Z w^2``. The
    transmissibility a test's tracking filter measures (NaN without a base motion)."""
    return line / (1j * displacement_m * w * w) if displacement_m > 0 else complex("nan")


@dataclass
class SineResponse:
    """Response of the joint system to a sine input along a frequency axis.

    Arrays are ordered by ascending frequency (whatever the sweep direction);
    :data:`QUANTITIES` lists them with units. Used for stepped (steady-state)
    and swept (per-cycle envelope) results alike.
    """

    kind: str  # "stepped" or "swept"
    direction: str  # "up" or "down"
    frequency_hz: np.ndarray
    data: dict[str, np.ndarray]
    capacities: JointCapacities
    status: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    messages: np.ndarray | None = None  # why a point did not converge ("" if it did)
    states_x0: np.ndarray | None = None  # (n, 4) state at phase 0 of each point (NaN: none)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def gapping(self) -> np.ndarray:
        """Where the joint opens by more than :data:`GAP_TOLERANCE_M`."""
        return self.data["zr_max_m"] > GAP_TOLERANCE_M

    @property
    def converged(self) -> np.ndarray:
        """Mask of the converged points (all True for a swept response, which has no status)."""
        if self.status is None:
            return np.ones(self.frequency_hz.size, bool)
        return np.array([str(v) == Status.PERIODIC.value for v in self.status])

    def n_failed(self) -> int:
        """Points that did not converge (their response values are NaN)."""
        return int(np.sum(~self.converged))

    @property
    def limits(self) -> JointLimits:
        """The joint's static levels (N/m) and small-displacement limits."""
        return self.capacities.limits

    def margins(self) -> JointMargins:
        """The joint's margins at every point (largest tension line load per unit length
        of ``2 pi R0`` and opening ``Z_R = 2 z_r``; NaN where a point did not converge)."""
        return self.limits.assess(self.data["line_load_max_N_per_m"],
                                  2.0 * self.data["zr_max_m"])

    def capacity_lines(self, label: str = "") -> list[str]:
        """Where the points lie beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere); ``label`` names the response."""
        return summary_lines(self.limits, [(label, self.frequency_hz, self.margins())])

    def summary_lines(self, lead: str = "") -> list[str]:
        """The response in words: peaks, the opening and the margins, each with its
        verdict (:func:`verdict`), and where the joint is beyond its capacity."""
        out = []
        if self.status is not None and self.n_failed():
            out.append(f"{lead} {self.n_failed()} of {self.frequency_hz.size} points did not "
                       "converge (left out below; status in --json / --out)")
        if not np.any(np.isfinite(self.data["payload_g"])):
            return out + [f"{lead} no converged point"]
        pg, fpg = self.peak("payload_g")
        pf, fpf = self.peak("interface_force_N")
        f, d, caps = self.frequency_hz, self.data, self.capacities
        nm = f"{GAP_TOLERANCE_M * 1e9:g} nm"
        opening = verdict(f, d["zr_max_m"], GAP_TOLERANCE_M, "max", 1e-3, "mm",
                          f"opens by more than {nm} at", f"never opens by more than {nm}")
        gap = verdict(f, d["gap_margin_N"], 0.0, "min", 1e3, "kN",
                      "gaps: contact pressure lost at", "never gaps")
        slip = verdict(f, caps.slip_onset_N - d["tension_max_N"], 0.0, "min", 1e3, "kN",
                       "slips open at", "never slips")
        out_ = verdict(f, d["slip_margin_N"], 0.0, "min", 1e3, "kN", "slips out at",
                       "never slips out")
        out.append(f"{lead} payload {pg:.3g} g at {fpg:.4g} Hz; interface {pf / 1e3:.3g} kN "
                   f"at {fpf:.4g} Hz; z_r max {opening}")
        out.append(f"{lead} min margin to gap onset {gap}; to slip onset {slip}; to slip-out "
                   f"(T_max) {out_}")
        return out + [f"{lead} {line}" for line in self.capacity_lines()]

    def min_margins(self) -> dict:
        """Smallest slip and gap margins and where they occur."""
        out = {}
        for key in ("slip_margin_N", "gap_margin_N"):
            a = self.data[key]
            if np.any(np.isfinite(a)):
                i = int(np.nanargmin(a))
                out[f"min_{key}"] = float(a[i])
                out[f"min_{key.replace('_N', '_at_hz')}"] = float(self.frequency_hz[i])
        return out

    def peak(self, name: str) -> tuple[float, float]:
        """Largest value of ``name`` over the converged points and its frequency (Hz).

        ``(nan, nan)`` when no point converged.
        """
        a = self.data[name]
        if not np.any(np.isfinite(a)):
            return float("nan"), float("nan")
        i = int(np.nanargmax(a))
        return float(a[i]), float(self.frequency_hz[i])

    def plot(self, ax=None, path=None):
        """Without ``ax``: the six panels of ``clampband sine --plot`` for this response;
        with ``ax``: the payload acceleration (g) against frequency, into that axes.

        Saves to ``path`` when given (.png, .svg, .pdf) and returns the
        :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.sine import plot_sine, plot_sine_payload

        if ax is None:
            return finish(plot_sine([self]), path)
        return finish(plot_sine_payload(self, ax=ax), path)

    def label(self) -> str:
        """What the response is, as the ``long_name`` of its variables begin."""
        if self.kind == "swept":
            return (f"swept sine {self.direction} "
                    f"{self.attrs.get('rate_oct_per_min', float('nan')):g} oct/min, per cycle")
        if self.kind == "worst_case":
            return "largest stable response"
        return "stepped sine"

    def to_xarray(self):
        """The response arrays along ``frequency`` (ascending), with units and long names.

        Every array of :data:`QUANTITIES` (and ``period_multiple``, ``n_attractors`` of a
        worst case), the status codes and messages when the response has them; the
        joint capacities and the string/number ``attrs`` as attributes.
        """
        import xarray as xr

        data = quantity_variables(self, self.label())
        if self.status is not None:
            from ..analysis.frf import status_attributes, status_codes

            data["status"] = ("frequency", status_codes(self.status), status_attributes())
        if self.messages is not None:
            data["message"] = ("frequency", np.asarray(self.messages, dtype=str),
                               {"long_name": "reason a point did not converge (empty: "
                                             "converged)"})
        attrs = {"kind": self.kind, "direction": self.direction,
                 "wall_time_s": self.wall_time_s, **self.capacities.to_json(),
                 **self.limits.attrs(),
                 **{k: v for k, v in self.attrs.items() if isinstance(v, int | float | str)
                    and not isinstance(v, bool)}}
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"})}, attrs=attrs)

    def to_json(self) -> dict:
        out = {"kind": self.kind, "direction": self.direction,
               "frequency_hz": self.frequency_hz.tolist()}
        for name in QUANTITIES:
            out[name] = self.data[name].tolist()
        out["gapping"] = self.gapping.tolist()
        m = self.margins()
        out.update(m.to_json())
        out["capacity_limits"] = self.limits.to_json()
        out["beyond_capacity_points"] = int(m.beyond_capacity.sum())
        out["beyond_small_displacement_points"] = int(m.beyond_small_displacement.sum())
        if self.status is not None:
            out["status"] = [str(s) for s in self.status]
            out["converged"] = self.converged.tolist()
            out["failed_points"] = self.n_failed()
        if self.messages is not None:
            out["message"] = [str(m) for m in self.messages]
        out.update(self.min_margins())
        out["wall_time_s"] = self.wall_time_s
        out.update({k: v for k, v in self.attrs.items() if isinstance(v, int | float | str)})
        return out


#: units and meaning of the further arrays of a worst-case response
EXTRA_QUANTITIES = {
    "period_multiple": ("1", "its period multiple (0: none found)"),
    "n_attractors": ("1", "stable responses found"),
}


def quantity_variables(r: SineResponse, label: str, dim: str = "frequency",
                       prefix: str = "") -> dict:
    """The response arrays of ``r`` as Dataset variables along ``dim``, named
    ``prefix + name``, with units and the long name ``label: meaning``; the joint's
    margins and flags (:meth:`SineResponse.margins`) among them."""
    out = {f"{prefix}{name}": (dim, r.data[name], {"units": unit,
                                                   "long_name": f"{label}: {LONG_NAMES[name]}"})
           for name, unit in QUANTITIES.items()}
    for name, (unit, text) in EXTRA_QUANTITIES.items():
        if name in r.data:
            out[f"{prefix}{name}"] = (dim, r.data[name], {"units": unit,
                                                          "long_name": f"{label}: {text}"})
    for name, (_dims, a, attrs) in r.margins().data_vars((dim,)).items():
        out[f"{prefix}{name}"] = (dim, a, {**attrs,
                                           "long_name": f"{label}: {attrs['long_name']}"})
    return out


#: the arrays a stepped response takes from its points (:class:`PointResponse`)
POINT_QUANTITIES = ("input_g", "payload_g", "payload_fundamental_g", "transmissibility",
                    "phase_deg", "interface_force_N", "tension_max_N", "compression_max_N",
                    "zr_max_m")


def _finish(freqs, pts, direction):
    order = np.argsort(freqs)
    arr = {name: np.array([getattr(p, name) for p in pts], float)[order]
           for name in POINT_QUANTITIES}
    status = np.array([p.status for p in pts])[order]
    messages = np.array([p.message for p in pts])[order]
    return np.asarray(freqs, float)[order], arr, status, messages


def add_margins(data: dict, capacities: JointCapacities) -> dict:
    """Fill ``amplification``, ``slip_margin_N``, ``gap_margin_N`` and the joint's line
    load ``line_load_max_N_per_m`` (per unit length of ``2 pi R0``) from the raw arrays."""
    data["amplification"] = data["payload_g"] / data["input_g"]
    data["slip_margin_N"] = capacities.slip_capacity_N - data["tension_max_N"]
    data["gap_margin_N"] = capacities.gap_onset_N - data["tension_max_N"]
    data["line_load_max_N_per_m"] = capacities.line_load(data["tension_max_N"])
    return data


def default_grid(spec: SineSpec, points_per_octave: int = 48, f_lo_hz: float | None = None,
                 f_hi_hz: float | None = None) -> np.ndarray:
    """Log-spaced frequencies over the spec (Hz), with the band edges included."""
    lo = spec.f_min_hz if f_lo_hz is None else f_lo_hz
    hi = spec.f_max_hz if f_hi_hz is None else f_hi_hz
    if not (0 < lo < hi):
        raise InputError(f"frequency range f_lo_hz-f_hi_hz = {lo:g}-{hi:g} Hz: "
                         f"need 0 < f_lo < f_hi")
    n = max(2, int(math.ceil(math.log2(hi / lo) * points_per_octave)) + 1)
    f = np.geomspace(lo, hi, n)
    edges = [b.f_lo_hz for b in spec.bands[1:] if lo < b.f_lo_hz < hi]
    f = np.unique(np.concatenate([f, edges]))
    # drop points closer than 1e-6 relative to an edge (keep the edge)
    keep = np.ones(f.size, bool)
    for e in edges:
        close = (np.abs(f / e - 1) < 1e-6) & (f != e)
        keep &= ~close
    return f[keep]


def stepped_sine(params: JointParameters | DynamicSystem, spec: SineSpec, freqs=None,
                 direction: str = "up", method: str = "exact", settings: dict | None = None,
                 progress: bool = False) -> SineResponse:
    """Stepped-sine response to ``spec`` over ``freqs`` (Hz; default :func:`default_grid`).

    Parameters
    ----------
    params : JointParameters or DynamicSystem
        The joint; its ``Z_H`` is replaced by the spec's level at each frequency.
    spec : SineSpec
    freqs : array, optional
        Frequencies (Hz), any order; stepped in ``direction``.
    direction : ``"up"`` or ``"down"``
    method : steady-state solver (``"exact"`` default, or ``"time"``)
    settings : solver settings
    progress : progress bar on stderr

    Returns
    -------
    SineResponse
        ``kind = "stepped"``, arrays on ascending frequency.
    """
    V.choice("direction", direction, ("up", "down"))
    if not isinstance(params, DynamicSystem):
        check_joint_parameters("params", params)
    if not isinstance(spec, SineSpec):
        raise InputError(f"spec = {spec!r} is not a SineSpec (read one with "
                         f"clampband.sine.read_spec or make one with SineSpec(...))")
    settings = V.options(f"{method} solver", settings, None) or None
    system = params if isinstance(params, DynamicSystem) else DynamicSystem.from_params(params)
    f = default_grid(spec) if freqs is None else np.sort(V.frequencies("freqs", freqs))
    if direction == "down":
        f = f[::-1]
    Z = dict(zip(f.tolist(), spec.displacement_m(f).tolist()))
    t0 = time.perf_counter()
    cls = get_solver(method)

    def solver_at(fi):  # the spec's amplitude at each frequency: a solver per frequency
        return cls(system.with_amplitude(Z[fi]), **(settings or {}))

    pts = []
    with Progress(f.size, f"stepped sine {direction}", enabled=progress) as bar:
        # the one stepped-sine loop (analysis.stepping): each point from the last one's state
        for fi, ss in zip(f.tolist(), stepping.stepped_sine(solver_at, f)):
            pts.append(response_of(system.with_amplitude(Z[fi]), fi, Z[fi], ss))
            bar.update(1)
    freqs_asc, data, status, messages = _finish(f, pts, direction)
    data["period_multiple"] = np.array([p.period_multiple for p in pts], float)[np.argsort(f)]
    caps = joint_capacities(system)
    x0s = np.array([p.x0 for p in pts], float)[np.argsort(f)]
    return SineResponse("stepped", direction, freqs_asc, add_margins(data, caps), caps,
                        status=status, attrs={"method": method, "spec": spec.name},
                        wall_time_s=time.perf_counter() - t0, messages=messages,
                        states_x0=x0s)


def worst_case_sine(params: JointParameters | DynamicSystem, spec: SineSpec, freqs=None,
                    samples: int = 32, kmax: int = 6, seed: int | None = 0,
                    seed_responses=(), progress: bool = False) -> SineResponse:
    """The response to ``spec`` on the largest stable steady state at each frequency.

    At each frequency (``Z_H`` the spec's level there) every stable steady state
    the attractor search finds (:func:`clampband.attractors.find_attractors`,
    exact solver: ``samples`` initial states, ``k <= kmax``, seeded with the
    previous frequency's attractors and the states of ``seed_responses``, e.g.
    the stepped sweeps, at that frequency) is a candidate; the one of largest
    payload amplitude is the worst case, and its response quantities and margins
    are those reported. ``kind = "worst_case"``, ``direction = "all"``; a
    frequency where no stable response was found has NaN values and status
    ``not_periodic``. ``attrs`` has the search settings; per frequency the period
    multiple and the number of stable responses are in ``data["period_multiple"]``
    and ``data["n_attractors"]``.
    """
    from ..attractors import JointModel, find_attractors

    if not isinstance(spec, SineSpec):
        raise InputError(f"spec = {spec!r} is not a SineSpec")
    system = params if isinstance(params, DynamicSystem) else DynamicSystem.from_params(
        check_joint_parameters("params", params))
    f = default_grid(spec) if freqs is None else np.sort(V.frequencies("freqs", freqs))
    samples = V.integer("samples", samples, 1)
    kmax = V.integer("kmax", kmax, 1, 64)
    Z = spec.displacement_m(f)
    t0 = time.perf_counter()
    pts, ks, ns = [], [], []
    prev = np.empty((0, 4))
    with Progress(f.size, "worst case (attractor search)", enabled=progress) as bar:
        for fi, zi in zip(f, Z):
            sysz = system.with_amplitude(float(zi))
            seeds = [prev]
            for r in seed_responses:
                if r.states_x0 is not None:
                    j = np.nonzero(np.isclose(r.frequency_hz, fi, rtol=1e-12, atol=0))[0]
                    seeds.append(r.states_x0[j])
            seeds = np.concatenate(seeds) if seeds else prev
            seeds = seeds[np.all(np.isfinite(seeds), axis=1)]
            model = JointModel(sysz.params, excitation=sysz.excitation)
            res = find_attractors(model, float(fi), samples, kmax, seed,
                                  seed_states=seeds if len(seeds) else None)
            best = res.largest()
            if best is None:
                nan = float("nan")
                inp = float(zi) * (2 * math.pi * fi) ** 2 / G0_M_S2
                pts.append(PointResponse(float(fi), inp, nan, nan, nan, nan, nan, nan,
                                         Status.NOT_PERIODIC.value, 0, np.full(4, nan),
                                         "no stable response found by the attractor search"))
            else:
                pts.append(response_of(sysz, float(fi), float(zi), best.steady_state))
            ks.append(best.period_multiple if best is not None else 0)
            ns.append(len(res.attractors))
            prev = np.array([a.points[0] for a in res.attractors]).reshape(-1, 4)
            bar.update(1)
    freqs_asc, data, status, messages = _finish(f, pts, "all")
    caps = joint_capacities(system)
    data = add_margins(data, caps)
    data["period_multiple"] = np.asarray(ks, float)
    data["n_attractors"] = np.asarray(ns, float)
    return SineResponse("worst_case", "all", freqs_asc, data, caps, status=status,
                        attrs={"method": "exact", "spec": spec.name, "samples": samples,
                               "kmax": kmax, "seed": -1 if seed is None else seed,
                               "selection": "largest stable response amplitude at each "
                                            "frequency (attractor search)"},
                        wall_time_s=time.perf_counter() - t0, messages=messages,
                        states_x0=np.array([p.x0 for p in pts], float))
