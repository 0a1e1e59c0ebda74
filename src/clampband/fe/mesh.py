"""Meshing the joint section with gmsh (quadratic axisymmetric elements).

Each body of :class:`~clampband.fe.geometry.Section` is meshed on its own
(no shared nodes: bodies interact only through contact). The mesh is
quadratic -- 8-node quadrilaterals (CalculiX CAX8) where gmsh can recombine,
6-node triangles (CAX6) elsewhere -- with counter-clockwise node order in
the ``(r, z)`` plane, which CalculiX requires.

gmsh is an optional dependency (extra ``fe``) and is imported inside
:func:`mesh_section` only.
"""

from __future__ import annotations

import math
import signal
import threading
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError
from ..parameters import ParameterError
from .geometry import FEGeometry, Section

# gmsh element type -> (CalculiX element, corner count)
_GMSH_TYPES = {16: ("CAX8", 4), 9: ("CAX6", 3)}


@dataclass
class Mesh:
    """A meshed section.

    Attributes
    ----------
    nodes : ``{node id: (r, z)}`` coordinates (m).
    elements : ``{body: [(elem id, ccx type, node ids), ...]}``.
    faces : ``{edge name: [(elem id, face number), ...]}`` element faces on a named
        edge of the section (CalculiX face numbering ``S1..S4``).
    edge_nodes : ``{edge name: sorted node ids}`` all nodes on a named edge.
    size : the mesh size parameter ``H`` (m).
    """

    nodes: dict[int, tuple[float, float]]
    elements: dict[str, list[tuple[int, str, list[int]]]]
    faces: dict[str, list[tuple[int, int]]]
    edge_nodes: dict[str, list[int]]
    size: float
    body_nodes: dict[str, list[int]] = field(default_factory=dict)

    @property
    def n_elements(self) -> int:
        return sum(len(v) for v in self.elements.values())

    def nearest_node(self, body: str, point: tuple[float, float]) -> int:
        """The node of ``body`` nearest to ``point`` (m)."""
        ids = self.body_nodes[body]
        xy = np.array([self.nodes[i] for i in ids])
        d = np.hypot(xy[:, 0] - point[0], xy[:, 1] - point[1])
        return ids[int(np.argmin(d))]

    def element_areas(self, body: str) -> dict[int, float]:
        """Area of each element of ``body`` in the ``(r, z)`` plane (m^2), straight sides."""
        out = {}
        for eid, _typ, conn in self.elements[body]:
            ncorner = 4 if len(conn) == 8 else 3
            xy = np.array([self.nodes[n] for n in conn[:ncorner]])
            out[eid] = _signed_area(xy)
        return out


def _signed_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _reverse(conn: list[int]) -> list[int]:
    """Counter-clockwise node order of a clockwise quadratic element."""
    if len(conn) == 8:
        return [conn[i] for i in (0, 3, 2, 1, 7, 6, 5, 4)]
    return [conn[i] for i in (0, 2, 1, 5, 4, 3)]


#: contact edges near which a graded mesh keeps the size ``H`` (wedge and joint face:
#: they carry R_f, r_c, f_n, f_f and k_p; the belt contact is a uniform pressure)
GRADED_EDGES = ("ring_wedge_face", "vseg_flank", "ring_joint_face", "block_face")


def check_mesh_settings(size: float, grading: float = 1.0) -> None:
    """Refuse a mesh size ``H`` (m) or grading outside their ranges (one line)."""
    if not (isinstance(size, int | float) and math.isfinite(size) and 1e-5 < size <= 0.01):
        raise ParameterError(f"mesh size H = {size!r} m is outside the allowed range (1e-05, 0.01]")
    if not (isinstance(grading, int | float) and math.isfinite(grading)
            and 1.0 <= grading <= 10.0):
        raise ParameterError(f"mesh grading = {grading!r} is outside the allowed range [1, 10]")


