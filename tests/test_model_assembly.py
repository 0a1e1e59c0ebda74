"""The model as an assembly: structures, joint elements, systems.

Eq. (22) built as a MechanicalSystem must be the paper's system exactly, every
solver that takes assemblies must give the same answers on it, and assemblies
other than Eq. (22) (sectors, a two-mass payload) must behave as their physics says.
"""

from __future__ import annotations

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model import ClampBandJoint, LinearStructure, MechanicalSystem, paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M, HarmonicBase
from clampband.model.joint import CLOSED, CLOSING, OPENING
from clampband.solvers.base import SteadyStateSolver, get_solver, resolve_problem
from clampband.solvers.time_integration import simulate

P0 = JointParameters()
SYSTEM = DynamicSystem.from_params(P0)

# Outputs of the time solver before it was made generic (commit 95e0744, the
# specialised Eq. (22) integrator): amplitude (m) and period multiple at the
# default settings. The generic integrator reaches the same converged steady
# states (the differences are rounding: its operations are ordered otherwise).
BEFORE = {60.0: (0.0013055541998171181, 1), 122.0: (0.00677827789912641, 1),
          300.0: (0.0005038726695931156, 2)}


def _amp(ss, dof=0):
    return 0.5 * float(np.ptp(ss.x[:, dof]))


def test_eq22_assembly_is_the_paper_system_exactly():
    ms = paper_system(P0)
    assert ms.dof_names == ("z", "z_r") and ms.n_joints == 1
    for state, closed in ((CLOSED, True), (OPENING, False), (CLOSING, False)):
        M, C, K, f0 = ms.linear_state((state,))
        M2, C2, K2 = SYSTEM.matrices(closed, symmetric=True)
        assert np.array_equal(M, M2) and np.array_equal(C, C2) and np.array_equal(K, K2)
        fv = ms.joints[0].wedge_force({CLOSED: 0.0, OPENING: 1.0, CLOSING: -1.0}[state])
        np.testing.assert_allclose(f0, SYSTEM.constant_forcing(fv), rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(ms.structure.base * [2.0 / SYSTEM.P[4], 1.0],
                               SYSTEM.base_forcing(), rtol=1e-14)
    np.testing.assert_allclose(ms.rest_state(), SYSTEM.rest, rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(ms.structure.natural_frequencies_hz(ms.all_closed()[2]),
                               SYSTEM.eigenfrequencies_hz(True), rtol=1e-12)
    assert np.array_equal(SYSTEM.assembly.all_closed()[2], ms.all_closed()[2])


@pytest.mark.parametrize("f", sorted(BEFORE))
def test_time_solver_regression_on_eq22(f):
    ss = get_solver("time")(SYSTEM).solve(f)
    amp, k = BEFORE[f]
    assert ss.ok and ss.period_multiple == k
    assert _amp(ss) == pytest.approx(amp, rel=1e-9)


def test_assembly_and_dynamic_system_give_the_same_answer():
    a = get_solver("time")(SYSTEM).solve(122.0)
    b = get_solver("time")(paper_system(P0),
                           excitation=HarmonicBase(PAPER_AMPLITUDE_M)).solve(122.0)
    # the same kernel; the rest states differ by rounding (1e-22 m: Eq. (23) against a solve)
    assert np.all(np.abs(a.x - b.x).max(axis=0) <= 1e-8 * np.abs(a.x).max(axis=0))
    assert a.period_multiple == b.period_multiple
    # the excitation is the solver's: another amplitude, another response
    c = get_solver("time")(paper_system(P0), excitation=0.5 * PAPER_AMPLITUDE_M).solve(122.0)
    d = get_solver("time")(SYSTEM, excitation=0.5 * PAPER_AMPLITUDE_M).solve(122.0)
    assert np.all(np.abs(c.x - d.x).max(axis=0) <= 1e-8 * np.abs(c.x).max(axis=0))
    assert _amp(c) < 0.9 * _amp(a)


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
