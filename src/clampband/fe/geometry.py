"""Axisymmetric section of the joint for the finite-element model of Sec. 3.1.

The model is the radial section ``(r, z)`` of the upper half of the joint:
the upper interface ring (cylindrical shell plus flange), the upper half of
the V-segment and the upper half of the metal belt, with the joint plane
``z = 0`` as a plane of symmetry (assumption 5 of the paper). Coordinates: ``r``
radial (CalculiX x), ``z`` axial (CalculiX y), metres.

Why an axisymmetric section stands in for the paper's cyclic sector
(Fig. 6): with continuous V-segments along the circumference (assumption 4)
and a frictionless belt (assumption 3) every radial section deforms alike,
so one section carries the whole solution. What the real gaps between
V-segments do -- the segments cannot carry hoop force -- is kept by giving
the V-segment an orthotropic material with a nearly zero hoop modulus
(see :class:`FEGeometry.vseg_hoop_modulus_ratio`); a continuous ring with
full hoop stiffness would take a large share of the belt load in hoop
compression and clamp the flanges far less than the rigid-wedge value.

Why symmetry about the joint plane rather than both flanges: under the
symmetric loads of Sec. 3.1 the two flanges mirror each other, so points of
the joint face do not slide on each other and the tangential force there
vanishes (assumption 5); the lower flange is then exactly a rigid
frictionless plane. It is modelled as a one-layer block whose nodes are
all fixed, so the contact formulation is the same as for the wedge.

Flange shape. The joint face is flat (``z = 0``); the wedge face of the
flange, on which the V-segment bears, runs from ``(R2, t0)`` to
``(R1, t0 - (R1 - R2) tan(alpha))``: inclined at ``alpha`` to the radial
direction so that its normal makes the angle ``alpha`` with the axis, as the
force decomposition of Eqs. (5) and (17) requires. (The paper's
``t(r) = t0 - 2 (r - R2) tan(alpha/2)`` for the flange-pair thickness differs
by less than 2 % of the taper for alpha <= 20 deg; the section integrals of
:mod:`clampband.section` keep the paper's form.)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..parameters import JointParameters, ParameterError


@dataclass(frozen=True)
class FEGeometry:
    """Dimensions and materials the paper does not give (SI units).

    Attributes
    ----------
    belt_thickness : radial thickness of the metal belt (m); its middle surface is ``Rb``.
    belt_half_width : half the axial width of the belt (m).
    vseg_half_height : half the axial height of the V-segment (m).
    groove_clearance : radial clearance between the flange edge ``R1`` and the
        bottom of the V-segment groove (m).
    block_thickness : thickness of the fixed block standing for the mirrored
        lower flange (m); its nodes are all fixed, so only its face matters.
    E_belt, nu_belt : elastic constants of the (steel) belt (Pa, -).
    vseg_hoop_modulus_ratio : hoop modulus of the V-segment as a fraction of
        ``E`` (-). Separate V-segments carry almost no hoop force (see module text).
    expansion_belt : virtual thermal expansion coefficient of the belt (1/K); the
        preload is ``expansion_belt * delta_T`` of hoop strain, Sec. 3.1.
    shell_far_size_factor : element size at the loaded shell end, as a multiple
        of the shell thickness (-); the shell's far field is a uniform membrane.
    """

    belt_thickness: float = 0.002
    belt_half_width: float = 0.024
    vseg_half_height: float = 0.028
    groove_clearance: float = 0.0015
    block_thickness: float = 0.002
    E_belt: float = 200e9
    nu_belt: float = 0.3
    vseg_hoop_modulus_ratio: float = 1e-3
    expansion_belt: float = 1e-5
    shell_far_size_factor: float = 0.5

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class Section:
    """Polygons of the bodies (counter-clockwise ``(r, z)`` vertices, m) and named edges.

    ``edges`` maps a name to ``(body, i)``: the edge from vertex ``i`` to
    ``i + 1`` of that body's polygon.
    """

    bodies: dict[str, list[tuple[float, float]]]
    edges: dict[str, tuple[str, int]]
    junction: tuple[float, float]  # shell mid-surface at the flange, where z_r is read
    wedge_line: tuple[float, float]  # (z at r = 0, dz/dr) of the flange wedge face
    shell_end_z: float


def flange_face_z(r: float, p: JointParameters) -> float:
    """Axial coordinate of the flange wedge face at radius ``r`` (m)."""
    return p.t0 - (r - p.R2) * math.tan(p.alpha_rad)


def build_section(p: JointParameters, g: FEGeometry | None = None) -> Section:
    """The radial section of ring, V-segment half, belt half and rigid block.

    Parameters
    ----------
    p : joint parameters (``R0, R1, R2, R3, Rf0, Rb, t0, t_s, l_s, alpha``; m, deg).
    g : FE-only dimensions (:class:`FEGeometry`).

    Raises
    ------
    ParameterError
        If the FE dimensions do not fit the joint (one line).
    """
    g = g or FEGeometry()
    for name, value in g.to_dict().items():
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"FE geometry {name} = {value!r} must be > 0 and finite")
    r_in, r_out = p.R0 - p.t_s / 2, p.R0 + p.t_s / 2
    if r_out >= p.R2:
        raise ParameterError(
            f"FE geometry needs the shell (outer radius {r_out:g} m) to join the flange's "
            f"rectangular part, inside R2 = {p.R2:g} m")
    Rg = p.R1 + g.groove_clearance
    Rv = p.Rb - g.belt_thickness / 2  # V-segment outer surface = belt inner surface
    if Rv <= Rg + 1e-3:
        raise ParameterError(
            f"FE geometry: the belt inner radius Rb - belt_thickness/2 = {Rv:g} m leaves "
            f"no V-segment back behind the groove bottom {Rg:g} m")
    z_top_flank = flange_face_z(p.Rf0, p)
    if g.vseg_half_height <= z_top_flank + 1e-3:
        raise ParameterError(
            f"FE geometry vseg_half_height = {g.vseg_half_height:g} m must exceed the flange "
            f"height at the wedge head ({z_top_flank:g} m) by 1 mm")
    if g.belt_half_width > g.vseg_half_height:
        raise ParameterError("FE geometry belt_half_width must not exceed vseg_half_height")
    tR1 = flange_face_z(p.R1, p)
    zs = p.t0 + p.l_s
    ring = [  # counter-clockwise, starting at the inner corner of the joint face
        (p.R3, 0.0), (p.R1, 0.0), (p.R1, tR1), (p.R2, p.t0), (r_out, p.t0),
        (r_out, zs), (r_in, zs), (r_in, p.t0), (p.R3, p.t0),
    ]
    # V-segment: flank from the wedge head down to the groove bottom, groove
    # bottom down to the symmetry plane, then the back and the top.
    z_flank_Rg = flange_face_z(Rg, p)
    vseg = [
        (Rg, z_flank_Rg), (Rg, 0.0), (Rv, 0.0), (Rv, g.vseg_half_height),
        (p.Rf0, g.vseg_half_height), (p.Rf0, z_top_flank),
    ]
    belt = [
        (Rv, 0.0), (Rv + g.belt_thickness, 0.0), (Rv + g.belt_thickness, g.belt_half_width),
        (Rv, g.belt_half_width),
    ]
    b0, b1 = p.R3 - 1e-3, min(p.R1 + 0.5 * g.groove_clearance, Rg - 1e-4)
    block = [(b0, -g.block_thickness), (b1, -g.block_thickness), (b1, 0.0), (b0, 0.0)]
    edges = {
        "ring_joint_face": ("ring", 0),   # R3..R1 at z = 0
        "ring_wedge_face": ("ring", 2),   # taper R1 -> R2
        "ring_shell_end": ("ring", 5),    # loaded end of the shell
        "vseg_flank": ("vseg", 5),        # wedge head -> groove bottom (closing edge)
        "vseg_symmetry": ("vseg", 1),     # z = 0
        "vseg_back": ("vseg", 2),         # r = Rv, bears on the belt
        "belt_inner": ("belt", 3),        # r = Rv (closing edge)
        "belt_symmetry": ("belt", 0),     # z = 0
        "block_face": ("block", 2),       # z = 0, the mirrored lower flange
    }
    return Section(
        bodies={"ring": ring, "vseg": vseg, "belt": belt, "block": block},
        edges=edges,
        junction=(p.R0, p.t0),
        wedge_line=(p.t0 + p.R2 * math.tan(p.alpha_rad), -math.tan(p.alpha_rad)),
        shell_end_z=zs,
    )
