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
:mod:`clampband.section` keep the paper's form.) Being steeper, the FE face
can reach the joint plane before ``R1`` for a flange that the paper's form
still accepts (thin ``t0``, large ``alpha``): the tip is then cut off at a
minimum height (:class:`FEGeometry.min_tip_height_ratio`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from ..parameters import JointParameters, ParameterError


@dataclass(frozen=True)
class FEGeometry:
    """Dimensions and materials the paper does not give (SI units).

    Attributes
    ----------
    belt_thickness : radial thickness of the metal belt (m); its middle surface is ``Rb``.
    belt_half_width : half the axial width of the belt (m).
    vseg_half_height : half the axial height of the V-segment (m); ``None`` (default):
        28 mm, or ``t0 + 8 mm`` for a taller flange, so the V-segment always covers it.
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
    min_tip_height_ratio : smallest height of the flange tip, as a fraction of
        ``t0`` (-). The FE wedge face (slope ``tan(alpha)``) is steeper than the
        paper's taper ``2 tan(alpha/2)``; where it would thin the flange below this
        height before ``R1`` (thin flanges, large ``alpha``), the tip is cut off
        there (a vertical tip face inside ``R1``) instead of meshing a knife edge.
    """

    belt_thickness: float = 0.002
    belt_half_width: float = 0.024
    vseg_half_height: float | None = None
    groove_clearance: float = 0.0015
    block_thickness: float = 0.002
    E_belt: float = 200e9
    nu_belt: float = 0.3
    vseg_hoop_modulus_ratio: float = 1e-3
    expansion_belt: float = 1e-5
    shell_far_size_factor: float = 1.5
    min_tip_height_ratio: float = 0.25

    def to_dict(self) -> dict[str, float | None]:
        return asdict(self)

    def resolved(self, p: JointParameters) -> FEGeometry:
        """A copy with the automatic dimensions (``None``) set for the joint ``p``."""
        if self.vseg_half_height is not None:
            return self
        return replace(self, vseg_half_height=max(0.028, p.t0 + 0.008))


@dataclass(frozen=True)
class Section:
    """Polygons of the bodies (counter-clockwise ``(r, z)`` vertices, m) and named edges.

    ``edges`` maps a name to ``(body, i)``: the edge from vertex ``i`` to
    ``i + 1`` of that body's polygon. ``tip`` is the flange's outer corner on
    the wedge face (``(R1, t(R1))`` unless the tip is cut off, see
    :class:`FEGeometry.min_tip_height_ratio`); ``shell_radii`` the shell's inner
    and outer surface radii.
    """

    bodies: dict[str, list[tuple[float, float]]]
    edges: dict[str, tuple[str, int]]
    junction: tuple[float, float]  # shell mid-surface at the flange, where z_r is read
    wedge_line: tuple[float, float]  # (z at r = 0, dz/dr) of the flange wedge face
    shell_end_z: float
    shell_radii: tuple[float, float] = (0.0, 0.0)
    tip: tuple[float, float] = (0.0, 0.0)


def flange_face_z(r: float, p: JointParameters) -> float:
    """Axial coordinate of the flange wedge face at radius ``r`` (m)."""
    return p.t0 - (r - p.R2) * math.tan(p.alpha_rad)


# edges shorter than this are dropped: flush faces (R3 = R0 - t_s/2, R2 = R0 + t_s/2)
# would otherwise give gmsh a zero-length line and break the surface
_FLUSH = 1e-9


def _polygon(labelled: list[tuple[tuple[float, float], str | None]], body: str,
             edges: dict[str, tuple[str, int]]) -> list[tuple[float, float]]:
    """Vertices of a polygon given as ``(vertex, name of the edge to the next vertex)``,
    with zero-length edges removed; records the named edges' indices in ``edges``."""
    kept = []
    n = len(labelled)
    for i, (pt, name) in enumerate(labelled):
        nxt = labelled[(i + 1) % n][0]
        if math.hypot(nxt[0] - pt[0], nxt[1] - pt[1]) <= _FLUSH:
            if name is not None:
                raise ParameterError(f"FE geometry: the {name} edge has zero length")
            continue
        kept.append((pt, name))
    for i, (_pt, name) in enumerate(kept):
        if name is not None:
            edges[name] = (body, i)
    return [pt for pt, _ in kept]


def _segments_cross(a, b, c, d) -> bool:
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0) and (o3 * o4 < 0)


def check_polygon(poly: list[tuple[float, float]], body: str) -> None:
    """Refuse a polygon that is not simple and counter-clockwise (a bug guard)."""
    n = len(poly)
    area = 0.5 * sum(poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1]
                     for i in range(n))
    bad = area <= 0 or any(
        _segments_cross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])
        for i in range(n) for j in range(i + 2, n) if not (i == 0 and j == n - 1))
    if bad:
        raise ParameterError(f"FE geometry: the {body} section is not a simple "
                             f"counter-clockwise polygon for these parameters")


