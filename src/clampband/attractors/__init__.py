"""Coexisting steady states: attractors, basins of attraction and the bifurcation diagram.

* :mod:`.model`: what the analysis needs from a system (:class:`OrbitModel`), and the
  clamp band joint with the exact solver (:class:`JointModel`);
* :mod:`.search`: every stable steady state at one frequency, with basin shares;
* :mod:`.basins`: a 2-D slice of initial states coloured by the attractor it ends on;
* :mod:`.diagram`: attractors over a frequency range, matched from one frequency to the
  next, and every branch continued (stable and unstable parts, folds);
* :mod:`.ode_model`: reference oscillators (Duffing, bilinear) for tests and comparison;
* :mod:`.sectors`: the joint under bending (the sector model of
  :mod:`clampband.model.bending`, beyond the paper) with the exact solver.
"""

from .model import JointModel, OrbitModel
from .search import Attractor, AttractorSet, find_attractors

__all__ = ["Attractor", "AttractorSet", "JointModel", "OrbitModel", "find_attractors"]
