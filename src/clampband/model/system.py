"""A mechanical system: one linear structure and its joint elements.

With the DOFs ``q`` (n of them) of the structure and m clamp band elements,
element ``e`` acting on DOF ``d_e``:

    M q'' + C q' + K q = b z_H + b_v z_H' + b_a z_H'' + f0 + sum_e e_{d_e} f_e(q_{d_e}, q'_{d_e})

Inside a combined joint state (one state per element, none sticking) every
``f_e`` is affine, so the system is linear: :meth:`MechanicalSystem.linear_state`
gives its matrices. A sticking element freezes its DOF (``q'_{d_e} = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .joint import CLOSED, ClampBandJoint
from .structure import LinearStructure


@dataclass(frozen=True, eq=False)  # arrays inside: identity, not ==
class MechanicalSystem:
    """A linear structure with clamp band joint elements on some of its DOFs.

    Parameters
    ----------
    structure : LinearStructure
    joints : the elements, each on its own DOF (``joint.dof``)
    name : a label for messages
    """

    structure: LinearStructure
    joints: tuple[ClampBandJoint, ...]
    name: str = "system"
    joint_dofs: tuple[int, ...] = field(default=(), init=False)

    def __post_init__(self):
        if not isinstance(self.structure, LinearStructure):
            raise InputError(f"{self.name} structure: expected a LinearStructure, got "
                             f"{type(self.structure).__name__}")
        joints = tuple(self.joints)
        if not joints or not all(isinstance(j, ClampBandJoint) for j in joints):
            raise InputError(f"{self.name} joints: expected one or more ClampBandJoint")
        dofs = tuple(self.structure.dof(j.dof) for j in joints)
        if len(set(dofs)) != len(dofs):
            raise InputError(f"{self.name} joints: two elements act on the same DOF "
                             f"({', '.join(j.dof for j in joints)}); allowed: one per DOF")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "joint_dofs", dofs)

    @property
    def n_dofs(self) -> int:
        return self.structure.n_dofs

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def dof_names(self) -> tuple[str, ...]:
        return self.structure.dof_names

    def linear_state(self, states) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K, f0)`` of the system with element ``e`` in ``states[e]`` (none stick).

        ``f0`` is the constant load: the structure's plus each element's affine part.
        """
        states = tuple(int(s) for s in states)
        if len(states) != self.n_joints or any(s not in (0, 1, 2) for s in states):
            raise InputError(f"states = {states}: expected {self.n_joints} codes in 0, 1, 2 "
                             "(closed, open-opening, open-closing)")
        s = self.structure
        C, K, f0 = s.C.copy(), s.K.copy(), s.constant_force.copy()
        for j, d, st in zip(self.joints, self.joint_dofs, states):
            k, c, f = j.affine_force(st)
            K[d, d] += k
            C[d, d] += c
            f0[d] += f
        return s.M.copy(), C, K, f0

    def all_closed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K, f0)`` with every element closed (the joint's linear limit)."""
        return self.linear_state((CLOSED,) * self.n_joints)

    def rest_state(self) -> np.ndarray:
        """Static equilibrium with ``z_H = 0`` and frictionless wedges (as after preloading).

        Without friction the wedge force is ``(p_s/2) cot(alpha)`` open or closed, so
        each element is closed exactly where its DOF is ``<= 0``: the combination is
        found by fixed-point iteration from all open (at most m + 1 solves for the
        monotone contact of a stiffening joint). Returns ``(q, q')`` with ``q' = 0``.
        """
        s = self.structure
        closed = np.zeros(self.n_joints, bool)
        for _ in range(self.n_joints + 2):
            K, f0 = s.K.copy(), s.constant_force.copy()
            for e, (j, d) in enumerate(zip(self.joints, self.joint_dofs)):
                f0[d] += -j.lever * j.wedge_force(0.0) + j.preload_moment
                if closed[e]:
                    K[d, d] += j.k_p
            q = np.linalg.solve(K, f0)
            now = np.array([q[d] <= 0.0 for d in self.joint_dofs])
            if np.array_equal(now, closed):
                return np.concatenate([q, np.zeros(self.n_dofs)])
            closed = now
        raise InputError(f"{self.name}: no consistent contact state at rest (the joints' "
                         "contact alternates); check the structure's stiffness")

    def accelerations(self, x, zh, zhd, zhdd=0.0, dofs=None) -> np.ndarray:
        """``q''`` (n_samples, n) from the equations of motion at states ``x``
        (n_samples, 2 n: ``q`` then ``q'``) under the base motion ``zh``, ``zhd``, ``zhdd``
        (arrays of n_samples or numbers), the elements' forces by :meth:`ClampBandJoint.force`.

        ``dofs``: only these DOFs' accelerations (n_samples, len(dofs)); an element whose
        force does not reach them through ``M^-1`` is not evaluated (the payload of
        Eq. (22): its row holds no joint force).
        """
        n = self.n_dofs
        x = np.atleast_2d(np.asarray(x, float))
        ns = x.shape[0]
        A, a_b, a_v, a_a, a_0, reach = self._acceleration_rows(
            tuple(range(n)) if dofs is None else tuple(int(d) for d in dofs))
        out = a_0 - x[:, :2 * n] @ A.T
        for values, row in ((zh, a_b), (zhd, a_v), (zhdd, a_a)):
            if row is not None:
                out += np.multiply.outer(np.broadcast_to(np.asarray(values, float), (ns,)), row)
        for e, d, col in reach:
            out += np.multiply.outer(e.force(x[:, d], x[:, n + d]), col)
        return out

    def _acceleration_rows(self, dofs: tuple[int, ...]):
        """``M^-1`` applied to each term of the equations of motion, for the rows ``dofs``:
        ``(M^-1 [K C], M^-1 b, M^-1 b_v, M^-1 b_a, M^-1 f0, elements that reach them)``;
        once per system and selection (frozen: kept in the instance's dict)."""
        cache = self.__dict__.setdefault("_acceleration_rows_cache", {})
        if dofs not in cache:
            s = self.structure
            Minv = np.linalg.inv(s.M)[list(dofs)]

            def term(v):
                r = Minv @ v
                return None if not np.any(r) else r

            reach = tuple((e, d, Minv[:, d].copy()) for e, d in zip(self.joints, self.joint_dofs)
                          if np.any(Minv[:, d] != 0.0))
            cache[dofs] = (np.hstack([Minv @ s.K, Minv @ s.C]), term(s.base),
                           term(s.base_velocity), term(s.base_acceleration),
                           Minv @ s.constant_force, reach)
        return cache[dofs]

    def kernel_data(self) -> dict:
        """Arrays for the compiled kernels: ``M, C, K, b, bv, ba, f0`` and the elements'
        DOFs ``jd`` and parameter rows ``jp`` (see :mod:`clampband.model.joint`)."""
        s = self.structure
        c = np.ascontiguousarray
        return dict(M=c(s.M), C=c(s.C), K=c(s.K), b=c(s.base), bv=c(s.base_velocity),
                    ba=c(s.base_acceleration),
                    f0=c(s.constant_force),
                    jd=np.array(self.joint_dofs, np.int64),
                    jp=c(np.array([j.kernel_row() for j in self.joints])))

