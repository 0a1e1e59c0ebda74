"""Real structures on both sides of the joint: a payload above, an adapter below.

Beyond the paper. Eq. (22) is rewritten with its payload and base as
structures. Per unit circumference, with the payload rows weighted by
``w = r0/2`` as in :mod:`clampband.model.paper`, the shells and the flange
store the energy

    V = 1/2 [ w k_s/2 (z - u)^2 - 2 w k_s (z - u) z_r + (k_r + k_s r0) z_r^2 ],

``z`` the payload's interface (the axial motion of its interface ring, its
interface DOFs tied rigidly), ``u`` the adapter's (or, without an adapter,
the base ``z_H``), ``z_r`` the flange opening carrying the clamp band
element (Eqs. (15)-(21)). A payload structure (whole-structure matrices
``M_p, C_p, K_p``, SI) enters as ``w M_p / L`` etc., ``L = 2 pi Rbar`` the
circumference of the paper's payload mass per length (Sec. 2.3), and so does
an adapter, whose base DOFs move with ``z_H``: its coupling to them becomes
the base input (``-K_fb``, ``-C_fb``, ``-M_fb`` on ``z_H``, ``z_H'``, ``z_H''``).

A payload of one DOF of mass ``M`` with ``C = [[c L]]`` (the paper's absolute
payload damping ``c`` per unit length, Eq. (21)) and no adapter is Eq. (22):
:func:`rigid_payload` makes it, and the test compares the matrices to 1e-12.

Damping models (parameter ``damping_model``): ``paper`` and ``constant`` as in
Eq. (22) for the flange; ``relative`` damps the payload structure on its
velocity relative to the base (``C_p (q' - r z_H')``, ``r`` the rigid axial
translation); ``modal`` is refused (give the structure's ``modal_damping``).

With the bending model's sectors (:func:`coupled_bending_system`) the joint
couples the interfaces' axial and rocking motion: each sector's shell carries
the relative axial displacement of the interface rings at its angle, and the
lateral base input enters through the structures (the interface rigid in shear).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.band_block import add_clamp_band, line_loads
from ..model.bending import smoothing_eps
from ..model.paper import eq22_coefficients
from ..model.structure import LinearStructure, scaled_eigh
from ..model.system import MechanicalSystem
from ..parameters import JointParameters


@dataclass(frozen=True, eq=False)
class CoupledModel:
    """The coupled system and where each structure's DOFs are in it.

    Attributes
    ----------
    system : MechanicalSystem (DOFs ``payload.<name>``, ``adapter.<name>``, ``z_r``)
    payload_dofs : {payload DOF name: index in the system} (tied interface DOFs map to
        the one interface DOF)
    adapter_dofs : the same for the adapter (base DOFs absent: they move with ``z_H``)
    interface : index of the payload's interface DOF (the paper's ``z``)
    """

    system: MechanicalSystem
    payload_dofs: dict
    adapter_dofs: dict
    interface: int
    payload: object = None
    adapter: object = None
    band: object = None  # the joint block's rows (BandBlock; axisymmetric models)

    def dof(self, name: str) -> int:
        """Index of a DOF given as ``payload.<name>``, ``adapter.<name>`` or ``z_r``."""
        return self.system.structure.dof(name)

    def output_rows(self) -> dict:
        """Name -> row over the system's DOFs for every reportable DOF: the system's own,
        and a reduced payload's or adapter's recovered physical DOFs (``payload.<name>``)."""
        n = self.system.n_dofs
        eye = np.eye(n)  # one n x n array; the rows are views of it (n^2 memory, not n^3)
        out = {nm: eye[j] for j, nm in enumerate(self.system.dof_names)}
        for prefix, s, where in (("payload.", self.payload, self.payload_dofs),
                                 ("adapter.", self.adapter, self.adapter_dofs)):
            if s is None or s.recovery is None:
                continue
            own = np.array([where.get(nm, -1) for nm in s.dof_names])
            if np.any(own < 0):  # an adapter's base DOFs move with z_H: not recovered here
                continue
            for nm, r in zip(s.recovery_names, s.recovery):
                row = np.zeros(n)
                np.add.at(row, own, r)
                out.setdefault(prefix + nm, row)
        return out

    def default_outputs(self) -> tuple[str, ...]:
        """The payload's interface and its last physical DOF (the top of a beam)."""
        first = self.system.dof_names[self.interface]
        names = [nm for nm in self.output_rows() if nm.startswith("payload.")
                 and not nm.startswith("payload.cb_mode")]
        return tuple(dict.fromkeys([first, names[-1]]))


