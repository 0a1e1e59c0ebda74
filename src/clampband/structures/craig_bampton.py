"""Craig-Bampton reduction: the boundary DOFs kept, the interior in fixed-interface modes.

With the boundary ``b`` (the interface and base DOFs) and the interior ``i``,
the constraint modes ``Psi = -K_ii^-1 K_ib`` and the first ``k`` fixed-interface
modes ``Phi`` (``K_ii Phi = M_ii Phi diag(w^2)``, mass-normalised, from
``scipy.sparse.linalg.eigsh`` in shift-invert about 0 for large interiors),

    q = T (q_b, eta),   T = [[I, 0], [Psi, Phi]],   M_cb = T^T M T,   K_cb = T^T K T.

Truncation check: the fixed-interface modes' effective masses along the rigid
axial translation, ``L_j^2`` with ``L = Phi^T M_i: T_c r`` (``T_c`` the constraint
modes, ``r`` the rigid translation of the boundary); their sum over all interior
modes is ``v^T M_ii^-1 v`` with ``v = M_i: T_c r`` (one solve), so the fraction
captured by the ``k`` kept modes is known without computing the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .model import StructureModel


@dataclass(frozen=True)
class Reduction:
    """A Craig-Bampton reduction and its truncation check."""

    structure: StructureModel  # the reduced structure: boundary DOFs, then modal coordinates
    modes_kept: int
    mode_frequencies_hz: np.ndarray  # of the kept fixed-interface modes
    effective_mass_kg: np.ndarray  # of each kept mode, along the rigid axial translation
    interior_effective_mass_kg: float  # of all interior modes together
    transformation: np.ndarray  # T (n_full x n_reduced)

    @property
    def effective_mass_fraction(self) -> float:
        tot = self.interior_effective_mass_kg
        return float(self.effective_mass_kg.sum() / tot) if tot > 0 else 1.0

    def summary(self) -> dict:
        return {"modes_kept": self.modes_kept,
                "mode_frequencies_hz": self.mode_frequencies_hz.tolist(),
                "effective_mass_kg": self.effective_mass_kg.tolist(),
                "interior_effective_mass_kg": self.interior_effective_mass_kg,
                "effective_mass_fraction": self.effective_mass_fraction,
                "reduced_dofs": self.structure.n_dofs}


def _sym(a):
    """The symmetric part (round-off of ``T^T A T``), None for None."""
    return None if a is None else 0.5 * (a + a.T)


def companions(s: StructureModel) -> tuple[int, ...]:
    """The other DOFs of the interface's and base's nodes, kept as boundary DOFs too.

    A planar beam's interface node ``n0.u`` brings ``n0.v`` and ``n0.rot`` (the joint
    under bending couples its rotation); a Nastran grid's ``1.T3`` brings the grid's other
    components ``1.T1`` ... ``1.R3``, as a Nastran Craig-Bampton boundary set does. Held in
    the fixed-interface modes; free DOFs of the reduced model, under their own names.
    """
    import re

    index = {nm: j for j, nm in enumerate(s.dof_names)}
    taken = set(s.interface + s.base)
    out = []
    for j in s.interface + s.base:
        nm = s.dof_names[j]
        if nm.endswith(".u"):
            cands = [nm[:-2] + ".v", nm[:-2] + ".rot"]
        elif re.fullmatch(r".+\.[TR][1-3]", nm):
            cands = [nm[:-3] + "." + c for c in ("T1", "T2", "T3", "R1", "R2", "R3")]
        else:
            cands = []
        for c in cands:
            if c in index and index[c] not in taken:
                taken.add(index[c])
                out.append(index[c])
    return tuple(out)


def craig_bampton(s: StructureModel, modes: int) -> Reduction:
    """Reduce ``s`` to its boundary DOFs and ``modes`` fixed-interface modes.

    The boundary: the interface, the base and their nodes' other DOFs
    (:func:`companions`).
    """
    from ..model.structure import scaled_eigh

    extra = companions(s)
    b = np.array(s.interface + s.base + extra, int)
    i = np.setdiff1d(np.arange(s.n_dofs), b)
    if isinstance(modes, bool) or not isinstance(modes, int | np.integer) \
            or not 0 <= modes <= i.size:
        raise InputError(f"modes = {modes!r}; allowed: an integer in 0..{i.size} (the "
                         f"interior DOFs of {s.name})")
    M, K = s.M, s.K
    Kii, Kib = K[np.ix_(i, i)], K[np.ix_(i, b)]
    Mii = M[np.ix_(i, i)]
    # NumPy's LAPACK calls release the GIL (SciPy's hold it): a Ctrl-C is answered while
    # a large structure is reduced (the command runs this in a worker thread)
    scale = max(float(np.abs(Kii).max()), 1e-300)
    try:
        Lk = np.linalg.cholesky(Kii / scale)
    except np.linalg.LinAlgError:
        raise InputError(f"{s.name}: the interior is not held by the interface and base DOFs "
                         "(K_ii is singular): a mechanism the joint does not restrain") from None
    Psi = -np.linalg.solve(Lk.T, np.linalg.solve(Lk, Kib / scale))
    if modes == 0:
        lam, Phi = np.zeros(0), np.zeros((i.size, 0))
    else:
        lam, Phi = scaled_eigh(Kii, Mii, modes=modes)
    nb, k = b.size, Phi.shape[1]
    T = np.zeros((s.n_dofs, nb + k))
    T[b, np.arange(nb)] = 1.0
    T[np.ix_(i, np.arange(nb))] = Psi
    T[np.ix_(i, nb + np.arange(k))] = Phi
    Mr, Kr = T.T @ M @ T, T.T @ K @ T
    Cr = None if s.C is None else T.T @ s.C @ T
    # effective masses along the rigid axial translation of the boundary
    Tc = T[:, :nb]
    r = s.rigid_axial()[b]
    v = M[i, :] @ (Tc @ r)
    L = Phi.T @ v
    total = float(v @ np.linalg.solve(Mii, v)) if i.size else 0.0
    names = tuple(s.dof_names[j] for j in b) + tuple(f"cb_mode{j + 1}" for j in range(k))
    R = T if s.recovery is None else s.recovery @ T
    reduced = StructureModel(M=_sym(Mr), K=_sym(Kr), C=_sym(Cr), modal_damping=s.modal_damping,
                             recovery=R, recovery_names=s.physical_names(),
                             interface=tuple(range(len(s.interface))),
                             base=tuple(range(len(s.interface),
                                              len(s.interface) + len(s.base))),
                             dof_names=names,
                             axial=tuple(c for c, j in enumerate(b) if j in s.axial)
                             if s.axial else (),
                             name=f"{s.name} (Craig-Bampton, {k} modes)")
    return Reduction(structure=reduced, modes_kept=k,
                     mode_frequencies_hz=np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi),
                     effective_mass_kg=L ** 2, interior_effective_mass_kg=total,
                     transformation=T)
