"""Hill's method in its faster form (standard dgeev after one LU of the mass) keeps its results.

Reference: the quadratic eigenproblem's companion pencil solved by QZ
(``scipy.linalg.eig(A, B)``), as the multipliers were computed before, with the
same filtering of the truncation-born exponents; and the Jacobian's single matrix
product against the FFT analysis it replaced. No timing here: the speed is
measured, side by side with pyHarm, by benchmarks/peer_pyharm.py.
"""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.solvers.hbm import HarmonicBalance


def _qz_multipliers(hb, Q, f):
    """The pre-speed-up Hill multipliers: QZ on the pencil (A, B), complex eigenvectors."""
    w = hb.omega(f)
    _, J, _, (Cv, Ca) = hb.residual(Q, f, hill=True)
    n, nh = hb.n_unknowns, hb.nh
    J0 = J / hb.row_weight[:, None]
    D1, D2 = np.zeros((n, n)), np.zeros((n, n))
    for d in range(2):
        for e in range(2):
            D2[d * nh:(d + 1) * nh, e * nh:(e + 1) * nh] = hb.M[d, e] * np.eye(nh)
            D1[d * nh:(d + 1) * nh, e * nh:(e + 1) * nh] = (
                2.0 * w * hb.M[d, e] * hb.D + hb.C[d, e] * np.eye(nh))
    D1[nh:, nh:] += Cv + 2.0 * w * Ca @ hb.D
    D2[nh:, nh:] += Ca
    A, B = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -J0
    A[n:, n:] = -D1
    B[:n, :n] = np.eye(n)
    B[n:, n:] = D2
    lam, V = sla.eig(A, B)
    U = np.abs(V[:n]) ** 2
    hidx = np.zeros(nh)
    hidx[1::2] = hidx[2::2] = np.arange(1, hb.H + 1)
    score = (np.concatenate([hidx, hidx]) @ U) / U.sum(axis=0)
    keep = []
    for i in np.argsort(score):
        d = lam[keep] - lam[i]
        m = np.round(d.imag / w)
        if not (keep and np.any((m != 0) & (np.abs(d.imag - m * w) < 2e-2 * w)
                                & (np.abs(d.real) < 2e-2 * w))):
            keep.append(int(i))
        if len(keep) == 4:
            break
    return np.exp(lam[keep] * (2.0 * math.pi / w))


@pytest.mark.parametrize("f, k, mu", [(120.0, 1, 0.0), (230.0, 1, 0.0), (250.0, 2, 0.0),
                                      (150.0, 1, 0.2)])
def test_hill_multipliers_match_the_qz_reference(f, k, mu):
    from clampband.analysis.branches import start_from_time

    params = JointParameters().replace(mu=mu)
    system = DynamicSystem.from_params(params)
    hb = HarmonicBalance(system, 10 * k, k)
    # a converged period-1 orbit from the time solver's steady state (period-k: embedded)
    hb1 = HarmonicBalance(system, 10)
    ss = start_from_time(params, f)
    x = ss.x[:len(ss.x) // max(ss.period_multiple, 1)] if ss.period_multiple > 1 else ss.x
    sol = hb1.solve(hb1.guess_from_samples(x), f)
    assert sol.converged, sol.message
    Q = hb.embed(sol.coefficients.ravel(), 10, 1)
    if k > 1:  # a small subharmonic part, so the odd harmonics of f/k enter the Jacobian
        Q[3] += 1e-5
    new = np.sort_complex(hb.hill_multipliers(Q, f))
    ref = np.sort_complex(_qz_multipliers(hb, Q, f))
    # the two LAPACK paths differ by the eigenvalues' conditioning (1e-7..2e-6 here, the
    # flange being 1e-5 of the payload's mass), far inside Hill's own truncation error
    # (~1e-2 against shooting at H = 10)
    assert np.allclose(np.sort(np.abs(new)), np.sort(np.abs(ref)), rtol=1e-5, atol=1e-9)
    assert np.allclose(np.prod(new + 1.0).real, np.prod(ref + 1.0).real, rtol=1e-5, atol=1e-9)


def test_jacobian_product_equals_the_fft_analysis():
    hb = HarmonicBalance(DynamicSystem.from_params(JointParameters()), 10)
    rng = np.random.default_rng(1)
    Q = np.zeros(hb.n_unknowns)
    Q[hb.nh] = -2e-6
    Q[hb.nh + 1:hb.nh + 7] = 3e-5 * rng.standard_normal(6)
    Q[1:5] = 1e-3 * rng.standard_normal(4)
    f = 140.0
    w = hb.omega(f)
    _, J, _ = hb.residual(Q, f)
    Jg = hb.analyse(hb._dz[:, None] * hb.E + (w * hb._dv)[:, None] * hb.Ed
                    + (w * w * hb._da)[:, None] * hb.Edd)
    L = hb.linear_operator(w).copy()
    L[hb.nh:, hb.nh:] += Jg
    assert np.allclose(J, L * hb.row_weight[:, None], rtol=1e-12, atol=1e-12 * np.abs(L).max())
    assert np.count_nonzero(np.abs(Jg) > 0) > 10  # the contact is crossed: Jg is not trivial
