"""The model's side of an identification: the transmissibility it predicts at the
measured points.

A measured sweep (:class:`~clampband.testdata.MeasuredFRF`: one input level, one
direction) is reproduced as the test ran it: a stepped sine at constant base
acceleration ``level_g`` (or constant displacement ``displacement_m``) over the measured
frequencies, in the measured direction
(``unknown`` is stepped up), each steady state from the previous one
(:func:`clampband.analysis.stepping.stepped_sine`, the one stepping loop). The model's
value at a point is the tracking-filter transmissibility ``A_out / A_in`` of the payload
acceleration (``transmissibility`` and ``phase_deg`` of the stepped sine). Sweeps that share a
level and a direction are one stepped sine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import stepping
from ..dynamics import DynamicSystem
from ..errors import InputError
from ..parameters import FIELDS, JointParameters
from ..sine.spec import G0_M_S2
from ..sine.stepped import payload_line, transmissibility_of
from ..solvers.base import get_solver

#: the parameters an identification may take as unknowns (symbols of Table 1 and of
#: the parameters the paper leaves out), with why each is identifiable from a sine test
IDENTIFIABLE = {
    "R2": "flange taper start: the joint's bending stiffness, so the resonance",
    "R3": "flange inner radius: the flange's stiffness and mass",
    "t0": "flange thickness: the joint's stiffness",
    "l_s": "shell length: the shell's axial stiffness, so the linear resonance",
    "S": "belt preload: where the joint gaps and slips, so the level dependence",
    "mu": "wedge friction: the slip threshold and the friction dissipation",
    "xi": "damping ratio of the damping model: the peaks' height and the isolas' width",
    "alpha": "wedge angle: the wedge's stiffness and the slip threshold",
}


#: samples per period of the identification's steady states: the displacement's line
#: is within 1.2e-7 of its 4096-sample value at 64 (baseline, 80-220 Hz, 1 and 4 g),
#: far below a test's noise, at a quarter of the default's sampling cost
SAMPLES_PER_PERIOD = 64


@dataclass(frozen=True)
class Prediction:
    """The model's transmissibility at every measured point of every sweep.

    ``response[i]`` is complex along ``data[i].frequency_hz`` (NaN where the steady
    state did not converge), ``period_multiple[i]`` the response's period multiple
    there (0: not converged).
    """

    response: tuple[np.ndarray, ...]
    period_multiple: tuple[np.ndarray, ...]

    @property
    def n_failed(self) -> int:
        """Points where the model gave no periodic steady state."""
        return int(sum(np.count_nonzero(~np.isfinite(r)) for r in self.response))


def check_unknowns(unknowns) -> tuple[str, ...]:
    """The unknowns as a tuple of distinct symbols of :data:`IDENTIFIABLE` (one-line
    :class:`InputError` otherwise)."""
    if isinstance(unknowns, str):
        unknowns = [u.strip() for u in unknowns.split(",")]
    names = tuple(unknowns)
    allowed = ", ".join(IDENTIFIABLE)
    if not names or any(not isinstance(n, str) or not n for n in names):
        raise InputError(f"unknowns = {list(names)!r}: name one or more of {allowed}")
    for n in names:
        if n not in IDENTIFIABLE:
            what = ("a parameter the identification does not take" if n in FIELDS
                    else "not a parameter")
            raise InputError(f"unknown {n!r} is {what}; choose among {allowed}")
    if len(set(names)) != len(names):
        raise InputError(f"unknowns = {','.join(names)}: a parameter is named twice")
    return names


class ForwardModel:
    """Predict the measured sweeps for a vector of the unknowns.

    Parameters
    ----------
    base : JointParameters
        Every parameter that is not an unknown.
    unknowns : sequence of str
        Symbols of :data:`IDENTIFIABLE`, in the order of the vector ``theta``.
    data : sequence of MeasuredFRF
    method : the steady-state solver (default ``exact``)
    settings : solver settings; ``samples_per_period`` defaults to
        :data:`SAMPLES_PER_PERIOD` here (the line at the excitation frequency is taken
        from the displacement: :func:`~clampband.sine.stepped.payload_line`)
    """

    def __init__(self, base: JointParameters, unknowns, data, method: str = "exact",
                 settings: dict | None = None):
        self.base = base
        self.unknowns = check_unknowns(unknowns)
        self.data = tuple(data)
        if not self.data:
            raise InputError("no measured sweep to identify from")
        self.method = method
        self.settings = {"samples_per_period": SAMPLES_PER_PERIOD, **(settings or {})}
        # one stepped sine per (level, direction): the sweeps that share them
        groups: dict[tuple[float, str, str], list[int]] = {}
        for i, d in enumerate(self.data):
            direction = "down" if d.direction == "down" else "up"
            groups.setdefault((*_input_level(d), direction), []).append(i)
        self.groups = groups

    def params(self, theta) -> JointParameters:
        """The parameter set of ``theta`` (a ParameterError when it is out of range)."""
        theta = np.asarray(theta, float)
        return self.base.replace(**{n: float(v) for n, v in zip(self.unknowns, theta)})

    def __call__(self, theta) -> Prediction:
        """The model's transmissibility at the measured points for ``theta``."""
        p = self.params(theta)
        resp: list = [None] * len(self.data)
        kk: list = [None] * len(self.data)
        system = DynamicSystem.from_params(p)
        cls = get_solver(self.method)
        for (level, unit, direction), idx in self.groups.items():
            freqs = np.unique(np.concatenate([self.data[i].frequency_hz for i in idx]))
            h, k = transmissibility_sweep(system, cls, freqs, level, unit, direction,
                                          self.settings)
            for i in idx:
                j = np.searchsorted(freqs, self.data[i].frequency_hz)
                resp[i], kk[i] = h[j], k[j]
        return Prediction(tuple(resp), tuple(kk))


