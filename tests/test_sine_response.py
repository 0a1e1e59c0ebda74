"""Stepped and swept sine response to a spec, margins, and notching."""

import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.plotting.sine import swept_minus_stepped
from clampband.sine.notching import Limits, LimitsError, load_limits, notch
from clampband.sine.spec import G0_M_S2, SineSpec
from clampband.sine.stepped import stepped_sine
from clampband.sine.swept import sweep_duration_s, swept_sine

P = JointParameters()


def closed_form_payload_g(system, spec, f):
    """Payload acceleration of the closed (linear) joint: (K - w^2 M + i w C) X = F Z."""
    M, C, K = system.matrices(closed=True)
    F = system.base_forcing()
    out = []
    for fi in f:
        w = 2 * math.pi * fi
        X = np.linalg.solve(K - w * w * M + 1j * w * C, F * spec.displacement_m(fi))
        out.append(w * w * abs(X[0]) / G0_M_S2)
    return np.array(out)


def test_linear_system_matches_closed_form_transmissibility():
    """At 0.15 g (0.02 mm below 20 Hz) the joint never opens: Eq. (22) is linear."""
    spec = SineSpec.from_bands([(10, 20, 0.02, "mm"), (20, 400, 0.15, "g")])
    system = DynamicSystem.from_params(P)
    f = np.geomspace(10, 400, 41)
    r = stepped_sine(system, spec, f)
    assert np.all(r["zr_max_m"] < 0), "the joint opened: not the linear case"
    want = closed_form_payload_g(system, spec, f)
    np.testing.assert_allclose(r["payload_g"], want, rtol=2e-4)
    np.testing.assert_allclose(r["payload_fundamental_g"], want, rtol=2e-4)
    np.testing.assert_allclose(r["amplification"], want / spec.acceleration_g(f), rtol=2e-4)
    # the resonance really is in the range: a test of the transmissibility, not of statics
    assert r["amplification"].max() > 8
    # margins follow from the interface load and the joint's capacities
    caps = r.capacities
    np.testing.assert_allclose(r["slip_margin_N"], caps.slip_capacity_N - r["tension_max_N"])
    np.testing.assert_allclose(r["gap_margin_N"], caps.gap_onset_N - r["tension_max_N"])
    assert caps.slip_capacity_N == pytest.approx(541.4e3, rel=1e-3)


def test_interface_force_balances_payload_inertia_and_damping():
    """T = -2 pi Rbar (m z'' + c z') from the payload row of Eq. (22) (absolute damping):
    the payload's inertia and damping force (one circumference convention)."""
    from clampband.coefficients import derive

    spec = SineSpec.from_bands([(30, 60, 0.3, "g")])
    r = stepped_sine(P, spec, [40.0])
    c = derive(P)
    w = 2 * math.pi * 40.0
    a = r["payload_fundamental_g"][0] * G0_M_S2
    # harmonic z: |m z'' + c z'| = |a| sqrt(m^2 + (c/w)^2)
    want = P.M / c.m * a * math.hypot(c.m, c.c / w)  # M / m = 2 pi Rbar
    assert r["interface_force_N"][0] == pytest.approx(want, rel=2e-3)


@pytest.fixture(scope="module")
def linear_case():
    spec = SineSpec.from_bands([(150, 190, 0.2, "g")])
    stepped = stepped_sine(P, spec, np.geomspace(150, 190, 41))
    fast = swept_sine(P, spec, 16.0, settings=dict(rtol=1e-4, atol=1e-4))
    slow = swept_sine(P, spec, 4.0, settings=dict(rtol=1e-4, atol=1e-4))
    return spec, stepped, fast, slow


def test_slow_sweep_converges_to_stepped_linear(linear_case):
    spec, stepped, fast, slow = linear_case
    assert np.all(stepped["zr_max_m"] < 0) and np.all(slow["zr_max_m"] < 0)
    _, d_fast = swept_minus_stepped(fast, stepped)
    _, d_slow = swept_minus_stepped(slow, stepped)
    assert np.max(np.abs(d_slow)) < 0.015
    # sweep-rate error shrinks with the rate (about in proportion)
    assert np.max(np.abs(d_fast)) > 2.5 * np.max(np.abs(d_slow))
    # the fast sweep lags: its peak comes later (above the stepped resonance going up)
    assert fast.peak("payload_g")[1] > stepped.peak("payload_g")[1]
    # one envelope value per complete excitation cycle
    assert slow.attrs["cycles"] == math.floor((190 - 150) / (math.log(2) * 4 / 60))
    assert slow.attrs["duration_s"] == pytest.approx(sweep_duration_s(150, 190, 4.0), rel=1e-3)
    np.testing.assert_allclose(slow["input_g"], 0.2)


def test_slow_sweep_converges_to_stepped_with_gapping():
    """Near the resonance at 0.8 g the joint gaps; same friction law (the "time" solver)."""
    spec = SineSpec.from_bands([(158, 172, 0.8, "g")])
    f = np.geomspace(158, 172, 8)
    stepped = stepped_sine(P, spec, f, method="time")
    assert np.any(stepped["zr_max_m"] > 1e-7)
    sw = swept_sine(P, spec, 1.0, settings=dict(rtol=1e-4, atol=1e-4))
    fs, d = swept_minus_stepped(sw, stepped)
    assert np.max(np.abs(d)) < 0.01, (fs, d)