def rigid_payload(p: JointParameters, contact=None):
    """The paper's rigid payload as a 1-DOF structure (mass ``M``, damping ``c L``)."""
    from .model import StructureModel

    e = eq22_coefficients(p, contact)
    L = p.M / e.m
    return StructureModel(M=[[p.M]], K=[[0.0]], C=[[e.c * L]], interface=(0,),
                          dof_names=("z",), name="rigid payload")


def _tie(s, ids: tuple[int, ...], drop: tuple[int, ...] = ()):
    """Transformation to coordinates with the DOFs ``ids`` tied into the first one and the
    DOFs ``drop`` removed: ``q_full = T q + d * (dropped motion)``. Returns
    ``(T, kept, D)``: ``kept`` the full indices of the new coordinates after the first,
    ``D`` (n,) the indicator of the dropped DOFs (they move together)."""
    n = s.n_dofs
    rest = [j for j in range(n) if j not in ids and j not in drop]
    T = np.zeros((n, 1 + len(rest)))
    T[list(ids), 0] = 1.0
    for c, j in enumerate(rest):
        T[j, 1 + c] = 1.0
    D = np.zeros(n)
    D[list(drop)] = 1.0
    return T, rest, D


def _payload_and_adapter(p: JointParameters, payload, adapter, rigid):
    """The payload (``rigid()`` when None) and the adapter as checked structures."""
    from .files import load_structure

    if int(p.damping_model) == 3:
        raise InputError("damping_model = modal with structures on the joint; allowed: paper, "
                         "constant, relative (give the structures' own modal_damping)")
    pay = rigid() if payload is None else load_structure(payload)
    if pay.base:
        raise InputError(f"{pay.name}: a payload has no base DOFs (found {len(pay.base)})")
    ada = None if adapter is None else load_structure(adapter)
    if ada is not None and not ada.base:
        raise InputError(f"{ada.name}: an adapter needs base DOFs (its bottom, which moves "
                         "with the base)")
    return pay, ada


def coupled_system(p: JointParameters, payload=None, adapter=None, contact=None
                   ) -> CoupledModel:
    """The joint of ``p`` between a ``payload`` and an optional ``adapter`` structure.

    Parameters
    ----------
    p : the joint (its payload mass ``M`` is not used when a payload structure is given)
    payload : a :class:`~clampband.structures.model.StructureModel` (or a file / example
        name); default the rigid payload (:func:`rigid_payload`)
    adapter : a StructureModel with ``interface`` (top) and ``base`` (bottom) DOFs, or None
        (the rigid base of the paper)
    contact : an identified contact law (see :func:`clampband.model.paper.eq22_coefficients`)
    """
    return _coupled_assembly(p, payload, adapter, contact)[0]


