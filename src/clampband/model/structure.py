"""A linear structure: ``M q'' + C q' + K q = b z_H + b_v z_H' + b_a z_H'' + f0``, named DOFs.

``q`` are the structure's generalised coordinates (its DOFs), ``z_H(t)`` the
base displacement (the excitation, given to the solver) and ``b`` the force
per unit base displacement that it puts on each DOF (for a structure on a
spring to the base, the spring's stiffness on that DOF). ``f0`` is a constant
load (gravity, a preload). The matrices are symmetric, ``M`` positive
definite, ``C`` and ``K`` positive semi-definite (checked).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


def check_square(name: str, a, n: int | None) -> np.ndarray:
    """``a`` as a finite square float matrix (of size ``n`` when given); one line otherwise.

    A complex matrix is refused unless every imaginary part is zero (then its real part
    is the matrix): casting would drop the imaginary parts silently.
    """
    try:
        m = np.asarray(a)
    except (TypeError, ValueError):
        m = None
    if m is not None and np.iscomplexobj(m):
        imag = float(np.max(np.abs(m.imag), initial=0.0))
        if not imag == 0.0:  # NaN too
            raise InputError(f"{name}: complex entries (largest |imaginary part| "
                             f"{imag:.3g}); allowed: real matrices")
        m = m.real
    try:
        m = np.array(a if m is None else m, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a square matrix of numbers") from None
    if m.ndim != 2 or m.shape[0] != m.shape[1] or (n is not None and m.shape[0] != n):
        want = f"({n}, {n})" if n is not None else "square"
        raise InputError(f"{name}: shape {m.shape}; allowed: {want}")
    if not np.all(np.isfinite(m)):
        raise InputError(f"{name}: has entries that are not finite")
    return m


def scaled_eigh(K: np.ndarray, M: np.ndarray | None = None, eigvals_only: bool = False,
                modes: int | None = None):
    """Eigenvalues (ascending) and mass-normalised eigenvectors of ``K phi = lam M phi``.

    Two choices, measured: the matrices are scaled to a largest entry of 1 first (with
    entries of 1e9-1e11 N/m LAPACK's reduction of a banded matrix makes subnormal
    numbers, handled in microcode: 7.2 s against 0.98 s for a 1000-DOF spring chain, the
    same eigenvalues); and the work is NumPy's (the generalised problem by the Cholesky
    factor of ``M``), which releases the GIL, where ``scipy.linalg.eigh`` holds it (a
    Ctrl-C would wait for the end of the call: 17 s for n = 2000). ``modes``: only the
    lowest ones. The eigenvalues scale back by ``s_K / s_M``, the eigenvectors by
    ``1 / sqrt(s_M)``.
    """
    K = np.asarray(K, float)
    sK = max(float(np.abs(K).max()), 1e-300)
    A = K / sK
    sM, L = 1.0, None
    if M is not None:
        M = np.asarray(M, float)
        sM = max(float(np.abs(M).max()), 1e-300)
        L = np.linalg.cholesky(M / sM)
        Li = np.linalg.inv(L)
        A = Li @ A @ Li.T
        A = 0.5 * (A + A.T)
    if eigvals_only:
        lam = np.linalg.eigvalsh(A)
        return (lam if modes is None else lam[:modes]) * (sK / sM)
    lam, y = np.linalg.eigh(A)
    if modes is not None:
        lam, y = lam[:modes], y[:, :modes]
    phi = y if L is None else np.linalg.solve(L.T, y)
    return lam * (sK / sM), phi / np.sqrt(sM)


def check_symmetric(name: str, m: np.ndarray, definite: bool) -> None:
    """``m`` symmetric and positive definite (``definite``) or semi-definite; one line."""
    scale = max(float(np.abs(m).max()), 1e-300)
    asym = float(np.abs(m - m.T).max()) / scale
    if asym > 1e-9:
        raise InputError(f"{name}: not symmetric (max |{name} - {name}^T| / max |{name}| = "
                         f"{asym:.2g}; allowed <= 1e-9)")
    lam = scaled_eigh(0.5 * (m + m.T), eigvals_only=True)
    low = float(lam.min()) / scale
    if definite and low <= 0.0:
        raise InputError(f"{name}: not positive definite (smallest eigenvalue "
                         f"{lam.min():.3g}); allowed: > 0")
    if not definite and low < -1e-9:
        raise InputError(f"{name}: not positive semi-definite (smallest eigenvalue "
                         f"{lam.min():.3g}); allowed: >= 0")


@dataclass(frozen=True, eq=False)  # arrays inside: identity, not ==
class LinearStructure:
    """Mass, damping and stiffness of a linear structure, its base input and its DOFs.

    Parameters
    ----------
    M, C, K : (n, n) arrays
        Symmetric; ``M`` positive definite, ``C`` and ``K`` positive semi-definite.
        Units are those of the DOFs (kg, N s/m, N/m for a displacement DOF, or per
        unit circumference for the paper's model).
    base : (n,) array
        Generalised force per unit base displacement ``z_H`` on each DOF.
    dof_names : n names, unique
    constant_force : (n,) array, optional
        Constant generalised load (default zero).
    base_velocity : (n,) array, optional
        Generalised force per unit base velocity ``z_H'`` (a damper to the base; default
        zero).
    base_acceleration : (n,) array, optional
        Generalised force per unit base acceleration ``z_H''`` (default zero).
    name : a label for messages
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    base: np.ndarray
    dof_names: tuple[str, ...]
    constant_force: np.ndarray | None = None
    base_velocity: np.ndarray | None = None
    name: str = "structure"
    base_acceleration: np.ndarray | None = None
    _index: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        M = check_square(f"{self.name} M", self.M, None)
        n = M.shape[0]
        C = check_square(f"{self.name} C", self.C, n)
        K = check_square(f"{self.name} K", self.K, n)
        for label, m, definite in (("M", M, True), ("C", C, False), ("K", K, False)):
            check_symmetric(f"{self.name} {label}", m, definite)
        b = np.array(self.base, dtype=float).reshape(-1)
        f0 = (np.zeros(n) if self.constant_force is None
              else np.array(self.constant_force, dtype=float).reshape(-1))
        bv = (np.zeros(n) if self.base_velocity is None
              else np.array(self.base_velocity, dtype=float).reshape(-1))
        ba = (np.zeros(n) if self.base_acceleration is None
              else np.array(self.base_acceleration, dtype=float).reshape(-1))
        for label, v in (("base", b), ("constant_force", f0), ("base_velocity", bv),
                         ("base_acceleration", ba)):
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise InputError(f"{self.name} {label}: expected {n} finite numbers, got "
                                 f"shape {v.shape}")
        names = tuple(str(s) for s in self.dof_names)
        if len(names) != n or len(set(names)) != n:
            raise InputError(f"{self.name} dof_names: expected {n} unique names, got "
                             f"{len(names)} ({len(set(names))} unique)")
        for a in (M, C, K, b, f0, bv, ba):
            a.setflags(write=False)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "base", b)
        object.__setattr__(self, "constant_force", f0)
        object.__setattr__(self, "base_velocity", bv)
        object.__setattr__(self, "base_acceleration", ba)
        object.__setattr__(self, "dof_names", names)
        object.__setattr__(self, "_index", {s: i for i, s in enumerate(names)})

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    def dof(self, name: str) -> int:
        """Index of the DOF called ``name`` (an InputError naming the valid ones)."""
        try:
            return self._index[name]
        except KeyError:
            raise InputError(f"{self.name}: no DOF '{name}'; allowed: "
                             f"{', '.join(self.dof_names)}") from None

    def natural_frequencies_hz(self, K: np.ndarray | None = None) -> np.ndarray:
        """Undamped natural frequencies (Hz), ascending, of ``K`` (default the structure's)."""
        lam = scaled_eigh(self.K if K is None else K, self.M, eigvals_only=True)
        return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
