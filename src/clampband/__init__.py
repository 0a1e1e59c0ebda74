"""clampband: nonlinear dynamics of clamp band (Marman / V-band) joints.

Implements Qin, Yan and Chu, *Dynamic analysis of clamp band joint system
subjected to axial vibration*, J. Sound Vib. (2010), and goes beyond it.

Examples
--------
>>> from clampband import JointParameters, derive
>>> c = derive(JointParameters())
>>> round(c.linear_resonance_hz, 1)
171.7
"""

from . import presets
from .coefficients import Coefficients, derive
from .parameters import FIELDS, JointParameters, ParameterError
from .static import load_cycle

__all__ = ["FIELDS", "Coefficients", "JointParameters", "ParameterError", "derive",
           "load_cycle", "presets"]
__version__ = "0.1.0"
