"""The exact solver's general path: any MechanicalSystem (sector models, structures).

Eq. (22) as an assembly must give what the Eq. (22) kernels give (one sector and
three alike), and an assembly with other base inputs and a two-mass payload must
agree with itself written in other coordinates and with the time integrator.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model import LinearStructure, MechanicalSystem, paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M, HarmonicBase
from clampband.solvers.base import get_solver

P0 = JointParameters()
EXACT = get_solver("exact")
# 300 Hz: a period-2 response (the baseline's period doubling near 213.5 Hz,
# tests/test_exact_shooting.py); the others period 1 (122 Hz: the resonance)
FREQS = (100.0, 122.0, 250.0, 300.0, 400.0)


@pytest.fixture(scope="module")
def eq22():
    """The Eq. (22) kernels' steady states from rest at FREQS."""
    solver = EXACT(DynamicSystem.from_params(P0))
    return {f: solver.solve(f) for f in FREQS}


def _amp(ss, dof=0):
    return 0.5 * float(np.ptp(ss.x[:, dof]))


def _matched(ref, mult, tol):
    """Every multiplier of ``ref`` has one of ``mult`` within ``tol`` (each used once)."""
    left = list(np.asarray(mult, complex))
    for mu in np.asarray(ref, complex):
        i = int(np.argmin([abs(mu - v) for v in left]))
        if abs(mu - left[i]) > tol:
            return False
        left.pop(i)
    return True


def test_exact_takes_assemblies():
    assert EXACT.takes_assemblies and EXACT.resolves_contact_states


@pytest.mark.parametrize("f", FREQS)
def test_eq22_assembly_equals_the_eq22_kernels(eq22, f):
    ref = eq22[f]
    ss = EXACT(paper_system(P0), excitation=HarmonicBase(PAPER_AMPLITUDE_M)).solve(f)
    assert ref.ok and ss.ok, ss.message
    assert ss.period_multiple == ref.period_multiple
    assert _amp(ss) == pytest.approx(_amp(ref), rel=1e-10)
    assert _amp(ss, 1) == pytest.approx(_amp(ref, 1), rel=1e-10)
    assert np.all(np.abs(ss.x0 - ref.x0) <= 1e-10 * np.abs(ref.x).max(axis=0))
    assert np.array_equal(ss.extra["state_codes"], ref.extra["state_codes"])
    assert ss.extra["stick_phases"] == ref.extra["stick_phases"]
    assert len(ss.extra["multipliers"]) == 4
    assert _matched(ref.extra["multipliers"], ss.extra["multipliers"], 1e-8)
    assert ss.floquet_max_abs == pytest.approx(ref.floquet_max_abs, abs=1e-8)


@pytest.mark.parametrize("f", (100.0, 300.0, 400.0))
def test_three_sectors_move_as_eq22(eq22, f):
    """Three equal sectors move alike: each one's states are Eq. (22)'s, so is the payload.

    Their closed-state modes include a repeated eigenvalue (two antisymmetric flange
    modes) 5e-8 from the symmetric one: taking the three for one repeated eigenvalue
    (a loose clustering) put 1e-4 into the nm stick opening and 2e-10 into the
    payload amplitude, which this test sees.
    """
    ref = eq22[f]
    ss = EXACT(paper_system(P0, sectors=3), excitation=PAPER_AMPLITUDE_M).solve(f)
    assert ss.ok and ss.period_multiple == ref.period_multiple
    assert _amp(ss) == pytest.approx(_amp(ref), rel=1e-10)
    codes = ss.extra["state_codes"]
    assert codes.shape == (len(ref.t), 3)
    for i in range(3):
        assert np.array_equal(codes[:, i], ref.extra["state_codes"])
        assert _amp(ss, 1 + i) == pytest.approx(_amp(ref, 1), rel=1e-10)
    assert ss.extra["stick_zr_min"] == pytest.approx(ref.extra["stick_zr_min"], rel=1e-6)
    assert len(ss.extra["multipliers"]) == 8
    assert _matched(ref.extra["multipliers"], ss.extra["multipliers"], 1e-8)
    assert ss.floquet_max_abs == pytest.approx(ref.floquet_max_abs, abs=1e-8)


@pytest.mark.parametrize("f", (122.0, 300.0))
def test_five_sectors_large_system_path(f):
    """Five sectors (12 states: the BLAS products, the large-system Newton, four equal
    antisymmetric modes) converged tighter than the default on both sides."""
    ref = EXACT(DynamicSystem.from_params(P0), newton_tol=1e-12).solve(f)
    ss = EXACT(paper_system(P0, sectors=5), excitation=PAPER_AMPLITUDE_M, newton_tol=1e-12).solve(f)
    assert ss.ok and ss.period_multiple == ref.period_multiple
    assert _amp(ss) == pytest.approx(_amp(ref), rel=1e-10)
    for i in range(5):
        assert np.array_equal(ss.extra["state_codes"][:, i], ref.extra["state_codes"])
    assert _matched(ref.extra["multipliers"], ss.extra["multipliers"], 1e-8)
    assert ss.floquet_max_abs == pytest.approx(ref.floquet_max_abs, abs=1e-8)