def _coupled_assembly(p: JointParameters, payload, adapter, contact):
    """``(CoupledModel, BandBlock)`` of :func:`coupled_system`."""
    e = eq22_coefficients(p, contact)
    model = int(p.damping_model)
    pay, ada = _payload_and_adapter(p, payload, adapter, lambda: rigid_payload(p, contact))
    w = e.r0 / 2.0
    L = p.M / e.m  # 2 pi Rbar
    Tp, _, _ = _tie(pay, pay.interface)
    Mp, Kp, Cp = (Tp.T @ a @ Tp for a in (pay.M, pay.K, pay.damping()))
    # the rigid axial translation in the tied coordinates (Tp's columns have disjoint 0/1
    # supports): for the relative model's base velocity
    rp = (Tp.T @ pay.rigid_axial()) / Tp.sum(axis=0)
    n_p = Mp.shape[0]
    names = ["payload." + pay.dof_names[pay.interface[0]]] + [
        "payload." + pay.dof_names[j] for j in range(pay.n_dofs) if j not in pay.interface]
    n_a = 0
    if ada is not None:
        Ta, _, Da = _tie(ada, ada.interface, ada.base)
        Ma_f, Ka_f, Ca_f = (Ta.T @ a @ Ta for a in (ada.M, ada.K, ada.damping()))
        # coupling of the free adapter DOFs to the base DOFs (moving together with z_H)
        ba_K, ba_C, ba_M = (-(Ta.T @ a @ Da) for a in (ada.K, ada.damping(), ada.M))
        n_a = Ma_f.shape[0]
        names += ["adapter." + ada.dof_names[ada.interface[0]]] + [
            "adapter." + ada.dof_names[j] for j in range(ada.n_dofs)
            if j not in ada.interface and j not in ada.base]
    names.append("z_r")
    n = n_p + n_a + 1
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    b, bv, ba = np.zeros(n), np.zeros(n), np.zeros(n)
    sp = slice(0, n_p)
    M[sp, sp], K[sp, sp], C[sp, sp] = w * Mp / L, w * Kp / L, w * Cp / L
    if model == 2:  # the payload damped on its velocity relative to the base
        bv[sp] += w * Cp @ rp / L
    iz, ir = 0, n - 1
    iu = n_p if ada is not None else None
    if ada is not None:
        sa = slice(n_p, n_p + n_a)
        M[sa, sa], K[sa, sa], C[sa, sa] = w * Ma_f / L, w * Ka_f / L, w * Ca_f / L
        b[sa] += w * ba_K / L
        bv[sa] += w * ba_C / L
        ba[sa] += w * ba_M / L
    # the shells and the flange: V(z - u, z_r); without an adapter u is z_H (base input)
    attach = np.zeros((1, n))
    attach[0, iz] = 1.0
    if iu is not None:
        attach[0, iu] = -1.0
    block = add_clamp_band(p, e, M, C, K, b, attach, [0.0 if iu is not None else -1.0], [ir],
                           names, e.eps)
    structure = LinearStructure(M=M, C=C, K=K, base=b, base_velocity=bv, base_acceleration=ba,
                                dof_names=tuple(names), name="coupled structure")
    joint, = block.joints
    system = MechanicalSystem(structure, (joint,), name="payload, clamp band and adapter"
                              if ada is not None else "payload on the clamp band")
    Mc, Cc, Kc, _ = system.all_closed()
    if scaled_eigh(Kc, eigvals_only=True).min() <= 1e-12 * np.abs(Kc).max():
        raise InputError(f"{pay.name}" + (f" and {ada.name}" if ada else "") + ": the coupled "
                         "system has a mechanism (a DOF the joint and base do not hold)")
    pay_map = {nm: (0 if j in pay.interface else names.index("payload." + nm))
               for j, nm in enumerate(pay.dof_names)}
    ada_map = {} if ada is None else {
        nm: names.index("adapter." + (ada.dof_names[ada.interface[0]] if j in ada.interface
                                      else nm))
        for j, nm in enumerate(ada.dof_names) if j not in ada.base}
    return CoupledModel(system=system, payload_dofs=pay_map, adapter_dofs=ada_map,
                        interface=iz, payload=pay, adapter=ada, band=block), block


# --- the sector model between structures ------------------------------------------------

#: the lever of a structure's rotation DOF at sector ``i`` is ``ROTATION_SIGN R0 cos(theta_i -
#: psi)``: the rotation DOFs of :mod:`clampband.structures.beams` are the slope ``dv/dz``
#: (lateral ``v`` toward ``theta = psi``), so a positive rotation lowers the side at ``psi``,
#: while the bending model's rocking angle ``phi`` lifts it (``phi = -rot``)
ROTATION_SIGN = -1.0


