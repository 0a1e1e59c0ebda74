"""The joint's block: the two shells, the flange rings and the clamp band, assembled once.

Every model of clampband is structures joined by this block: the paper's rigid payload
(Eq. (22)), the sector model under a rocking payload, and payloads and adapters given
as structures, axisymmetric or in sectors. They differ only in where the block's shells
attach; :func:`add_clamp_band` adds it, sector by sector, to the matrices of the
structures (the one place where Eq. (22)'s shell and flange rows are written).

Sector ``i`` of ``N`` carries ``1/N`` of the flange's mass, stiffness, damping, contact
and wedge. Its shells stretch by ``s_i = a_i . q + h_i z_H``: ``a_i`` is the row of the
payload's axial displacement at the sector minus the adapter's (the base's when there
is no adapter, which is then ``h_i = -1`` under an axial input), in the system's
coordinates. With the payload rows weighted by ``r0/2`` (symmetric matrices), Eq. (22)
per sector is

    K += (w k_s/2 a a^T - w k_s (a e_r^T + e_r a^T) + (k_r + k_s r0) e_r e_r^T) / N
    b += -h (w k_s/2 a - w k_s e_r) / N,    M_rr += m_r / N,    C_rr += c_r / N

(``w = r0/2``, ``e_r`` the unit row of the sector's flange DOF ``z_r``), and one
:class:`~clampband.model.joint.ClampBandJoint` acts on ``z_r`` (Eqs. (15)-(21)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..coefficients import static_line_load
from ..parameters import JointParameters
from .joint import ClampBandJoint


def line_loads(rows: np.ndarray, base: np.ndarray, q, s) -> np.ndarray:
    """The sectors' tension line loads (N/m), ``(..., N)``: ``rows @ q + base * s`` for
    states ``q`` ``(..., n)`` and the base sine ``s`` (the one place it is evaluated)."""
    return np.asarray(q, float) @ rows.T + np.multiply.outer(np.asarray(s, float), base)


@dataclass(frozen=True)
class BandBlock:
    """What :func:`add_clamp_band` returns besides the matrices it added to.

    Attributes
    ----------
    joints : one :class:`ClampBandJoint` per sector, on its flange DOF
    line_load_rows : ``(N, n)``: the shells' tension line load of each sector (N/m, per
        unit length of ``2 pi R0``, the static levels' convention) is
        ``line_load_rows @ q + line_load_base * s`` for the base sine ``s``
    line_load_base : ``(N,)``
    opening_rows : ``(N, n)``: each sector's opening ``Z_R = 2 z_r`` (m) is ``rows @ q``
    """

    joints: tuple[ClampBandJoint, ...]
    line_load_rows: np.ndarray
    line_load_base: np.ndarray
    opening_rows: np.ndarray

    def line_loads(self, q, s) -> np.ndarray:
        """Line loads (N/m) of every sector, ``(..., N)`` (:func:`line_loads`)."""
        return line_loads(self.line_load_rows, self.line_load_base, q, s)

    def openings(self, q) -> np.ndarray:
        """``Z_R`` (m) of every sector, ``(..., N)``."""
        return np.asarray(q, float) @ self.opening_rows.T


def add_clamp_band(p: JointParameters, e, M, C, K, b, attach, offsets, flanges, names,
                   eps: float, bv=None, payload_damping: bool = False,
                   base_velocity: float = 0.0) -> BandBlock:
    """Add the shells, flange rings and clamp band of ``N`` sectors to ``M, C, K, b``.

    Parameters
    ----------
    p : the joint (for the line loads' convention)
    e : its :class:`~clampband.model.paper.Eq22Coefficients`
    M, C, K : ``(n, n)`` arrays of the structures, added to in place
    b : ``(n,)`` the base sine's column, added to in place
    attach : ``(N, n)``: ``a_i``, sector ``i``'s shell stretch over the DOFs
    offsets : ``(N,)``: ``h_i``, the base sine's share of that stretch
    flanges : the ``N`` indices of the sectors' flange DOFs ``z_r``
    names : the system's DOF names (the joints act on ``names[flanges[i]]``)
    eps : the friction law's smoothing velocity (m/s) of the elements
    bv : ``(n,)`` the base velocity's column, added to in place with ``payload_damping``
    payload_damping : also the paper's payload damping on each sector's attachment: ``c``
        (Eq. (21)) and, for the modal model, the couplings ``c_pr``, ``c_rp`` and the
        base velocity's ``c_base``, ``c_base_r`` (times ``base_velocity``); a payload
        given as a structure has its own damping instead
    base_velocity : the base velocity's share of the attachment (1 under an axial input)
    """
    attach = np.atleast_2d(np.asarray(attach, float))
    N = attach.shape[0]
    n = M.shape[0]
    w = e.r0 / 2.0  # the payload rows' weight: symmetric matrices
    rows, base_rows, opening = np.zeros((N, n)), np.zeros(N), np.zeros((N, n))
    for i in range(N):
        a = attach[i]
        h = float(offsets[i])
        r = int(flanges[i])
        er = np.zeros(n)
        er[r] = 1.0
        K += (w * e.k_s / 2.0 * np.outer(a, a) - w * e.k_s * (np.outer(a, er) + np.outer(er, a))
              + (e.k_r + e.k_s * e.r0) * np.outer(er, er)) / N
        M[r, r] += e.m_r / N
        C[r, r] += e.c_r_open / N
        if payload_damping:
            C += (w * e.c * np.outer(a, a) + w * e.c_pr * np.outer(a, er)
                  + e.c_rp * np.outer(er, a)) / N
            bv += base_velocity * (w * e.c_base * a + e.c_base_r * er) / N
        b += -h * (w * e.k_s / 2.0 * a - w * e.k_s * er) / N
        # the shells' tension per unit length of Eq. (22) (2 pi Rbar), given per unit
        # length of 2 pi R0 (the static levels' convention: the same total force)
        rows[i] = static_line_load(p, e.k_s / 2.0 * a - e.k_s * er)
        base_rows[i] = static_line_load(p, e.k_s / 2.0 * h)
        opening[i, r] = 2.0
    joints = tuple(
        ClampBandJoint(dof=names[int(r)], k_p=e.k_p / N,
                       damping_closed=(e.c_r_closed - e.c_r_open) / N, lever=e.lever,
                       half_ps=e.half_ps / N, alpha_rad=e.alpha_rad, mu=e.mu, eps=eps,
                       preload_moment=e.preload_moment / N,
                       name="clamp band" if N == 1 else f"clamp band sector {i + 1}")
        for i, r in enumerate(flanges))
    return BandBlock(joints=joints, line_load_rows=rows, line_load_base=base_rows,
                     opening_rows=opening)
