"""Harmonic balance of Eq. (22) by alternating frequency-time (AFT), with Hill stability.

The periodic response of period ``k T`` (``T = 1/f``; ``k = 2, 3`` for the
1/2 and 1/3 subharmonics) is written as a truncated Fourier series in the
base frequency ``w_b = 2 pi f / k``,

    x(t) = c0 + sum_{j=1..H} a_j cos(j w_b t) + b_j sin(j w_b t),   x = (z, z_r),

and Eq. (22) is balanced harmonic by harmonic. The payload row and the
open-state part of the flange row are linear and balanced exactly; the rest
of the flange row, ``g(z_r, z_r')`` (the contact stiffness ``k_p`` of
Eq. (15), the contact-state damping ``c_r`` of Eq. (21) and the wedge force
``f_v`` of Eq. (18) with the arc-tangent friction of Sec. 3.3), is
evaluated at ``N`` time samples by a compiled kernel
(:mod:`clampband.solvers._hbm_kernels`) and brought back by the FFT. The
Jacobian comes the same way, analytically: ``dG/dQ = F diag(dg/dz_r) E +
F diag(dg/dz_r') E'`` (``E``, ``E'``: synthesis of ``z_r`` and ``z_r'``,
``F``: FFT analysis); no finite differences.

Weighting: unknowns are scaled by ``Z_H``, the payload row by ``k_s Z_H``
and the flange row by ``k_s r0 Z_H``, so that Newton's residual and steps are
of order one in both rows even though the flange states are some 10^4 times
stiffer than the payload (open flange mode ~6 kHz, closed ~50 kHz, against
the 20-600 Hz payload dynamics).

Stability by Hill's method: the Floquet exponents ``lambda`` solve the
quadratic eigenproblem ``(J + lambda D1 + lambda^2 D2) u = 0`` with ``J``
the HBM Jacobian, ``D1 = 2 M (d/dt) + C_eff`` and ``D2 = M`` in the Fourier
basis; of its ``4 (2H+1)`` eigenvalues, the 4 whose eigenvectors are most
concentrated on the low harmonics are kept (the usual filtering of the
spurious, truncation-born exponents; copies ``lambda + i m w_b`` give the
same multiplier ``exp(lambda k T)``).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .. import validation as V
from ..contact import ATAN
from ..dynamics import I_FW, I_KS, I_R0, I_ZH, DynamicSystem
from ._hbm_kernels import flange_force_kernel

_BLAS_SYMBOLS = (("numpy", "numpy.libs", "libscipy_openblas64_",
                  "scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
                 ("scipy", "scipy.libs", "libscipy_openblas", "scipy_openblas_set_num_threads",
                  "scipy_openblas_get_num_threads"))


@contextlib.contextmanager
def single_thread_blas():
    """Run the block with one OpenBLAS thread (numpy's and scipy's bundled libraries).

    Why: HBM and shooting solve many small dense systems (n ~ 20..400), for
    which OpenBLAS threads cost more than they give (measured 30x slower on
    a machine with few cores when another process is busy). A no-op where the
    libraries cannot be found.
    """
    import ctypes
    import glob
    import importlib
    import os

    saved = []
    for pkg, libdir, stem, setter, getter in _BLAS_SYMBOLS:
        try:
            mod = importlib.import_module(pkg)
            root = os.path.join(os.path.dirname(mod.__file__), os.pardir, libdir)
            for path in glob.glob(os.path.join(root, stem + "*.so")):
                lib = ctypes.CDLL(path)
                get, put = getattr(lib, getter), getattr(lib, setter)
                saved.append((put, int(get())))
                put(1)
        except (OSError, AttributeError, ImportError):
            continue
    try:
        yield
    finally:
        for put, n in saved:
            put(n)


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


@dataclass
class HBMSolution:
    """A converged (or failed) harmonic balance solution at one frequency."""

    frequency_hz: float
    period_multiple: int
    harmonics: int  # of the base frequency f/k
    coefficients: np.ndarray  # (2, 2H+1): rows z, z_r; [c0, a1, b1, a2, b2, ...] (m)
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


class HarmonicBalance:
    """The AFT harmonic balance residual of Eq. (22) and its analytic Jacobians.

    Parameters
    ----------
    system : DynamicSystem
        Eq. (22) coefficients.
    harmonics : int
        ``H``, harmonics of the base frequency ``f/k`` kept.
    period_multiple : int
        ``k``: base frequency ``f/k`` (1: period-1; 2, 3: 1/2, 1/3 subharmonic).
    n_time : int, optional
        AFT time samples ``N`` per base period (default: the power of two
        ``>= max(16 H, 256)``: the contact kink and the stick-slip corners of
        ``g`` need ``N`` well above the ``4 H`` of a smooth nonlinearity).
    mode : int
        Friction regularisation code (default the arc-tangent law).

    Examples
    --------
    >>> from clampband import JointParameters
    >>> from clampband.dynamics import DynamicSystem
    >>> hb = HarmonicBalance(DynamicSystem.from_params(JointParameters()), 10)
    >>> hb.n_unknowns
    42
    """

    def __init__(self, system: DynamicSystem, harmonics: int, period_multiple: int = 1,
                 n_time: int | None = None, mode: int = ATAN):
        harmonics, period_multiple, n_time = check_hbm_arguments(harmonics, period_multiple,
                                                                 n_time)
        self.system = system
        self.H = int(harmonics)
        self.k = int(period_multiple)
        self.nh = 2 * self.H + 1
        self.n_unknowns = 2 * self.nh
        if n_time is None:
            n_time = 1 << int(math.ceil(math.log2(max(16 * self.H, 256))))
        self.N = int(n_time)
        self.mode = mode
        P = system.P
        self.ZH = float(P[I_ZH]) if P[I_ZH] > 0 else 1e-3
        self.row_weight = np.repeat([1.0 / (P[I_KS] * self.ZH),
                                     1.0 / (P[I_KS] * P[I_R0] * self.ZH)], self.nh)
        theta = 2.0 * math.pi * np.arange(self.N) / self.N
        j = np.arange(1, self.H + 1)
        E = np.empty((self.N, self.nh))
        Ed = np.zeros((self.N, self.nh))  # d/d(theta)
        E[:, 0] = 1.0
        E[:, 1::2] = np.cos(np.outer(theta, j))
        E[:, 2::2] = np.sin(np.outer(theta, j))
        Ed[:, 1::2] = -j * E[:, 2::2]
        Ed[:, 2::2] = j * E[:, 1::2]
        Edd = np.zeros((self.N, self.nh))  # d^2/d(theta)^2
        Edd[:, 1:] = -np.repeat(j, 2)[None, :] ** 2 * E[:, 1:]
        self.E, self.Ed, self.Edd = E, Ed, Edd
        # for the Jacobian: the AFT analysis as a matrix (nh x N; what analyse() does by FFT)
        # and the three synthesis matrices stacked, so dG/dQ is one matrix product
        self._Fa = np.vstack([np.full((1, self.N), 1.0 / self.N), (2.0 / self.N) * E[:, 1:].T])
        self._Ecat = np.vstack([E, Ed, Edd])
        self._Fw = np.empty((self.nh, 3 * self.N))
        # derivative operator on coefficients (per unit w_b): (a, b) -> j (b, -a)
        D = np.zeros((self.nh, self.nh))
        for jj in j:
            D[2 * jj - 1, 2 * jj] = jj
            D[2 * jj, 2 * jj - 1] = -jj
        self.D = D
        M, C, K = system.matrices(closed=False)
        self.M, self.C, self.K = M, C, K
        self._LK, self._LC, self._LM = self._linear_parts()
        self.F, self.Fv = self._forcing(system)
        self._g = np.empty(self.N)
        self._dz = np.empty(self.N)
        self._dv = np.empty(self.N)
        self._da = np.empty(self.N)

    def retarget(self, system: DynamicSystem) -> HarmonicBalance:
        """The same discretisation (and weights) for another parameter set (cheap copy)."""
        import copy

        new = copy.copy(self)
        new.system = system
        new.M, new.C, new.K = system.matrices(closed=False)
        new._LK, new._LC, new._LM = new._linear_parts()
        new.F, new.Fv = new._forcing(system)
        new._g, new._dz = np.empty(self.N), np.empty(self.N)
        new._dv, new._da = np.empty(self.N), np.empty(self.N)
        new._Fw = np.empty_like(self._Fw)
        return new

    def _forcing(self, system: DynamicSystem):
        """``(F, Fv)``: the balanced forcing is ``F + w_b Fv``.

        ``F``: the base displacement ``z_H = Z_H sin(k w_b t)`` (its sine harmonic ``k``)
        and the belt's constant moment; ``Fv``: the base velocity ``z_H' = Z_H k w_b
        cos(k w_b t)`` per unit ``w_b`` (the payload's damping to the base, damping model
        ``relative``; zero otherwise).
        """
        P = system.P
        F = np.zeros(self.n_unknowns)
        Fv = np.zeros(self.n_unknowns)
        bf, bv = system.base_forcing(), system.base_velocity_forcing()
        if self.k <= self.H:
            for row in range(2):
                F[row * self.nh + 2 * self.k] = bf[row] * P[I_ZH]  # sin(k w_b t)
                Fv[row * self.nh + 2 * self.k - 1] = bv[row] * P[I_ZH] * self.k  # cos
        F[self.nh] += P[I_FW]
        return F, Fv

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

    def synthesise(self, coef: np.ndarray, n: int | None = None) -> np.ndarray:
        """Samples of a coefficient vector on ``n`` uniform points of a base period (FFT)."""
        n = self.N if n is None else int(n)
        m = n // 2 + 1
        X = np.zeros(m, complex)
        X[0] = coef[0] * n
        hm = min(self.H, m - 1)
        X[1:hm + 1] = 0.5 * n * (coef[1:2 * hm:2] - 1j * coef[2:2 * hm + 1:2])
        return np.fft.irfft(X, n=n)

    def _linear_parts(self):
        """Constant pieces of the linear operator: ``L(w) = L_K + w L_C - w^2 L_M``."""
        nh = self.nh
        jj = np.zeros(nh)
        jj[1::2] = np.arange(1, self.H + 1)
        jj[2::2] = np.arange(1, self.H + 1)
        I2 = np.diag(jj ** 2)
        LK = np.kron(self.K, np.eye(nh))
        LM = np.kron(self.M, I2)
        LC = np.kron(self.C, self.D)
        return LK, LC, LM

    def linear_operator(self, w: float) -> np.ndarray:
        """Dynamic stiffness of the linear (open-state) part of Eq. (22), ``(2 nh)^2``."""
        return self._LK + w * self._LC - (w * w) * self._LM

    def linear_operator_dw(self, w: float) -> np.ndarray:
        """``d L / d w_b``."""
        return self._LC - (2.0 * w) * self._LM

    # --- the residual ---------------------------------------------------------
    def time_samples(self, Q: np.ndarray, w: float):
        """``z_r``, ``z_r'`` and ``z_r''`` at the AFT samples."""
        qr = Q[self.nh:]
        return self.E @ qr, w * (self.Ed @ qr), w * w * (self.Edd @ qr)

    def _kernel(self, Q, w):
        zr, vr, ar = self.time_samples(Q, w)
        dt = 2.0 * math.pi / w / self.N
        flange_force_kernel(zr, vr, ar, dt, self.system.P, self.mode, self._g, self._dz,
                            self._dv, self._da)
        return vr, ar, dt

    def residual(self, Q: np.ndarray, frequency_hz: float, jacobian: bool = True,
                 hill: bool = False):
        """Weighted HBM residual of Eq. (22) and its derivatives.

        Parameters
        ----------
        Q : array (2 (2H+1),)
            Coefficients of ``z`` then ``z_r`` (m).
        frequency_hz : excitation frequency ``f``.
        jacobian : also return ``dR/dQ`` and ``dR/df`` (analytic, AFT).
        hill : also return the nonlinear velocity Jacobian block for Hill's method.

        Returns
        -------
        R : weighted residual (dimensionless, ``1`` ~ the base forcing)
        J : ``dR/dQ`` (weighted, per metre), when ``jacobian``
        dRdf : ``dR/df`` (weighted, per Hz), when ``jacobian``
        Cnl : ``(Cv, Ca)``: ``dG`` per unit ``z_r'`` and ``z_r''`` perturbation coefficients
            (unweighted), for Hill's method, when ``hill``
        """
        w = self.omega(frequency_hz)
        L = self.linear_operator(w)
        vr, ar, dt = self._kernel(Q, w)
        nh = self.nh
        G = np.zeros(self.n_unknowns)
        G[nh:] = self.analyse(self._g)
        R = (L @ Q + G - self.F - w * self.Fv) * self.row_weight
        if not jacobian:
            return R
        J = L.copy()
        N, Fa, Fw = self.N, self._Fa, self._Fw
        np.multiply(Fa, self._dz, out=Fw[:, :N])
        np.multiply(Fa, w * self._dv, out=Fw[:, N:2 * N])
        np.multiply(Fa, (w * w) * self._da, out=Fw[:, 2 * N:])
        J[nh:, nh:] += Fw @ self._Ecat
        J *= self.row_weight[:, None]
        # d/dw at fixed coefficients: z_r' ~ w, z_r'' ~ w^2; the cell width dt ~ 1/w
        # (the sub-cell quadrature's own w-dependence is of its truncation order: left out)
        dGdw = np.zeros(self.n_unknowns)
        dGdw[nh:] = self.analyse(self._dv * vr / w + self._da * 2.0 * ar / w)
        dRdf = ((self.linear_operator_dw(w) @ Q + dGdw - self.Fv) * self.row_weight
                * (2.0 * math.pi / self.k))
        if not hill:
            return R, J, dRdf
        Cv = self.analyse(self._dv[:, None] * self.E)
        Ca = self.analyse(self._da[:, None] * self.E)
        return R, J, dRdf, (Cv, Ca)

    # --- solving -------------------------------------------------------------
    def solve(self, Q0: np.ndarray, frequency_hz: float, tol: float = 1e-9,
              max_iter: int = 40) -> HBMSolution:
        """Newton (with backtracking) on the HBM residual at fixed frequency.

        ``tol``: residual bound (scaled max-norm, in (0, 1)); ``max_iter``: Newton
        iterations (the budget of the call, >= 1).
        """
        tol, max_iter = check_solve_settings(tol, max_iter)
        Q = np.array(Q0, float)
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
        return HBMSolution(frequency_hz, self.k, self.H, Q.reshape(2, self.nh).copy(), ok,
                           res, it, msg)

    def guess_from_samples(self, x: np.ndarray) -> np.ndarray:
        """Coefficients from states sampled uniformly over one period ``k T`` (shape (n, >=2))."""
        n = x.shape[0]
        X = np.fft.rfft(x[:, :2], axis=0) / n
        Q = np.zeros((2, self.nh))
        hm = min(self.H, X.shape[0] - 1)
        Q[:, 0] = X[0].real
        Q[:, 1:2 * hm:2] = 2.0 * X[1:hm + 1].real.T
        Q[:, 2:2 * hm + 1:2] = -2.0 * X[1:hm + 1].imag.T
        return Q.ravel()

    def embed(self, Q: np.ndarray, H_from: int, k_from: int) -> np.ndarray:
        """Coefficients of another discretisation (``H_from``, ``k_from``) in this one."""
        nh_from = 2 * H_from + 1
        Qf = np.asarray(Q, float).reshape(2, nh_from)
        out = np.zeros((2, self.nh))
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
        """Samples of ``z`` and ``z_r`` over one base period, shape (n, 2)."""
        n = max(4 * self.N, 1024) if n is None else n
        Q = np.asarray(Q).reshape(2, self.nh)
        return np.stack([self.synthesise(Q[0], n), self.synthesise(Q[1], n)], axis=1)

    def amplitude(self, Q: np.ndarray) -> float:
        """Half the peak-to-peak of the payload displacement ``z`` (m)."""
        z = self.waveform(Q)[:, 0]
        return 0.5 * float(z.max() - z.min())

    def hill_multipliers(self, Q: np.ndarray, frequency_hz: float, J=None, Cnl=None):
        """Floquet multipliers by Hill's method, spurious exponents filtered.

        Returns the ``4`` multipliers ``exp(lambda k T)`` of the retained exponents.
        """
        w = self.omega(frequency_hz)
        if J is None or Cnl is None:
            _, J, _, Cnl = self.residual(Q, frequency_hz, hill=True)
        Cv, Ca = Cnl
        n, nh = self.n_unknowns, self.nh
        J0 = J / self.row_weight[:, None]  # unweighted
        D1 = np.zeros((n, n))
        D2 = np.zeros((n, n))
        for d in range(2):
            for e in range(2):
                D2[d * nh:(d + 1) * nh, e * nh:(e + 1) * nh] = self.M[d, e] * np.eye(nh)
                D1[d * nh:(d + 1) * nh, e * nh:(e + 1) * nh] = (
                    2.0 * w * self.M[d, e] * self.D + self.C[d, e] * np.eye(nh))
        # the sub-cell terms in z_r'' add lambda (2 w Ca D) and lambda^2 Ca
        D1[nh:, nh:] += Cv + 2.0 * w * Ca @ self.D
        D2[nh:, nh:] += Ca
        # first-order companion form in standard form: [u, lam u], with D2 (the mass,
        # invertible) moved to the left: one LU of n x n, then LAPACK's dgeev on 2n x 2n
        # (about 1.5x (H = 10) to 2.5x (H = 20) cheaper than QZ on the pencil)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu = sla.lu_factor(D2, check_finite=False)
            A[n:, :n] = -sla.lu_solve(lu, J0, check_finite=False)
            A[n:, n:] = -sla.lu_solve(lu, D1, check_finite=False)
        if np.all(np.isfinite(A)):
            # dgeev directly: right vectors only, no complex copies or normalisation (the
            # score below is scale-free); a complex pair's vector is (re, im) in j, j+1
            wr, wi, _, vr, info = sla.lapack.dgeev(A, compute_vl=0, compute_vr=1,
                                                   overwrite_a=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"Hill eigenproblem: dgeev info = {info}")
            lam = wr + 1j * wi
            U = vr[:n] ** 2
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
            U = np.abs(V[:n]) ** 2
        good = np.isfinite(lam)
        lam, U = lam[good], U[:, good]
        hidx = np.zeros(nh)
        hidx[1::2] = np.arange(1, self.H + 1)
        hidx[2::2] = np.arange(1, self.H + 1)
        hw = np.concatenate([hidx, hidx])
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
            if len(keep) == 4:
                break
        mu = np.exp(lam[keep] * (2.0 * math.pi / w))
        real = np.abs(mu.imag) < 1e-2 * np.maximum(np.abs(mu), 1e-300)
        mu[real] = mu[real].real
        return mu
