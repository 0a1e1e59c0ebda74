"""Exact solver: shooting, Floquet multipliers, agreement with the time integrator."""

from __future__ import annotations

import numpy as np
import pytest

from clampband import JointParameters
from clampband.analysis.bifurcations import locate_bifurcations
from clampband.dynamics import DynamicSystem
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.solvers import _exact_kernels as K
from clampband.solvers import exact as E
from clampband.solvers.base import get_solver


@pytest.fixture(scope="module")
def baseline():
    return DynamicSystem.from_params(JointParameters())


def _amp(ss):
    return 0.5 * np.ptp(ss.x[:, 0])


@pytest.mark.parametrize("f_hz, k", [(100.0, 1), (250.0, 2)])
def test_floquet_matches_finite_difference_monodromy(baseline, f_hz, k):
    ss = E.steady_state(baseline, f_hz)
    assert ss.ok and ss.period_multiple == k
    x0 = ss.x0
    xe, M = E.periodic_map(baseline, f_hz, x0, k)
    scale = np.abs(ss.x).max(axis=0)
    assert np.all(np.abs(xe - x0) <= 1e-8 * scale)
    Mfd = np.empty((4, 4))
    for j in range(4):
        h = 1e-6 * scale[j]
        dp, dm = x0.copy(), x0.copy()
        dp[j] += h
        dm[j] -= h
        Mfd[:, j] = (E.periodic_map(baseline, f_hz, dp, k)[0]
                     - E.periodic_map(baseline, f_hz, dm, k)[0]) / (2 * h)
    # compare in scaled coordinates
    S = np.diag(1 / scale)
    Ms, Mfds = S @ M @ np.linalg.inv(S), S @ Mfd @ np.linalg.inv(S)
    np.testing.assert_allclose(Ms, Mfds, atol=1e-4 * np.abs(Ms).max())
    mu = np.sort(np.abs(np.linalg.eigvals(M)))
    mu_fd = np.sort(np.abs(np.linalg.eigvals(Mfd)))
    np.testing.assert_allclose(mu[-2:], mu_fd[-2:], rtol=1e-3)
    assert ss.floquet_max_abs == pytest.approx(mu[-1], rel=1e-6) and ss.stable


def test_stick_at_tiny_opening(baseline):
    """The ERRATA's stuck contact at z_r = 0 appears as stick at z_r = delta ~ nm."""
    ss = E.steady_state(baseline, 100.0)
    assert ss.extra["stick_phases"] >= 1
    delta = ss.extra["stick_zr_min"]
    assert 1e-12 < delta < 1e-8
    codes = ss.extra["state_codes"]
    assert {K.ST_C, K.ST_U, K.ST_S} <= set(codes)


def test_subharmonic_and_outputs(baseline):
    ss = E.steady_state(baseline, 300.0)
    assert ss.ok and ss.period_multiple == 2
    assert len(ss.t) == 2 * 256 and ss.x.shape == (512, 4)
    np.testing.assert_allclose(np.diff(ss.t), 1 / 300.0 / 256)
    assert ss.t[0] == 0.0
    np.testing.assert_allclose(ss.x[0], ss.x0, rtol=1e-12, atol=1e-18)
    assert ss.extra["closure"] < 1e-6
    assert len(ss.extra["multipliers"]) == 4


@pytest.mark.parametrize("f_hz", [100.0, 250.0, 500.0])
def test_exact_agrees_with_smoothed_time_integrator(f_hz):
    """As eps -> 0 the arctan-smoothed law tends to the exact one (within 0.5 %)."""
    exact = E.steady_state(DynamicSystem.from_params(JointParameters()), f_hz)
    time_solver = get_solver("time")
    amps = []
    for eps in (1e-4, 1e-5):
        ts = time_solver(DynamicSystem.from_params(JointParameters(eps=eps))).solve(f_hz)
        assert ts.ok, ts.message
        assert ts.period_multiple == exact.period_multiple
        amps.append(_amp(ts))
    assert abs(amps[-1] - _amp(exact)) <= 5e-3 * _amp(exact)
    # and the smaller eps is not farther away (convergence towards the exact law)
    assert abs(amps[-1] - _amp(exact)) <= abs(amps[0] - _amp(exact)) + 1e-4 * _amp(exact)


def test_sweep_carries_state_and_locates_period_doubling(baseline):
    freqs = np.arange(211.0, 217.0)
    x0, sweep = None, []
    for f in freqs:
        ss = E.steady_state(baseline, f, x0)
        sweep.append(ss)
        x0 = ss.x0
    ks = [ss.period_multiple for ss in sweep if ss.ok]
    assert ks[0] == 1 and 2 in ks
    res = locate_bifurcations(baseline, freqs, sweep, tol_hz=0.01)
    assert res["period_doublings_hz"]
    pd = res["period_doublings_hz"][0]
    assert 211.0 < pd < 216.0
    ev = [e for e in res["events"] if e["kind"] == "period_doubling"][0]
    # refined to the tolerance: the k=1 orbit is stable just below and unstable above
    solver = E.ExactSolver(baseline)
    lo = sweep[list(freqs).index(ev["bracket_hz"][0])]
    ok, x, mu, _ = solver.shoot(pd - 0.01, lo.x0, 1)
    assert ok and np.abs(mu).max() < 1.0
    ok, x, mu, _ = solver.shoot(pd + 0.01, x, 1)
    assert (not ok) or np.abs(mu).max() > 1.0


def test_bifurcations_of_an_assembly_equal_eq22s(baseline):
    """The bifurcation locator takes any system the exact solver takes: Eq. (22) as an
    assembly (the general path, paper_system) gives Eq. (22)'s period doubling."""
    from clampband.model import paper_system

    freqs = np.arange(211.0, 217.0)
    found = []
    for solver in (E.ExactSolver(baseline),
                   E.ExactSolver(paper_system(baseline.params),
                                 excitation=baseline.excitation)):
        x0, sweep = None, []
        for f in freqs:
            ss = solver.solve(f, x0)
            sweep.append(ss)
            x0 = ss.x0
        found.append(locate_bifurcations(solver, freqs, sweep, tol_hz=0.01))
    ref, res = (r["period_doublings_hz"] for r in found)
    assert ref and len(res) == len(ref)
    np.testing.assert_allclose(res, ref, atol=0.02)


def test_shooting_branches_of_an_assembly_equal_eq22s():
    """Continuation by shooting on any MechanicalSystem (the exact solver's general path):
    Eq. (22) as an assembly gives Eq. (22)'s branches and period doublings."""
    from clampband.analysis.branches import frequency_response_branches
    from clampband.model import paper_system

    p = JointParameters()
    a = frequency_response_branches(p, 190.0, 320.0, "shooting")
    b = frequency_response_branches(None, 190.0, 320.0, "shooting", system=paper_system(p),
                                    excitation=PAPER_AMPLITUDE_M)
    assert len(a.period_doublings_hz) == 2
    np.testing.assert_allclose(b.period_doublings_hz, a.period_doublings_hz, rtol=1e-8)
    assert [len(x.value) for x in b.branches] == [len(x.value) for x in a.branches]
    np.testing.assert_allclose(b.branches[0].amplitude, a.branches[0].amplitude, rtol=1e-7)
