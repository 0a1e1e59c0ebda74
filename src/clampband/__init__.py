"""clampband: nonlinear dynamics of clamp band (Marman / V-band) joints.

Implements Qin, Yan and Chu, *Dynamic analysis of clamp band joint system
subjected to axial vibration*, J. Sound Vib. (2010), and goes beyond it.

The front door (:mod:`clampband.api`): :func:`steady_state`, :func:`sweep`,
:func:`branches`, :func:`simulate`, :func:`find_attractors`, :func:`attractor_map`,
and for the command line and the report :func:`jump`, :func:`basin_map`,
:func:`linear_reference`, :func:`joint_model`, :func:`solver` and the input checks
(:func:`parse_frequencies`, :func:`parse_basin_grid`, :func:`check_harmonics`,
:func:`check_attractor_search`).

Examples
--------
>>> from clampband import JointParameters, derive
>>> c = derive(JointParameters())
>>> round(c.linear_resonance_hz, 1)
171.7
"""

from . import presets
from .api import (
    STATE_NAMES,
    attractor_map,
    basin_map,
    branches,
    check_attractor_search,
    check_harmonics,
    find_attractors,
    harmonic_balance,
    joint_model,
    jump,
    linear_reference,
    local_peak,
    notch,
    parse_basin_grid,
    parse_frequencies,
    preload_study,
    preload_trends,
    simulate,
    sine_grid,
    sine_limits,
    sine_spec,
    sine_sweep_duration,
    solver,
    stable_ends,
    steady_state,
    stepped_sine,
    subharmonic_ranges,
    sweep,
    swept_sine,
    wedge_study,
    wedge_trends,
    worst_case_sine,
)
from .coefficients import Coefficients, derive
from .parameters import FIELDS, JointParameters, ParameterError
from .static import load_cycle

__all__ = ["FIELDS", "STATE_NAMES", "Coefficients", "JointParameters", "ParameterError",
           "attractor_map", "basin_map", "branches", "check_attractor_search",
           "check_harmonics", "derive", "find_attractors", "harmonic_balance", "joint_model",
           "jump", "linear_reference", "load_cycle", "local_peak", "notch", "parse_basin_grid",
           "parse_frequencies", "preload_study", "preload_trends", "presets", "simulate",
           "sine_grid", "sine_limits", "sine_spec", "sine_sweep_duration", "solver",
           "stable_ends", "steady_state", "stepped_sine", "subharmonic_ranges", "sweep",
           "swept_sine", "wedge_study", "wedge_trends", "worst_case_sine"]
__version__ = "0.1.0"
