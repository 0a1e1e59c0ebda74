"""The continuation core on closed forms: Duffing FRC folds, a linear resonance, bad input."""

import math

import numpy as np
import pytest

from clampband.analysis.continuation import ContinuationSettings, Problem, continue_branch


class Duffing1HB(Problem):
    """One-harmonic balance of x'' + 2 z x' + x + b x^3 = F cos(w t) (closed form residual).

    Unknowns (a, b) of x = a cos + b sin; frequency response
    ((1 - w^2 + 3/4 beta A^2)^2 + (2 zeta w)^2) A^2 = F^2.
    """

    n = 2

    def __init__(self, zeta=0.02, beta=1.0, F=0.1):
        self.z, self.b, self.F = zeta, beta, F

    def evaluate(self, y, w, jacobian=True):
        a, c = y
        A2 = a * a + c * c
        k = 1 - w * w + 0.75 * self.b * A2
        R = np.array([k * a + 2 * self.z * w * c - self.F, k * c - 2 * self.z * w * a])
        if not jacobian:
            return R
        dk = 1.5 * self.b * np.array([a, c])
        J = np.array([[k + dk[0] * a, 2 * self.z * w + dk[1] * a],
                      [-2 * self.z * w + dk[0] * c, k + dk[1] * c]])
        Rl = np.array([-2 * w * a + 2 * self.z * c, -2 * w * c - 2 * self.z * a])
        return R, J, Rl

    def monitor(self, y, w):
        return {"amplitude": float(np.hypot(*y))}


def test_duffing_frc_folds_match_closed_form():
    p = Duffing1HB()
    br = continue_branch(p, np.array([0.1, 0.0]), 0.5, (0.5, 2.5),
                         ContinuationSettings(ds=0.02, ds_max=0.05))
    assert br.end_reason.startswith("reached the bound")
    folds = [sp for sp in br.special if sp.kind == "fold"]
    assert len(folds) == 2
    for sp in folds:
        a, c = sp.y
        A2 = a * a + c * c
        w = sp.lam
        # fold: d(F^2)/d(A^2) = 0 along the closed-form curve at fixed w
        k = 1 - w * w + 0.75 * p.b * A2
        g = k * k + (2 * p.z * w) ** 2 + 1.5 * p.b * A2 * k
        # located to locate_tol = 1e-4 in w: g, linear in arclength, to ~1e-2 (dw ~ ds^2)
        assert abs(g) < 1e-2 * (k * k + (2 * p.z * w) ** 2)
    # every point satisfies the closed form
    A = br.amplitude
    w = br.lam
    lhs = ((1 - w ** 2 + 0.75 * A ** 2) ** 2 + (2 * 0.02 * w) ** 2) * A ** 2
    assert np.allclose(lhs, 0.01, rtol=1e-6)
    # the peak lies on the backbone w^2 = 1 + 3/4 beta A^2
    i = int(np.argmax(A))
    assert abs(w[i] ** 2 - (1 + 0.75 * A[i] ** 2)) < 2e-2


class FailingProblem(Duffing1HB):
    def evaluate(self, y, w, jacobian=True):
        if w > 0.9:
            raise RuntimeError("no solution here")
        return super().evaluate(y, w, jacobian)


def test_corrector_failure_ends_the_branch_with_a_reason():
    br = continue_branch(FailingProblem(), np.array([0.1, 0.0]), 0.5, (0.5, 2.5),
                         ContinuationSettings(ds=0.05, ds_min=1e-4, ds_max=0.1, max_steps=500))
    assert "corrector failed at the minimum step" in br.end_reason
    assert br.lam.max() <= 0.9 + 1e-9


def test_bad_settings():
    with pytest.raises(ValueError, match="ds_min"):
        ContinuationSettings(ds=1.0, ds_max=0.5).check()


def test_piecewise_linear_oscillator_closed_form():
    """1-DOF bilinear oscillator, free period: 2 w1 w2 / (w1 + w2) (ERRATA closed form).

    x'' + k(x) x = 0, k = w1^2 (x > 0), w2^2 (x <= 0). Its free oscillation is even in
    time, ``x = c0 + sum a_j cos(j w t)``; continued by the core in the amplitude
    ``a1 = lam`` (unknowns ``c0, a2..aH`` and ``w``), the frequency must stay at the closed
    form along the whole branch: it does not depend on the amplitude.
    """
    w1, w2 = 1.0, 3.0
    N, H = 512, 15
    th = 2 * math.pi * (np.arange(N) + 0.5) / N
    cos = np.cos(np.outer(np.arange(H + 1), th))  # (H + 1, N)

    class Bilinear(Problem):
        n = H + 1  # c0, a2..aH, w

        def _residual(self, y, lam):
            c = np.concatenate([[y[0], lam], y[1:H]])  # c0, a1 = lam, a2..aH
            w = y[H]
            x = c @ cos
            f = np.where(x > 0, w1 ** 2, w2 ** 2) * x
            R = 2 * (cos @ f) / N - (np.arange(H + 1) * w) ** 2 * c
            R[0] = np.mean(f)  # the mean balance: no inertia term
            return R

        def evaluate(self, y, lam, jacobian=True):
            R = self._residual(y, lam)
            if not jacobian:
                return R
            h = 1e-7
            J = np.column_stack([(self._residual(y + h * e, lam) - R) / h
                                 for e in np.eye(self.n)])
            Rl = (self._residual(y, lam + h) - R) / h
            return R, J, Rl

        def monitor(self, y, lam):
            return {"amplitude": lam}

    y0 = np.zeros(H + 1)
    y0[0], y0[H] = -0.3, 1.4  # a rough guess: the core corrects it at lam = 1
    br = continue_branch(Bilinear(), y0, 1.0, (1.0, 2.0),
                         ContinuationSettings(ds=0.05, ds_max=0.2, max_steps=200))
    assert br.end_reason.startswith("reached the bound"), br.end_reason
    assert len(br.lam) > 4 and br.lam.max() >= 2.0
    # the frequency, to the truncation error of H = 15 harmonics of a kinked signal
    assert np.all(np.abs(br.y[:, H] - 2 * w1 * w2 / (w1 + w2)) < 5e-3)
    # the mean shifts with the amplitude, linearly (homogeneous problem): c0 / a1 constant
    ratio = br.y[:, 0] / br.lam
    assert np.ptp(ratio) < 1e-6
