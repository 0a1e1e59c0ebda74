"""The model as an assembly: linear structures and joint elements.

* :class:`~clampband.model.structure.LinearStructure`: mass, damping and
  stiffness matrices, the base-input vector and named DOFs;
* :class:`~clampband.model.joint.ClampBandJoint`: the clamp band's contact and
  wedge-friction law of Eqs. (15)-(21) acting on one DOF of the structure (the
  flange opening), with its parameters and its states (closed, open and
  slipping either way, open and sticking);
* :class:`~clampband.model.system.MechanicalSystem`: a structure with its
  joint elements, n DOFs and m elements; the linear system of every combined
  joint state;
* :func:`~clampband.model.paper.paper_system`: Eq. (22) as such an assembly
  (2 DOFs, one element), built from :class:`~clampband.parameters.JointParameters`.

The excitation is not part of the model: it is the base displacement
``z_H(t)`` given to the solver (for Eq. (22), ``Z_H sin(2 pi f t)``).
"""

from .joint import ClampBandJoint
from .paper import paper_system
from .structure import LinearStructure
from .system import MechanicalSystem

__all__ = ["ClampBandJoint", "LinearStructure", "MechanicalSystem", "paper_system"]
