"""Real structures on both sides of the joint (beyond the paper).

* :mod:`~clampband.structures.model`: :class:`StructureModel`, a payload's or an
  adapter's whole-structure matrices, interface, base and DOF names;
* :mod:`~clampband.structures.files`: reading ``.npz``, TOML (Matrix Market
  matrices, beams, chains, Nastran files) and the built-in examples, writing ``.npz``;
* :mod:`~clampband.structures.nastran`: OP4 matrices and BDF models through pyNastran;
* :mod:`~clampband.structures.bdf_assembly`: stiffness and mass of a small Nastran model
  from its cards;
* :mod:`~clampband.structures.beams`: axial bars and planar Timoshenko beams, chains;
* :mod:`~clampband.structures.craig_bampton`: the Craig-Bampton reduction and its
  truncation check;
* :mod:`~clampband.structures.coupling`: the joint of Eq. (22) between a payload and an
  adapter structure, as a :class:`~clampband.model.system.MechanicalSystem`
  (``coupled_system``), and the joint under bending in sectors between them
  (``coupled_bending_system``; ``rigid_rocking_payload`` is the sector model's rigid
  payload as a structure).
"""
