"""The model as an assembly: structures, joint elements, systems.

Eq. (22) built as a MechanicalSystem must be the paper's system exactly, every
solver that takes assemblies must give the same answers on it, and assemblies
other than Eq. (22) (sectors, a two-mass payload) must behave as their physics says.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model import ClampBandJoint, LinearStructure, MechanicalSystem, paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.model.joint import CLOSED, CLOSING, OPENING
from clampband.model.paper import eq22_coefficients
from clampband.solvers.base import SteadyStateSolver, get_solver, resolve_problem
from clampband.solvers.time_integration import simulate

P0 = JointParameters()
SYSTEM = DynamicSystem.from_params(P0)

def _amp(ss, dof=0):
    return 0.5 * float(np.ptp(ss.x[:, dof]))


def _eq22_as_printed(closed: bool):
    """Eq. (22) written out from its coefficients, the payload row weighted by r0/2 (the
    symmetric form), in one contact state: ``M, C, K``, the base's column and the
    constant forcing (the wedge of Eq. (18) with ``f_v = (p_s/2) cot(alpha)`` closed,
    frictionless open, and the preload's moment)."""
    e = eq22_coefficients(P0)
    w = e.r0 / 2.0
    kp = e.k_p if closed else 0.0
    cr = e.c_r_closed if closed else e.c_r_open
    M = np.diag([w * e.m, e.m_r])
    C = np.array([[w * e.c, 0.0], [0.0, cr]])
    K = np.array([[w * e.k_s / 2.0, -w * e.k_s], [-e.k_s * e.r0 / 2.0, e.k_r + kp + e.k_s * e.r0]])
    base = np.array([w * e.k_s / 2.0, -e.k_s * e.r0 / 2.0])
    f_v = e.half_ps / math.tan(e.alpha_rad)
    f0 = np.array([0.0, -e.lever * f_v + e.preload_moment])
    return M, C, K, base, f0


def test_eq22_assembly_is_eq22_as_printed():
    e = eq22_coefficients(P0)
    assert e.c_pr == e.c_rp == e.c_base == 0.0  # the default damping model: no coupling
    ms = paper_system(P0)
    assert ms.dof_names == ("z", "z_r") and ms.n_joints == 1
    for state, closed in ((CLOSED, True), (OPENING, False), (CLOSING, False)):
        M, C, K, f0 = ms.linear_state((state,))
        M2, C2, K2, base, f02 = _eq22_as_printed(closed)
        for a, b in ((M, M2), (C, C2), (K, K2)):
            np.testing.assert_allclose(a, b, rtol=1e-14, atol=0.0)
        if state == CLOSED:
            np.testing.assert_allclose(f0, f02, rtol=1e-12)
        np.testing.assert_allclose(ms.structure.base, base, rtol=1e-14)
    # the packed form of the other solvers (unweighted) is the same equation
    M, C, K, _b, _f = _eq22_as_printed(True)
    Mp, Cp, Kp = SYSTEM.matrices(True)
    np.testing.assert_allclose(Mp[0], M[0] / (e.r0 / 2.0), rtol=1e-14)
    np.testing.assert_allclose(Kp, np.diag([2.0 / e.r0, 1.0]) @ K, rtol=1e-14)


def test_eq22_rest_state_and_frequencies_in_closed_form():
    # rest (z_H = 0, closed, no friction): K x = f0, solved by hand for two DOFs
    M, _C, K, _b, f0 = _eq22_as_printed(True)
    det = K[0, 0] * K[1, 1] - K[0, 1] * K[1, 0]
    rest = np.array([-K[0, 1] * f0[1], K[0, 0] * f0[1]]) / det
    ms = paper_system(P0)
    np.testing.assert_allclose(ms.rest_state()[:2], rest, rtol=1e-10)
    np.testing.assert_allclose(SYSTEM.rest[:2], rest, rtol=1e-10)  # via Eq. (23)
    assert rest[1] < 0.0 and rest[0] == pytest.approx(2.0 * rest[1], rel=1e-12)
    # natural frequencies: the roots in omega^2 of det(K - omega^2 M) = 0
    for closed in (True, False):
        M, _C, K, _b, _f = _eq22_as_printed(closed)
        a = M[0, 0] * M[1, 1]
        b = -(K[0, 0] * M[1, 1] + K[1, 1] * M[0, 0])
        c = K[0, 0] * K[1, 1] - K[0, 1] * K[1, 0]
        roots = (-b + np.array([-1.0, 1.0]) * math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
        hz = np.sqrt(roots) / (2.0 * math.pi)
        np.testing.assert_allclose(SYSTEM.eigenfrequencies_hz(closed), hz, rtol=1e-9)
        state = ms.all_closed() if closed else ms.linear_state((OPENING,))
        np.testing.assert_allclose(ms.structure.natural_frequencies_hz(state[2]), hz,
                                   rtol=1e-9)


@pytest.mark.parametrize("sectors", [2, 5])
def test_sectors_under_axial_load_move_alike_and_equal_eq22(sectors):
    ms = paper_system(P0, sectors=sectors)
    assert ms.n_dofs == 1 + sectors and ms.n_joints == sectors
    ss = get_solver("time")(ms, excitation=PAPER_AMPLITUDE_M).solve(122.0)
    ref = get_solver("time")(SYSTEM).solve(122.0)
    assert ss.ok and ss.period_multiple == ref.period_multiple
    zr = ss.x[:, 1:1 + sectors]
    np.testing.assert_allclose(zr, zr[:, :1].repeat(sectors, axis=1), rtol=0,
                               atol=1e-9 * np.abs(zr).max())
    assert _amp(ss) == pytest.approx(_amp(ref), rel=1e-7)
    assert _amp(ss, 1) == pytest.approx(_amp(ref, 1), rel=1e-7)


def _two_mass_payload(k_c: float) -> MechanicalSystem:
    """Eq. (22) with the payload split in two halves joined by a spring ``k_c`` (N/m^2)."""
    base = paper_system(P0)
    s = base.structure
    w = float(s.M[0, 0] / (derive_m := SYSTEM.P[0]))  # the payload row's weight r0/2
    M = np.zeros((3, 3))
    C = np.zeros((3, 3))
    K = np.zeros((3, 3))
    M[0, 0] = M[1, 1] = 0.5 * w * derive_m
    M[2, 2] = s.M[1, 1]
    C[1, 1], C[2, 2] = s.C[0, 0], s.C[1, 1]
    K[1:, 1:] = s.K
    K[0, 0] += w * k_c
    K[1, 1] += w * k_c
    K[0, 1] = K[1, 0] = -w * k_c
    structure = LinearStructure(M=M, C=C, K=K, base=[0.0, *s.base], dof_names=("z_top", "z",
                                "z_r"), name="two-mass payload")
    return MechanicalSystem(structure, base.joints, name="two-mass payload")


def test_a_stiff_two_mass_payload_converges_to_the_rigid_one():
    ref = _amp(get_solver("time")(SYSTEM).solve(100.0))
    errs = []
    for factor in (30.0, 300.0, 3000.0):
        ms = _two_mass_payload(factor * SYSTEM.P[2])
        ss = get_solver("time")(ms, excitation=PAPER_AMPLITUDE_M).solve(100.0)
        assert ss.ok and ss.x.shape[1] == 6
        errs.append(abs(_amp(ss, 1) / ref - 1.0))
    # the split payload's internal mode moves up as sqrt(k_c): the error falls ~1/k_c
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-3 and errs[0] / errs[2] > 100


def test_simulate_an_assembly():
    ms = paper_system(P0, sectors=3)
    t, x, f = simulate(ms, [(100.0, 0.02), (120.0, 0.01)], Z_H=PAPER_AMPLITUDE_M)
    assert x.shape == (len(t), 8) and np.all(np.isfinite(x))
    t2, x2, _ = simulate(SYSTEM, [(100.0, 0.02), (120.0, 0.01)])
    np.testing.assert_allclose(x[:, 0], x2[:, 0], rtol=0, atol=1e-8 * np.abs(x2[:, 0]).max())


# --- bad input: one line naming the part and the allowed range -----------------------
def _joint(**kw):
    base = dict(dof="u", k_p=1e9, damping_closed=1.0, lever=0.01, half_ps=1e5,
                alpha_rad=0.26, mu=0.1, eps=1e-4, preload_moment=10.0)
    base.update(kw)
    return ClampBandJoint(**base)


@pytest.mark.parametrize("make, match", [
    (lambda: LinearStructure([[1.0, 0.1], [0.0, 1.0]], np.eye(2), np.eye(2), [0, 0],
                             ("a", "b")), "M: not symmetric"),
    (lambda: LinearStructure(np.diag([1.0, -1.0]), np.eye(2), np.eye(2), [0, 0], ("a", "b")),
     "M: not positive definite"),
    (lambda: LinearStructure(np.eye(2), np.eye(2), np.diag([1.0, -1.0]), [0, 0], ("a", "b")),
     "K: not positive semi-definite"),
    (lambda: LinearStructure(np.eye(2), np.eye(3), np.eye(2), [0, 0], ("a", "b")),
     r"C: shape \(3, 3\); allowed: \(2, 2\)"),
    (lambda: LinearStructure(np.eye(2), np.eye(2), np.eye(2), [0, 0, 0], ("a", "b")),
     "base: expected 2 finite numbers"),
    (lambda: LinearStructure(np.eye(2), np.eye(2), np.eye(2), [0, 0], ("a", "a")),
     "dof_names: expected 2 unique names"),
    (lambda: _joint(mu=0.5), "locks the wedge"),
    (lambda: _joint(k_p=-1.0), r"k_p = -1.0; allowed: \(0, inf\)"),
    (lambda: _joint(alpha_rad=2.0), r"alpha_rad = 2.0; allowed"),
    (lambda: MechanicalSystem(LinearStructure(np.eye(2), np.eye(2), np.eye(2), [0, 0],
                                              ("a", "b")), (_joint(),)),
     "no DOF 'u'; allowed: a, b"),
    (lambda: MechanicalSystem(LinearStructure(np.eye(2), np.eye(2), np.eye(2), [0, 0],
                                              ("u", "b")), (_joint(), _joint())),
     "two elements act on the same DOF"),
    (lambda: paper_system(P0, sectors=0), r"sectors = 0; allowed: an integer in 1\.\.4096"),
    (lambda: resolve_problem(type("Eq22Only", (SteadyStateSolver,), {"name": "eq22-only"}),
                             paper_system(P0), 1e-3),
     "'eq22-only' takes Eq. \\(22\\) \\(a DynamicSystem\\) only; for a MechanicalSystem "
     "allowed: exact, hbm, time"),
    (lambda: get_solver("time")(paper_system(P0)), "excitation: a MechanicalSystem needs"),
    (lambda: get_solver("time")(SYSTEM, excitation=-1.0), r"amplitude_m = -1.0; allowed"),
    (lambda: get_solver("time")(paper_system(P0, sectors=2), excitation=1e-3).solve(
        100.0, [0.0] * 4), "x0 = .*expected 6 numbers"),
])
def test_bad_assemblies_are_refused_in_one_line(make, match):
    with pytest.raises(InputError, match=match) as exc:
        make()
    assert "\n" not in str(exc.value)


def test_accelerations_are_the_equations_the_time_solver_integrates():
    # MechanicalSystem.accelerations (numpy, the elements' ClampBandJoint.force) against
    # the compiled right-hand side of the time solver, on states that open and close
    from clampband.solvers.time_integration import (
        harmonic_excitation,
        kernel_system,
        state_derivative,
    )

    ms = paper_system(JointParameters(damping_model=2.0), sectors=3)
    rng = np.random.default_rng(5)
    n = ms.n_dofs
    x = rng.normal(size=(40, 2 * n)) * np.r_[np.full(n, 1e-4), np.full(n, 1e-2)]
    x[::2, 1:n] = np.abs(x[::2, 1:n])  # half the samples with the flanges open
    t = rng.uniform(0.0, 0.01, 40)
    Z, f = 1e-3, 120.0
    w = 2.0 * math.pi * f
    a = ms.accelerations(x, Z * np.sin(w * t), Z * w * np.cos(w * t))
    S, E = kernel_system(ms), harmonic_excitation(Z, f)
    out, fe = np.empty(2 * n), np.empty(ms.n_joints)
    for j in range(len(t)):
        closed = np.array([x[j, d] <= 0.0 for d in ms.joint_dofs])
        state_derivative(float(t[j]), x[j], S, closed, 0, E, fe, out)
        np.testing.assert_allclose(a[j], out[n:], rtol=1e-10, atol=1e-12 * np.abs(a).max())
