"""Eq. (22) by compiled time integration: closed forms, invariants, convergence, harmonics."""

import math

import numpy as np
import pytest

from clampband import JointParameters, derive
from clampband.analysis.harmonics import summarise
from clampband.analysis.response import steady_response
from clampband.dynamics import DynamicSystem, linear_reference_amplitude
from clampband.errors import InputError
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.solvers.base import SolverError, Status
from clampband.solvers.time_integration import (
    Plant,
    harmonic_excitation,
    integrate,
    steady_state,
)


def amplitude(ss):
    return 0.5 * np.ptp(ss.x[:, 0])


def transmissibility(system, f, closed):
    """Closed-form payload amplitude of the linear 2-DOF state per unit Z_H."""
    M, C, K = system.matrices(closed)
    w = 2 * math.pi * f
    X = np.linalg.solve(K - w**2 * M + 1j * w * C, system.base_forcing())
    return abs(X[0])


@pytest.mark.parametrize("f", [40.0, 150.0, 171.0, 400.0])
def test_small_amplitude_equals_closed_linear_2dof(f):
    """Baseline rests closed; with Z_H = 1 nm the joint never opens."""
    system = DynamicSystem.from_params(JointParameters(), excitation=1e-9)
    ss = steady_state(system, f)
    assert ss.ok and ss.period_multiple == 1
    assert ss.x[:, 1].max() < 0.0  # stayed closed
    assert amplitude(ss) == pytest.approx(1e-9 * transmissibility(system, f, True), rel=5e-3)


def test_closed_eigenfrequencies_are_the_roots_of_the_2dof_determinant():
    system = DynamicSystem.from_params(JointParameters())
    M, _, K = system.matrices(True)
    for fn in system.eigenfrequencies_hz(True):
        w2 = (2 * math.pi * fn) ** 2
        det = np.linalg.det(K - w2 * M)
        assert abs(det) < 1e-9 * abs(K[0, 0] * K[1, 1])
    # rings fixed together (Eq. 24) is the k_p -> infinity limit of the closed state
    stiff = JointParameters(E=71.7e9)
    f_closed = DynamicSystem.from_params(stiff).eigenfrequencies_hz(True)[0]
    assert f_closed < derive(stiff).linear_resonance_hz
    assert f_closed == pytest.approx(derive(stiff).linear_resonance_hz, rel=0.01)


def test_linear_reference_closed_form():
    p = JointParameters()
    c = derive(p)
    f = np.array([10.0, c.linear_resonance_hz, 1000.0])
    a = linear_reference_amplitude(p, f)
    assert a[1] == pytest.approx(PAPER_AMPLITUDE_M / (2 * p.xi), rel=1e-3)  # peak ~ 1/(2 xi)
    assert a[0] == pytest.approx(PAPER_AMPLITUDE_M, rel=0.01)
    b = linear_reference_amplitude(p, f, excitation=2e-3)  # linear in the excitation
    np.testing.assert_allclose(b, 2.0 * a, rtol=1e-14)


def symmetric_energy(system, y, fv_const):
    """Piecewise-quadratic invariant of the undamped, frictionless Eq. (22)."""
    M, _, K = system.matrices(closed=False, symmetric=True)
    q, v = y[:2], y[2:]
    e = 0.5 * v @ M @ v + 0.5 * q @ K @ q
    e -= system.constant_forcing(fv_const)[1] * q[1]
    if q[1] <= 0.0:
        e += 0.5 * system.P[6] * q[1] ** 2
    return e


def test_energy_invariant_over_many_contact_cycles():
    p = JointParameters(xi=0.0, mu=0.0)
    system = DynamicSystem.from_params(p)
    fv = derive(p).f_v_closed
    E = harmonic_excitation(0.0, 100.0)  # no excitation
    y0 = np.array([2e-3, 0.0, 0.0, 0.0])  # payload displaced: joint opens and closes
    e0 = symmetric_energy(system, y0, fv)
    period, n = 0.01, 30
    poincare = np.empty((n, 4))
    st, t, y, closed, h, steps, switches, npc = integrate(
        Plant(system).S, 0, E, 0.0, y0, np.zeros(1, np.bool_), n * period, period, 1e-7,
        1e-14, 1e-6, 0.0, 0.0, np.empty((0, 4)), poincare, 50_000_000, 100_000)
    assert st == 0 and npc == n and switches > 100
    # the method is not symplectic: the drift is of the order of rtol per unit time
    drift = max(abs(symmetric_energy(system, pc, fv) - e0) for pc in poincare[:npc]) / e0
    assert drift < 2e-4


@pytest.mark.parametrize("f", [120.0, 300.0])
def test_converged_in_step_size(f):
    system = DynamicSystem.from_params(JointParameters())
    a_default = amplitude(steady_state(system, f))
    a_fine = amplitude(steady_state(system, f, settings=dict(rtol=1e-7, atol=1e-7)))
    assert a_default == pytest.approx(a_fine, rel=1e-3)


@pytest.mark.parametrize("f", [60.0, 300.0])
def test_converged_in_eps(f):
    a = {eps: amplitude(steady_state(DynamicSystem.from_params(JointParameters(eps=eps)), f))
         for eps in (1e-4, 1e-5)}
    assert a[1e-4] == pytest.approx(a[1e-5], rel=5e-3)


def test_second_harmonic_at_low_frequency():
    s = summarise(steady_state(DynamicSystem.from_params(JointParameters()), 60.0))
    orders = {float(h.order): h.amplitude for h in s.harmonics_z}
    assert s.period_multiple == 1
    assert orders[2.0] > 0.05 * orders[1.0]


def test_half_subharmonic_where_return_map_says_period_2():
    ss = steady_state(DynamicSystem.from_params(JointParameters()), 300.0)
    s = summarise(ss)
    assert ss.period_multiple == 2
    orders = {float(h.order): h.amplitude for h in s.harmonics_z}
    assert orders[0.5] > 0.5 * orders[1.0]
    # the same signal seen as period 1 would be wrong: odd lines present
    assert 1.5 in orders


def test_balance_position_moves_up_with_frequency():
    """Fig. 12: the payload's balance position rises as the flanges open."""
    system = DynamicSystem.from_params(JointParameters())
    m60 = summarise(steady_state(system, 60.0)).mean
    m500 = summarise(steady_state(system, 500.0)).mean
    assert m500 > m60 > 0


def test_not_periodic_is_reported_not_hidden():
    system = DynamicSystem.from_params(JointParameters())
    ss = steady_state(system, 120.0, settings=dict(max_periods=8, tol=1e-14))
    assert ss.status is Status.NOT_PERIODIC and "120" not in ss.message
    with pytest.raises(SolverError, match="at 120 Hz"):
        ss.raise_for_status()


def test_divergence_detected():
    system = DynamicSystem.from_params(JointParameters())
    ss = steady_state(system, 100.0, x0=np.array([np.nan, 0.0, 0.0, 0.0]))
    assert ss.status is Status.DIVERGED and len(ss.t) == 0
    assert ss.period_multiple == 0 and ss.stable is None and len(ss.x0) == 0
    with pytest.raises(SolverError, match="at 100 Hz: diverged"):
        ss.raise_for_status()
    # the library's steady_response refuses a non-finite start as bad input
    with pytest.raises(InputError, match="x0"):
        steady_response(JointParameters(), 100.0, x0=np.array([np.nan, 0.0, 0.0, 0.0]))
