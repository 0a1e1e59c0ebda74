"""A linear structure as an engineer brings it: whole-structure matrices and an interface.

A :class:`StructureModel` is a payload or an adapter: mass ``M``, stiffness
``K`` and damping ``C`` (or a modal damping ratio per mode) of the whole
structure in SI units (kg, N/m, N s/m; not per unit circumference), the
indices of the DOFs that attach to the joint (``interface``: axial
displacements of the interface ring's nodes, tied rigidly to one DOF by the
coupling), optionally the DOFs that sit on the base (``base``: an adapter's
bottom), and the names of its DOFs. ``C`` is absolute damping (relative to
the inertial frame, as the paper's payload damping), e.g. Rayleigh
``alpha M + beta K``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.structure import check_square, check_symmetric


@dataclass(frozen=True, eq=False)  # arrays inside: identity, not ==
class StructureModel:
    """A structure's matrices, its interface and its DOF names (checked on creation).

    Parameters
    ----------
    M, K : (n, n) symmetric; ``M`` positive definite, ``K`` positive semi-definite
    C : (n, n) symmetric positive semi-definite damping, or None
    modal_damping : damping ratio per mode (ascending frequency; the last value repeats
        for the higher modes), used when ``C`` is None
    interface : indices of the DOFs attached to the joint (axial), at least one
    base : indices of the DOFs on the base (an adapter's bottom), or empty
    dof_names : n unique names (default ``q0 .. q<n-1>``)
    name : for messages (the file's name)
    recovery : (m, n) matrix giving the ``m`` physical DOFs of the model this one was
        reduced from (Craig-Bampton), or None; ``recovery_names`` their names
    axial : indices of the DOFs that move with a rigid axial translation (default: from
        the names, see :meth:`rigid_axial`)
    """

    M: np.ndarray
    K: np.ndarray
    interface: tuple[int, ...]
    C: np.ndarray | None = None
    modal_damping: tuple[float, ...] = ()
    base: tuple[int, ...] = ()
    dof_names: tuple[str, ...] = ()
    name: str = "structure"
    recovery: np.ndarray | None = None
    recovery_names: tuple[str, ...] = ()
    axial: tuple[int, ...] = ()

    def __post_init__(self):
        M = check_square(f"{self.name}: M", self.M, None)
        n = M.shape[0]
        K = check_square(f"{self.name}: K", self.K, n)
        check_symmetric(f"{self.name}: M", M, True)
        check_symmetric(f"{self.name}: K", K, False)
        C = None
        if self.C is not None:
            C = check_square(f"{self.name}: C", self.C, n)
            check_symmetric(f"{self.name}: C", C, False)
        zeta = tuple(float(z) for z in np.atleast_1d(np.asarray(self.modal_damping, float)))
        if C is not None and zeta:
            # two damping descriptions: which one the analyses used would be a guess
            raise InputError(f"{self.name}: both a damping matrix C and modal_damping "
                             f"{list(zeta)}; allowed: one of them (C, or a ratio per mode)")
        if any(not (0.0 <= z < 1.0) for z in zeta):
            raise InputError(f"{self.name}: modal_damping {zeta}; allowed: ratios in [0, 1)")
        iface = _indices(self.name, "interface", self.interface, n)
        if not iface:
            raise InputError(f"{self.name}: interface is empty; allowed: one or more DOF "
                             f"indices in 0..{n - 1}")
        base = _indices(self.name, "base", self.base, n)
        if set(base) & set(iface):
            raise InputError(f"{self.name}: DOFs {sorted(set(base) & set(iface))} are both "
                             "interface and base")
        axial = _indices(self.name, "axial", self.axial, n) if len(self.axial) else ()
        names = tuple(str(s) for s in self.dof_names) or tuple(f"q{i}" for i in range(n))
        if len(names) != n or len(set(names)) != n:
            raise InputError(f"{self.name}: dof_names: expected {n} unique names, got "
                             f"{len(names)} ({len(set(names))} unique)")
        R, rnames = None, ()
        if self.recovery is not None:
            R = np.array(self.recovery, dtype=float)
            rnames = tuple(str(x) for x in self.recovery_names)
            if R.ndim != 2 or R.shape[1] != n or len(rnames) != R.shape[0] \
                    or not np.all(np.isfinite(R)):
                raise InputError(f"{self.name}: recovery: expected a finite (m, {n}) matrix "
                                 f"with m names, got shape {R.shape} and {len(rnames)} names")
            R.setflags(write=False)
        object.__setattr__(self, "recovery", R)
        object.__setattr__(self, "recovery_names", rnames)
        for a in (M, K) + ((C,) if C is not None else ()):
            a.setflags(write=False)
        for k, v in (("M", M), ("K", K), ("C", C), ("modal_damping", zeta),
                     ("interface", iface), ("base", base), ("dof_names", names),
                     ("axial", axial)):
            object.__setattr__(self, k, v)

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    @property
    def mass(self) -> float:
        """Total mass along the interface's direction (kg): ``r^T M r``, ``r`` all ones on
        the DOFs that move with a rigid axial translation (here: every DOF named axial or,
        when no name says, all DOFs)."""
        r = self.rigid_axial()
        return float(r @ self.M @ r)

    def rigid_axial(self) -> np.ndarray:
        """The rigid axial translation as a DOF vector: 1 on axial DOFs, 0 on others.

        The DOFs listed in ``axial`` when it is given (a Nastran model: those of the launch
        axis's component). Otherwise a DOF is axial unless its name ends in ``.v``
        (lateral) or ``.rot`` (rotation), the names of :mod:`clampband.structures.beams`,
        or it is a modal coordinate of a Craig-Bampton model (``cb_mode<j>``: the
        constraint modes carry the rigid motion).
        """
        if self.axial:
            r = np.zeros(self.n_dofs)
            r[list(self.axial)] = 1.0
            return r
        return np.array([0.0 if s.endswith((".v", ".rot")) or s.startswith("cb_mode") else 1.0
                         for s in self.dof_names])

    def output_map(self) -> dict:
        """Name -> row vector over this model's DOFs, for every DOF that can be reported: its
        own (unit rows) and, for a reduced model, the recovered physical DOFs."""
        eye = np.eye(self.n_dofs)  # one identity: each row a view of it (one per DOF: n^3)
        out = {nm: eye[j] for j, nm in enumerate(self.dof_names)}
        if self.recovery is not None:
            for nm, row in zip(self.recovery_names, self.recovery):
                out.setdefault(nm, row)
        return out

    def physical_names(self) -> tuple[str, ...]:
        """Names of the physical DOFs: the recovered ones, else its own."""
        return self.recovery_names or self.dof_names

    def damping(self) -> np.ndarray:
        """``C``, or the modal damping ``M Phi diag(2 zeta_j w_j) Phi^T M`` (rigid modes: 0)."""
        if self.C is not None:
            return np.array(self.C)
        if not self.modal_damping:
            return np.zeros_like(self.M)
        from ..model.structure import scaled_eigh

        lam, phi = scaled_eigh(self.K, self.M)
        w = np.sqrt(np.clip(lam, 0.0, None))
        z = np.array([self.modal_damping[min(j, len(self.modal_damping) - 1)]
                      for j in range(w.size)])
        Mp = self.M @ phi
        C = Mp @ np.diag(2.0 * z * w) @ Mp.T
        return 0.5 * (C + C.T)

    def natural_frequencies_hz(self, fixed: tuple[int, ...] = ()) -> np.ndarray:
        """Natural frequencies (Hz), ascending, with the DOFs ``fixed`` held (default free)."""
        from ..model.structure import scaled_eigh

        keep = np.setdiff1d(np.arange(self.n_dofs), np.asarray(fixed, int))
        lam = scaled_eigh(self.K[np.ix_(keep, keep)], self.M[np.ix_(keep, keep)],
                          eigvals_only=True)
        return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)

    def summary(self, modes: int = 6) -> dict:
        """What ``clampband structure info`` prints: sizes, interface, first modes."""
        free = self.natural_frequencies_hz()
        fixed = self.natural_frequencies_hz(self.interface + self.base)
        return {"name": self.name, "n_dofs": self.n_dofs, "dof_names": list(self.dof_names),
                "interface": [self.dof_names[i] for i in self.interface],
                "base": [self.dof_names[i] for i in self.base],
                "mass_kg": self.mass,
                "damping": ("matrix C" if self.C is not None else
                            f"modal ratios {list(self.modal_damping)}" if self.modal_damping
                            else "none"),
                "free_modes_hz": free[:modes].tolist(),
                "fixed_interface_modes_hz": fixed[:modes].tolist()}


def toml_text(value, limit: int = 60) -> str:
    """``value`` as it is written in a TOML file (``true``, ``"1:3"``, ``[0, 1]``), for
    messages: a value read from TOML is shown as the user wrote it, not as Python or
    NumPy prints it (``True``, ``np.True_``); cut to ``limit`` characters."""
    text = _toml_text(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _toml_text(value) -> str:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


def check_keys(name: str, where: str, table, allowed, elsewhere: dict | None = None) -> None:
    """Refuse a key of ``table`` (a TOML table, ``where`` its name in messages) that is not
    in ``allowed``: one line naming it, the closest allowed key and every allowed one.

    A misspelt key would otherwise be ignored silently and its default used.
    ``elsewhere`` maps keys that belong to another table to that table's name, for the
    hint.
    """
    import difflib

    allowed = tuple(allowed)
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            if elsewhere and key in elsewhere:
                hint = f"; '{key}' goes in {elsewhere[key]}"
            raise InputError(f"{name}: {where} has an unknown key '{key}'{hint} (allowed: "
                             f"{', '.join(allowed) or 'none'})")


def _indices(name: str, what: str, idx, n: int) -> tuple[int, ...]:
    msg = f"{name}: {what} = {toml_text(idx)}: expected DOF indices (integers)"
    if isinstance(idx, str | bool | np.bool_) or (
            isinstance(idx, list | tuple | np.ndarray)
            and any(isinstance(v, str | bool | np.bool_) for v in np.ravel(
                np.asarray(idx, dtype=object)))):
        raise InputError(msg)  # true is not DOF 1
    try:
        arr = np.atleast_1d(np.asarray(idx, dtype=float))
    except (TypeError, ValueError):
        raise InputError(msg) from None
    if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
        raise InputError(msg)
    vals = tuple(int(i) for i in arr.ravel())
    bad = [i for i in vals if not 0 <= i < n]
    if bad:
        raise InputError(f"{name}: {what} index {bad[0]} out of range; allowed: 0..{n - 1}")
    if len(set(vals)) != len(vals):
        raise InputError(f"{name}: {what}: repeated DOF indices")
    return vals