def transmissibility_sweep(system: DynamicSystem, cls, freqs: np.ndarray, level: float,
                           unit: str, direction: str, settings: dict | None = None):
    """The stepped sine's transmissibility (complex) and period multiple (0: not
    converged) on the ascending grid ``freqs``, stepped ``direction`` at a constant base
    acceleration (``unit`` ``"g"``) or displacement (``"m"``).

    The quantity is that of :func:`clampband.sine.stepped.stepped_sine`
    (``transmissibility``, ``phase_deg``), computed alone: an identification evaluates it
    tens of thousands of times.
    """
    w = 2.0 * math.pi * freqs
    amps = level * G0_M_S2 / w**2 if unit == "g" else np.full(freqs.size, float(level))
    order = np.arange(freqs.size)[::-1] if direction == "down" else np.arange(freqs.size)
    h = np.full(freqs.size, complex(math.nan, math.nan))
    k = np.zeros(freqs.size, int)
    first = cls(system, float(amps[order[0]]), **(settings or {}))
    if hasattr(first, "payload_lines"):  # the whole stepped sine in compiled code
        lines, kk = first.payload_lines(freqs[order], amps[order])
        for i, line, ki in zip(order, lines, kk):
            if ki > 0:
                k[i] = int(ki)
                h[i] = transmissibility_of(line, amps[i], w[i])
        return h, k
    solver = stepping.amplitude_solver(cls, system, freqs, amps, settings)
    for i, ss in zip(order, stepping.stepped_sine(solver, freqs[order])):
        if not ss.ok or len(ss.x) == 0:
            continue
        k[i] = max(int(ss.period_multiple), 1)
        h[i] = transmissibility_of(payload_line(ss, w[i]), amps[i], w[i])
    return h, k


def _input_level(d) -> tuple[float, str]:
    """The sweep's constant input: ``(level, "g")`` or ``(displacement, "m")``."""
    disp = getattr(d, "displacement_m", None)
    return (float(disp), "m") if disp is not None else (float(d.level_g), "g")