def build_section(p: JointParameters, g: FEGeometry | None = None) -> Section:
    """The radial section of ring, V-segment half, belt half and rigid block.

    Every parameter set that :func:`clampband.parameters.validate` accepts gives a
    section that meshes, except where the FE model's own dimensions cannot fit
    (then a one-line :class:`ParameterError` names the parameter and the range):
    flush shell faces (``R3 = R0 - t_s/2``, ``R2 = R0 + t_s/2``) drop the
    zero-length edge; a wedge face that would thin the flange below
    ``min_tip_height_ratio * t0`` before ``R1`` is cut off there.

    Parameters
    ----------
    p : joint parameters (``R0, R1, R2, R3, Rf0, Rb, t0, t_s, l_s, alpha``; m, deg).
    g : FE-only dimensions (:class:`FEGeometry`).

    Raises
    ------
    ParameterError
        If the FE dimensions do not fit the joint (one line).
    """
    g = (g or FEGeometry()).resolved(p)
    for name, value in g.to_dict().items():
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ParameterError(f"FE geometry {name} = {value!r} must be > 0 and finite")
    if g.min_tip_height_ratio >= 0.9:
        raise ParameterError(f"FE geometry min_tip_height_ratio = {g.min_tip_height_ratio:g} "
                             f"must be in (0, 0.9)")
    r_in, r_out = p.R0 - p.t_s / 2, p.R0 + p.t_s / 2
    if r_out > p.R2 + _FLUSH or r_in < p.R3 - _FLUSH:
        # validate() refuses these; kept for parameter sets built around it
        raise ParameterError(
            f"FE geometry needs the shell wall ({r_in:g}..{r_out:g} m) on the flange's "
            f"rectangular part R3..R2 = {p.R3:g}..{p.R2:g} m")
    ta = math.tan(p.alpha_rad)
    h_tip = g.min_tip_height_ratio * p.t0
    z_head = flange_face_z(p.Rf0, p)
    if z_head <= h_tip:
        need = (p.Rf0 - p.R2) * ta / (1.0 - g.min_tip_height_ratio)
        raise ParameterError(
            f"parameter t0 = {p.t0:g} m: the FE flange's wedge face (slope tan(alpha), "
            f"alpha = {p.alpha:g} deg) leaves only {z_head:g} m at the wedge head Rf0; the "
            f"FE model needs t0 > {need:g} m at this alpha (or a smaller alpha or Rf0 - R2)")
    # flange tip: at R1, or cut off where the face reaches the minimum tip height
    if flange_face_z(p.R1, p) >= h_tip:
        r_tip = p.R1
    else:
        r_tip = p.R2 + (p.t0 - h_tip) / ta
    z_tip = flange_face_z(r_tip, p)
    # groove bottom: groove_clearance outside R1, but never where the flank would
    # reach below half the tip height (it must stay above the joint plane)
    Rg = min(p.R1 + g.groove_clearance, p.R2 + (p.t0 - 0.5 * h_tip) / ta)
    Rv = p.Rb - g.belt_thickness / 2  # V-segment outer surface = belt inner surface
    if Rv <= Rg + 1e-3:
        need = Rg + 1e-3 + g.belt_thickness / 2
        raise ParameterError(
            f"parameter Rb = {p.Rb:g} m: the FE model needs room for the V-segment back "
            f"between its groove bottom ({Rg:g} m) and the belt (thickness "
            f"{g.belt_thickness:g} m): allowed Rb > {need:g} m (or a thinner FEGeometry belt)")
    if g.vseg_half_height <= z_head + 1e-3:
        raise ParameterError(
            f"FE geometry vseg_half_height = {g.vseg_half_height:g} m must exceed the flange "
            f"height at the wedge head ({z_head:g} m) by 1 mm")
    if g.belt_half_width > g.vseg_half_height:
        raise ParameterError("FE geometry belt_half_width must not exceed vseg_half_height")
    zs = p.t0 + p.l_s
    edges: dict[str, tuple[str, int]] = {}
    ring = _polygon([  # counter-clockwise, starting at the inner corner of the joint face
        ((p.R3, 0.0), "ring_joint_face"), ((r_tip, 0.0), "ring_tip"),
        ((r_tip, z_tip), "ring_wedge_face"), ((p.R2, p.t0), None), ((r_out, p.t0), None),
        ((r_out, zs), "ring_shell_end"), ((r_in, zs), None), ((r_in, p.t0), None),
        ((p.R3, p.t0), None),
    ], "ring", edges)
    # V-segment: flank from the wedge head down to the groove bottom (closing edge),
    # groove bottom down to the symmetry plane, then the back and the top
    vseg = _polygon([
        ((Rg, flange_face_z(Rg, p)), None), ((Rg, 0.0), "vseg_symmetry"),
        ((Rv, 0.0), "vseg_back"), ((Rv, g.vseg_half_height), None),
        ((p.Rf0, g.vseg_half_height), None), ((p.Rf0, z_head), "vseg_flank"),
    ], "vseg", edges)
    belt = _polygon([
        ((Rv, 0.0), "belt_symmetry"), ((Rv + g.belt_thickness, 0.0), None),
        ((Rv + g.belt_thickness, g.belt_half_width), None),
        ((Rv, g.belt_half_width), "belt_inner"),
    ], "belt", edges)
    # the mirrored lower flange: a fixed block reaching past the flange tip
    b0, b1 = p.R3 - 1e-3, r_tip + 0.5 * (Rg - r_tip)
    block = _polygon([
        ((b0, -g.block_thickness), None), ((b1, -g.block_thickness), None),
        ((b1, 0.0), "block_face"), ((b0, 0.0), None),
    ], "block", edges)
    edges.pop("ring_tip", None)
    bodies = {"ring": ring, "vseg": vseg, "belt": belt, "block": block}
    for body, poly in bodies.items():
        check_polygon(poly, body)
    return Section(
        bodies=bodies,
        edges=edges,
        junction=(p.R0, p.t0),
        wedge_line=(p.t0 + p.R2 * ta, -ta),
        shell_end_z=zs,
        shell_radii=(r_in, r_out),
        tip=(r_tip, z_tip),
    )