@dataclass(frozen=True, eq=False)
class CoupledBendingModel(CoupledModel):
    """The sector model of the joint between structures, with its outputs.

    The attributes of :class:`CoupledModel` (the system's DOFs ``payload.<name>``,
    ``adapter.<name>``, ``z_r1 .. z_rN``) and of
    :class:`~clampband.model.bending.BendingModel`: ``line_load_rows`` ``(N, n)`` and
    ``line_load_base`` ``(N,)`` give the tension line load (N/m) of each sector as
    ``rows @ q + base * s`` (``s`` the base sine), ``opening_rows`` its ``Z_R``;
    ``rotation`` is the index of the payload's interface rotation (None: held, no
    rotation DOF) and ``interface_dofs`` the names used (axial, lateral, rotation).
    """

    sectors: int = 1
    theta: np.ndarray = None
    direction_rad: float = 0.0
    input_axes: str = "axial"
    line_load_rows: np.ndarray = None
    line_load_base: np.ndarray = None
    opening_rows: np.ndarray = None
    rotation: int | None = None
    interface_dofs: dict = None

    def line_loads(self, q: np.ndarray, s) -> np.ndarray:
        """Line loads (N/m) of every sector, ``(..., N)``, for states ``q`` ``(..., n)`` and
        the base sine ``s``."""
        return line_loads(self.line_load_rows, self.line_load_base, q, s)

    def openings(self, q: np.ndarray) -> np.ndarray:
        """``Z_R`` (m) of every sector, ``(..., N)``."""
        return np.asarray(q, float) @ self.opening_rows.T

    def default_outputs(self) -> tuple[str, ...]:
        """The payload's interface and its last physical DOF along the input (lateral with
        a lateral input, else axial; the top of a beam)."""
        if self.sectors == 1:
            return super().default_outputs()
        kind = "axial" if self.input_axes == "axial" else "lateral"
        first = self.system.dof_names[self.interface]
        names = [nm for nm in self.output_rows() if nm.startswith("payload.")
                 and not nm.startswith("payload.cb_mode") and _dof_kind(nm) == kind]
        return tuple(dict.fromkeys([first] + names[-1:]))

    def rocking(self, q: np.ndarray) -> np.ndarray:
        """The payload's interface rocking angle ``phi = -rot`` (rad; zero when held)."""
        q = np.asarray(q, float)
        if self.rotation is None:
            return np.zeros(q.shape[:-1])
        return ROTATION_SIGN * q[..., self.rotation]


def rigid_rocking_payload(p: JointParameters, contact=None):
    """The bending model's rigid payload as a 3-DOF structure at the separation plane.

    DOFs ``plane.u`` (axial), ``plane.v`` (lateral, toward ``theta = psi``) and
    ``plane.rot`` (the slope, ``-phi``) of the point of the axis in the plane: mass ``M``
    with its centre of gravity at ``h_cg`` above it and ``I_cg`` about it (``v_cg = v +
    h_cg rot``); the paper's absolute payload damping ``c`` per unit length acting at
    each point of the ring of radius ``R0`` (``C = c L diag(1, 0, R0^2 / 2)``, as
    :func:`clampband.model.bending.bending_system` spreads it).
    """
    from .model import StructureModel

    e = eq22_coefficients(p, contact)
    L = p.M / e.m
    M, h = p.M, p.h_cg
    Mm = [[M, 0.0, 0.0], [0.0, M, M * h], [0.0, M * h, p.I_cg + M * h * h]]
    C = np.diag([e.c * L, 0.0, e.c * L * p.R0 ** 2 / 2.0])
    return StructureModel(M=Mm, K=np.zeros((3, 3)), C=C, interface=(0,),
                          dof_names=("plane.u", "plane.v", "plane.rot"),
                          name="rigid rocking payload")


def _dof_kind(name: str) -> str:
    """``lateral`` (``.v``), ``rotation`` (``.rot``) or ``axial``: the beams' DOF names."""
    return "lateral" if name.endswith(".v") else "rotation" if name.endswith(".rot") \
        else "axial"


