"""The reference oscillators of the attractor analysis on their own (attractors/ode_model.py)."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from clampband.attractors.ode_model import bilinear, duffing
from clampband.errors import InputError
from clampband.solvers.base import Status


def test_linear_oscillator_matches_closed_form():
    # m x'' + c x' + k x = F cos(w t): x = A cos(w t - phi), multipliers eig(expm(A_sys T))
    m, c, k, F, f = 1.0, 0.3, (2 * math.pi) ** 2, 2.0, 1.3
    model = duffing(m=m, c=c, k=k, k3=0.0, F=F)
    ss = model.steady_state(f, [0.0, 0.0], 3)
    assert ss.ok and ss.period_multiple == 1 and ss.stable
    w = 2 * math.pi * f
    amp = F / math.hypot(k - m * w * w, c * w)
    phi = math.atan2(c * w, k - m * w * w)
    exact = np.column_stack([amp * np.cos(w * ss.t - phi), -amp * w * np.sin(w * ss.t - phi)])
    assert np.max(np.abs(ss.x - exact)) < 1e-8 * amp * w
    assert model.describe(ss.x)["amplitude"] == pytest.approx(amp, rel=1e-7)  # peak interp.
    mu = np.sort_complex(np.linalg.eigvals(expm(np.array([[0, 1], [-k / m, -c / m]]) / f)))
    got = np.sort_complex(np.array(ss.extra["multipliers"]))
    assert np.max(np.abs(got - mu)) < 1e-8
    assert ss.floquet_max_abs == pytest.approx(math.exp(-0.5 * c / m / f), rel=1e-8)


@pytest.mark.parametrize("model, f, x0, k", [
    (duffing(c=0.2, k=1.0, k3=1.0, F=1.0), 0.3, [1.9, 0.3], 2),
    # bilinear: the orbit crosses the switch x = 0 twice per period
    (bilinear(c=0.05, k1=1.0, k2=4.0, F=1.0), 0.7, [0.05, 0.1], 3),
])
def test_monodromy_matches_finite_differences(model, f, x0, k):
    x0 = np.array(x0)
    _, M = model.period_map(f, x0, k)
    sc = model.scale(f)
    fd = np.empty((2, 2))
    for j in range(2):
        d = np.zeros(2)
        d[j] = 1e-6 * sc[j]
        fd[:, j] = (model.periods(f, x0 + d, k)[-1] - model.periods(f, x0 - d, k)[-1]) / (
            2 * d[j])
    assert np.max(np.abs(M - fd)) < 1e-6 * np.max(np.abs(M))


@pytest.mark.parametrize("f", [0.2, 0.45])
def test_duffing_first_order_harmonic_balance(f):
    # one response at these frequencies (HB has one root). First-order HB neglects the
    # harmonics 3, 5, ...: measured 2.4 % (0.2 Hz, A = 1.35) and 0.3 % (0.45 Hz) off
    model = duffing(c=0.2, k=1.0, k3=1.0, F=1.0)
    hb = model.harmonic_balance(f)
    assert len(hb) == 1
    ss = model.steady_state(f, [0.0, 0.0], 3)
    assert ss.ok and ss.period_multiple == 1
    assert model.describe(ss.x)["amplitude"] == pytest.approx(hb[0], rel=0.04)


def test_step_convergence_and_located_switch():
    """256 steps per period (the default) converge the reference quantities; locating the
    bilinear switch inside the step keeps fourth order, not locating it does not."""
    cases = [(duffing(c=0.2, k=1.0, k3=1.0, F=1.0), 0.3, [2.0, 0.0], 1),
             (bilinear(c=0.05, k1=1.0, k2=4.0, F=1.0), 0.7, [0.05, 0.0], 1)]
    for model, f, x0, kmax in cases:
        def make(model=model, **o):
            if model.kind == 0:
                return duffing(c=model.c, k=1.0, k3=1.0, F=model.F, **o)
            return bilinear(c=model.c, k1=1.0, k2=4.0, F=model.F, **o)
        ref = make(steps_per_period=2048).steady_state(f, x0, kmax)
        a_ref = model.describe(ref.x)["amplitude"]
        err = {}
        for spp in (128, 256):
            m = make(steps_per_period=spp)
            ss = m.steady_state(f, x0, kmax)
            err[spp] = np.max(np.abs(ss.x0 - ref.x0) / m.scale(f))
            assert m.describe(ss.x)["amplitude"] == pytest.approx(a_ref, rel=2e-7)
        assert err[256] < 2e-7
        assert err[128] / err[256] > 10  # fourth order: 16
    m = make(steps_per_period=256, locate_switch=False)
    crude = np.max(np.abs(m.steady_state(0.7, [0.05, 0.0], 1).x0 - ref.x0) / m.scale(0.7))
    assert crude > 100 * err[256]


def test_failures_and_bad_input():
    soft = duffing(c=0.1, k=1.0, k3=-1.0, F=2.0)  # softening: escapes to infinity
    ss = soft.steady_state(0.15, [0.0, 0.0], 2)
    assert ss.status is Status.DIVERGED and ss.period_multiple == 0 and ss.stable is None
    assert "0.15 Hz" in ss.message
    model = duffing()
    for bad in (dict(frequency_hz=0.0, x0=[0, 0], kmax=1),
                dict(frequency_hz=0.2, x0=[0, 0], kmax=0),
                dict(frequency_hz=0.2, x0=[0, 0, 0], kmax=1)):
        with pytest.raises(InputError):
            model.steady_state(**bad)
    with pytest.raises(InputError):
        bilinear(k1=-1.0)


def test_continuation_problem_contract():
    model = duffing(c=0.2, k=1.0, k3=1.0, F=1.0)
    pb = model.continuation_problem(1)
    assert pb.physical(pb.scaled(0.3)) == pytest.approx(0.3)
    ss = model.steady_state(0.3, [0.0, 0.0], 1)
    R, J, Rl = pb.evaluate(ss.x0 / pb.scale, pb.scaled(0.3))
    assert np.max(np.abs(R)) < 1e-9 and J.shape == (2, 2) and Rl.shape == (2,)
    mon = pb.monitor(ss.x0 / pb.scale, pb.scaled(0.3))
    assert mon["amplitude"] == pytest.approx(model.describe(ss.x)["amplitude"], rel=1e-12)
    assert np.max(np.abs(mon["multipliers"])) == pytest.approx(ss.floquet_max_abs, rel=1e-9)
    assert model.releases_gil()
