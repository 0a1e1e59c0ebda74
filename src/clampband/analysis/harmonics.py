"""Harmonic content of a steady state (Fig. 12): lines labelled n/k of f, mean, amplitude."""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..solvers.base import Status, SteadyState
from .joint_margins import axisymmetric_loads


@dataclass
class Line:
    """One spectral line of a periodic response."""

    order: Fraction  # multiple of the excitation frequency, n/k
    frequency_hz: float
    amplitude: float  # m

    @property
    def label(self) -> str:
        o = self.order
        return f"{o.numerator}f" if o.denominator == 1 else f"{o.numerator}/{o.denominator} f"

    def to_json(self) -> dict:
        return {"order": float(self.order), "label": self.label,
                "frequency_hz": self.frequency_hz, "amplitude_m": self.amplitude}


def spectrum(signal: np.ndarray, frequency_hz: float, k: int, max_order: float = 10.0,
             rel_floor: float = 1e-3) -> list[Line]:
    """Lines of a ``k``-periodic signal sampled uniformly over one period ``k/f``.

    Line ``j`` of the FFT sits at ``j f / k`` (order ``j/k``); its amplitude is
    ``2 |X_j| / n``. Lines below ``rel_floor`` times the largest are dropped.
    """
    n = len(signal)
    X = np.fft.rfft(signal - signal.mean()) / n
    amp = 2.0 * np.abs(X)
    amp[0] = 0.0
    jmax = min(len(amp) - 1, int(max_order * k))
    top = amp[1:jmax + 1].max(initial=0.0)
    lines = []
    for j in range(1, jmax + 1):
        if top > 0 and amp[j] >= rel_floor * top:
            o = Fraction(j, k)
            lines.append(Line(order=o, frequency_hz=float(o) * frequency_hz,
                              amplitude=float(amp[j])))
    return lines


@dataclass
class ResponseSummary:
    """What Fig. 12 shows of one steady state, as numbers.

    A point that did not converge (``converged`` False: not periodic within
    the bound, diverged, no convergence, budget exhausted) carries its
    ``status`` and ``message`` only: every steady-state quantity is NaN
    (``None`` in JSON), ``period_multiple`` is 0 and there are no lines.
    """

    frequency_hz: float
    period_multiple: int
    status: str
    message: str
    amplitude: float  # half peak-to-peak of z (m)
    mean: float  # balance position of z (m)
    zr_min: float
    zr_max: float
    harmonics_z: list[Line] = field(default_factory=list)
    harmonics_zr: list[Line] = field(default_factory=list)
    transient_time: float = 0.0
    stable: bool | None = None
    floquet_max_abs: float | None = None
    # the joint's loads, set by the sweep that knows the system (NaN: not computed)
    line_load_max: float = float("nan")  # N/m, per unit length of 2 pi R0
    opening_max: float = float("nan")  # largest Z_R = 2 z_r (m)
    # complex amplitude A of z at the excitation frequency (z ~ Re(A e^{i w t}), m)
    fundamental_z: complex = complex(float("nan"), float("nan"))

    @property
    def converged(self) -> bool:
        """True when the point is a converged periodic steady state."""
        return self.status == Status.PERIODIC.value

    def to_json(self) -> dict:
        return {
            "frequency_hz": self.frequency_hz,
            "converged": self.converged,
            "period_multiple": self.period_multiple if self.converged else None,
            "status": self.status,
            "message": self.message,
            "amplitude_m": self.amplitude,
            "mean_m": self.mean,
            "zr_min_m": self.zr_min,
            "zr_max_m": self.zr_max,
            "harmonics": [h.to_json() for h in self.harmonics_z],
            "harmonics_zr": [h.to_json() for h in self.harmonics_zr],
            "transient_time_s": self.transient_time,
            "stable": self.stable,
            "floquet_max_abs": self.floquet_max_abs,
            "line_load_max_N_per_m": None if self.line_load_max != self.line_load_max
            else self.line_load_max,
            "opening_max_m": None if self.opening_max != self.opening_max
            else self.opening_max,
        }


def summarise(ss: SteadyState, max_order: float = 10.0,
              harmonics: bool = True, system=None) -> ResponseSummary:
    """Amplitude, mean, gap extremes and (with ``harmonics``) labelled lines of a steady state.

    Sweeps skip the spectra (``harmonics=False``): they need only the scalars. With
    ``system`` (the :class:`~clampband.dynamics.DynamicSystem` solved), the joint's
    largest line load and opening too (:func:`~.joint_margins.axisymmetric_loads`).
    A steady state that is not ``ok`` gives a summary with its status and
    message and NaN for every quantity: whatever trajectory the solver kept
    is not a steady state, and no number is read from it.
    """
    nan = float("nan")
    if not ss.ok or len(ss.x) == 0 or ss.period_multiple < 1 \
            or not np.all(np.isfinite(ss.x[:, :2])):
        status = ss.status.value if not ss.ok else Status.NO_CONVERGENCE.value
        message = ss.message if not ss.ok else "solver returned no finite period"
        return ResponseSummary(ss.frequency_hz, 0, status, message, nan, nan, nan, nan,
                               transient_time=ss.transient_time)
    z, zr = ss.x[:, 0], ss.x[:, 1]
    k = ss.period_multiple
    loads = (nan, nan) if system is None else axisymmetric_loads(ss, system)
    return ResponseSummary(
        frequency_hz=ss.frequency_hz,
        period_multiple=k,
        status=ss.status.value,
        message=ss.message,
        amplitude=0.5 * float(z.max() - z.min()),
        mean=float(z.mean()),
        zr_min=float(zr.min()),
        zr_max=float(zr.max()),
        harmonics_z=spectrum(z, ss.frequency_hz, k, max_order) if harmonics else [],
        harmonics_zr=spectrum(zr, ss.frequency_hz, k, max_order) if harmonics else [],
        transient_time=ss.transient_time,
        stable=ss.stable,
        floquet_max_abs=ss.floquet_max_abs,
        line_load_max=loads[0],
        opening_max=loads[1],
        fundamental_z=fundamental(z, k),
    )


def fundamental(x: np.ndarray, k: int) -> complex:
    """The complex amplitude ``A`` of a ``k``-periodic record ``x`` (uniform samples from
    phase 0) at the excitation frequency, ``x ~ Re(A e^{i w t})``: FFT line ``k``."""
    n = len(x)
    return complex(2.0 * np.fft.rfft(x)[k] / n) if n > 2 * k else complex("nan")