def _interface_node(s, given, role: str) -> dict:
    """``{"axial": [indices], "lateral": index | None, "rotation": index | None}``.

    ``given``: ``(axial, lateral, rotation)`` DOF names (lateral, rotation may be None);
    else the interface DOFs (axial, tied) and, for one interface DOF named ``<node>.u``,
    the DOFs ``<node>.v`` and ``<node>.rot`` when the structure has them.
    """
    names = s.dof_names
    if given is not None:
        given = tuple(given) + (None,) * (3 - len(tuple(given)))
        if len(given) != 3 or given[0] is None:
            raise InputError(f"{s.name}: {role} interface DOFs {given!r}; allowed: (axial, "
                             "lateral, rotation) DOF names, lateral and rotation may be None")
        idx = []
        for g in given:
            if g is not None and g not in names:
                shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
                raise InputError(f"{s.name}: {role} interface DOF {g!r} is not a DOF; "
                                 f"allowed: {shown}")
            idx.append(None if g is None else names.index(g))
        if len({i for i in idx if i is not None}) != sum(i is not None for i in idx):
            raise InputError(f"{s.name}: {role} interface DOFs {given!r} repeat a DOF")
        return {"axial": [idx[0]], "lateral": idx[1], "rotation": idx[2]}
    out = {"axial": list(s.interface), "lateral": None, "rotation": None}
    if len(s.interface) == 1 and names[s.interface[0]].endswith(".u"):
        node = names[s.interface[0]][:-2]
        for kind, suffix in (("lateral", ".v"), ("rotation", ".rot")):
            if node + suffix in names:
                out[kind] = names.index(node + suffix)
    return out


