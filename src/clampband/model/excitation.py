"""The excitation, apart from the model: what the base does.

A :class:`MechanicalSystem` says how the structure and its joints respond; an
excitation says how the base moves. The solvers take both (for the paper's
:class:`~clampband.dynamics.DynamicSystem`, the excitation defaults to its
parameter ``Z_H``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError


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


def harmonic(excitation) -> HarmonicBase:
    """``excitation`` as a :class:`HarmonicBase` (a number is its amplitude in m)."""
    if isinstance(excitation, HarmonicBase):
        return excitation
    if isinstance(excitation, int | float) and not isinstance(excitation, bool):
        return HarmonicBase(float(excitation))
    raise InputError(f"excitation = {excitation!r}: expected a HarmonicBase or an amplitude "
                     "Z_H in m")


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
