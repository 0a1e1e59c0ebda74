"""Eq. (22) of the paper as an assembly: a 2-DOF structure and one clamp band element.

Eq. (22), per unit circumference, DOFs ``q = (z, z_r)``::

    m z''   + c z'     + (k_s/2) z - k_s z_r                      = (k_s/2) z_H
    m_r z_r'' + c_r z_r' - (k_s r0/2) z + (k_r + k_p + k_s r0) z_r
                       = -(k_s r0/2) z_H - (R1 - R_f) f_v + (t_r - t_f/2) p_s/2

The payload row (a force per unit length) is multiplied by ``r0/2`` so that
``M``, ``C`` and ``K`` are symmetric (the flange row is a moment per unit
length); the solution is the same. The structure holds the payload, the
shells and the flange with its open-state damping ``c_r`` open; the element
(:class:`~clampband.model.joint.ClampBandJoint` on ``z_r``) holds ``k_p``
(Eq. (15)), the rest of ``c_r`` closed (Eq. (21), ERRATA reading), the wedge
force of Eq. (18) and the belt's moment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..coefficients import derive
from ..errors import InputError
from ..parameters import JointParameters
from .band_block import add_clamp_band
from .structure import LinearStructure
from .system import MechanicalSystem


@dataclass(frozen=True)
class Eq22Coefficients:
    """The coefficients of Eq. (22) (SI, per unit circumference), one parameter set."""

    m: float  # payload mass per length (kg/m), Sec. 2.3
    c: float  # payload damping (N s/m^2), Eq. (21)
    k_s: float  # shell stiffness per length (N/m^2), Sec. 2.3
    m_r: float  # flange mass (kg), Eq. (8)
    r0: float  # lever r0 (m), Eq. (8) (less r_c with an identified contact)
    k_r: float  # flange stiffness (N/m), Eq. (8)
    k_p: float  # contact stiffness (N/m), Eq. (14) or identified
    c_r_open: float  # flange damping, open (N s/m), Eq. (21)
    c_r_closed: float  # flange damping, closed (N s/m), Eq. (21)
    c_base: float  # payload row's damping on the base velocity (N s/m^2): `relative`, `modal`
    c_base_r: float  # flange row's damping on the base velocity (N s/m): `modal` only
    c_pr: float  # payload row's damping on z_r' (N s/m^2): the modal model's coupling
    c_rp: float  # flange row's damping on z' (N s/m): the modal model's coupling
    lever: float  # R1 - R_f (- r_c) (m), Eqs. (13), (19)
    preload_moment: float  # (t_r - t_f/2) p_s/2 (N), Eq. (19)
    half_ps: float  # p_s / 2 (N/m), Eq. (5)
    alpha_rad: float
    mu: float
    eps: float


#: what an identified contact law gives Eq. (22): ``R_f`` (m), ``r_c`` (m), ``k_p`` (N/m)
CONTACT_KEYS = ("R_f", "r_c", "k_p")


def contact_values(contact) -> dict[str, float]:
    """``R_f``, ``r_c``, ``k_p`` of an identified contact law (an object with
    ``effective()``, e.g. :class:`clampband.fe.identified.IdentifiedContact`, or a mapping
    with those keys), as finite floats; one line naming ``contact`` otherwise."""
    from collections.abc import Mapping

    from ..validation import is_number

    text = repr(contact)
    shown = text if len(text) <= 60 else text[:57] + "..."
    form = ("allowed: an identified contact law (clampband fe identify) or a mapping of "
            "R_f (m), r_c (m) and k_p (N/m) to finite numbers")
    eff = contact.effective() if hasattr(contact, "effective") else contact
    if not isinstance(eff, Mapping) or any(k not in eff for k in CONTACT_KEYS):
        raise InputError(f"contact = {shown}: {form}")
    bad = [k for k in CONTACT_KEYS if not is_number(eff[k]) or not math.isfinite(eff[k])]
    if bad:
        raise InputError(f"contact = {shown}: {bad[0]} = {eff[bad[0]]!r}; {form}")
    return {k: float(eff[k]) for k in CONTACT_KEYS}


def eq22_coefficients(p: JointParameters, contact=None) -> Eq22Coefficients:
    """The coefficients of Eq. (22) for ``p``, with ``R_f = R_f0`` and ``r_c = 0`` (Sec. 3.2).

    ``contact``: optional identified contact law (an object with
    ``effective() -> {"R_f", "r_c", "k_p"}``, e.g.
    :class:`clampband.fe.identified.IdentifiedContact`, or such a dict) used
    in place of the paper's ``R_f = R_f0``, ``r_c = 0`` and Eq. (14)'s ``k_p``.
    Deviation, stated: the identified ``R_f`` and ``r_c`` enter as constants
    (their means over the open range, where they are nearly constant, Sec. 3.2)
    so the solvers keep piecewise-constant coefficients; ``r_c`` shortens
    both levers of Eq. (13), ``R1 - R_f - r_c`` and ``r0 - r_c`` (the latter also
    in the ``k_s r0`` stiffness, which keeps the matrices symmetric).
    """
    c = derive(p)
    lever = p.R1 - p.Rf0  # R1 - R_f with R_f = R_f0, r_c = 0 (Sec. 3.2)
    r0, kp, cr_closed = c.r0, c.k_p, c.c_r_closed
    if contact is not None:
        eff = contact_values(contact)
        lever = p.R1 - eff["R_f"] - eff["r_c"]
        r0 = c.r0 - eff["r_c"]
        kp = eff["k_p"]
        cr_closed = 2.0 * p.xi * math.sqrt((c.k_r + kp + c.k_s * r0) * c.m_r)
        if not (lever > 0 and r0 > 0 and kp > 0):
            raise InputError(f"identified contact gives non-physical levers or k_p "
                             f"(R1 - R_f - r_c = {lever:g} m, r0 - r_c = {r0:g} m, "
                             f"k_p = {kp:g} N/m; each must be > 0)")
    # the damping model (parameter damping_model) and the velocity it damps:
    # 0 paper: Eq. (21), the payload on its absolute velocity, c_r of the contact state
    #   (ERRATA) on the flange's velocity relative to the shell end (z_r is relative);
    # 1 constant: as paper, c_r fixed at its closed value;
    # 2 relative: the payload on its velocity relative to the base, c (z' - z_H'), c_r fixed;
    # 3 modal: the ratio xi on every mode of the joint-closed system, on the velocities
    #   relative to the base, C (q' - r z_H') with r = (1, 0) the base's rigid motion
    #   (C = M Phi diag(2 xi w_j) Phi^T M, mass-normalised Phi; no switching)
    model = int(p.damping_model)
    c_p, cr_open, c_pr, c_rp = c.c, (c.c_r_open if model == 0 else cr_closed), 0.0, 0.0
    c_base, c_base_r = (c.c if model == 2 else 0.0), 0.0
    if model == 3:
        w = r0 / 2.0  # the payload row's weight: symmetric matrices
        Cm = modal_damping_matrix(np.diag([w * c.m, c.m_r]),
                                  np.array([[w * c.k_s / 2.0, -w * c.k_s],
                                            [-c.k_s * r0 / 2.0, c.k_r + kp + c.k_s * r0]]), p.xi)
        c_p, c_pr, c_rp, cr_open = Cm[0, 0] / w, Cm[0, 1] / w, Cm[1, 0], Cm[1, 1]
        cr_closed = cr_open
        c_base, c_base_r = c_p, c_rp  # C r: the first column (unweighted rows)
    return Eq22Coefficients(m=c.m, c=c_p, k_s=c.k_s, m_r=c.m_r, r0=r0, k_r=c.k_r, k_p=kp,
                            c_r_open=cr_open, c_r_closed=cr_closed,
                            c_base=c_base, c_base_r=c_base_r, c_pr=c_pr, c_rp=c_rp,
                            lever=lever,
                            preload_moment=(c.t_r - c.t_f / 2.0) * c.p_s / 2.0,
                            half_ps=c.p_s / 2.0, alpha_rad=p.alpha_rad, mu=p.mu, eps=p.eps)


def modal_damping_matrix(M, K, xi: float) -> np.ndarray:
    """``C = M Phi diag(2 xi w_j) Phi^T M``: the ratio ``xi`` on every mode of ``(K, M)``.

    ``Phi`` holds the mass-normalised modes and ``w_j`` their circular frequencies, so
    ``Phi^T C Phi = diag(2 xi w_j)``; ``M`` and ``K`` symmetric (the weighted form).
    """
    from scipy.linalg import eigh

    lam, phi = eigh(np.asarray(K, float), np.asarray(M, float))
    Mphi = np.asarray(M, float) @ phi
    C = Mphi @ np.diag(2.0 * xi * np.sqrt(np.clip(lam, 0.0, None))) @ Mphi.T
    return 0.5 * (C + C.T)


def paper_system(p: JointParameters, contact=None, sectors: int = 1) -> MechanicalSystem:
    """Eq. (22) for ``p`` as a :class:`MechanicalSystem`: DOFs ``z``, ``z_r`` and one element.

    With ``sectors = N > 1`` the joint is divided into N equal circumferential
    sectors, each with its own flange DOF ``z_r<i>`` and element carrying ``1/N``
    of the flange's mass, stiffness, damping, contact and wedge (the payload
    equation per unit length is unchanged, its shell force the mean of the
    sectors'). The sectors are independent around the circumference (discrete
    V-segments): under axial load alone they move alike and the system is
    Eq. (22) exactly. The excitation ``z_H = Z_H sin(2 pi f t)`` is not part of
    it (the solver's ``excitation``). ``contact``: see :func:`eq22_coefficients`.
    """
    return paper_assembly(p, contact, sectors)[0]


def paper_assembly(p: JointParameters, contact=None, sectors: int = 1):
    """``(MechanicalSystem, BandBlock)`` of :func:`paper_system`: the system and its
    joint block's line-load and opening rows (:mod:`clampband.model.band_block`)."""
    if isinstance(sectors, bool) or not isinstance(sectors, int) or not 1 <= sectors <= 4096:
        raise InputError(f"sectors = {sectors!r}; allowed: an integer in 1..4096")
    e = eq22_coefficients(p, contact)
    N = sectors
    w = e.r0 / 2.0  # the payload row's weight: symmetric matrices
    n = 1 + N
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    base, base_velocity = np.zeros(n), np.zeros(n)
    M[0, 0] = w * e.m  # the rigid payload; every sector's shells hang from it
    names = ("z", "z_r") if N == 1 else ("z",) + tuple(f"z_r{i}" for i in range(1, n))
    attach = np.zeros((N, n))
    attach[:, 0] = 1.0
    block = add_clamp_band(p, e, M, C, K, base, attach, np.full(N, -1.0), range(1, n), names,
                           e.eps, bv=base_velocity, payload_damping=True, base_velocity=1.0)
    if int(p.damping_model) == 3 and N > 1:
        # the ratio on every closed mode of the sectors' system (the sector-to-sector ones
        # too), on the velocities relative to the base (its rigid motion is z = z_H)
        C = modal_damping_matrix(M, K + np.diag([0.0] + [e.k_p / N] * N), p.xi)
        base_velocity = C[:, 0]
    structure = LinearStructure(M=M, C=C, K=K, base=base, dof_names=names,
                                base_velocity=base_velocity, name="Eq. (22) structure")
    ms = MechanicalSystem(structure, block.joints, name="Eq. (22)" if N == 1
                          else f"Eq. (22), {N} sectors")
    return ms, block
