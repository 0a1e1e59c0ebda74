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
