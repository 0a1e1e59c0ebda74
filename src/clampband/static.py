"""The static joint model of Sec. 4, Eq. (23), through axial load cycles.

With the flange inertia neglected, Eq. (19) gives the relative axial
displacement at the joint surface

    Z_R = 2 z_r = (2 r0 p_t - 2 (R1 - R_f) f_v + (t_r - t_f/2) p_s) / (k_r + k_p)   (23)

ERRATA reading (set-valued contact and friction): for ``Z_R > 0`` the wedge
force ``f_v`` lies in ``[f_v(-1), f_v(+1)]`` of Eq. (18); it is at the upper
limit while the joint opens, at the lower while it closes, and in between
(stick, ``Z_R`` constant) after a load reversal. At ``Z_R = 0`` the rings
touch without pressing: ``f_v`` lies between the frictionless value
``(p_s/2) cot(alpha)`` and the opening slip value, which is what keeps
``Z_R = 0`` over a range of tension instead of a jump. For ``Z_R < 0`` the
rings are in full contact (``k_p``) and friction vanishes (Eq. (16)).

The zero-load state after preloading is the frictionless one (Sec. 4.1: the
belt is tapped around its periphery after each increment of preload, which
releases the friction): a closed joint or a gap, whichever Eq. (23) gives.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import validation as V
from .coefficients import Coefficients, derive
from .parameters import JointParameters, check_joint_parameters

PHASES = ("tension-loading", "tension-unloading", "compression-loading", "compression-unloading")


@dataclass(frozen=True)
class _Joint:
    """The constants of Eq. (23) for one parameter set."""

    two_r0: float
    two_a: float  # 2 (R1 - R_f0), with R_f = R_f0 (Sec. 3.2)
    wedge: float  # (t_r - t_f/2) p_s
    k_open: float
    k_closed: float
    fv_closed: float
    fv_open: float
    fv_close: float
    circumference: float  # 2 pi R0: p_t = T / (2 pi R0), Eq. (5)

    @classmethod
    def of(cls, p: JointParameters, c: Coefficients) -> _Joint:
        return cls(
            two_r0=2.0 * c.r0,
            two_a=2.0 * (p.R1 - p.Rf0),
            wedge=(c.t_r - c.t_f / 2.0) * c.p_s,
            k_open=c.k_r,
            k_closed=c.k_r + c.k_p,
            fv_closed=c.f_v_closed,
            fv_open=c.f_v_opening,
            fv_close=c.f_v_closing,
            circumference=2.0 * math.pi * p.R0,
        )

    def numerator(self, T: float, f_v: float) -> float:
        """Numerator of Eq. (23) (N)."""
        return self.two_r0 * T / self.circumference - self.two_a * f_v + self.wedge

    def wedge_force_for(self, T: float, Z: float) -> float:
        """The ``f_v`` that holds an open joint at ``Z`` under ``T`` (stick)."""
        return (self.two_r0 * T / self.circumference + self.wedge - self.k_open * Z) / self.two_a


def zero_load_state(p: JointParameters, c: Coefficients | None = None) -> float:
    """``Z_R`` after preloading with no axial load (m): frictionless Eq. (23)."""
    j = _Joint.of(p, c or derive(p))
    n = j.numerator(0.0, j.fv_closed)
    return n / (j.k_closed if n <= 0 else j.k_open)


def equilibrium(j: _Joint, T: float, Z_prev: float) -> tuple[float, str, float]:
    """Advance Eq. (23) to load ``T`` from the state ``Z_prev``.

    Returns ``(Z_R, state, f_v)``; ``state`` is one of ``closed``,
    ``contact-stick`` (``Z_R = 0``), ``stick``, ``slip-opening``, ``slip-closing``.

    A joint that slides shut reaches ``Z_R = 0`` with ``f_v`` at the closing slip value;
    in full contact friction vanishes (Eq. (16)), so ``f_v`` steps up to the frictionless
    value and ``Z_R`` steps down by ``2 (R1 - R_f0) (f_v(0) - f_v(-1)) / (k_r + k_p)``
    (1.26e-7 m at baseline; docs/errata.md): Eq. (16) as written, kept.
    """
    if Z_prev > 0.0:
        f_stick = j.wedge_force_for(T, Z_prev)
        if f_stick > j.fv_open:
            return j.numerator(T, j.fv_open) / j.k_open, "slip-opening", j.fv_open
        if f_stick >= j.fv_close:
            return Z_prev, "stick", f_stick
        Z = j.numerator(T, j.fv_close) / j.k_open
        if Z > 0.0:
            return Z, "slip-closing", j.fv_close
        # slid shut: fall through to the closed/contact branch
    Zc = j.numerator(T, j.fv_closed) / j.k_closed
    if Zc <= 0.0:
        return Zc, "closed", j.fv_closed
    f_stick = j.wedge_force_for(T, 0.0)
    if f_stick <= j.fv_open:
        return 0.0, "contact-stick", f_stick
    return j.numerator(T, j.fv_open) / j.k_open, "slip-opening", j.fv_open


@dataclass
class StaticResult:
    """A static load cycle of Eq. (23) with its inputs."""

    params: JointParameters
    T: np.ndarray
    Z_R: np.ndarray
    Z_R_extensometer: np.ndarray
    f_v: np.ndarray
    phase: list[str]
    state: list[str]
    slip_capacity_N: float
    Z_R_at_zero_load: float
    load_max: float
    warnings: list[str] = field(default_factory=list)

    def slopes(self) -> dict[str, float]:
        """Compliance ``dZ_R/dT`` of the open and closed branches (m/N), for checks."""
        j = _Joint.of(self.params, derive(self.params))
        return {
            "open": j.two_r0 / (j.circumference * j.k_open),
            "closed": j.two_r0 / (j.circumference * j.k_closed),
        }

    def to_json(self) -> dict:
        return {
            "T_N": self.T.tolist(),
            "Z_R_m": self.Z_R.tolist(),
            "Z_R_extensometer_m": self.Z_R_extensometer.tolist(),
            "phase": list(self.phase),
            "state": list(self.state),
            "f_v_N_per_m": self.f_v.tolist(),
            "slip_capacity_N": self.slip_capacity_N,
            "Z_R_at_zero_load_m": self.Z_R_at_zero_load,
            "load_max_N": self.load_max,
            "warnings": list(self.warnings),
        }

    def to_xarray(self):
        import xarray as xr

        ds = xr.Dataset(
            {
                "Z_R": ("step", self.Z_R, {"units": "m", "long_name": "relative axial "
                                           "displacement at the joint surface, Eq. (23)"}),
                "Z_R_extensometer": ("step", self.Z_R_extensometer, {
                    "units": "m", "long_name": "Z_R as the extensometer reads it (zeroed at "
                    "the start of each cycle, Sec. 4.1)"}),
                "f_v": ("step", self.f_v, {"units": "N/m", "long_name": "wedge force"}),
                "phase": ("step", np.array(self.phase, dtype=str)),
                "state": ("step", np.array(self.state, dtype=str)),
            },
            coords={"T": ("step", self.T, {"units": "N", "long_name": "axial load"})},
            attrs={"slip_capacity_N": self.slip_capacity_N,
                   "Z_R_at_zero_load_m": self.Z_R_at_zero_load,
                   **{f"param_{k}": v for k, v in self.params.to_dict().items()}},
        )
        return ds

    def plot(self, ax=None, path=None, extensometer: bool = True, label: str | None = None):
        """Axial force against relative displacement, as Fig. 11.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from .plotting.common import finish
        from .plotting.static import plot_static

        return finish(plot_static(self, ax=ax, extensometer=extensometer, label=label), path)


