"""Launch-vehicle sine vibration: specs, stepped and swept response, margins, notching.

* :mod:`.spec` -- :class:`SineSpec` (bands of constant acceleration or displacement),
  TOML, unit conversions, :func:`paper_spec` (the paper's constant 1 mm).
* :mod:`.stepped` -- :func:`stepped_sine`: steady states at the spec's level per frequency;
  payload g, interface load, joint opening, slip and gap margins, amplification.
* :mod:`.swept` -- :func:`swept_sine`: a continuous log sweep integrated in time, reduced
  per cycle by peak hold and a tracking filter.
* :mod:`.notching` -- :func:`notch`: the notched input that keeps responses within limits.
"""

from .notching import Limits, LimitsError, NotchResult, load_limits, notch, notched_spec
from .spec import (
    G0_M_S2,
    Band,
    SineSpec,
    SpecError,
    acceleration_to_displacement,
    displacement_to_acceleration,
    g_to_m_s2,
    load_spec,
    m_s2_to_g,
    m_to_mm,
    mm_to_m,
    paper_spec,
)
from .stepped import JointCapacities, SineResponse, joint_capacities, stepped_sine
from .swept import sweep_duration_s, swept_sine

__all__ = [
    "G0_M_S2", "Band", "JointCapacities", "Limits", "LimitsError", "NotchResult", "SineResponse",
    "SineSpec", "SpecError", "acceleration_to_displacement", "displacement_to_acceleration",
    "g_to_m_s2", "joint_capacities", "load_limits", "load_spec", "m_s2_to_g", "m_to_mm",
    "mm_to_m", "notch", "notched_spec", "paper_spec", "stepped_sine", "sweep_duration_s",
    "swept_sine",
]