def test_shoot_and_simulate_on_the_assembly(eq22):
    ref = eq22[300.0]
    ds = DynamicSystem.from_params(P0)
    gen = EXACT(paper_system(P0), excitation=PAPER_AMPLITUDE_M)
    ok, x, mu, amp = gen.shoot(300.0, ref.x0, 2)
    ok2, x2, mu2, amp2 = EXACT(ds).shoot(300.0, ref.x0, 2)
    assert ok and ok2
    assert amp == pytest.approx(amp2, rel=1e-10)
    assert _matched(mu2, mu, 1e-8)
    schedule = [(120.0, 0.05), (125.0, 0.05)]
    t, xs, fs, codes = gen.simulate(schedule, samples_per_period=64)
    t2, xs2, fs2, codes2 = EXACT(ds).simulate(schedule, samples_per_period=64)
    assert np.array_equal(t, t2) and np.array_equal(fs, fs2)
    # the general path ends a bracketed root with a Newton step (to rounding); the Eq. (22)
    # kernels stop at t_tol = 1e-13 s, a switch's timing that moves the flange's velocity
    # by up to 5e-9 of its scale (measured) after a switch with a jump in acceleration
    assert np.all(np.abs(xs - xs2) <= 1e-8 * np.abs(xs2).max(axis=0))
    assert np.array_equal(codes, codes2)


def payload_chain(p: JointParameters, relative: bool, masses: int = 1, share: float = 0.5,
                  f2_hz: float = 150.0, zeta: float = 0.02) -> MechanicalSystem:
    """Eq. (22) with a chain of ``masses`` more payload masses on springs and dampers above z.

    ``share`` of the payload mass is split equally over the chain. ``relative``: the
    chain's DOFs measured from the base (``q - z_H``), so that the base enters through
    all three inputs: ``b`` and ``b_v`` (the first spring and damper, from ``z``) and
    ``b_a = -m_i`` (inertia); else absolute, with the base on the shell only. The two
    are one physical system. One mass: 3 DOFs (the Eq. (22) sized kernels' loops);
    four: 6 DOFs, 12 states (the BLAS products and the large-system Newton).
    """
    s = paper_system(p).structure
    n = 2 + masses
    w_m = s.M[0, 0]
    mi = share * w_m / masses
    k2 = mi * (2.0 * math.pi * f2_hz) ** 2
    c2 = 2.0 * zeta * math.sqrt(k2 * mi)
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    M[:2, :2], C[:2, :2], K[:2, :2] = s.M, s.C, s.K
    M[0, 0] = (1.0 - share) * w_m
    chain = [0] + list(range(2, n))
    for i in chain[1:]:
        M[i, i] = mi
    for a, c in zip(chain[:-1], chain[1:]):
        for A, v in ((K, k2), (C, c2)):
            A[a, a] += v
            A[c, c] += v
            A[a, c] -= v
            A[c, a] -= v
    b, bv, ba = np.zeros(n), np.zeros(n), np.zeros(n)
    b[:2], bv[:2] = s.base, s.base_velocity
    if relative:
        b[0] += k2
        b[2] -= k2
        bv[0] += c2
        bv[2] -= c2
        ba[2:] = -mi
    names = ("z", "z_r") + tuple(f"z{i}" for i in range(2, n))
    st = LinearStructure(M=M, C=C, K=K, base=b, dof_names=names, base_velocity=bv,
                         base_acceleration=ba, name="payload chain")
    return MechanicalSystem(st, paper_system(p).joints, name="Eq. (22), payload chain")


@pytest.mark.parametrize("masses, f", [(1, 100.0), (1, 180.0), (1, 250.0), (4, 100.0),
                                       (4, 300.0)])
def test_base_velocity_and_acceleration_inputs(masses, f):
    """Relative coordinates q - z_H (b, b_v and b_a all nonzero) give the same motion."""
    a = EXACT(payload_chain(P0, False, masses), excitation=PAPER_AMPLITUDE_M).solve(f)
    b = EXACT(payload_chain(P0, True, masses), excitation=PAPER_AMPLITUDE_M).solve(f)
    assert a.ok and b.ok and a.period_multiple == b.period_multiple
    n = 2 + masses
    w = 2.0 * math.pi * f
    x = b.x.copy()
    x[:, 2:n] += PAPER_AMPLITUDE_M * np.sin(w * b.t)[:, None]
    x[:, n + 2:] += PAPER_AMPLITUDE_M * w * np.cos(w * b.t)[:, None]
    assert np.all(np.abs(x - a.x) <= 1e-8 * np.abs(a.x).max(axis=0))
    assert b.floquet_max_abs == pytest.approx(a.floquet_max_abs, abs=1e-8)