def mesh_section(section: Section, size: float, g: FEGeometry | None = None,
                 shell_length: float | None = None, quads: bool = True,
                 grading: float = 1.0) -> Mesh:
    """Mesh ``section`` with element size ``size`` (m) at the flange and contacts.

    With ``grading = 1`` the flange, V-segment and belt are meshed uniformly
    with ``size``. With ``grading = G > 1`` the size is ``size`` on the wedge and
    joint contact faces (:data:`GRADED_EDGES`) and grows to ``G * size`` within
    a few elements of them (the bulk of the flange and V-segment, where the
    stress field is smooth); the belt keeps ``size``. The shell is graded from
    the flange to ``g.shell_far_size_factor * t_s`` at its loaded end (where
    only a uniform membrane stress remains). A node is placed exactly at the
    shell mid-surface / flange junction, where ``z_r`` is read.

    Parameters
    ----------
    section : the section polygons (m).
    size : mesh size ``H`` at the contact faces (m), in (1e-5, 0.01].
    g : FE-only dimensions.
    quads : recombine into quadrilaterals (CAX8) where possible.
    grading : ratio of the bulk element size to ``size``, in [1, 10].
    """
    check_mesh_settings(size, grading)
    import gmsh

    g = g or FEGeometry()
    r_in, r_out = section.shell_radii
    bulk = grading * size
    far = max(bulk, g.shell_far_size_factor * (r_out - r_in))
    body_size = {"ring": bulk, "vseg": bulk, "belt": size, "block": bulk}
    far_corners: set[int] = set()
    if "ring_shell_end" in section.edges:
        i = section.edges["ring_shell_end"][1]
        far_corners = {i, (i + 1) % len(section.bodies["ring"])}
    handler = signal.getsignal(signal.SIGINT)
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    if handler is not None and threading.current_thread() is threading.main_thread():
        # gmsh (its newer versions) sets SIGINT to its default action for the whole process:
        # a Ctrl-C would then kill it with no cleanup and no "interrupted" line (and, in
        # a test session, end the session). Ours back; gmsh.finalize restores it too.
        signal.signal(signal.SIGINT, handler)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("clampband")
        surf_of: dict[str, int] = {}
        curves_of: dict[str, list[int]] = {}
        for body, poly in section.bodies.items():
            sizes = [body_size[body]] * len(poly)
            if body == "ring":  # the two loaded-end corners
                for k in far_corners:
                    sizes[k] = far
            pts = [gmsh.model.geo.addPoint(r, z, 0.0, h) for (r, z), h in zip(poly, sizes)]
            lines = [gmsh.model.geo.addLine(pts[i], pts[(i + 1) % len(pts)])
                     for i in range(len(pts))]
            loop = gmsh.model.geo.addCurveLoop(lines)
            surf_of[body] = gmsh.model.geo.addPlaneSurface([loop])
            curves_of[body] = lines
        # a node exactly at the shell mid-surface / flange junction, where z_r is read:
        # the flange rotates, so a node a fraction of H away would bias z_r
        junction = gmsh.model.geo.addPoint(*section.junction, 0.0, bulk)
        gmsh.model.geo.synchronize()
        gmsh.model.mesh.embed(0, [junction], 2, surf_of["ring"])
        if grading > 1.0:
            curves = [curves_of[b][i] for name, (b, i) in section.edges.items()
                      if name in GRADED_EDGES]
            dist = gmsh.model.mesh.field.add("Distance")
            gmsh.model.mesh.field.setNumbers(dist, "CurvesList", curves)
            gmsh.model.mesh.field.setNumber(dist, "Sampling", 200)
            thr = gmsh.model.mesh.field.add("Threshold")
            gmsh.model.mesh.field.setNumber(thr, "InField", dist)
            gmsh.model.mesh.field.setNumber(thr, "SizeMin", size)
            gmsh.model.mesh.field.setNumber(thr, "SizeMax", bulk)
            gmsh.model.mesh.field.setNumber(thr, "DistMin", size)
            gmsh.model.mesh.field.setNumber(thr, "DistMax", size + 2.0 * bulk)
            # beyond DistMax the point sizes rule (the shell grades on to its far size)
            gmsh.model.mesh.field.setNumber(thr, "StopAtDistMax", 1)
            gmsh.model.mesh.field.setAsBackgroundMesh(thr)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8 if quads else 6)
        if quads:
            gmsh.option.setNumber("Mesh.RecombineAll", 1)
            gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)  # 8-node serendipity quads
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        nodes = {int(t): (float(coords[3 * i]), float(coords[3 * i + 1]))
                 for i, t in enumerate(tags)}
        elements: dict[str, list] = {}
        body_nodes: dict[str, list[int]] = {}
        edge_keys: dict[frozenset, tuple[int, int]] = {}
        eid = 0
        for body, s in surf_of.items():
            etypes, _etags, enodes = gmsh.model.mesh.getElements(2, s)
            lst = []
            used: set[int] = set()
            for et, conn_flat in zip(etypes, enodes):
                if et not in _GMSH_TYPES:
                    raise ParameterError(f"gmsh produced element type {et}, not quadratic "
                                         f"quad/triangle; try another mesh size")
                ccx_type, nc = _GMSH_TYPES[int(et)]
                npe = 8 if nc == 4 else 6
                arr = np.asarray(conn_flat, dtype=int).reshape(-1, npe)
                for row in arr:
                    conn = [int(v) for v in row]
                    xy = np.array([nodes[n] for n in conn[:nc]])
                    if _signed_area(xy) < 0:
                        conn = _reverse(conn)
                    eid += 1
                    lst.append((eid, ccx_type, conn))
                    used.update(conn)
                    for k in range(nc):
                        key = frozenset((conn[k], conn[(k + 1) % nc]))
                        edge_keys[key] = (eid, k + 1)
            elements[body] = lst
            body_nodes[body] = sorted(used)
        faces: dict[str, list] = {}
        edge_nodes: dict[str, list[int]] = {}
        for name, (body, i) in section.edges.items():
            curve = curves_of[body][i]
            _t, _tags, lnodes = gmsh.model.mesh.getElements(1, curve)
            arr = np.asarray(lnodes[0], dtype=int).reshape(-1, 3)
            fl = []
            for a, b, _mid in arr:
                key = frozenset((int(a), int(b)))
                if key not in edge_keys:
                    raise SolverError(f"gmsh mesh of the FE section is inconsistent: edge {name} "
                                      f"has a boundary segment on no element (mesh size "
                                      f"{size:g} m); try another --mesh-size")
                fl.append(edge_keys[key])
            faces[name] = fl
            edge_nodes[name] = sorted({int(v) for v in arr.ravel()})
    finally:
        gmsh.finalize()
    return Mesh(nodes=nodes, elements=elements, faces=faces, edge_nodes=edge_nodes, size=size,
                body_nodes=body_nodes)
