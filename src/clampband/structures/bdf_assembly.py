"""Stiffness and mass of a small Nastran model, assembled from its cards.

The cards come as a :class:`Deck` of plain numbers (read by
:mod:`clampband.structures.nastran`); this module knows nothing of pyNastran. Six
DOFs per grid in the basic coordinate system (``T1 T2 T3 R1 R2 R3``). Elements:

* ``CBAR`` (``PBAR``): a two-node beam, axial ``EA/L``, torsion ``GJ/L``, bending in
  plane 1 (``I1``, local x-y) and plane 2 (``I2``, local x-z) with the shear
  flexibility ``12 E I / (K G A L^2)`` when ``K1``/``K2`` are given (Timoshenko),
  none when blank, as in Nastran; local y in the plane of the bar and its
  orientation vector;
* ``CROD`` (``PROD``), ``CONROD``: axial ``EA/L`` and torsion ``GJ/L``;
* ``CELAS1`` (``PELAS``), ``CELAS2``: a spring between two DOFs or to ground;
* ``CONM2``: a mass with its offset and inertia about its centre of gravity;
* ``RBE2``: rigid links, eliminated (the dependent DOFs follow the independent grid);
* ``SPC``/``SPC1`` and the grids' ``PS``: removed.

Structural mass (``rho A + NSM`` per length, scaled by ``PARAM,WTMASS`` as all mass
is) is lumped, half at each end's translations (Nastran's default), or coupled
(``PARAM,COUPMASS`` > 0): the consistent mass of axial and bending motion, without
the torsional inertia. DOFs with neither stiffness nor mass are dropped (Nastran's
AUTOSPC); DOFs with stiffness and no mass (a lumped-mass beam's rotations) are
condensed statically, which is exact for massless DOFs, and kept recoverable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

COMPONENTS = ("T1", "T2", "T3", "R1", "R2", "R3")


@dataclass
class Deck:
    """A Nastran model's cards as plain numbers (SI units assumed; ``name`` for messages).

    ``grids``: id -> position in basic (m); ``bars``: (eid, ga, gb, v, E, G, A, I1, I2, J,
    K1, K2, mass per length); ``rods``: (eid, ga, gb, E, G, A, J, mass per length);
    ``springs``: (eid, g1, c1, g2, c2, k) with ``g2 = 0`` for ground; ``masses``: (eid,
    grid, m, offset (3,), inertia (3, 3) about the CG); ``rbe2``: (eid, gn, components,
    dependent grids); ``spc``: (grid, components); ``wtmass``; ``coupled_mass``.
    """

    name: str
    grids: dict = field(default_factory=dict)
    bars: list = field(default_factory=list)
    rods: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    masses: list = field(default_factory=list)
    rbe2: list = field(default_factory=list)
    spc: list = field(default_factory=list)
    wtmass: float = 1.0
    coupled_mass: bool = False


@dataclass(frozen=True, eq=False)
class Assembled:
    """The assembled model: ``K``, ``M`` over the kept DOFs ``names`` (``<grid>.T3`` ...),
    and ``recovery`` (rows over the kept DOFs) for every DOF of the model's grids that is
    not constrained (``recovery_names``)."""

    K: np.ndarray
    M: np.ndarray
    names: tuple[str, ...]
    recovery: np.ndarray
    recovery_names: tuple[str, ...]


def dof_name(grid: int, component: int) -> str:
    """``101.T3`` for grid 101, component 3 (1-3 translations, 4-6 rotations)."""
    return f"{grid}.{COMPONENTS[component - 1]}"


def _skew(r) -> np.ndarray:
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _frame(name: str, eid: int, xa, xb, v=None) -> tuple[float, np.ndarray]:
    """Length and rows (local x, y, z) of a line element; y in the plane of x and ``v``."""
    d = np.asarray(xb, float) - np.asarray(xa, float)
    L = float(np.linalg.norm(d))
    if not L > 0.0:
        raise InputError(f"{name}: element {eid}: zero length (coincident grids)")
    ex = d / L
    if v is None:  # rods: any perpendicular pair (their matrices do not depend on it)
        v = np.eye(3)[int(np.argmin(np.abs(ex)))]
    vy = np.asarray(v, float) - np.dot(v, ex) * ex
    if not np.linalg.norm(vy) > 1e-9 * max(1.0, float(np.linalg.norm(v))):
        raise InputError(f"{name}: CBAR {eid}: orientation vector parallel to the bar")
    ey = vy / np.linalg.norm(vy)
    return L, np.vstack([ex, ey, np.cross(ex, ey)])


def _bending(EI: float, L: float, phi: float, sign: float) -> np.ndarray:
    """Timoshenko bending stiffness on (w1, rot1, w2, rot2); ``sign`` -1 for plane 2."""
    s = sign * L
    k = np.array([[12.0, 6 * s, -12.0, 6 * s],
                  [6 * s, (4 + phi) * L * L, -6 * s, (2 - phi) * L * L],
                  [-12.0, -6 * s, 12.0, -6 * s],
                  [6 * s, (2 - phi) * L * L, -6 * s, (4 + phi) * L * L]])
    return EI / ((1.0 + phi) * L ** 3) * k


def _bending_mass(m: float, L: float, sign: float) -> np.ndarray:
    """Consistent (Euler-Bernoulli) mass on (w1, rot1, w2, rot2) for total mass ``m``."""
    s = sign * L
    return m / 420.0 * np.array([[156.0, 22 * s, 54.0, -13 * s],
                                 [22 * s, 4 * L * L, 13 * s, -3 * L * L],
                                 [54.0, 13 * s, 156.0, -22 * s],
                                 [-13 * s, -3 * L * L, -22 * s, 4 * L * L]])


def bar_matrices(L: float, E: float, G: float, A: float, I1: float, I2: float, J: float,
                 K1, K2, mass: float, coupled: bool) -> tuple[np.ndarray, np.ndarray]:
    """Local 12 x 12 stiffness and mass of a CBAR (DOFs u, v, w, rx, ry, rz at A then B)."""
    k, m = np.zeros((12, 12)), np.zeros((12, 12))
    ax = np.array([[1.0, -1.0], [-1.0, 1.0]])
    for i, kk in ((0, E * A / L), (3, G * J / L)):
        k[np.ix_([i, i + 6], [i, i + 6])] += kk * ax

    def phi(I, Kf):
        return 0.0 if Kf is None or G <= 0.0 or A <= 0.0 else 12 * E * I / (Kf * G * A * L * L)

    # plane 1: v and rz; plane 2: w and ry (the rotation's sign flips)
    for (w, r, I, Kf, sg) in ((1, 5, I1, K1, 1.0), (2, 4, I2, K2, -1.0)):
        idx = [w, r, w + 6, r + 6]
        k[np.ix_(idx, idx)] += _bending(E * I, L, phi(I, Kf), sg)
        if coupled:
            m[np.ix_(idx, idx)] += _bending_mass(mass * L, L, sg)
    if coupled:
        m[np.ix_([0, 6], [0, 6])] += mass * L / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    else:
        for i in (0, 1, 2, 6, 7, 8):
            m[i, i] = 0.5 * mass * L
    return k, m


def _rod_matrices(L, E, G, A, J, mass, coupled) -> tuple[np.ndarray, np.ndarray]:
    """Local 12 x 12 stiffness and mass of a CROD/CONROD."""
    k, m = np.zeros((12, 12)), np.zeros((12, 12))
    ax = np.array([[1.0, -1.0], [-1.0, 1.0]])
    k[np.ix_([0, 6], [0, 6])] += E * A / L * ax
    k[np.ix_([3, 9], [3, 9])] += G * J / L * ax
    for i in range(3):
        if coupled:
            m[np.ix_([i, i + 6], [i, i + 6])] += mass * L / 6.0 * np.array([[2.0, 1.0],
                                                                          [1.0, 2.0]])
        else:
            m[i, i] = m[i + 6, i + 6] = 0.5 * mass * L
    return k, m


def assemble(deck: Deck, keep=()) -> Assembled:
    """``K`` and ``M`` of ``deck`` over its free DOFs; ``keep``: DOF names that must stay
    (the interface and base), checked to be free, independent and carrying mass or stiffness.
    """
    name = deck.name
    gid = sorted(deck.grids)
    if not gid:
        raise InputError(f"{name}: no GRID cards")
    pos = {g: i for i, g in enumerate(gid)}
    n = 6 * len(gid)
    K, M = np.zeros((n, n)), np.zeros((n, n))

    def dofs(g, eid):
        if g not in pos:
            raise InputError(f"{name}: element {eid} refers to grid {g}, which is not defined")
        return np.arange(6 * pos[g], 6 * pos[g] + 6)

    def add_line(eid, ga, gb, kl, ml, lam):
        T = np.kron(np.eye(4), lam)
        idx = np.concatenate([dofs(ga, eid), dofs(gb, eid)])
        K[np.ix_(idx, idx)] += T.T @ kl @ T
        M[np.ix_(idx, idx)] += deck.wtmass * (T.T @ ml @ T)

    for (eid, ga, gb, v, E, G, A, I1, I2, J, K1, K2, mpl) in deck.bars:
        dofs(ga, eid), dofs(gb, eid)
        L, lam = _frame(name, eid, deck.grids[ga], deck.grids[gb], v)
        kl, ml = bar_matrices(L, E, G, A, I1, I2, J, K1, K2, mpl, deck.coupled_mass)
        add_line(eid, ga, gb, kl, ml, lam)
    for (eid, ga, gb, E, G, A, J, mpl) in deck.rods:
        dofs(ga, eid), dofs(gb, eid)
        L, lam = _frame(name, eid, deck.grids[ga], deck.grids[gb])
        kl, ml = _rod_matrices(L, E, G, A, J, mpl, deck.coupled_mass)
        add_line(eid, ga, gb, kl, ml, lam)
    for (eid, g1, c1, g2, c2, k) in deck.springs:
        i = dofs(g1, eid)[c1 - 1]
        K[i, i] += k
        if g2:
            j = dofs(g2, eid)[c2 - 1]
            K[j, j] += k
            K[i, j] -= k
            K[j, i] -= k
    for (eid, g, m, r, inertia) in deck.masses:
        idx = dofs(g, eid)
        T = np.eye(6)
        T[:3, 3:] = -_skew(r)  # the CG moves with u + rot x r
        Mc = np.zeros((6, 6))
        Mc[:3, :3] = m * np.eye(3)
        Mc[3:, 3:] = inertia
        M[np.ix_(idx, idx)] += deck.wtmass * (T.T @ Mc @ T)

    all_names = [dof_name(g, c) for g in gid for c in range(1, 7)]
    index = {s: i for i, s in enumerate(all_names)}
    # RBE2: dependent DOFs = rigid motion of the independent grid (no chains)
    Tf = np.eye(n)
    dependent: dict[int, int] = {}
    independent = set()
    for (eid, gn, comps, gms) in deck.rbe2:
        ind = dofs(gn, eid)
        independent.update(int(i) for i in ind)
        for gm in gms:
            dep = dofs(gm, eid)
            R = np.eye(6)
            R[:3, 3:] = -_skew(np.asarray(deck.grids[gm]) - np.asarray(deck.grids[gn]))
            for c in comps:
                j = int(dep[c - 1])
                if j in dependent:
                    raise InputError(f"{name}: RBE2 {eid}: {all_names[j]} is already "
                                     f"dependent (RBE2 {dependent[j]})")
                dependent[j] = eid
                Tf[j, :] = 0.0
                Tf[j, ind] = R[c - 1]
    if set(dependent) & independent:
        j = sorted(set(dependent) & independent)[0]
        raise InputError(f"{name}: {all_names[j]} is dependent in one RBE2 and independent in "
                         "another (chained RBE2s are not supported)")
    constrained = set()
    for (g, comps) in deck.spc:
        if g not in pos:
            raise InputError(f"{name}: SPC on grid {g}, which is not defined")
        for c in comps:
            j = 6 * pos[g] + c - 1
            if j in dependent:
                raise InputError(f"{name}: {all_names[j]} is both constrained and RBE2-"
                                 "dependent")
            constrained.add(j)
    for s in keep:
        if s not in index:
            raise InputError(f"{name}: interface/base DOF {s}: no such grid or component")
        j = index[s]
        if j in dependent:
            raise InputError(f"{name}: interface/base DOF {s} is dependent on RBE2 "
                             f"{dependent[j]}; name its independent grid's DOF")
        if j in constrained:
            raise InputError(f"{name}: interface/base DOF {s} is constrained (SPC or PS)")
    free = [j for j in range(n) if j not in dependent and j not in constrained]
    T = Tf[:, free]
    Kt, Mt = T.T @ K @ T, T.T @ M @ T
    names = [all_names[j] for j in free]
    keep_idx = {names.index(s) for s in keep}
    # AUTOSPC: DOFs with neither stiffness nor mass
    scale_k = max(float(np.abs(Kt).max()), 1e-300)
    scale_m = max(float(np.abs(Mt).max()), 1e-300)
    active = [i for i in range(len(free)) if np.abs(Kt[i]).max() > 1e-13 * scale_k
              or np.abs(Mt[i]).max() > 1e-13 * scale_m]
    for i in keep_idx:
        if i not in active:
            raise InputError(f"{name}: interface/base DOF {names[i]} has neither stiffness "
                             "nor mass")
    massless = [i for i in active if np.abs(Mt[i]).max() <= 1e-13 * scale_m]
    for i in keep_idx:
        if i in massless:
            raise InputError(f"{name}: interface/base DOF {names[i]} carries no mass (a "
                             "lumped-mass model has none on rotations); add a CONM2 there")
    kept = [i for i in active if i not in massless]
    # static condensation of the massless DOFs (exact: no inertia acts on them)
    G = np.zeros((len(massless), len(kept)))
    if massless:
        Kss = Kt[np.ix_(massless, massless)]
        w = np.linalg.eigvalsh(Kss)
        if not w.min() > 1e-10 * max(float(w.max()), 1e-300):
            raise InputError(f"{name}: massless DOFs form a mechanism (their stiffness is "
                             "singular); add mass, constraints or stiffness to them")
        G = -np.linalg.solve(Kss, Kt[np.ix_(massless, kept)])
    P = np.zeros((len(active), len(kept)))  # active DOFs over the kept ones
    pos_a = {i: a for a, i in enumerate(active)}
    for c, i in enumerate(kept):
        P[pos_a[i], c] = 1.0
    for r, i in enumerate(massless):
        P[pos_a[i]] = G[r]
    Ta = np.zeros((len(free), len(kept)))
    Ta[active] = P
    Kr = Ta.T @ Kt @ Ta
    Mr = Ta.T @ Mt @ Ta
    if not kept:
        raise InputError(f"{name}: no DOF carries mass")
    rec = T @ Ta  # every grid DOF over the kept ones
    rows = [j for j in range(n) if j not in constrained]
    return Assembled(K=0.5 * (Kr + Kr.T), M=0.5 * (Mr + Mr.T),
                     names=tuple(names[i] for i in kept), recovery=rec[rows],
                     recovery_names=tuple(all_names[j] for j in rows))
