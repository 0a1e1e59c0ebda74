"""clampband: nonlinear dynamics of clamp band (Marman / V-band) joints.

Implements Qin, Yan and Chu, *Dynamic analysis of clamp band joint system
subjected to axial vibration*, J. Sound Vib. (2010), and goes beyond it.

The front door (:mod:`clampband.api`): :func:`steady_state`, :func:`sweep`,
:func:`branches`, :func:`simulate`, :func:`find_attractors`, :func:`attractor_map`.

Examples
--------
>>> from clampband import JointParameters, derive
>>> c = derive(JointParameters())
>>> round(c.linear_resonance_hz, 1)
171.7
"""

from . import presets
from .api import attractor_map, branches, find_attractors, simulate, steady_state, sweep
from .coefficients import Coefficients, derive
from .parameters import FIELDS, JointParameters, ParameterError
from .static import load_cycle

__all__ = ["FIELDS", "Coefficients", "JointParameters", "ParameterError", "attractor_map",
           "branches", "derive", "find_attractors", "load_cycle", "presets", "simulate",
           "steady_state", "sweep"]
__version__ = "0.1.0"