def load_cycle(
    p: JointParameters,
    load_max: float,
    compression_max: float | None = None,
    points_per_phase: int = 100,
    cycles: int = 1,
    progress=None,
) -> StaticResult:
    """Eq. (23) through ``cycles`` load cycles (Sec. 3.1 / 4.1 loading sequence).

    Each cycle: tension loading 0 -> ``load_max``, unloading to 0, compression
    loading 0 -> ``-compression_max`` (default ``load_max``), unloading to 0.
    The extensometer reading is ``Z_R`` minus its value at the start of each
    cycle (Sec. 4.1: the extensometer is reset before each cycle). ``progress``
    (anything with ``update(n)``, e.g. a :class:`~clampband.progress.Progress`) counts
    the load points solved, ``4 points_per_phase cycles`` in all.

    Examples
    --------
    >>> from clampband import presets
    >>> r = load_cycle(presets.get("specimen"), 9e3)
    >>> r.phase[0], r.phase[-1]
    ('tension-loading', 'compression-unloading')
    """
    check_joint_parameters("p", p)
    load_max = V.number("load_max", load_max, low=0.0, unit="N")
    comp = load_max if compression_max is None else V.number(
        "compression_max", compression_max, low=0.0, low_inclusive=True, unit="N")
    points_per_phase = V.integer("points_per_phase", points_per_phase, 2, 100_000)
    cycles = V.integer("cycles", cycles, 1, 100)
    c = derive(p)
    j = _Joint.of(p, c)
    up = np.linspace(0.0, load_max, points_per_phase)
    down = np.linspace(-0.0, -comp, points_per_phase)
    legs = [(up, PHASES[0]), (up[::-1], PHASES[1]), (down, PHASES[2]), (down[::-1], PHASES[3])]
    Z = zero_load_state(p, c)
    Z0 = Z
    T_all, Z_all, ext, fv, phases, states = [], [], [], [], [], []
    for _ in range(cycles):
        Z_start = Z
        for loads, name in legs:
            for T in loads:
                Z, state, f = equilibrium(j, float(T), Z)
                T_all.append(float(T))
                Z_all.append(Z)
                ext.append(Z - Z_start)
                fv.append(f)
                phases.append(name)
                states.append(state)
            if progress is not None:
                progress.update(len(loads))
    msgs = []
    if load_max > c.slip_capacity_N:
        msgs.append(f"axial load {load_max:g} N exceeds the slip capacity T_max = "
                    f"{c.slip_capacity_N:.4g} N: the wedge would slip out (joint failure)")
        warnings.warn(msgs[-1], stacklevel=2)
    return StaticResult(
        params=p, T=np.array(T_all), Z_R=np.array(Z_all), Z_R_extensometer=np.array(ext),
        f_v=np.array(fv), phase=phases, state=states, slip_capacity_N=c.slip_capacity_N,
        Z_R_at_zero_load=Z0, load_max=load_max, warnings=msgs,
    )
