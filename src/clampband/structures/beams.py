"""Beam models of a payload or an adapter: axial bars or planar Timoshenko beams.

A straight beam along the launch axis, ``elements`` equal elements over
``length_m``, section ``area_m2`` and ``I_m4``, material ``E_Pa``, ``G_Pa``,
``rho_kg_m3``, and lumped masses at given heights. ``motion = "axial"``: two-node
bar elements, one DOF per node (``n<i>.u``, axial displacement), consistent mass.
``motion = "planar"``: Timoshenko beam elements with the axial, lateral and
rotation DOFs per node (``n<i>.u``, ``n<i>.v``, ``n<i>.rot``), the shear parameter
``Phi = 12 E I / (kappa G A l^2)`` in the stiffness and the consistent
translational and rotary mass of Euler-Bernoulli elements (adequate for
the slender elements of a few-element model).

Node 0 is the bottom (``z = 0``), node ``elements`` the top. The interface is
the bottom node's axial DOF for a payload (``interface = "bottom"``) and the top
node's for an adapter (``interface = "top"``, ``base = "bottom"``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .model import StructureModel, check_keys

_FIELDS = {"length_m": (0.0, math.inf), "elements": (1, 10_000), "E_Pa": (0.0, math.inf),
           "rho_kg_m3": (0.0, math.inf), "area_m2": (0.0, math.inf)}

#: the keys of a [beam] table, of each of its [[beam.mass]] entries and of a [chain] table
BEAM_KEYS = ("motion", "length_m", "elements", "E_Pa", "G_Pa", "rho_kg_m3", "area_m2", "I_m4",
             "shear_factor", "interface", "base", "modal_damping", "mass")
MASS_KEYS = ("z_m", "mass_kg", "I_kg_m2")
CHAIN_KEYS = ("masses_kg", "springs_N_m", "dampers_N_s_m", "absolute_dampers_N_s_m")


def _number(name: str, spec: dict, key: str, lo: float, hi: float, default=None) -> float:
    v = spec.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
            or not lo < v < hi:
        raise InputError(f"{name}: beam {key} = {v!r}; allowed: ({lo:g}, {hi:g})")
    return float(v)


def _ends(name: str, spec: dict, key: str, default: str | None, n_nodes: int):
    v = spec.get(key, default)
    if v is None or v == "none":
        return ()
    if v not in ("bottom", "top"):
        raise InputError(f"{name}: beam {key} = {v!r}; allowed: bottom, top, none")
    return (0,) if v == "bottom" else (n_nodes - 1,)


def beam_structure(spec: dict, name: str = "beam") -> StructureModel:
    """A :class:`StructureModel` from a beam table (see the module docstring)."""
    if not isinstance(spec, dict):
        raise InputError(f"{name}: [beam] must be a table")
    check_keys(name, "[beam]", spec, BEAM_KEYS)
    motion = spec.get("motion", "axial")
    if motion not in ("axial", "planar"):
        raise InputError(f"{name}: beam motion = {motion!r}; allowed: axial, planar")
    L = _number(name, spec, "length_m", 0.0, math.inf)
    ne = spec.get("elements", 8)
    if isinstance(ne, bool) or not isinstance(ne, int) or not 1 <= ne <= 10_000:
        raise InputError(f"{name}: beam elements = {ne!r}; allowed: an integer in 1..10000")
    E = _number(name, spec, "E_Pa", 0.0, math.inf)
    rho = _number(name, spec, "rho_kg_m3", 0.0, math.inf)
    A = _number(name, spec, "area_m2", 0.0, math.inf)
    nn = ne + 1
    dpn = 1 if motion == "axial" else 3
    n = nn * dpn
    K, M = np.zeros((n, n)), np.zeros((n, n))
    le = L / ne
    ka = E * A / le * np.array([[1.0, -1.0], [-1.0, 1.0]])
    ma = rho * A * le / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    if motion == "planar":
        G = _number(name, spec, "G_Pa", 0.0, math.inf)
        I = _number(name, spec, "I_m4", 0.0, math.inf)  # noqa: E741  (the symbol)
        kappa = _number(name, spec, "shear_factor", 0.0, 1.0 + 1e-12, 0.5)
        phi = 12.0 * E * I / (kappa * G * A * le ** 2)
        c = E * I / ((1.0 + phi) * le ** 3)
        kb = c * np.array([[12.0, 6 * le, -12.0, 6 * le],
                           [6 * le, (4.0 + phi) * le ** 2, -6 * le, (2.0 - phi) * le ** 2],
                           [-12.0, -6 * le, 12.0, -6 * le],
                           [6 * le, (2.0 - phi) * le ** 2, -6 * le, (4.0 + phi) * le ** 2]])
        mb = rho * A * le / 420.0 * np.array([
            [156.0, 22 * le, 54.0, -13 * le], [22 * le, 4 * le ** 2, 13 * le, -3 * le ** 2],
            [54.0, 13 * le, 156.0, -22 * le], [-13 * le, -3 * le ** 2, -22 * le, 4 * le ** 2]])
        mb += rho * I / (30.0 * le) * np.array([  # rotary inertia
            [36.0, 3 * le, -36.0, 3 * le], [3 * le, 4 * le ** 2, -3 * le, -le ** 2],
            [-36.0, -3 * le, 36.0, -3 * le], [3 * le, -le ** 2, -3 * le, 4 * le ** 2]])
    for e in range(ne):
        ia = [e * dpn, (e + 1) * dpn]
        K[np.ix_(ia, ia)] += ka
        M[np.ix_(ia, ia)] += ma
        if motion == "planar":
            ib = [e * dpn + 1, e * dpn + 2, (e + 1) * dpn + 1, (e + 1) * dpn + 2]
            K[np.ix_(ib, ib)] += kb
            M[np.ix_(ib, ib)] += mb
    for i, lump in enumerate(spec.get("mass", []) or []):
        if not isinstance(lump, dict):
            raise InputError(f"{name}: beam mass {i}: expected a table (z_m, mass_kg)")
        check_keys(name, f"[[beam.mass]] {i}", lump, MASS_KEYS)
        z = _number(name, lump, "z_m", -1e-12, L + 1e-12)
        mk = _number(name, lump, "mass_kg", 0.0, math.inf)
        node = int(round(z / le))
        if abs(node * le - z) > 1e-6 * L:
            raise InputError(f"{name}: beam mass {i} at z = {z:g} m is not at a node "
                             f"(nodes every {le:g} m)")
        M[node * dpn, node * dpn] += mk
        if motion == "planar":
            M[node * dpn + 1, node * dpn + 1] += mk
            Ir = lump.get("I_kg_m2", 0.0)
            M[node * dpn + 2, node * dpn + 2] += _number(name, {"I": Ir}, "I", -1e-300,
                                                          math.inf)
    names = []
    for i in range(nn):
        names += [f"n{i}.u"] + ([f"n{i}.v", f"n{i}.rot"] if motion == "planar" else [])
    iface_nodes = _ends(name, spec, "interface", "bottom", nn)
    base_nodes = _ends(name, spec, "base", None, nn)
    if not iface_nodes:
        raise InputError(f"{name}: beam interface = none; allowed: bottom, top")
    zeta = spec.get("modal_damping", ())
    return StructureModel(M=M, K=K, interface=tuple(i * dpn for i in iface_nodes),
                          base=tuple(i * dpn for i in base_nodes),
                          modal_damping=tuple(np.atleast_1d(zeta)) if zeta != () else (),
                          dof_names=tuple(names), name=name)


def chain_structure(spec: dict, name: str = "chain") -> StructureModel:
    """Masses in a chain joined by springs: ``masses_kg`` bottom up, ``springs_N_m`` between
    them (one fewer), the first mass the interface; optional ``dampers_N_s_m`` in parallel
    with the springs and ``absolute_dampers_N_s_m`` on each mass's absolute velocity (the
    paper's payload damping is of this kind)."""
    if not isinstance(spec, dict):
        raise InputError(f"{name}: [chain] must be a table")
    check_keys(name, "[chain]", spec, CHAIN_KEYS)
    m = np.atleast_1d(np.asarray(spec.get("masses_kg", []), float))
    k = np.atleast_1d(np.asarray(spec.get("springs_N_m", []), float))
    if m.ndim != 1 or m.size < 1 or not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise InputError(f"{name}: chain masses_kg: expected one or more masses > 0 (kg)")
    if k.size != m.size - 1 or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise InputError(f"{name}: chain springs_N_m: expected {m.size - 1} stiffnesses > 0")
    c = np.atleast_1d(np.asarray(spec.get("dampers_N_s_m", np.zeros(k.size)), float))
    if c.size != k.size or np.any(c < 0) or not np.all(np.isfinite(c)):
        raise InputError(f"{name}: chain dampers_N_s_m: expected {k.size} values >= 0")
    ca = np.atleast_1d(np.asarray(spec.get("absolute_dampers_N_s_m", np.zeros(m.size)),
                                  float))
    if ca.size != m.size or np.any(ca < 0) or not np.all(np.isfinite(ca)):
        raise InputError(f"{name}: chain absolute_dampers_N_s_m: expected {m.size} values "
                         ">= 0")
    n = m.size
    K, C = np.zeros((n, n)), np.diag(ca)
    for i in range(n - 1):
        e = np.array([[1.0, -1.0], [-1.0, 1.0]])
        K[i:i + 2, i:i + 2] += k[i] * e
        C[i:i + 2, i:i + 2] += c[i] * e
    return StructureModel(M=np.diag(m), K=K, C=C, interface=(0,),
                          dof_names=tuple(f"m{i}" for i in range(n)), name=name)