def test_swept_down_and_start_state():
    spec = SineSpec.from_bands([(20, 24, 0.5, "g")])
    up = swept_sine(P, spec, 8.0, "up", settings=dict(rtol=1e-4, atol=1e-4))
    down = swept_sine(P, spec, 8.0, "down", settings=dict(rtol=1e-4, atol=1e-4))
    assert np.all(np.diff(down.frequency_hz) > 0)  # ascending whatever the direction
    np.testing.assert_allclose(up["payload_g"].mean(), down["payload_g"].mean(), rtol=1e-3)
    # from rest the sudden start rings the payload mode; from the steady state it does not
    rest = swept_sine(P, spec, 8.0, "up", x0="rest", settings=dict(rtol=1e-4, atol=1e-4))
    assert rest["payload_g"][0] > 1.5 * up["payload_g"][0]
    with pytest.raises(ValueError, match="leaves the spec"):
        swept_sine(P, spec, 8.0, f_lo_hz=10.0)
    with pytest.raises(ValueError, match="must be > 0"):
        swept_sine(P, spec, -1.0)


SPEC = SineSpec.from_bands([(5, 6.3, 5.0, "mm"), (6.3, 150, 0.8, "g")])
GRID = np.geomspace(5, 150, 90)


@pytest.fixture(scope="module")
def unnotched():
    return stepped_sine(P, SPEC, GRID)


def test_notching_with_high_limits_changes_nothing(unnotched):
    lim = Limits(payload_g=1.01 * unnotched["payload_g"].max(),
                 interface_force_N=1.01 * unnotched["interface_force_N"].max())
    res = notch(P, SPEC, lim, GRID)
    assert res.notches == []
    np.testing.assert_array_equal(res.factor, 1.0)
    np.testing.assert_allclose(res.notched_input_g, SPEC.acceleration_g(GRID), rtol=1e-12)
    np.testing.assert_allclose(res.notched["payload_g"], unnotched["payload_g"], rtol=1e-9)


@pytest.mark.parametrize("limit", [
    dict(payload_g=1.5),
    dict(payload_g=2.0, interface_force_N=40e3),
    dict(interface_force_N=30e3),
])
def test_notching_brings_response_to_the_limit(unnotched, limit):
    lim = Limits(**limit)
    res = notch(P, SPEC, lim, GRID)
    assert res.notches
    ratio = np.max([res.notched[k] / v for k, v in lim.active().items()], axis=0)
    assert np.all(ratio <= 1.0 + 1e-9)
    notched = res.factor < 1
    # wherever notched, the limiting response is at its limit within 2 %
    assert np.all(ratio[notched] > 0.98), ratio[notched].min()
    # where not notched the input and the response are the spec's
    np.testing.assert_allclose(res.notched["payload_g"][~notched],
                               unnotched["payload_g"][~notched], rtol=1e-9)
    # the notched spec reproduces the notched input at the grid and is log-log between
    ns = res.notched_spec()
    np.testing.assert_allclose(ns.acceleration_g(GRID), res.notched_input_g, rtol=1e-9)
    # the unnotched response really exceeded the limit where notched
    raw = np.max([unnotched[k] / v for k, v in lim.active().items()], axis=0)
    assert np.all(raw[notched] > 1.0)
    deepest = min(res.notches, key=lambda n: n.depth_factor)
    assert deepest.depth_dB < 0 and deepest.limited_by in lim.active()
    # the plot names the limits in words with units, not as a raw mapping
    from clampband.plotting.sine import plot_notch

    title = plot_notch(res).get_title()
    assert lim.describe() in title and "{" not in title


def test_notching_on_joint_opening():
    spec = SineSpec.from_bands([(120, 180, 0.8, "g")])
    f = np.geomspace(120, 180, 30)
    res = notch(P, spec, Limits(zr_max_m=0.5e-6), f)
    assert res.notches and res.notched["zr_max_m"].max() <= 0.5e-6 * (1 + 1e-9)
    ok = (res.factor < 1) & (res.flags == "")
    assert np.all(res.notched["zr_max_m"][ok] > 0.98 * 0.5e-6)


def test_limits_file(tmp_path):
    p = tmp_path / "l.toml"
    p.write_text("[limits]\npayload_g = 1.5\ninterface_force_kN = 40\nzr_max_mm = 0.001\n")
    lim = load_limits(p)
    assert lim.active() == {"payload_g": 1.5, "interface_force_N": 40e3, "zr_max_m": 1e-6}
    p.write_text("payload_g = -1\n")
    with pytest.raises(LimitsError, match="payload_g = -1.0 must be a number > 0"):
        load_limits(p)
    p.write_text("payload_gs = 1\n")
    with pytest.raises(LimitsError, match="unknown limit 'payload_gs'"):
        load_limits(p)
