"""Harmonic balance of Eq. (22): convergence in H, agreement with time integration."""


import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.solvers.hbm import HarmonicBalance, check_hbm_arguments, single_thread_blas
from clampband.solvers.time_integration import steady_state


@pytest.fixture(scope="module")
def system():
    return DynamicSystem.from_params(JointParameters())


@pytest.fixture(scope="module")
def resonance(system):
    return steady_state(system, 122.0)


def _amp(x):
    return 0.5 * (x.max() - x.min())


def test_convergence_in_H_and_agreement_with_time(system, resonance):
    """Payload amplitude at the primary resonance (122 Hz) versus H.

    Reference: H = 80. The error is below 1 % from H = 5 and below 0.2 % at the
    default H = 20; HBM (atan law, eps = 1e-4) and the time integrator (same law)
    agree to 0.2 %.
    """
    amps = {}
    with single_thread_blas():
        for H in (5, 10, 20, 40, 80):
            hb = HarmonicBalance(system, H)
            sol = hb.solve(hb.guess_from_samples(resonance.x), 122.0)
            assert sol.converged, (H, sol.message)
            amps[H] = hb.amplitude(sol.coefficients)
    ref = amps[80]
    err = {H: abs(a - ref) / ref for H, a in amps.items()}
    assert err[5] < 1e-2
    assert err[20] < 2e-3
    t_amp = _amp(resonance.x[:, 0])
    assert abs(amps[20] - t_amp) / t_amp < 3e-3


def test_newton_from_the_linear_guess_and_subharmonic_embedding(system):
    hb = HarmonicBalance(system, 10)
    ss = steady_state(system, 400.0)
    sol = hb.solve(hb.guess_from_samples(ss.x), 400.0)
    assert sol.converged
    # the same orbit written in the base f/2 with 2H harmonics solves the k = 2 balance
    hb2 = HarmonicBalance(system, 20, 2)
    Q2 = hb2.embed(sol.coefficients.ravel(), 10, 1)
    R = hb2.residual(Q2, 400.0, jacobian=False)
    assert np.max(np.abs(R)) < 1e-6


def test_analytic_jacobian_matches_differences(system, resonance):
    hb = HarmonicBalance(system, 8)
    Q = hb.solve(hb.guess_from_samples(resonance.x), 122.0).coefficients.ravel()
    Q = Q + 1e-6 * np.random.default_rng(1).standard_normal(Q.size)
    R, J, dRdf = hb.residual(Q, 122.0)
    h = 1e-10
    for i in (0, 3, hb.nh + 1, hb.nh + 4):
        d = np.zeros_like(Q)
        d[i] = h
        fd = (hb.residual(Q + d, 122.0, False) - hb.residual(Q - d, 122.0, False)) / (2 * h)
        assert np.allclose(fd, J[:, i], rtol=1e-3, atol=1e-3 * np.max(np.abs(J[:, i])))
    fd = (hb.residual(Q, 122.0 + 1e-5, False) - hb.residual(Q, 122.0 - 1e-5, False)) / 2e-5
    assert np.allclose(fd, dRdf, rtol=1e-2, atol=1e-2 * np.max(np.abs(dRdf)))


def test_hill_multipliers_of_a_linear_state_are_exact(system):
    """Small Z_H: the joint stays closed, Eq. (22) is linear: multipliers exp(lambda_i T)."""
    s = DynamicSystem.from_params(JointParameters(), excitation=1e-9)
    hb = HarmonicBalance(s, 6)
    Q = np.zeros(hb.n_unknowns)
    Q[hb.nh] = -1e-7  # closed rest state as the guess
    sol = hb.solve(Q, 100.0)
    assert sol.converged
    mu = hb.hill_multipliers(sol.coefficients.ravel(), 100.0)
    M, C, K = s.matrices(closed=True)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    exact = np.exp(np.linalg.eigvals(A) / 100.0)
    assert np.allclose(np.sort(np.abs(mu))[-2:], np.sort(np.abs(exact))[-2:], rtol=1e-6)


@pytest.mark.parametrize("H, k", [(0, 1), (1, 0), (1.5, 1), (10, 99)])
def test_bad_harmonics_or_period_multiple(H, k):
    with pytest.raises(ValueError, match="must be an integer"):
        check_hbm_arguments(H, k)
