"""Harmonic balance of an assembled system by alternating frequency-time (AFT), with stability.

The system is any :class:`~clampband.model.system.MechanicalSystem` (n DOFs
``q``, m clamp band elements, each on one DOF), under the base motion
``z_H = Z_H sin(2 pi f t)`` of a :class:`~clampband.model.excitation.HarmonicBase`:

    M q'' + C q' + K q = b z_H + b_v z_H' + b_a z_H'' + f0 + sum_e e_{d_e} f_e(q_{d_e}, q'_{d_e})

Eq. (22) is the assembly of :func:`clampband.model.paper.paper_system` (a
:class:`~clampband.dynamics.DynamicSystem` is solved through its
:attr:`~clampband.dynamics.DynamicSystem.assembly`). The periodic response of
period ``k T`` (``T = 1/f``; ``k = 2, 3`` for the 1/2 and 1/3 subharmonics) is
a truncated Fourier series in the base frequency ``w_b = 2 pi f / k``,

    q_i(t) = c0 + sum_{j=1..H} a_j cos(j w_b t) + b_j sin(j w_b t),

balanced harmonic by harmonic; the unknowns are ordered DOF by DOF, ``(n, 2H+1)``.
The structure (with the elements open) is linear and balanced exactly; each
element's state-dependent force ``g(u, u')`` (contact stiffness ``k_p`` of
Eq. (15), the contact-state damping of Eq. (21), the wedge force ``f_v`` of
Eq. (18) with the arc-tangent friction of Sec. 3.3) is evaluated at ``N`` time
samples by a compiled kernel (:mod:`clampband.solvers._hbm_kernels`) and brought
back by the FFT. The Jacobian comes the same way, analytically: ``dG/dQ = F
diag(dg/du) E + F diag(dg/du') E'`` (``E``, ``E'``: synthesis of ``u`` and
``u'``, ``F``: FFT analysis), one ``(2H+1)^2`` block per element; no finite
differences. Uncondensed, the residual, its Jacobian and ``dR/df`` are one compiled
call (:func:`~clampband.solvers._hbm_kernels.hbm_residual_kernel`): each block is
built from the Fourier sums of the slopes up to ``2H`` (the product identities of
cos/sin at the samples, exact), not as an ``nh x N x nh`` product. The continuation's
corrector solves its bordered Newton systems with the linear DOFs eliminated harmonic
by harmonic (:func:`~clampband.solvers._hbm_kernels.structured_bordered_solve`).

Condensation (``condense=True``): Newton's unknowns are the harmonics of the m
joint DOFs only. The linear DOFs ``L`` are eliminated harmonic by harmonic with
the complex dynamic stiffness ``Z_j = K - (j w_b)^2 M + i j w_b C``: ``X_L =
Z_LL^-1 (F_L - Z_LJ X_J)`` and the joint rows see ``S_j = Z_JJ - Z_JL Z_LL^-1
Z_LJ`` (``Z_LL`` inverted once per frequency, for all harmonics at once).
Stability is then computed on the full system rebuilt from the condensed
solution.

Weighting: unknowns are in metres (continuation scales them by ``Z_H``); row
``i`` is divided by ``s_i Z_H`` with ``s_i`` the diagonal of the structure's
stiffness (the elements open), so that Newton's residual is of order one on
stiff flange DOFs and on the payload alike (the flange states are some 10^4
times stiffer than the payload: open flange mode ~6 kHz, closed ~50 kHz,
against the 20-600 Hz payload dynamics). Why not the joint-closed diagonal:
it weights a flange row by ``k_p``, 75 times its open stiffness, and measured
on the period-2 branch of Eq. (22) (190-320 Hz) the continuation then takes
280 steps instead of 121. For a DynamicSystem the weights of Eq. (22) are those used before
the assembly (``k_s Z_H`` on the payload row, ``k_s r0 Z_H`` on the flange row,
i.e. ``s = (k_s r0/2, k_s r0)`` on the assembly's symmetric rows), so that its
tolerances and continuation steps mean what they meant.

Stability (option ``stability``): ``monodromy``, the exact solution followed over one
response period from the orbit's phase-0 state, whose monodromy matrix gives the
multipliers (:mod:`clampband.solvers.hbm_stability`; where the exact solver's law is
the balance's: the sign law, or ``mu = 0``), or ``hill``; ``auto`` (default) takes the
first where it applies. Measured on Eq. (22), H = 10: Hill's eigenproblem (LAPACK
``dgeev`` on the ``2 n (2H+1)``-square companion matrix, ~3-4 ms) was 80 % of a
continuation point's time; the exact map costs some 60 us.

Hill's method: the Floquet exponents ``lambda`` solve the
quadratic eigenproblem ``(J + lambda D1 + lambda^2 D2) u = 0`` with ``J``
the HBM Jacobian, ``D1 = 2 M (d/dt) + C_eff`` and ``D2 = M`` in the Fourier
basis; of its ``2 n (2H+1)`` eigenvalues, the ``2 n`` whose eigenvectors are most
concentrated on the low harmonics are kept (the usual filtering of the
spurious, truncation-born exponents; copies ``lambda + i m w_b`` give the
same multiplier ``exp(lambda k T)``). For a large structure (``hill_modes``) the
eigenproblem is that of a Craig-Bampton reduction (:func:`craig_bampton`: the joint
DOFs, the static constraint modes and the lowest fixed-interface modes), whose
Jacobian is exact because the elements act on the joint DOFs alone; the exponents
are filtered on their eigenvectors mapped back to the physical DOFs. Measured on a
50-DOF chain (benchmarks/hbm_assembled.py): Hill on every DOF ~12 s a point, on 4
modes ~40 ms, the largest multiplier within 1e-5.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .. import validation as V
from ..contact import ATAN, SIGN
from ..dynamics import I_KS, I_R0, DynamicSystem
from ._hbm_kernels import (
    _fourier_pairs,
    _product_matrix,
    element_force_kernel,
    hbm_residual_kernel,
    orbit_summary_kernel,
)
from .base import check_stability
from .blas import OneBlasThread
from .exact import KernelError
from .hbm_stability import ExactMonodromy, exact_law

#: HBM and shooting solve many small dense systems (n ~ 20..400), for which OpenBLAS
#: threads cost more than they give: the continuation runs on one (see :mod:`.blas`)
single_thread_blas = OneBlasThread


#: default harmonics of the excitation frequency f (see docs/continuation.md, convergence study)
DEFAULT_HARMONICS = 10
MAX_HARMONICS = 400
MAX_SUBHARMONIC = 6


def check_hbm_arguments(H, k=1, n_time=None):
    """Check harmonics ``H``, period multiple ``k`` and samples ``N`` (one-line errors).

    Python or NumPy integers are accepted; booleans, floats, strings and values out
    of range raise :class:`~clampband.errors.InputError`.
    """
    def whole(v):
        return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)

    if not whole(H) or not (1 <= H <= MAX_HARMONICS):
        raise V.InputError(f"harmonics H = {H!r}: must be an integer in 1..{MAX_HARMONICS}")
    if not whole(k) or not (1 <= k <= MAX_SUBHARMONIC):
        raise V.InputError(f"period multiple k = {k!r}: must be an integer in "
                           f"1..{MAX_SUBHARMONIC}")
    if n_time is not None and (not whole(n_time) or not 4 * H <= n_time <= 2**20):
        raise V.InputError(f"time samples N = {n_time!r}: must be an integer in "
                           f"{4 * H}..{2**20} (>= 4 H)")
    return int(H), int(k), None if n_time is None else int(n_time)


def check_solve_settings(tol, max_iter):
    """Check the Newton settings of :meth:`HarmonicBalance.solve` (one-line errors)."""
    return (V.number("harmonic balance tol", tol, 0.0, 1.0),
            V.integer("harmonic balance max_iter", max_iter, 1, 10**4))


def resolve_system(system, excitation=None):
    """``(model, Z_H)``: the MechanicalSystem to balance and the base amplitude ``Z_H`` (m).

    A DynamicSystem gives its :attr:`~clampband.dynamics.DynamicSystem.assembly` and its
    ``Z_H`` (unless ``excitation`` is given); a MechanicalSystem needs ``excitation`` (a
    :class:`~clampband.model.excitation.HarmonicBase` or an amplitude in m).
    """
    from ..model.excitation import harmonic
    from ..model.system import MechanicalSystem

    if isinstance(system, DynamicSystem):
        Z_H = system.amplitude_m if excitation is None else harmonic(excitation).amplitude_m
        return system.assembly, Z_H
    if isinstance(system, MechanicalSystem):
        if excitation is None:
            raise V.InputError("excitation: a MechanicalSystem needs one (a HarmonicBase or an "
                               "amplitude Z_H in m)")
        return system, harmonic(excitation).amplitude_m
    raise V.InputError(f"system = {type(system).__name__}: expected a DynamicSystem or a "
                       "MechanicalSystem")


def row_stiffness(system, model) -> np.ndarray:
    """``s_i`` (one per DOF): the residual's row ``i`` is weighted by ``1 / (s_i Z_H)``.

    The diagonal of the structure's stiffness, the elements open (floored at ``1e-6`` of
    its largest entry, for a DOF without stiffness of its own); for a DynamicSystem the
    weights of Eq. (22) before the assembly (see the module).
    """
    if isinstance(system, DynamicSystem):
        P = system.P
        return np.array([P[I_KS] * P[I_R0] / 2.0, P[I_KS] * P[I_R0]])
    d = np.abs(np.diag(model.structure.K))
    return np.maximum(d, 1e-6 * max(float(d.max()), 1e-300))


def craig_bampton(model, modes: int):
    """``(reduced, T)``: the Craig-Bampton reduction of ``model`` onto its joint DOFs.

    ``q = T (q_J, eta)``: the joint DOFs ``q_J`` kept, the linear DOFs ``q_L = Psi q_J +
    Phi eta`` with the static constraint modes ``Psi = -K_LL^-1 K_LJ`` and the ``modes``
    lowest fixed-interface modes ``Phi`` (mass-normalised, of ``(K_LL, M_LL)``). The
    reduced system has the same joint elements on the same DOF names, first; exact in
    the static limit and for the kept modes' dynamics below the first mode left out.
    """
    from scipy.linalg import eigh

    from ..model.structure import LinearStructure
    from ..model.system import MechanicalSystem

    s = model.structure
    jd = list(model.joint_dofs)
    ld = [i for i in range(model.n_dofs) if i not in set(jd)]
    m = len(jd)
    KLL = s.K[np.ix_(ld, ld)]
    lam, Phi = eigh(KLL, s.M[np.ix_(ld, ld)])
    if not lam[0] > 1e-12 * max(abs(lam[-1]), 1e-300):
        raise V.InputError(f"hill_modes: {model.name}'s linear DOFs are not held with the "
                           "joint DOFs fixed (K_LL singular); allowed: hill_modes None")
    T = np.zeros((model.n_dofs, m + modes))
    T[jd, np.arange(m)] = 1.0
    T[np.ix_(ld, np.arange(m))] = -np.linalg.solve(KLL, s.K[np.ix_(ld, jd)])
    T[np.ix_(ld, np.arange(m, m + modes))] = Phi[:, :modes]

    def project(A):
        B = T.T @ A @ T
        return 0.5 * (B + B.T)

    names = tuple(s.dof_names[i] for i in jd) + tuple(f"mode {i + 1}" for i in range(modes))
    red = LinearStructure(M=project(s.M), C=project(s.C), K=project(s.K), base=T.T @ s.base,
                          dof_names=names, constant_force=T.T @ s.constant_force,
                          base_velocity=T.T @ s.base_velocity,
                          base_acceleration=T.T @ s.base_acceleration,
                          name=f"{s.name}, Craig-Bampton ({modes} modes)")
    return MechanicalSystem(red, model.joints, name=f"{model.name}, reduced for Hill"), T


@dataclass
class HBMSolution:
    """A converged (or failed) harmonic balance solution at one frequency."""

    frequency_hz: float
    period_multiple: int
    harmonics: int  # of the base frequency f/k
    coefficients: np.ndarray  # (n, 2H+1): one row per DOF; [c0, a1, b1, a2, b2, ...] (m)
    converged: bool
    residual: float
    iterations: int
    message: str = ""
    multipliers: np.ndarray | None = None

    @property
    def stable(self) -> bool | None:
        if self.multipliers is None:
            return None
        return bool(np.max(np.abs(self.multipliers)) < 1.0 + 1e-6)


@dataclass
class _Condensation:
    """The linear DOFs eliminated at one base frequency ``w`` (arrays per harmonic 0..H)."""

    w: float
    Zinv: np.ndarray  # (H+1, nl, nl) complex: Z_LL^-1
    P: np.ndarray  # (H+1, nl, m): Z_LL^-1 Z_LJ
    Y: np.ndarray  # (H+1, nl): Z_LL^-1 F_L
    ZJL: np.ndarray  # (H+1, m, nl)
    L: np.ndarray  # (m nh, m nh) real: the condensed linear operator S_j, harmonic by harmonic
    F: np.ndarray  # (m nh,) real: the condensed forcing F_J - Z_JL Z_LL^-1 F_L


class HarmonicBalance:
    """The AFT harmonic balance residual of an assembled system and its analytic Jacobians.

    Parameters
    ----------
    system : MechanicalSystem or DynamicSystem
        The assembly (Eq. (22): a DynamicSystem, or :func:`clampband.model.paper_system`).
    harmonics : int
        ``H``, harmonics of the base frequency ``f/k`` kept.
    period_multiple : int
        ``k``: base frequency ``f/k`` (1: period-1; 2, 3: 1/2, 1/3 subharmonic).
    n_time : int, optional
        AFT time samples ``N`` per base period (default: the power of two
        ``>= max(16 H, 256)``: the contact kink and the stick-slip corners of
        ``g`` need ``N`` well above the ``4 H`` of a smooth nonlinearity).
    mode : int
        Friction regularisation code (default the arc-tangent law; ``SIGN``: the sign law).
    excitation : HarmonicBase or float, optional
        The base displacement amplitude ``Z_H`` (m); required with a MechanicalSystem
        (a DynamicSystem: default its ``Z_H``).
    condense : bool
        Newton's unknowns are the harmonics of the joint DOFs only, the linear DOFs
        eliminated harmonic by harmonic (see the module). :meth:`solve` returns the
        coefficients of all DOFs either way.
    hill_modes : int, optional
        Hill's method on a Craig-Bampton reduction of the structure: the joint DOFs, the
        static constraint modes and the ``hill_modes`` lowest fixed-interface modes of the
        linear DOFs (``2 (m + hill_modes)`` multipliers; the modes left out, which the
        joint drives quasi-statically, give none). Default None: Hill on every DOF (its
        eigenproblem has ``2 n (2H+1)`` unknowns: ~12 s a point for n = 50, H = 10).
    stability : str
        How :meth:`multipliers` computes the Floquet multipliers: ``"hill"``
        (:meth:`hill_multipliers`), ``"monodromy"`` (the exact one-period map,
        :mod:`clampband.solvers.hbm_stability`; needs the sign law or ``mu = 0`` on every
        element, and no ``hill_modes``), or ``"auto"`` (default: ``monodromy`` where it
        applies, else ``hill``). The choice made is ``stability_method``.

    Examples
    --------
    >>> from clampband import JointParameters
    >>> from clampband.dynamics import DynamicSystem
    >>> hb = HarmonicBalance(DynamicSystem.from_params(JointParameters()), 10)
    >>> hb.n_unknowns
    42
    """

    def __init__(self, system, harmonics: int, period_multiple: int = 1,
                 n_time: int | None = None, mode: int = ATAN, *, excitation=None,
                 condense: bool = False, hill_modes: int | None = None,
                 stability: str = "auto"):
        harmonics, period_multiple, n_time = check_hbm_arguments(harmonics, period_multiple,
                                                                 n_time)
        self.stability = check_stability(stability)
        if isinstance(mode, bool) or mode not in (ATAN, SIGN):
            raise V.InputError(f"harmonic balance mode = {mode!r}: allowed {ATAN} (arc "
                               f"tangent) or {SIGN} (sign)")
        if not isinstance(condense, bool | np.bool_):
            raise V.InputError(f"harmonic balance condense = {condense!r}: allowed True or "
                               "False")
        self.system = system
        model, Z_H = resolve_system(system, excitation)
        self.H = int(harmonics)
        self.k = int(period_multiple)
        self.nh = 2 * self.H + 1
        if n_time is None:
            n_time = 1 << int(math.ceil(math.log2(max(16 * self.H, 256))))
        self.N = int(n_time)
        self.mode = int(mode)
        self.n_dofs = model.n_dofs
        self.n_joints = model.n_joints
        self.dof_names = model.dof_names
        self.joint_dofs = np.array(model.joint_dofs, dtype=np.int64)
        self.linear_dofs = np.array([i for i in range(self.n_dofs)
                                     if i not in set(model.joint_dofs)], dtype=np.int64)
        # condensation with no linear DOF left is the full balance
        self.condense = bool(condense) and self.linear_dofs.size > 0
        n_lin = int(self.linear_dofs.size)
        if hill_modes is not None and (
                isinstance(hill_modes, bool) or not isinstance(hill_modes, int | np.integer)
                or not 1 <= hill_modes <= n_lin):
            raise V.InputError(f"harmonic balance hill_modes = {hill_modes!r}: allowed None "
                               f"(Hill on every DOF) or an integer in 1..{n_lin} (the linear "
                               "DOFs' fixed-interface modes kept)")
        self.hill_modes = None if hill_modes is None else int(hill_modes)
        if self.stability == "monodromy" and self.hill_modes is not None:
            raise V.InputError(f"harmonic balance stability = 'monodromy' with hill_modes = "
                               f"{self.hill_modes}: hill_modes is Hill's reduction; allowed "
                               "stability 'auto' or 'hill' with it")
        self._score_basis: np.ndarray | None = None  # see _reduced_for_hill
        self.stability_fallbacks = 0  # points where the exact map failed (see multipliers)
        self._summary_tables = None  # orbit_summary's cos/sin tables, made when first used
        self.ZH = Z_H if Z_H > 0 else 1e-3  # the scale of the unknowns and rows
        nh = self.nh
        self._row_weight_full = np.repeat(1.0 / (row_stiffness(system, model) * self.ZH), nh)
        self._jrows = (self.joint_dofs[:, None] * nh + np.arange(nh)[None, :]).ravel()
        if self.condense:
            self.n_unknowns = self.n_joints * nh
            self.row_weight = self._row_weight_full[self._jrows]
        else:
            self.n_unknowns = self.n_dofs * nh
            self.row_weight = self._row_weight_full
        theta = 2.0 * math.pi * np.arange(self.N) / self.N
        j = np.arange(1, self.H + 1)
        E = np.empty((self.N, nh))
        Ed = np.zeros((self.N, nh))  # d/d(theta)
        E[:, 0] = 1.0
        E[:, 1::2] = np.cos(np.outer(theta, j))
        E[:, 2::2] = np.sin(np.outer(theta, j))
        Ed[:, 1::2] = -j * E[:, 2::2]
        Ed[:, 2::2] = j * E[:, 1::2]
        Edd = np.zeros((self.N, nh))  # d^2/d(theta)^2
        Edd[:, 1:] = -np.repeat(j, 2)[None, :] ** 2 * E[:, 1:]
        # cos / sin (p theta_n), p = 0..2H: the compiled residual's synthesis, analysis and
        # Jacobian blocks (products of two harmonics reach 2H)
        p2 = np.arange(2 * self.H + 1)
        self._cosp = np.ascontiguousarray(np.cos(np.outer(p2, theta)))
        self._sinp = np.ascontiguousarray(np.sin(np.outer(p2, theta)))
        self.E, self.Ed, self.Edd = E, Ed, Edd
        self._ET, self._EdT, self._EddT = (np.ascontiguousarray(a.T) for a in (E, Ed, Edd))
        # for the Jacobian: the AFT analysis as a matrix (nh x N; what analyse() does by FFT)
        # and the three synthesis matrices stacked, so dG/dQ is one matrix product
        self._Fa = np.vstack([np.full((1, self.N), 1.0 / self.N), (2.0 / self.N) * E[:, 1:].T])
        self._Ecat = np.vstack([E, Ed, Edd])
        # derivative operator on coefficients (per unit w_b): (a, b) -> j (b, -a)
        D = np.zeros((nh, nh))
        for jj in j:
            D[2 * jj - 1, 2 * jj] = jj
            D[2 * jj, 2 * jj - 1] = -jj
        self.D = D
        self._set_model(model, Z_H)

    def _set_model(self, model, Z_H: float) -> None:
        """Matrices, forcing and work arrays of ``model`` under the amplitude ``Z_H``."""
        self.model = model
        self.Z_H = float(Z_H)
        s = model.structure
        self.M, self.C, self.K = (np.array(a, dtype=float, order="C") for a in (s.M, s.C, s.K))
        self._jp = np.ascontiguousarray(np.array([e.kernel_row() for e in model.joints]))
        self._lin = None  # the full linear operator's pieces, made when first needed
        self._hill = None  # and Hill's
        self._hill_hb: HarmonicBalance | None = None  # the reduced model of hill_modes
        self._monodromy: ExactMonodromy | None = None  # the exact map, made when first used
        exact = exact_law(self._jp, self.mode)
        if self.stability == "monodromy" and not exact:
            raise V.InputError("harmonic balance stability = 'monodromy': needs the sign law "
                               "(mode SIGN) or mu = 0 on every element (the exact solver's "
                               "law); allowed here: 'auto' or 'hill'")
        # auto: the exact map where it is the balance's law (and no Hill reduction asked)
        self.stability_method = ("monodromy" if self.stability == "monodromy" or (
            self.stability == "auto" and exact and self.hill_modes is None) else "hill")
        self._cond: _Condensation | None = None
        self.F, self.Fv, self.Fa = self._forcing(model)
        self._has_fa = bool(np.any(self.Fa != 0.0))
        m, N = self.n_joints, self.N
        self._work = np.empty((4, m, N))
        self._Gw = self._work[0]
        self._DZ, self._DV, self._DA = self._work[1], self._work[2], self._work[3]
        # one element: (N,) views, as the kernel of Eq. (22) had them
        one = m == 1
        self._g = self._Gw[0] if one else self._Gw
        self._dz = self._DZ[0] if one else self._DZ
        self._dv = self._DV[0] if one else self._DV
        self._da = self._DA[0] if one else self._DA
        self._Fw = np.empty((self.nh, 3 * N))
        self._UVA = np.empty((3, m, N))
        self._T3 = np.empty((3, self.nh, self.nh))
        self._AB = np.empty((2, 2 * self.H + 1))
        self._S = np.empty(N)
        self._J0 = np.empty((1, 1))  # J's placeholder when no Jacobian is wanted

    def retarget(self, system, excitation=None) -> HarmonicBalance:
        """The same discretisation (and weights) for another system of the same layout.

        Used by continuation in a parameter. ``excitation`` None: a DynamicSystem's own
        ``Z_H``, or this balance's amplitude for a MechanicalSystem.
        """
        import copy

        if excitation is None and not isinstance(system, DynamicSystem):
            excitation = self.Z_H
        model, Z_H = resolve_system(system, excitation)
        if model.n_dofs != self.n_dofs or model.joint_dofs != tuple(self.joint_dofs):
            raise V.InputError(f"retarget: system {model.name} has {model.n_dofs} DOFs and "
                               f"joints on {model.joint_dofs}; allowed: the layout of "
                               f"{self.model.name} ({self.n_dofs} DOFs, joints on "
                               f"{tuple(self.joint_dofs)})")
        new = copy.copy(self)
        new.system = system
        new._set_model(model, Z_H)
        return new

    def _forcing(self, model):
        """``(F, Fv, Fa)``: the balanced forcing is ``F + w_b Fv + w_b^2 Fa`` (all DOFs).

        ``F``: the base displacement ``z_H = Z_H sin(k w_b t)`` (its sine harmonic ``k``),
        the constant load and the elements' belt moments ``F_w``; ``Fv``: the base
        velocity ``z_H' = Z_H k w_b cos(k w_b t)`` per unit ``w_b``; ``Fa``: the base
        acceleration ``z_H'' = -Z_H (k w_b)^2 sin(k w_b t)`` per unit ``w_b^2``.
        """
        s = model.structure
        nh, k, Z = self.nh, self.k, self.Z_H
        F = np.zeros((self.n_dofs, nh))
        Fv = np.zeros((self.n_dofs, nh))
        Fa = np.zeros((self.n_dofs, nh))
        if k <= self.H:
            F[:, 2 * k] = s.base * Z  # sin(k w_b t)
            Fv[:, 2 * k - 1] = s.base_velocity * Z * k  # cos
            Fa[:, 2 * k] = -s.base_acceleration * Z * (k * k)  # sin
        F[:, 0] += s.constant_force
        for e, d in zip(model.joints, model.joint_dofs):
            F[d, 0] += e.preload_moment
        return F.ravel(), Fv.ravel(), Fa.ravel()

    # --- Fourier helpers ----------------------------------------------------
    def omega(self, frequency_hz: float) -> float:
        """Base angular frequency ``w_b = 2 pi f / k``."""
        return 2.0 * math.pi * frequency_hz / self.k

    def analyse(self, samples: np.ndarray) -> np.ndarray:
        """Real Fourier coefficients ``[c0, a1, b1, ...]`` of samples along axis 0 (FFT)."""
        X = np.fft.rfft(samples, axis=0) / self.N
        out = np.empty((self.nh,) + samples.shape[1:])
        out[0] = X[0].real
        out[1::2] = 2.0 * X[1:self.H + 1].real
        out[2::2] = -2.0 * X[1:self.H + 1].imag
        return out

    def _analyse_rows(self, samples: np.ndarray) -> np.ndarray:
        """:meth:`analyse` of each row of ``samples`` (m, N): coefficients (m, nh)."""
        if samples.shape[0] == 1:  # one element (Eq. (22)): the 1-D transform is cheaper
            return self.analyse(samples[0])[None]
        X = np.fft.rfft(samples, axis=1) / self.N
        out = np.empty((samples.shape[0], self.nh))
        out[:, 0] = X[:, 0].real
        out[:, 1::2] = 2.0 * X[:, 1:self.H + 1].real
        out[:, 2::2] = -2.0 * X[:, 1:self.H + 1].imag
        return out

    def synthesise(self, coef: np.ndarray, n: int | None = None) -> np.ndarray:
        """Samples of a coefficient vector on ``n`` uniform points of a base period (FFT)."""
        n = self.N if n is None else int(n)
        m = n // 2 + 1
        X = np.zeros(m, complex)
        X[0] = coef[0] * n
        hm = min(self.H, m - 1)
        X[1:hm + 1] = 0.5 * n * (coef[1:2 * hm:2] - 1j * coef[2:2 * hm + 1:2])
        return np.fft.irfft(X, n=n)

    def _to_complex(self, Qr: np.ndarray) -> np.ndarray:
        """Real coefficients (d, nh) as complex amplitudes (H+1, d): ``a_j - i b_j``."""
        X = np.empty((self.H + 1, Qr.shape[0]), complex)
        X[0] = Qr[:, 0]
        X[1:] = (Qr[:, 1::2] - 1j * Qr[:, 2::2]).T
        return X

    def _to_real(self, X: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`_to_complex`: (H+1, d) complex to (d, nh) real."""
        out = np.empty((X.shape[1], self.nh))
        out[:, 0] = X[0].real
        out[:, 1::2] = X[1:].real.T
        out[:, 2::2] = -X[1:].imag.T
        return out

    def _linear_parts(self):
        """Constant pieces of the linear operator: ``L(w) = L_K + w L_C - w^2 L_M``."""
        if self._lin is None:
            nh = self.nh
            jj = np.zeros(nh)
            jj[1::2] = np.arange(1, self.H + 1)
            jj[2::2] = np.arange(1, self.H + 1)
            I2 = np.diag(jj ** 2)
            self._lin = (np.kron(self.K, np.eye(nh)), np.kron(self.C, self.D),
                         np.kron(self.M, I2))
        return self._lin

    def _hill_parts(self):
        """Constant pieces of Hill's matrices: ``M x I``, ``M x D`` and ``C x I``."""
        if self._hill is None:
            eye = np.eye(self.nh)
            self._hill = (np.kron(self.M, eye), np.kron(self.M, self.D), np.kron(self.C, eye))
        return self._hill

    def linear_operator(self, w: float) -> np.ndarray:
        """Dynamic stiffness of the structure (elements open), all DOFs, ``(n nh)^2``."""
        LK, LC, LM = self._linear_parts()
        return LK + w * LC - (w * w) * LM

    def linear_operator_dw(self, w: float) -> np.ndarray:
        """``d L / d w_b``."""
        _, LC, LM = self._linear_parts()
        return LC - (2.0 * w) * LM

    def forcing(self, w: float) -> np.ndarray:
        """The balanced forcing ``F + w_b Fv + w_b^2 Fa`` (all DOFs, unweighted)."""
        if self._has_fa:
            return self.F + w * self.Fv + (w * w) * self.Fa
        return self.F + w * self.Fv

    # --- the residual ---------------------------------------------------------
    def time_samples(self, Q: np.ndarray, w: float):
        """``u``, ``u'`` and ``u''`` of every joint DOF at the AFT samples, each (m, N).

        ``Q``: all DOFs' coefficients (``n nh``), or the joint DOFs' (``m nh``).
        """
        Q = np.asarray(Q)
        Qj = Q.reshape(-1, self.nh)
        if Qj.shape[0] != self.n_joints:
            Qj = Qj[self.joint_dofs]
        return Qj @ self.E.T, w * (Qj @ self.Ed.T), (w * w) * (Qj @ self.Edd.T)

    def _kernel(self, Qj, w):
        """The elements' ``g`` and slopes into the work arrays; returns ``(u', u'', dt)``."""
        U, Vv, A = Qj @ self._ET, Qj @ self._EdT, Qj @ self._EddT
        Vv *= w
        A *= w * w
        dt = 2.0 * math.pi / w / self.N
        element_force_kernel(U, Vv, A, dt, self._jp, self.mode, self._Gw, self._DZ,
                             self._DV, self._DA)
        return Vv, A, dt

    def _dG_dw(self, vr, ar, w):
        """``dG/dw_b`` of the elements at fixed coefficients (m, nh), from the last kernel.

        ``u' ~ w`` and ``u'' ~ w^2``; the sub-cell quadrature's own dependence on the
        sample spacing ``dt ~ 1/w`` is left out, as before the assemblies (a relative
        error of ~3e-4 in ``dR/df`` on Eq. (22)). Why: with it, ``dR/df`` is exact but the
        period-2 branch of Eq. (22) took 338 continuation points instead of 121 (the
        bordered system is singular where the branch rejoins the period-1 branch, and the
        approximation keeps it regular); the branches and doublings are the same.
        """
        return self._analyse_rows((self._DV * vr + self._DA * 2.0 * ar) / w)

    def _element_jacobian(self, e: int, w: float) -> np.ndarray:
        """``dG_e/dQ_e`` (nh x nh) of element ``e`` from the kernel's slopes."""
        N, Fa, Fw = self.N, self._Fa, self._Fw
        np.multiply(Fa, self._DZ[e], out=Fw[:, :N])
        np.multiply(Fa, w * self._DV[e], out=Fw[:, N:2 * N])
        np.multiply(Fa, (w * w) * self._DA[e], out=Fw[:, 2 * N:])
        return Fw @ self._Ecat

    def residual(self, Q: np.ndarray, frequency_hz: float, jacobian: bool = True,
                 hill: bool = False):
        """Weighted HBM residual and its derivatives.

        Parameters
        ----------
        Q : array (n_unknowns,)
            The unknowns: the coefficients of every DOF, DOF by DOF (m); with
            ``condense``, of the joint DOFs only.
        frequency_hz : excitation frequency ``f``.
        jacobian : also return ``dR/dQ`` and ``dR/df`` (analytic, AFT).
        hill : also return the nonlinear velocity Jacobian blocks for Hill's method
            (not with ``condense``: :meth:`hill_multipliers` rebuilds the full system).

        Returns
        -------
        R : weighted residual (dimensionless, ``1`` ~ the base forcing)
        J : ``dR/dQ`` (weighted, per metre), when ``jacobian``
        dRdf : ``dR/df`` (weighted, per Hz), when ``jacobian``
        Cnl : ``(Cv, Ca)``: ``dG`` per unit ``u'`` and ``u''`` perturbation coefficients
            (unweighted), each (m, nh, nh), or (nh, nh) for one element, when ``hill``
        """
        if self.condense:
            if hill:
                raise V.InputError("harmonic balance residual hill = True: not with "
                                   "condense = True (hill_multipliers rebuilds the full "
                                   "system)")
            return self._condensed_residual(Q, frequency_hz, jacobian)
        return self._full_residual(Q, frequency_hz, jacobian, hill)

    def _full_residual(self, Q, frequency_hz, jacobian=True, hill=False):
        """:meth:`residual` with all DOFs' coefficients as the unknowns."""
        w = self.omega(frequency_hz)
        Q = np.ascontiguousarray(Q, dtype=float).ravel()
        nt = self.n_dofs * self.nh
        R, dRdf = np.empty(nt), np.empty(nt)
        J = np.empty((nt, nt)) if jacobian else self._J0
        # one compiled call (linear operator, samples, kernel, analysis, Jacobian blocks):
        # the numpy version of this balance cost ~10 calls and an (nh x 3N x nh) product
        U3 = self._UVA
        hbm_residual_kernel(Q, w, self.H, self.joint_dofs, self.K, self.C, self.M, self.F,
                            self.Fv, self.Fa, self._row_weight_full, 2.0 * math.pi / self.k,
                            self._cosp, self._sinp, self._jp, self.mode, bool(jacobian), R, J,
                            dRdf, self._Gw, self._DZ, self._DV, self._DA, U3[0], U3[1], U3[2],
                            self._T3, self._AB, self._S)
        if not jacobian:
            return R
        if not hill:
            return R, J, dRdf
        # F diag(dg/du') E and F diag(dg/du'') E from the slopes' Fourier sums (compiled)
        m, nh = self.n_joints, self.nh
        Cv, Ca = np.empty((m, nh, nh)), np.empty((m, nh, nh))
        al, be = self._AB
        for e in range(m):
            for src, out in ((self._DV[e], Cv[e]), (self._DA[e], Ca[e])):
                _fourier_pairs(src, self._cosp, self._sinp, al, be)
                _product_matrix(al, be, self.H, out)
        if self.n_joints == 1:
            Cv, Ca = Cv[0], Ca[0]
        return R, J, dRdf, (Cv, Ca)

    # --- condensation -------------------------------------------------------------
    def _condensation(self, w: float) -> _Condensation:
        """The linear DOFs eliminated at ``w`` (cached for the last frequency)."""
        c = self._cond
        if c is not None and c.w == w:
            return c
        jd, ld, H, m = self.joint_dofs, self.linear_dofs, self.H, self.n_joints
        jw = w * np.arange(H + 1)
        Z = (self.K[None] + 1j * jw[:, None, None] * self.C[None]
             - (jw * jw)[:, None, None] * self.M[None])
        ZLL = Z[:, ld][:, :, ld]
        ZLJ = Z[:, ld][:, :, jd]
        ZJL = Z[:, jd][:, :, ld]
        ZJJ = Z[:, jd][:, :, jd]
        Zinv = np.linalg.inv(ZLL)
        P = Zinv @ ZLJ
        S = ZJJ - ZJL @ P
        Fc = self._to_complex(self.forcing(w).reshape(self.n_dofs, self.nh))
        Y = np.einsum("hab,hb->ha", Zinv, Fc[:, ld])
        FJ = Fc[:, jd] - np.einsum("hab,hb->ha", ZJL, Y)
        nh = self.nh
        L4 = np.zeros((m, nh, m, nh))
        L4[:, 0, :, 0] = S[0].real
        ia = np.arange(1, H + 1) * 2 - 1
        ib = ia + 1
        L4[:, ia, :, ia] = S[1:].real
        L4[:, ia, :, ib] = S[1:].imag
        L4[:, ib, :, ia] = -S[1:].imag
        L4[:, ib, :, ib] = S[1:].real
        c = _Condensation(w=w, Zinv=Zinv, P=P, Y=Y, ZJL=ZJL, L=L4.reshape(m * nh, m * nh),
                          F=self._to_real(FJ).ravel())
        self._cond = c
        return c

    def _condensed_residual(self, y, frequency_hz, jacobian=True):
        """:meth:`residual` with the joint DOFs' coefficients as the unknowns."""
        w = self.omega(frequency_hz)
        c = self._condensation(w)
        nh, m = self.nh, self.n_joints
        Qj = np.asarray(y).reshape(m, nh)
        vr, ar, dt = self._kernel(Qj, w)
        rw = self.row_weight
        R = (c.L @ y + self._analyse_rows(self._Gw).ravel() - c.F) * rw
        if not jacobian:
            return R
        J = c.L.copy()
        for e in range(m):
            J[e * nh:(e + 1) * nh, e * nh:(e + 1) * nh] += self._element_jacobian(e, w)
        J *= rw[:, None]
        # d/dw of the condensed rows: r_J - Z_JL Z_LL^-1 r_L with r = dZ/dw X - dF/dw on
        # the rebuilt full solution X (the linear DOFs follow the joint DOFs and w)
        X = self._expand_complex(Qj, c)
        jj = np.arange(self.H + 1)
        dZ = 1j * jj[:, None, None] * self.C[None] - (2.0 * w) * (jj * jj)[:, None, None] \
            * self.M[None]
        dF = self._to_complex((self.Fv + (2.0 * w) * self.Fa).reshape(self.n_dofs, nh))
        r = np.einsum("hab,hb->ha", dZ, X) - dF
        rl = np.einsum("hab,hb->ha", c.Zinv, r[:, self.linear_dofs])
        rc = r[:, self.joint_dofs] - np.einsum("hab,hb->ha", c.ZJL, rl)
        dRdf = (self._to_real(rc) + self._dG_dw(vr, ar, w)).ravel() * rw \
            * (2.0 * math.pi / self.k)
        return R, J, dRdf

    def _expand_complex(self, Qj: np.ndarray, c: _Condensation) -> np.ndarray:
        """All DOFs' complex amplitudes (H+1, n) from the joint DOFs' coefficients (m, nh)."""
        XJ = self._to_complex(Qj)
        X = np.empty((self.H + 1, self.n_dofs), complex)
        X[:, self.joint_dofs] = XJ
        X[:, self.linear_dofs] = c.Y - np.einsum("hab,hb->ha", c.P, XJ)
        return X

    def full(self, Q: np.ndarray, frequency_hz: float) -> np.ndarray:
        """All DOFs' coefficients (``n nh``) from the unknowns (as is when uncondensed).

        With ``condense``, ``Q`` may be the joint DOFs' coefficients (``m nh``: the linear
        DOFs are rebuilt at ``frequency_hz``) or already all DOFs'.
        """
        Q = np.asarray(Q, float).ravel()
        if Q.size == self.n_dofs * self.nh:
            return Q
        if not self.condense or Q.size != self.n_joints * self.nh:
            raise V.InputError(f"harmonic balance coefficients: {Q.size} numbers; allowed: "
                               f"{self.n_unknowns} (the unknowns) or "
                               f"{self.n_dofs * self.nh} (every DOF)")
        c = self._condensation(self.omega(frequency_hz))
        X = self._expand_complex(Q.reshape(self.n_joints, self.nh), c)
        out = self._to_real(X)
        out[self.joint_dofs] = Q.reshape(self.n_joints, self.nh)  # exact, not round-tripped
        return out.ravel()

    def unknowns(self, Q: np.ndarray) -> np.ndarray:
        """The unknowns of all DOFs' coefficients ``Q`` (the joint DOFs' with ``condense``)."""
        Q = np.asarray(Q, float).ravel()
        if Q.size == self.n_unknowns:
            return Q
        if Q.size != self.n_dofs * self.nh:
            raise V.InputError(f"harmonic balance coefficients: {Q.size} numbers; allowed: "
                               f"{self.n_unknowns} (the unknowns) or "
                               f"{self.n_dofs * self.nh} (every DOF)")
        return Q[self._jrows]

    # --- solving -------------------------------------------------------------
    def solve(self, Q0: np.ndarray, frequency_hz: float, tol: float = 1e-9,
              max_iter: int = 40) -> HBMSolution:
        """Newton (with backtracking) on the HBM residual at fixed frequency.

        ``Q0``: the unknowns or all DOFs' coefficients; ``tol``: residual bound (scaled
        max-norm, in (0, 1)); ``max_iter``: Newton iterations (the budget of the call,
        >= 1). The solution's coefficients are those of every DOF, shape (n, nh).
        """
        tol, max_iter = check_solve_settings(tol, max_iter)
        Q = self.unknowns(Q0).copy()
        R = self.residual(Q, frequency_hz, jacobian=False)
        res = float(np.max(np.abs(R)))
        it = 0
        msg = ""
        while res > tol and it < max_iter:
            it += 1
            _, J, _ = self.residual(Q, frequency_hz)
            try:
                dQ = -np.linalg.solve(J, R)
            except np.linalg.LinAlgError:
                msg = "singular Jacobian"
                break
            lam = 1.0
            while lam > 1e-4:
                Qn = Q + lam * dQ
                Rn = self.residual(Qn, frequency_hz, jacobian=False)
                rn = float(np.max(np.abs(Rn)))
                if np.isfinite(rn) and rn < (1.0 - 0.25 * lam) * res:
                    break
                lam *= 0.5
            else:
                msg = "line search failed"
                break
            Q, R, res = Qn, Rn, rn
        ok = res <= tol
        if not ok and not msg:
            msg = f"residual {res:.3g} > {tol:g} after {it} iterations"
        Qf = self.full(Q, frequency_hz) if np.all(np.isfinite(Q)) else np.full(
            self.n_dofs * self.nh, np.nan)
        return HBMSolution(frequency_hz, self.k, self.H, Qf.reshape(self.n_dofs, self.nh).copy(),
                           ok, res, it, msg)

    def linear_guess(self, frequency_hz: float, x0=None) -> np.ndarray:
        """All DOFs' coefficients of the joint-closed linear response about the rest state.

        The response to the excitation of the system with every element closed
        (:meth:`~clampband.model.system.MechanicalSystem.all_closed`), about the rest
        state, shifted so that it passes through ``x0``'s displacements at phase 0
        (``x0``: ``2 n`` numbers, or None).
        """
        model, n, k = self.model, self.n_dofs, self.k
        M, C, K, _ = model.all_closed()
        s = model.structure
        w = 2.0 * math.pi * frequency_hz
        X = np.linalg.solve(K - w * w * M + 1j * w * C,
                            (s.base + 1j * w * s.base_velocity - w * w * s.base_acceleration)
                            * self.Z_H)
        rest = (self.system.rest if isinstance(self.system, DynamicSystem)
                else model.rest_state())
        Q = np.zeros((n, self.nh))
        Q[:, 0] = rest[:n]
        if k <= self.H:  # q = Im(X e^{i w t}) = Re(X) sin(k w_b t) + Im(X) cos(k w_b t)
            Q[:, 2 * k - 1] = X.imag
            Q[:, 2 * k] = X.real
        if x0 is not None:
            Q[:, 0] += np.asarray(x0[:n]) - (Q[:, 0] + Q[:, 2 * k - 1] * (k <= self.H))
        return Q.ravel()

    def guess_from_samples(self, x: np.ndarray) -> np.ndarray:
        """All DOFs' coefficients from states sampled uniformly over one period ``k T``.

        ``x``: shape (samples, >= n), the displacements of the n DOFs first.
        """
        n = x.shape[0]
        X = np.fft.rfft(x[:, :self.n_dofs], axis=0) / n
        Q = np.zeros((self.n_dofs, self.nh))
        hm = min(self.H, X.shape[0] - 1)
        Q[:, 0] = X[0].real
        Q[:, 1:2 * hm:2] = 2.0 * X[1:hm + 1].real.T
        Q[:, 2:2 * hm + 1:2] = -2.0 * X[1:hm + 1].imag.T
        return Q.ravel()

    def embed(self, Q: np.ndarray, H_from: int, k_from: int) -> np.ndarray:
        """Coefficients of another discretisation (``H_from``, ``k_from``) in this one.

        ``Q``: rows of ``2 H_from + 1`` coefficients (all DOFs', or the joint DOFs'
        with ``condense``); the result has as many rows.
        """
        nh_from = 2 * H_from + 1
        Qf = np.asarray(Q, float).reshape(-1, nh_from)
        out = np.zeros((Qf.shape[0], self.nh))
        out[:, 0] = Qf[:, 0]
        r = self.k / k_from
        for j in range(1, H_from + 1):
            jj = j * r
            if abs(jj - round(jj)) > 1e-12 or round(jj) > self.H:
                continue
            jj = int(round(jj))
            out[:, 2 * jj - 1] = Qf[:, 2 * j - 1]
            out[:, 2 * jj] = Qf[:, 2 * j]
        return out.ravel()

    # --- outputs ---------------------------------------------------------------
    def waveform(self, Q: np.ndarray, n: int | None = None) -> np.ndarray:
        """Samples of every DOF over one base period, shape (n, n_dofs) (all DOFs' ``Q``)."""
        n = max(4 * self.N, 1024) if n is None else n
        Qm = np.asarray(Q).reshape(self.n_dofs, self.nh)
        m = n // 2 + 1
        X = np.zeros((self.n_dofs, m), complex)
        X[:, 0] = Qm[:, 0] * n
        hm = min(self.H, m - 1)
        X[:, 1:hm + 1] = 0.5 * n * (Qm[:, 1:2 * hm:2] - 1j * Qm[:, 2:2 * hm + 1:2])
        return np.fft.irfft(X, n=n, axis=1).T

    def orbit_summary(self, Q: np.ndarray) -> tuple[float, float, float, float]:
        """``(amplitude, mean, zr_min, zr_max)`` on :meth:`waveform`'s samples (all DOFs' Q).

        The half peak-to-peak and the mean of the first DOF (Eq. (22)'s payload ``z``), the
        extremes of the joint DOFs; compiled (:func:`~._hbm_kernels.orbit_summary_kernel`).
        """
        if self._summary_tables is None:
            n = max(4 * self.N, 1024)
            th = 2.0 * math.pi * np.arange(n) / n
            j = np.arange(1, self.H + 1)
            self._summary_tables = (np.ascontiguousarray(np.cos(np.outer(th, j))),
                                    np.ascontiguousarray(np.sin(np.outer(th, j))),
                                    np.empty(4))
        c, s_, out = self._summary_tables
        Qm = np.ascontiguousarray(Q, dtype=float).reshape(self.n_dofs, self.nh)
        orbit_summary_kernel(Qm, self.joint_dofs, c, s_, out)
        return float(out[0]), float(out[1]), float(out[2]), float(out[3])

    def output_dof(self, dof=None) -> int:
        """Index of ``dof`` (a name or an index; None: the first DOF, Eq. (22)'s ``z``)."""
        if dof is None:
            return 0
        if isinstance(dof, str):
            return self.model.structure.dof(dof)
        if isinstance(dof, int | np.integer) and not isinstance(dof, bool) \
                and 0 <= dof < self.n_dofs:
            return int(dof)
        raise V.InputError(f"dof = {dof!r}: allowed a DOF name ({', '.join(self.dof_names)}) "
                           f"or an index in 0..{self.n_dofs - 1}")

    def amplitude(self, Q: np.ndarray, dof=None) -> float:
        """Half the peak-to-peak of one DOF (default the first: the payload ``z``) (m)."""
        i = self.output_dof(dof)
        z = self.waveform(Q)[:, i]
        return 0.5 * float(z.max() - z.min())

    def _reduced_for_hill(self) -> HarmonicBalance:
        """The balance of the Craig-Bampton reduction for ``hill_modes`` (made once)."""
        if self._hill_hb is None:
            red, T = craig_bampton(self.model, self.hill_modes)
            self._hill_hb = HarmonicBalance(red, self.H, self.k, self.N, self.mode,
                                            excitation=self.Z_H)
            # the exponents are filtered on their eigenvectors in the physical DOFs, as on
            # the full system (in the modal coordinates the filter can keep a copy twice)
            self._hill_hb._score_basis = np.kron(T, np.eye(self.nh))
        return self._hill_hb

    def multipliers(self, Q: np.ndarray, frequency_hz: float) -> np.ndarray:
        """Floquet multipliers of the orbit ``Q`` by the balance's stability method.

        ``stability_method`` (from the option ``stability``): ``"monodromy"``, the exact
        ``k T`` map from the orbit's phase-0 state (:mod:`.hbm_stability`), or
        ``"hill"`` (:meth:`hill_multipliers`). Where the exact map fails at a point (too
        many switches, grazing), that point's multipliers are Hill's, counted in
        ``stability_fallbacks``.
        """
        if self.stability_method == "monodromy":
            if self._monodromy is None:
                self._monodromy = ExactMonodromy(self.system, self.Z_H)
            try:
                return self._monodromy.multipliers(self.full(Q, frequency_hz), self.k,
                                                   frequency_hz)
            except KernelError:
                self.stability_fallbacks += 1
        return self.hill_multipliers(Q, frequency_hz)

    def hill_multipliers(self, Q: np.ndarray, frequency_hz: float, J=None, Cnl=None):
        """Floquet multipliers by Hill's method, spurious exponents filtered.

        ``Q``: the unknowns or all DOFs' coefficients (with ``condense`` the full system
        is rebuilt, ``J`` and ``Cnl`` are then ignored). Returns the ``2 n`` multipliers
        ``exp(lambda k T)`` of the retained exponents (``2 (m + hill_modes)`` on the
        reduced model when ``hill_modes`` is set).
        """
        w = self.omega(frequency_hz)
        Qf = self.full(Q, frequency_hz)
        if self.hill_modes is not None:
            red = self._reduced_for_hill()
            Qr = np.zeros((red.n_dofs, self.nh))
            # the reduced model's first DOFs are the joint DOFs; the Jacobian depends on
            # their motion only (the modal coordinates enter linearly)
            Qr[:self.n_joints] = Qf.reshape(self.n_dofs, self.nh)[self.joint_dofs]
            return red.hill_multipliers(Qr.ravel(), frequency_hz)
        if J is None or Cnl is None or self.condense:
            _, J, _, Cnl = self._full_residual(Qf, frequency_hz, hill=True)
        Cv, Ca = Cnl
        if self.n_joints == 1:
            Cv, Ca = Cv[None], Ca[None]
        n, nh = self.n_dofs * self.nh, self.nh
        J0 = J / self._row_weight_full[:, None]  # unweighted
        MI, MD, CI = self._hill_parts()
        D2 = MI.copy()
        D1 = (2.0 * w) * MD
        D1 += CI
        # the sub-cell terms in u'' add lambda (2 w Ca D) and lambda^2 Ca
        for e, d in enumerate(self.joint_dofs):
            blk = slice(d * nh, (d + 1) * nh)
            D1[blk, blk] += Cv[e] + 2.0 * w * Ca[e] @ self.D
            D2[blk, blk] += Ca[e]
        n_keep = 2 * self.n_dofs
        # first-order companion form in standard form: [u, lam u], with D2 (the mass,
        # invertible) moved to the left: one LU of n x n, then LAPACK's dgeev on 2n x 2n
        # (about 1.5x (H = 10) to 2.5x (H = 20) cheaper than QZ on the pencil)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        with OneBlasThread(), np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu = sla.lu_factor(D2, check_finite=False)
            A[n:, :n] = -sla.lu_solve(lu, J0, check_finite=False)
            A[n:, n:] = -sla.lu_solve(lu, D1, check_finite=False)
        if np.all(np.isfinite(A)):
            # dgeev directly: right vectors only, no complex copies or normalisation (the
            # score below is scale-free); a complex pair's vector is (re, im) in j, j+1
            with OneBlasThread():  # (N ~ 100-400: OpenBLAS's threads only spin, see blas)
                wr, wi, _, vr, info = sla.lapack.dgeev(A, compute_vl=0, compute_vr=1,
                                                       overwrite_a=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"Hill eigenproblem: dgeev info = {info}")
            lam = wr + 1j * wi
            U = vr[:n] if self._score_basis is None else self._score_basis @ vr[:n]
            U = U ** 2
            pair = np.nonzero(wi > 0)[0]
            if pair.size:
                both = U[:, pair] + U[:, pair + 1]
                U[:, pair] = both
                U[:, pair + 1] = both
        else:  # a singular effective mass: QZ on the pencil, infinite eigenvalues dropped
            A[n:, :n] = -J0
            A[n:, n:] = -D1
            B = np.zeros((2 * n, 2 * n))
            B[:n, :n] = np.eye(n)
            B[n:, n:] = D2
            lam, V = sla.eig(A, B)
            U = np.abs(V[:n] if self._score_basis is None else self._score_basis @ V[:n]) ** 2
        good = np.isfinite(lam)
        lam, U = lam[good], U[:, good]
        hidx = np.zeros(nh)
        hidx[1::2] = np.arange(1, self.H + 1)
        hidx[2::2] = np.arange(1, self.H + 1)
        hw = np.tile(hidx, U.shape[0] // nh)
        score = (hw @ U) / np.maximum(U.sum(axis=0), 1e-300)
        keep: list[int] = []
        for i in np.argsort(score):
            # a copy lambda + i m w_b of an exponent already kept gives the same multiplier:
            # at a period doubling both sigma +- i w_b / 2 look equally central
            d = lam[keep] - lam[i] if keep else np.empty(0)
            m = np.round(d.imag / w) if keep else np.empty(0)
            copy = keep and np.any((m != 0) & (np.abs(d.imag - m * w) < 2e-2 * w)
                                   & (np.abs(d.real) < 2e-2 * w))
            if not copy:
                keep.append(int(i))
            if len(keep) == n_keep:
                break
        mu = np.exp(lam[keep] * (2.0 * math.pi / w))
        real = np.abs(mu.imag) < 1e-2 * np.maximum(np.abs(mu), 1e-300)
        mu[real] = mu[real].real
        return mu
