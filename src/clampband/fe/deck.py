"""The CalculiX input deck of the joint section (Sec. 3.1).

Contents of the deck written by :func:`write_deck`:

- CAX8/CAX6 axisymmetric elements (quadratic; CAX4 is about 8 % stiffer).
- Materials: the ring (``E``, ``nu`` of Table 1); the V-segment, orthotropic
  with the ring's in-plane constants and a hoop modulus
  ``vseg_hoop_modulus_ratio * E`` (separate V-segments carry no hoop load;
  assumption 4, see :mod:`clampband.fe.geometry`); the steel belt with a
  virtual expansion coefficient; the fixed block.
- Contact, all ``*CONTACT PAIR, TYPE=SURFACE TO SURFACE`` with a linear
  pressure-overclosure penalty: V-segment flank on the flange wedge face with
  Coulomb friction ``mu`` (``*FRICTION``, stick slope); belt on the V-segment
  back without friction (assumption 3); flange joint face on the fixed block
  without friction (the mirrored lower flange, assumption 5).
- Boundary conditions: symmetry ``u_z = 0`` on the V-segment and belt at the
  joint plane; all block nodes fixed.
- Steps: (1) preload, a temperature change ``delta_T`` of the belt
  (``*EXPANSION``) that contracts it to the belt tension ``S``; then per load
  cycle (2) tension loading to ``T_max``, (3) unloading, (4) compression
  loading to ``-C_max``, (5) unloading; the axial load is a ``*DLOAD`` pressure
  on the shell end, ``sigma = T / (2 pi R0 t_s)``.
- Output per increment to the ``.dat`` file: ``U`` at the shell mid-surface
  node at the flange (``z_r``), ``RF`` totals of the block, stresses ``S`` of
  the belt, and ``CF`` (force and moment) of each contact pair, plus ``CSTR``
  (pressure and shear at the slave nodes).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

from ..parameters import JointParameters, ParameterError
from .geometry import FEGeometry, Section
from .mesh import Mesh

#: contact pairs: name -> (slave surface edge, master surface edge, interaction)
PAIRS = {
    "wedge": ("vseg_flank", "ring_wedge_face", "IWEDGE"),
    "belt": ("belt_inner", "vseg_back", "IBELT"),
    "joint": ("ring_joint_face", "block_face", "IPLANE"),
}

PHASES = ("tension-loading", "tension-unloading", "compression-loading",
          "compression-unloading")


@dataclass(frozen=True)
class LoadProgram:
    """Loads and solver controls of the FE run (SI units).

    Attributes
    ----------
    T_max : peak axial tension of each cycle (N), applied to the shell end.
    C_max : peak axial compression of each cycle (N, >= 0).
    cycles : number of load cycles (repeated until the cycle is stable, Sec. 3.1).
    increments : increments per load step (fixed target size 1/increments; CalculiX
        may cut back).
    preload_increments : initial increments of the preload step.
    penalty : slope of the linear pressure-overclosure law (Pa/m).
    stick_slope : stick slope of the friction law (Pa/m).
    delta_T : temperature change of the belt (K); negative contracts it.
    preload_only : write only the preload step (used to calibrate ``delta_T``).
    """

    T_max: float
    C_max: float
    cycles: int = 2
    increments: int = 10
    preload_increments: int = 4
    penalty: float = 1e14
    stick_slope: float = 1e13
    delta_T: float = -100.0
    preload_only: bool = False

    def __post_init__(self):
        for name in ("T_max", "C_max", "penalty", "stick_slope"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"{name} = {v!r} must be >= 0 and finite")
        if not (self.penalty > 0 and self.stick_slope > 0):
            raise ParameterError("penalty and stick_slope must be > 0")
        if not (1 <= self.cycles <= 20):
            raise ParameterError(f"cycles = {self.cycles} must be in [1, 20]")
        if not (1 <= self.increments <= 1000 and 1 <= self.preload_increments <= 1000):
            raise ParameterError("increments per step must be in [1, 1000]")
        if not math.isfinite(self.delta_T):
            raise ParameterError(f"delta_T = {self.delta_T!r} must be finite")

    def to_dict(self) -> dict:
        return asdict(self)

    def step_table(self) -> list[tuple[str, int, float, float]]:
        """``(phase, cycle, load at start, load at end)`` of each load step (N)."""
        if self.preload_only:
            return []
        out = []
        for c in range(1, self.cycles + 1):
            out += [(PHASES[0], c, 0.0, self.T_max), (PHASES[1], c, self.T_max, 0.0),
                    (PHASES[2], c, 0.0, -self.C_max), (PHASES[3], c, -self.C_max, 0.0)]
        return out


def _lines(ids, per_line: int = 10) -> list[str]:
    ids = list(ids)
    return [", ".join(str(i) for i in ids[k:k + per_line]) + ","
            for k in range(0, len(ids), per_line)]


def initial_delta_T(p: JointParameters, g: FEGeometry) -> float:
    """First estimate of the belt temperature change for the tension ``S`` (K).

    The belt's hoop strain ``S / (E_b A_b)`` plus the inward radial
    displacement of the flanges under the belt pressure (their hoop
    compression, Eq. (4) with ``q_t = 0``: ``u = (p_s/2) Rbar^2 / (E A)`` per
    flange), divided by the expansion coefficient. Contact and V-segment
    compliance are corrected afterwards from the achieved belt force.
    """
    from ..coefficients import mean_flange_radius
    from ..section import flange_section

    A_b = g.belt_thickness * 2.0 * g.belt_half_width
    u = (p.S / p.Rb / 2.0) * mean_flange_radius(p) ** 2 / (p.E * flange_section(p).area)
    strain = p.S / (g.E_belt * A_b) + u / p.Rb
    return -strain / g.expansion_belt


def write_deck(path: str | Path, p: JointParameters, g: FEGeometry, section: Section,
               mesh: Mesh, prog: LoadProgram) -> dict:
    """Write the CalculiX input deck to ``path`` (``.inp``); return the key node/set ids.

    Parameters
    ----------
    path : output ``.inp`` file.
    p : joint parameters (SI; ``E``, ``nu``, ``mu``, ``R0``, ``t_s`` are used here).
    g : FE-only dimensions and materials.
    section, mesh : the section and its mesh.
    prog : loads and controls.
    """
    L: list[str] = ["** clampband: axisymmetric clamp band joint section (Sec. 3.1)",
                    "** half model: symmetry about the joint plane z = 0 (assumption 5)"]
    L.append("*NODE, NSET=NALL")
    for nid, (r, z) in sorted(mesh.nodes.items()):
        L.append(f"{nid}, {r:.12g}, {z:.12g}")
    for body, elems in mesh.elements.items():
        for typ in ("CAX8", "CAX6"):
            rows = [(e, c) for e, t, c in elems if t == typ]
            if not rows:
                continue
            L.append(f"*ELEMENT, TYPE={typ}, ELSET=E{body.upper()}")
            for e, c in rows:
                L.append(f"{e}, " + ", ".join(str(n) for n in c))
    for body in mesh.elements:
        L.append(f"*NSET, NSET=N{body.upper()}")
        L += _lines(mesh.body_nodes[body])
    z_node = mesh.nearest_node("ring", section.junction)
    L += ["*NSET, NSET=NZR", f"{z_node},"]
    L.append("*NSET, NSET=NVSYM")
    L += _lines(mesh.edge_nodes["vseg_symmetry"])
    L.append("*NSET, NSET=NBSYM")
    L += _lines(mesh.edge_nodes["belt_symmetry"])
    for name in {s for pair in PAIRS.values() for s in pair[:2]}:
        L.append(f"*SURFACE, NAME=S_{name.upper()}, TYPE=ELEMENT")
        L += [f"{e}, S{f}" for e, f in mesh.faces[name]]
    # materials
    E, nu = p.E, p.nu
    G = E / (2.0 * (1.0 + nu))
    Eh = g.vseg_hoop_modulus_ratio * E
    L += ["*MATERIAL, NAME=RING", "*ELASTIC", f"{E:.6g}, {nu:.6g}",
          "*MATERIAL, NAME=VSEG",
          "** orthotropic: 1 = r, 2 = z, 3 = hoop; hoop modulus tiny (separate segments),",
          "** hoop Poisson ratios zero so the hoop direction does not stiffen the section",
          "*ELASTIC, TYPE=ENGINEERING CONSTANTS",
          f"{E:.6g}, {E:.6g}, {Eh:.6g}, {nu:.6g}, 0., 0., {G:.6g}, {G:.6g},",
          f"{G:.6g}, 0.",
          "*MATERIAL, NAME=BELT", "*ELASTIC", f"{g.E_belt:.6g}, {g.nu_belt:.6g}",
          "*EXPANSION", f"{g.expansion_belt:.6g}",
          "*MATERIAL, NAME=BLOCK", "*ELASTIC", f"{E:.6g}, {nu:.6g}"]
    for body, mat in (("ring", "RING"), ("vseg", "VSEG"), ("belt", "BELT"), ("block", "BLOCK")):
        L += [f"*SOLID SECTION, ELSET=E{body.upper()}, MATERIAL={mat}"]
    # contact
    for name, fric in (("IWEDGE", p.mu), ("IBELT", 0.0), ("IPLANE", 0.0)):
        L += [f"*SURFACE INTERACTION, NAME={name}",
              "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", f"{prog.penalty:.6g}"]
        if fric > 0:
            L += ["*FRICTION", f"{fric:.6g}, {prog.stick_slope:.6g}"]
    for slave, master, inter in PAIRS.values():
        L += [f"*CONTACT PAIR, INTERACTION={inter}, TYPE=SURFACE TO SURFACE",
              f"S_{slave.upper()}, S_{master.upper()}"]
    L += ["*BOUNDARY", "NBLOCK, 1, 2", "NVSYM, 2, 2", "NBSYM, 2, 2",
          "*INITIAL CONDITIONS, TYPE=TEMPERATURE", "NALL, 0."]

    def output() -> list[str]:
        out = ["*NODE PRINT, NSET=NZR", "U",
               "*NODE PRINT, NSET=NBLOCK, TOTALS=ONLY", "RF",
               "*EL PRINT, ELSET=EBELT", "S"]
        for slave, master, _ in PAIRS.values():
            out += [f"*CONTACT PRINT, SLAVE=S_{slave.upper()}, MASTER=S_{master.upper()}",
                    "CF"]
        out += ["*CONTACT PRINT", "CSTR", "*NODE FILE", "U", "*CONTACT FILE", "CSTR, CDIS"]
        return out

    d0 = 1.0 / prog.preload_increments
    L += ["** step 1: preload by thermal contraction of the belt",
          "*STEP, INC=1000", "*STATIC", f"{d0:.6g}, 1., 1e-6, {d0:.6g}",
          "*TEMPERATURE", f"NBELT, {prog.delta_T:.10g}"]
    L += output() + ["*END STEP"]
    sigma_per_N = 1.0 / (2.0 * math.pi * p.R0 * p.t_s)
    di = 1.0 / prog.increments
    shell_faces = mesh.faces["ring_shell_end"]
    for k, (phase, cycle, _a, b) in enumerate(prog.step_table(), start=2):
        # CalculiX pressure is positive into the face: tension is negative pressure
        pressure = -b * sigma_per_N
        L += [f"** step {k}: cycle {cycle}, {phase} to T = {b:g} N",
              "*STEP, INC=1000", "*STATIC", f"{di:.6g}, 1., 1e-6, {di:.6g}",
              "*DLOAD"]
        L += [f"{e}, P{f}, {pressure:.10g}" for e, f in shell_faces]
        L += output() + ["*END STEP"]
    Path(path).write_text("\n".join(L) + "\n")
    return {"z_node": z_node, "sigma_per_N": sigma_per_N}