@pytest.mark.parametrize("masses, f", [(1, 100.0), (1, 250.0), (4, 140.0)])
def test_payload_chain_agrees_with_the_time_integrator(masses, f):
    """As for Eq. (22) (tests/test_exact_shooting.py): the smoothed law with eps = 1e-5
    within 0.5 % of the exact one, same period multiple."""
    ex = EXACT(payload_chain(P0, True, masses), excitation=PAPER_AMPLITUDE_M).solve(f)
    ti = get_solver("time")(payload_chain(JointParameters(eps=1e-5), True, masses),
                            excitation=PAPER_AMPLITUDE_M).solve(f)
    assert ex.ok and ti.ok, (ex.message, ti.message)
    assert ti.period_multiple == ex.period_multiple
    for dof in (0, 1, 2 + masses - 1):
        assert abs(_amp(ti, dof) - _amp(ex, dof)) <= 5e-3 * _amp(ex, dof)


def unequal_sectors(p: JointParameters) -> MechanicalSystem:
    """Two sectors that move differently: the second's friction halved, contact twice as
    stiff, and the flanges coupled through mass (20 % of a flange's) and stiffness (so a
    sticking flange's holding force depends on the other's motion)."""
    ms = paper_system(p, sectors=2)
    s = ms.structure
    M, K = s.M.copy(), s.K.copy()
    M[1, 2] = M[2, 1] = 0.2 * M[1, 1]
    k = 0.1 * K[1, 1]
    K[1, 1] += k
    K[2, 2] += k
    K[1, 2] -= k
    K[2, 1] -= k
    j1, j2 = ms.joints
    j2 = dataclasses.replace(j2, mu=0.5 * j2.mu, k_p=2.0 * j2.k_p)
    st = LinearStructure(M=M, C=s.C, K=K, base=s.base, dof_names=s.dof_names,
                         base_velocity=s.base_velocity, name="coupled unequal sectors")
    return MechanicalSystem(st, (j1, j2), name="Eq. (22), two unequal sectors")


@pytest.mark.parametrize("f", (100.0, 250.0, 400.0))
def test_unequal_coupled_sectors_agree_with_the_time_integrator(f):
    """The sectors' states differ at times (mixed combined states), and the exact and the
    smoothed solutions agree on every DOF."""
    solver = EXACT(unequal_sectors(P0), excitation=PAPER_AMPLITUDE_M)
    ex = solver.solve(f)
    ti = get_solver("time")(unequal_sectors(JointParameters(eps=1e-5)),
                            excitation=PAPER_AMPLITUDE_M).solve(f)
    assert ex.ok and ti.ok, (ex.message, ti.message)
    assert ti.period_multiple == ex.period_multiple
    # the sectors do move differently
    assert np.abs(ex.x[:, 1] - ex.x[:, 2]).max() > 1e-2 * _amp(ex, 1)
    for dof in (0, 1, 2):
        assert abs(_amp(ti, dof) - _amp(ex, dof)) <= 2e-3 * _amp(ex, dof)
    codes = ex.extra["state_codes"]
    assert codes.shape == (len(ex.t), 2)
    assert {0, 3} <= set(codes[:, 0]) and {0, 3} <= set(codes[:, 1])
    assert np.any(codes[:, 0] != codes[:, 1])


def test_two_threads_share_the_table():
    """Up and down sweeps in two threads (solvers of one system share its state table,
    filled as they go) give what they give one after the other."""
    import threading

    from clampband.analysis.stepping import stepped_sine

    freqs = np.arange(110.0, 135.0, 2.0)

    def run(system, fr, out):
        out.extend(_amp(ss) for ss in stepped_sine(EXACT(system, excitation=PAPER_AMPLITUDE_M), fr))

    seq_up, seq_down = [], []
    run(paper_system(P0, sectors=2), freqs, seq_up)
    run(paper_system(P0, sectors=2), freqs[::-1], seq_down)
    shared = paper_system(P0, sectors=2)  # a fresh system: an empty table
    up, down = [], []
    th = [threading.Thread(target=run, args=(shared, freqs, up)),
          threading.Thread(target=run, args=(shared, freqs[::-1], down))]
    for t in th:
        t.start()
    for t in th:
        t.join()
    assert up == seq_up and down == seq_down


@pytest.mark.parametrize("make, match", [
    (lambda: EXACT(paper_system(P0)), "excitation: a MechanicalSystem needs"),
    (lambda: EXACT(paper_system(P0), excitation=PAPER_AMPLITUDE_M, rtol=1e-6), "rtol"),
    (lambda: EXACT(paper_system(P0), excitation=PAPER_AMPLITUDE_M, kmax=0), "kmax"),
    (lambda: EXACT(paper_system(P0), excitation=-1.0), r"amplitude_m = -1.0; allowed"),
    (lambda: EXACT(paper_system(P0), excitation=PAPER_AMPLITUDE_M).solve(
        100.0, [0.0, 0.0, 0.0, 0.0, 0.0]),
     "x0 = .*expected 4 finite numbers"),
    (lambda: EXACT(paper_system(P0), excitation=PAPER_AMPLITUDE_M).solve(-5.0), "frequency_hz"),
])
def test_bad_input(make, match):
    with pytest.raises(InputError, match=match):
        make()
