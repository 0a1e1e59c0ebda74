"""The excitation, apart from the model: what the base does.

A :class:`MechanicalSystem` says how the structure and its joints respond; an
excitation says how the base moves. :class:`~clampband.parameters.JointParameters`
describes the joint only; the base motion is stored once, here: a
:class:`HarmonicBase` (amplitude ``Z_H``), a :class:`LogSweep` (the swept sine's
clock) or a :class:`FrequencySchedule` (a dwell sequence, Fig. 14's jump). The
paper's test is :data:`PAPER_EXCITATION` (``Z_H = 1 mm``, Sec. 5.1), the default
of every analysis that is not given one.

On the command line, in studies and in continuation the amplitude keeps its paper
symbol ``Z_H`` (:data:`EXCITATION_FIELDS`): ``--set Z_H=2e-3`` or a study grid over
``Z_H`` changes the excitation, not the joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError
from ..parameters import FieldInfo, ParameterError
from ..validation import is_number


@dataclass(frozen=True)
class HarmonicBase:
    """Harmonic base displacement ``z_H(t) = amplitude_m sin(2 pi f t)`` (f: the solver's).

    Parameters
    ----------
    amplitude_m : ``Z_H`` (m), >= 0 (0: free vibration about the rest state)
    """

    amplitude_m: float

    def __post_init__(self):
        a = self.amplitude_m
        if isinstance(a, bool) or not isinstance(a, int | float) or not math.isfinite(a) \
                or a < 0.0:
            raise InputError(f"excitation amplitude_m = {a!r}; allowed: [0, inf) m")
        object.__setattr__(self, "amplitude_m", float(a))


#: ``Z_H`` of the paper's test (m): 1 mm, Sec. 5.1
PAPER_AMPLITUDE_M = 1e-3
#: the paper's base excitation, ``z_H = Z_H sin(2 pi f t)`` with ``Z_H = 1 mm`` (Sec. 5.1)
PAPER_EXCITATION = HarmonicBase(PAPER_AMPLITUDE_M)

#: the excitation's symbols, as ``--set``, studies and continuation name them
EXCITATION_FIELDS: dict[str, FieldInfo] = {
    "Z_H": FieldInfo("Z_H", "m", "amplitude of the base displacement excitation", 0.0,
                     math.inf, "Sec. 5.1 (Z_H = 1 mm)"),
}


def harmonic(excitation=None) -> HarmonicBase:
    """``excitation`` as a :class:`HarmonicBase` (a number is its amplitude in m; None the
    paper's, :data:`PAPER_EXCITATION`)."""
    if excitation is None:
        return PAPER_EXCITATION
    if isinstance(excitation, HarmonicBase):
        return excitation
    if isinstance(excitation, int | float) and not isinstance(excitation, bool):
        return HarmonicBase(float(excitation))
    raise InputError(f"excitation = {excitation!r}: expected a HarmonicBase or an amplitude "
                     "Z_H in m")


def amplitude_of(excitation=None) -> float:
    """The base displacement amplitude ``Z_H`` (m) of ``excitation`` (None: the paper's)."""
    return harmonic(excitation).amplitude_m


def check_amplitude(value, name: str = "Z_H") -> float:
    """``Z_H`` (m) as given on the command line or in a study: a finite number in (0, inf).

    One-line :class:`~clampband.parameters.ParameterError` otherwise.
    """
    info = EXCITATION_FIELDS["Z_H"]
    if not is_number(value):
        raise ParameterError(f"parameter {name} = {value!r} is not a number; allowed "
                             f"{info.range_text()} {info.unit} ({info.description})")
    v = float(value)
    if not math.isfinite(v) or v <= info.low:
        raise ParameterError(f"parameter {name} = {v:.10g} {info.unit} is outside the allowed "
                             f"range {info.range_text()} {info.unit} ({info.description})")
    return v


def split_symbols(values: dict) -> tuple[dict, dict]:
    """``{symbol: value}`` as ``(joint parameters, excitation symbols)``."""
    joint = {k: v for k, v in values.items() if k not in EXCITATION_FIELDS}
    return joint, {k: v for k, v in values.items() if k in EXCITATION_FIELDS}


def excitation_from(values: dict, base=None) -> HarmonicBase:
    """``base`` (default the paper's) with the excitation symbols of ``values`` applied."""
    exc = harmonic(base)
    if "Z_H" in values:
        exc = HarmonicBase(check_amplitude(values["Z_H"]))
    return exc


def _positive(name: str, value, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or value <= 0.0:
        raise InputError(f"{name} = {value!r}; allowed: (0, inf) {unit}")
    return float(value)


def sweep_rate_per_s(rate_oct_per_min: float) -> float:
    """``r = d ln f / dt = ln(2) rate / 60`` (1/s) of a sweep at ``rate`` octaves per minute."""
    return math.log(2.0) * rate_oct_per_min / 60.0


def cycle_time_s(k, f0_hz: float, r: float) -> float:
    """Time at which a log sweep from ``f0_hz`` at rate ``r`` (1/s) reaches phase ``2 pi k``."""
    return math.log1p(r * k / f0_hz) / r


@dataclass(frozen=True)
class LogSweep:
    """A logarithmic frequency sweep, ``f(t) = f_start exp(r t)``, the swept sine's clock.

    Parameters
    ----------
    f_lo_hz, f_hi_hz : the range (Hz), ``0 < f_lo < f_hi``
    rate_oct_per_min : the sweep rate (octaves per minute), > 0
    direction : ``up`` (from ``f_lo``) or ``down`` (from ``f_hi``)

    The sweep runs its complete excitation cycles only (at least one): cycle ``k`` starts
    where the phase ``2 pi f_start (e^{r t} - 1) / r`` reaches ``2 pi k``.
    """

    f_lo_hz: float
    f_hi_hz: float
    rate_oct_per_min: float
    direction: str = "up"

    def __post_init__(self):
        if not (isinstance(self.rate_oct_per_min, int | float)
                and not isinstance(self.rate_oct_per_min, bool) and self.rate_oct_per_min > 0
                and math.isfinite(self.rate_oct_per_min)):
            raise InputError(f"rate_oct_per_min = {self.rate_oct_per_min}: the sweep rate "
                             "must be > 0 and finite (oct/min)")
        if self.direction not in ("up", "down"):
            raise InputError(f"direction = '{self.direction}'; allowed: up, down")
        lo, hi = (float(v) for v in (self.f_lo_hz, self.f_hi_hz))
        if not (0 < lo < hi) or not math.isfinite(hi):
            raise InputError(f"sweep range f_lo_hz-f_hi_hz = {lo:g}-{hi:g} Hz: "
                             "need 0 < f_lo < f_hi")
        object.__setattr__(self, "f_lo_hz", lo)
        object.__setattr__(self, "f_hi_hz", hi)
        object.__setattr__(self, "rate_oct_per_min", float(self.rate_oct_per_min))
        if self.cycles < 1:
            raise InputError(f"sweep {self.start_hz:g} -> {self.end_hz:g} Hz at "
                             f"{self.rate_oct_per_min:g} oct/min has less than one cycle; "
                             "allowed: a range or a rate giving >= 1 cycle")

    @property
    def start_hz(self) -> float:
        return self.f_lo_hz if self.direction == "up" else self.f_hi_hz

    @property
    def end_hz(self) -> float:
        return self.f_hi_hz if self.direction == "up" else self.f_lo_hz

    @property
    def rate_per_s(self) -> float:
        """``r = ln(2) rate / 60`` (1/s), negative for a down sweep."""
        r = sweep_rate_per_s(self.rate_oct_per_min)
        return r if self.direction == "up" else -r

    @property
    def cycles(self) -> int:
        """Complete excitation cycles from ``start_hz`` to ``end_hz``."""
        return int(math.floor((self.end_hz - self.start_hz) / self.rate_per_s + 1e-9))

    def cycle_time_s(self, k) -> float:
        """Time at which the sweep's phase reaches ``2 pi k``."""
        return cycle_time_s(k, self.start_hz, self.rate_per_s)

    @property
    def duration_s(self) -> float:
        """The time of the complete cycles (s)."""
        return self.cycle_time_s(self.cycles)


@dataclass(frozen=True)
class FrequencySchedule:
    """Harmonic base motion whose frequency steps through segments, as a shaker's dwell
    sequence: ``segments`` ``((frequency_hz, duration_s), ...)``, each > 0.

    :meth:`jump` is Fig. 14's: ``f1``, then ``f2``, then ``f1`` again, each held.
    """

    segments: tuple

    def __post_init__(self):
        segs = tuple(self.segments)
        if not segs:
            raise InputError("schedule: no segments; allowed: one or more (frequency_hz, "
                             "duration_s)")
        out = []
        for i, seg in enumerate(segs):
            try:
                f, d = seg
            except (TypeError, ValueError):
                raise InputError(f"schedule segment {i}: {seg!r}; allowed: (frequency_hz, "
                                 "duration_s)") from None
            out.append((_positive(f"schedule segment {i} frequency", f, "Hz"),
                        _positive(f"schedule segment {i} duration", d, "s")))
        object.__setattr__(self, "segments", tuple(out))

    @classmethod
    def jump(cls, f1_hz: float, f2_hz: float, hold_s: float) -> FrequencySchedule:
        """``f1`` for ``hold_s``, then ``f2``, then ``f1`` again (Fig. 14)."""
        return cls(((f1_hz, hold_s), (f2_hz, hold_s), (f1_hz, hold_s)))

    @property
    def duration_s(self) -> float:
        return float(sum(d for _, d in self.segments))
