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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.joint import ClampBandJoint
from ..model.paper import eq22_coefficients
from ..model.structure import LinearStructure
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

    def dof(self, name: str) -> int:
        """Index of a DOF given as ``payload.<name>``, ``adapter.<name>`` or ``z_r``."""
        return self.system.structure.dof(name)

    def output_rows(self) -> dict:
        """Name -> row over the system's DOFs for every reportable DOF: the system's own,
        and a reduced payload's or adapter's recovered physical DOFs (``payload.<name>``)."""
        n = self.system.n_dofs
        out = {nm: np.eye(n)[j] for j, nm in enumerate(self.system.dof_names)}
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
    from .files import load_structure

    e = eq22_coefficients(p, contact)
    model = int(p.damping_model)
    if model == 3:
        raise InputError("damping_model = modal with structures on the joint; allowed: paper, "
                         "constant, relative (give the structures' own modal_damping)")
    pay = rigid_payload(p, contact) if payload is None else load_structure(payload)
    if pay.base:
        raise InputError(f"{pay.name}: a payload has no base DOFs (found {len(pay.base)})")
    ada = None if adapter is None else load_structure(adapter)
    if ada is not None and not ada.base:
        raise InputError(f"{ada.name}: an adapter needs base DOFs (its bottom, which moves "
                         "with z_H)")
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
    M[ir, ir] = e.m_r
    C[ir, ir] = e.c_r_open
    K[iz, iz] += w * e.k_s / 2.0
    K[iz, ir] += -w * e.k_s
    K[ir, iz] += -w * e.k_s
    K[ir, ir] += e.k_r + e.k_s * e.r0
    if iu is None:
        b[iz] += w * e.k_s / 2.0
        b[ir] += -w * e.k_s
    else:
        K[iu, iu] += w * e.k_s / 2.0
        K[iz, iu] += -w * e.k_s / 2.0
        K[iu, iz] += -w * e.k_s / 2.0
        K[iu, ir] += w * e.k_s
        K[ir, iu] += w * e.k_s
    structure = LinearStructure(M=M, C=C, K=K, base=b, base_velocity=bv, base_acceleration=ba,
                                dof_names=tuple(names), name="coupled structure")
    joint = ClampBandJoint(dof="z_r", k_p=e.k_p, damping_closed=e.c_r_closed - e.c_r_open,
                           lever=e.lever, half_ps=e.half_ps, alpha_rad=e.alpha_rad, mu=e.mu,
                           eps=e.eps, preload_moment=e.preload_moment)
    system = MechanicalSystem(structure, (joint,), name="payload, clamp band and adapter"
                              if ada is not None else "payload on the clamp band")
    Mc, Cc, Kc, _ = system.all_closed()
    if np.linalg.eigvalsh(Kc).min() <= 1e-12 * np.abs(Kc).max():
        raise InputError(f"{pay.name}" + (f" and {ada.name}" if ada else "") + ": the coupled "
                         "system has a mechanism (a DOF the joint and base do not hold)")
    pay_map = {nm: (0 if j in pay.interface else names.index("payload." + nm))
               for j, nm in enumerate(pay.dof_names)}
    ada_map = {} if ada is None else {
        nm: names.index("adapter." + (ada.dof_names[ada.interface[0]] if j in ada.interface
                                      else nm))
        for j, nm in enumerate(ada.dof_names) if j not in ada.base}
    return CoupledModel(system=system, payload_dofs=pay_map, adapter_dofs=ada_map,
                        interface=iz, payload=pay, adapter=ada)