def coupled_bending_system(p: JointParameters, payload=None, adapter=None, sectors: int = 8,
                           input_axes: str = "lateral", direction_deg: float = 0.0,
                           contact=None, payload_dofs=None, adapter_dofs=None
                           ) -> CoupledBendingModel:
    """The joint in ``sectors`` circumferential sectors between a payload and an adapter.

    The sector model of the joint under bending
    (:func:`clampband.model.bending.bending_system`) with the rigid rocking payload
    replaced by a structure (and the rigid base by an optional adapter). Sector ``i`` at
    ``theta_i`` carries the relative axial displacement

        s_i = (u_p - u_a) + R0 cos(theta_i - psi) (phi_p - phi_a)

    of the interfaces (``u`` axial, ``phi = -rot`` the rocking angle; without an adapter
    ``u_a = z_H`` and ``phi_a = 0``) in its shell, as Eq. (22) per unit length with a
    ``1/N`` share of the flange and the clamp band. The interface is rigid in shear:
    the payload's interface lateral DOF moves with the adapter's top (one DOF), or,
    without an adapter (or with one that has no lateral DOF there), with the base's
    ``x_H``, through the structure's own matrices (``-K_fv x_H - C_fv x_H' - M_fv x_H''``
    on the free DOFs). An adapter's base DOFs (and the lateral and rotation DOFs of its
    base nodes, found by name) move with ``z_H`` axially, ``x_H`` laterally, and do not
    rotate. A structure without a rotation DOF at its interface is held in rotation
    there (allowed with axial input only).

    Parameters
    ----------
    p : the joint (the payload's ``M``, ``I_cg``, ``h_cg`` only for the default payload)
    payload : a structure, file or example name; default :func:`rigid_rocking_payload`,
        which gives ``bending_system``'s equations (with ``phi = -payload.plane.rot``)
    adapter : a structure with ``interface`` (top) and ``base`` (bottom), or None
    sectors : N; 1 gives :func:`coupled_system` (axial input only), else >= 3
    input_axes : ``axial`` (``z_H = s``), ``lateral`` (``x_H = s``) or ``both``
    direction_deg : ``psi``, the plane of bending from sector 1 (deg)
    payload_dofs, adapter_dofs : ``(axial, lateral, rotation)`` DOF names of the interface
        node (default: found from the interface DOF ``<node>.u``, see the module's beams)
    """
    from ..model.bending import check_input, check_sectors, sector_angles

    check_input(input_axes, direction_deg)
    N = check_sectors(sectors, rocking=True)
    axial = 0.0 if input_axes == "lateral" else 1.0
    lateral = 0.0 if input_axes == "axial" else 1.0
    psi = math.radians(direction_deg)
    theta = sector_angles(N)
    e = eq22_coefficients(p, contact)
    if N == 1:
        if lateral:
            raise InputError("input = lateral needs sectors >= 3 (one sector has no "
                             "rocking DOF); allowed with sectors = 1: axial")
        cm, block = _coupled_assembly(p, payload, adapter, contact)
        return CoupledBendingModel(
            system=cm.system, payload_dofs=cm.payload_dofs, adapter_dofs=cm.adapter_dofs,
            interface=cm.interface, payload=cm.payload, adapter=cm.adapter, sectors=1,
            theta=theta, direction_rad=psi, input_axes=input_axes,
            line_load_rows=block.line_load_rows, line_load_base=block.line_load_base,
            opening_rows=block.opening_rows, rotation=None, interface_dofs={})
    pay, ada = _payload_and_adapter(p, payload, adapter,
                                    lambda: rigid_rocking_payload(p, contact))
    node_p = _interface_node(pay, payload_dofs, "payload")
    node_a = None if ada is None else _interface_node(ada, adapter_dofs, "adapter")
    for s, node in ((pay, node_p), (ada, node_a)):
        if s is None:
            continue
        if len(node["axial"]) > 1 and (node["rotation"] is not None or lateral):
            raise InputError(f"{s.name}: {len(node['axial'])} interface DOFs; sectors >= 3 "
                             f"with input {input_axes} need one interface node (tie a ring's "
                             "nodes to a centre node, e.g. an RBE2)")
    if lateral and (node_p["rotation"] is None or node_p["lateral"] is None):
        what = "rotation" if node_p["rotation"] is None else "lateral"
        raise InputError(
            f"{pay.name}: no {what} DOF at the interface "
            f"({pay.dof_names[node_p['axial'][0]]}); sectors >= 3 with input {input_axes} "
            "need the interface node's axial, lateral and rotation DOFs (e.g. a beam with "
            "motion = \"planar\")")
    n_p = pay.n_dofs
    n_full = n_p + (ada.n_dofs if ada is not None else 0)
    # prescribed DOFs (full index -> (axial, lateral) coefficients of the base sine)
    fixed = {}
    shared_v = ada is not None and node_a["lateral"] is not None \
        and node_p["lateral"] is not None
    if node_p["lateral"] is not None and not shared_v:
        fixed[node_p["lateral"]] = (0.0, 1.0)  # shear-rigid interface on the base
    if ada is not None:
        base = set(ada.base)
        for j in ada.base:  # the lateral and rotation DOFs of the base nodes
            nm = ada.dof_names[j]
            if nm.endswith(".u"):
                for suffix in (".v", ".rot"):
                    if nm[:-2] + suffix in ada.dof_names:
                        base.add(ada.dof_names.index(nm[:-2] + suffix))
        iface_a = set(node_a["axial"]) | {node_a["lateral"], node_a["rotation"]} - {None}
        if base & iface_a:
            raise InputError(f"{ada.name}: DOFs {sorted(base & iface_a)} are both interface "
                             "and base")
        for j in base:
            kind = _dof_kind(ada.dof_names[j])
            fixed[n_p + j] = {"axial": (1.0, 0.0), "lateral": (0.0, 1.0),
                              "rotation": (0.0, 0.0)}[kind]
    # the generalised coordinates: tied groups of full DOFs, with their names
    groups, names = [], []
    groups.append(list(node_p["axial"]))
    names.append("payload." + pay.dof_names[node_p["axial"][0]])
    for j in range(n_p):
        if j in node_p["axial"] or j in fixed:
            continue
        groups.append([j] + ([n_p + node_a["lateral"]] if shared_v and j == node_p["lateral"]
                             else []))
        names.append("payload." + pay.dof_names[j])
    if ada is not None:
        groups.append([n_p + j for j in node_a["axial"]])
        names.append("adapter." + ada.dof_names[node_a["axial"][0]])
        for j in range(ada.n_dofs):
            if j in node_a["axial"] or n_p + j in fixed or (shared_v and j == node_a["lateral"]):
                continue
            groups.append([n_p + j])
            names.append("adapter." + ada.dof_names[j])
    n_s = len(groups)
    T = np.zeros((n_full, n_s))
    for c, g in enumerate(groups):
        T[g, c] = 1.0
    d = np.zeros(n_full)  # the prescribed motion per unit base sine
    for j, (ca, cl) in fixed.items():
        d[j] = axial * ca + lateral * cl
    w = e.r0 / 2.0
    L = p.M / e.m  # 2 pi Rbar
    Mf, Cf, Kf = (np.zeros((n_full, n_full)) for _ in range(3))
    sp = slice(0, n_p)
    Mf[sp, sp], Cf[sp, sp], Kf[sp, sp] = pay.M, pay.damping(), pay.K
    if ada is not None:
        sa = slice(n_p, n_full)
        Mf[sa, sa], Cf[sa, sa], Kf[sa, sa] = ada.M, ada.damping(), ada.K
    Mf, Cf, Kf = w * Mf / L, w * Cf / L, w * Kf / L
    n = n_s + N
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    M[:n_s, :n_s], C[:n_s, :n_s], K[:n_s, :n_s] = T.T @ Mf @ T, T.T @ Cf @ T, T.T @ Kf @ T
    b, bv, ba = np.zeros(n), np.zeros(n), np.zeros(n)
    b[:n_s], bv[:n_s], ba[:n_s] = -T.T @ Kf @ d, -T.T @ Cf @ d, -T.T @ Mf @ d
    if int(p.damping_model) == 2:  # the payload damped on its velocity relative to the base
        r = np.zeros(n_full)
        r[sp] = axial * pay.rigid_axial() + lateral * np.array(
            [1.0 if _dof_kind(s) == "lateral" else 0.0 for s in pay.dof_names])
        Cp = np.zeros_like(Cf)
        Cp[sp, sp] = Cf[sp, sp]
        bv[:n_s] += T.T @ Cp @ r
    # the sectors: s_i = g_i . full + h_i (base sine)
    cos = np.cos(theta - psi)
    attach, offsets = np.zeros((N, n)), np.zeros(N)
    for i in range(N):
        g = np.zeros(n_full)
        g[node_p["axial"][0]] += 1.0
        if node_p["rotation"] is not None:
            g[node_p["rotation"]] += ROTATION_SIGN * p.R0 * cos[i]
        if ada is not None:
            g[n_p + node_a["axial"][0]] -= 1.0
            if node_a["rotation"] is not None:
                g[n_p + node_a["rotation"]] -= ROTATION_SIGN * p.R0 * cos[i]
        attach[i, :n_s] = T.T @ g
        offsets[i] = float(g @ d) - (axial if ada is None else 0.0)
    names += [f"z_r{i}" for i in range(1, N + 1)]
    block = add_clamp_band(p, e, M, C, K, b, attach, offsets, range(n_s, n), names,
                           smoothing_eps(p, input_axes))
    structure = LinearStructure(M=M, C=C, K=K, base=b, base_velocity=bv, base_acceleration=ba,
                                dof_names=tuple(names),
                                name=f"coupled bending structure ({N} sectors)")
    joints = block.joints
    system = MechanicalSystem(structure, joints, name=f"structures on the joint, {N} sectors")
    Kc = system.all_closed()[2]
    if scaled_eigh(Kc, eigvals_only=True).min() <= 1e-12 * np.abs(Kc).max():
        raise InputError(f"{pay.name}" + (f" and {ada.name}" if ada else "") + ": the coupled "
                         "sector model has a mechanism (a DOF the joint and base do not hold)")
    col = {j: c for c, g in enumerate(groups) for j in g}
    pay_map = {nm: col[j] for j, nm in enumerate(pay.dof_names) if j in col}
    ada_map = {} if ada is None else {nm: col[n_p + j] for j, nm in enumerate(ada.dof_names)
                                      if n_p + j in col}
    used = {k: (pay.dof_names[v] if isinstance(v, int) else None)
            for k, v in (("lateral", node_p["lateral"]), ("rotation", node_p["rotation"]))}
    used["axial"] = pay.dof_names[node_p["axial"][0]]
    rot = None if node_p["rotation"] is None else col[node_p["rotation"]]
    return CoupledBendingModel(
        system=system, payload_dofs=pay_map, adapter_dofs=ada_map, interface=0, payload=pay,
        adapter=ada, sectors=N, theta=theta, direction_rad=psi, input_axes=input_axes,
        line_load_rows=block.line_load_rows, line_load_base=block.line_load_base,
        opening_rows=block.opening_rows, rotation=rot,
        interface_dofs=used)
