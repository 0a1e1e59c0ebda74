"""Exact piecewise-linear solver: closed forms and the event core."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.contact import SIGN
from clampband.dynamics import (
    I_A,
    I_C,
    I_CRC,
    I_CRO,
    I_FW,
    I_HPS,
    I_KS,
    I_M,
    I_MU,
    I_ZH,
    DynamicSystem,
)
from clampband.model.excitation import HarmonicBase
from clampband.solvers import _exact_kernels as K
from clampband.solvers import exact as E
from clampband.solvers.base import Status, get_solver


@pytest.fixture(scope="module")
def baseline():
    return DynamicSystem.from_params(JointParameters())


def test_registered(baseline):
    assert get_solver("exact") is E.ExactSolver


@pytest.mark.parametrize("damping_model", [0, 2, 3])
def test_state_fields_agree_with_the_assembly(damping_model):
    """The per-state linear fields are Eq. (22) as the assembled equation of motion has it
    (:func:`clampband.solvers.time_integration.state_derivative`, sign law), with the
    base-velocity forcing of the relative and modal damping models (both rows)."""
    from clampband.solvers import time_integration as T

    baseline = DynamicSystem.from_params(JointParameters(damping_model=damping_model))
    sd = K.build_system_data(baseline)
    P = baseline.P
    S = T.Plant(baseline).S
    rng = np.random.default_rng(1)
    out, f, force = np.empty(4), np.empty(4), np.empty(1)
    for st, closed, sgn in ((K.ST_C, True, 1), (K.ST_U, False, 1), (K.ST_D, False, -1)):
        for _ in range(5):
            x = rng.normal(size=4) * [1e-3, 1e-6, 1.0, 1e-3]
            x[3] = sgn * abs(x[3])
            x[1] = -abs(x[1]) if closed else abs(x[1])
            t, om = rng.uniform(0, 0.01), 2 * math.pi * rng.uniform(20, 600)
            T.state_derivative(t, x, S, np.array([closed]), SIGN,
                               T.harmonic_excitation(P[I_ZH], om / (2 * math.pi)), force, out)
            K._field(st, x, t, om, P[I_ZH], sd["A"], sd["b"], sd["B"], sd["BV"], f)
            np.testing.assert_allclose(f, out, rtol=1e-12, atol=1e-12 * np.abs(out).max())


def _closed_response(system, f_hz):
    """Complex amplitudes (z, z_r) per unit z_H of the closed linear 2-DOF."""
    M, C, Kk = system.matrices(closed=True)
    w = 2 * math.pi * f_hz
    return np.linalg.solve(Kk - w**2 * M + 1j * w * C, system.base_forcing())


@pytest.mark.parametrize("f_hz", [50.0, 171.0, 400.0])
def test_small_amplitude_linear_limit(f_hz):
    """Z_H = 1e-9 m: stays closed; amplitude = closed-form 2-DOF transmissibility."""
    system = DynamicSystem.from_params(JointParameters(), excitation=1e-9)
    ss = E.steady_state(system, f_hz)
    assert ss.ok and ss.period_multiple == 1 and ss.stable
    assert np.all(ss.extra["state_codes"] == K.ST_C)
    H = _closed_response(system, f_hz)
    n = len(ss.t)
    for comp in (0, 1):
        amp = 2 * abs(np.fft.rfft(ss.x[:, comp])[1]) / n  # exact for a sinusoid
        assert amp == pytest.approx(abs(H[comp]) * 1e-9, rel=1e-6)
    # the mean is the rest state
    assert ss.x[:, 1].mean() == pytest.approx(system.static_state()[1], rel=1e-6)


def _bilinear_system(baseline):
    """Eq. (22) reduced to a 1-DOF bilinear flange oscillator switching at equilibrium.

    mu = 0 (f_v the same in every state), F_w = (R1 - Rf0) f_v (equilibrium at
    z_r = 0 in both states), no damping, no excitation, payload decoupled
    (k_s tiny): m_r z_r'' + (k_r + k_p [z_r <= 0]) z_r = 0.
    """
    P = baseline.P.copy()
    P[I_MU] = 0.0
    P[I_FW] = P[I_A] * P[I_HPS] * baseline.P[12] / baseline.P[13]  # a * (p_s/2) cot(alpha)
    P[I_C] = P[I_CRO] = P[I_CRC] = 0.0
    P[I_KS] = 1e-6
    P[I_M] = 1.0
    P[I_ZH] = 0.0
    P.setflags(write=False)
    return dataclasses.replace(baseline, P=P, excitation=HarmonicBase(0.0))  # free


def test_bilinear_frequency(baseline):
    """Free vibration switching at equilibrium has frequency 2 w1 w2 / (w1 + w2)."""
    system = _bilinear_system(baseline)
    P = system.P
    k_open = P[5] + P[I_KS] * P[4]
    w1 = math.sqrt((k_open + P[6]) / P[3])  # closed
    w2 = math.sqrt(k_open / P[3])           # open
    f_bil = 2 * w1 * w2 / (w1 + w2) / (2 * math.pi)
    T = 1.0 / f_bil
    x0 = np.array([0.0, 0.0, 0.0, 1e-3])  # z_r = 0 moving up: open
    for n in (1, 3):
        t, xs, codes = E.simulate(system, 1.0 / (n * T), x0, n * T, samples_per_period=4)
        assert abs(xs[-1, 1]) < 1e-9 * x0[3] / w2  # back at z_r = 0 ...
        assert xs[-1, 3] == pytest.approx(x0[3], rel=1e-9)  # ... with the same velocity
        assert set(codes[:-1]) <= {K.ST_U, K.ST_D, K.ST_C}
    # not periodic at the frequency of either linear piece
    t, xs, codes = E.simulate(system, f_bil, x0, 1.0 / (w2 / (2 * math.pi)))
    assert abs(xs[-1, 3] - x0[3]) > 1e-2 * x0[3]
    # time spent open vs closed: pi/w2 and pi/w1
    t, xs, codes = E.simulate(system, f_bil, x0, T, samples_per_period=20000)
    dt = t[1] - t[0]
    assert (codes == K.ST_C).sum() * dt == pytest.approx(math.pi / w1, rel=2e-3)


def test_zeno_bound_stops_with_message(baseline):
    ss = E.steady_state(baseline, 100.0, settings=dict(max_switches_per_period=4))
    assert ss.status is Status.TOO_MANY_SWITCHES
    assert "Zeno" in ss.message and "max_switches_per_period" in ss.message
    assert np.all(np.isfinite(ss.x))


def test_grazing_contact_completes():
    """An orbit whose z_r just touches 0 (tangency of the closed state's switch)."""
    f = 150.0
    base = DynamicSystem.from_params(JointParameters(), excitation=1e-9)
    zr_rest = abs(base.static_state()[1])
    zh_graze = zr_rest / abs(_closed_response(base, f)[1])
    for factor in (1.0 - 1e-7, 1.0, 1.0 + 1e-6, 1.0 + 1e-3):
        system = base.with_amplitude(zh_graze * factor)
        ss = E.steady_state(system, f)
        assert ss.ok, ss.message
        assert np.all(np.isfinite(ss.x))
        if factor == 1.0:
            assert ss.extra["grazing"]  # the tangency is detected and reported
        if factor > 1.0:
            # the touch opens the joint by femtometres and sticks (ERRATA's z_r = 0 reading)
            assert 0.0 < ss.extra["stick_zr_min"] < 1e-12


def test_bad_input(baseline):
    with pytest.raises(ValueError):
        E.steady_state(baseline, -5.0)
    with pytest.raises(ValueError):
        E.steady_state(baseline, 100.0, x0=np.array([np.nan, 0, 0, 0]))
