"""Identification of the joint's parameters from a measured sine test, with their
uncertainty (beyond the paper).

- :mod:`.forward`: the model's transmissibility at the measured points;
- :mod:`.likelihood`: the residuals (amplitude, phase, jumps) and the noise model;
- :mod:`.fit`: the least-squares fit (first estimate, the sampler's start);
- :mod:`.sampling`: priors, the ensemble sampler (emcee), diagnostics, predictive bands;
- :mod:`.run`: :func:`identify`, the steps in order;
- :mod:`.result`: :class:`IdentificationResult` (table, JSON, NetCDF, plots).
"""

from .forward import IDENTIFIABLE, ForwardModel
from .likelihood import NoiseModel, parse_noise
from .result import IdentificationResult
from .run import default_bounds, identify

__all__ = ["IDENTIFIABLE", "ForwardModel", "IdentificationResult", "NoiseModel",
           "default_bounds", "identify", "parse_noise"]
