"""The static joint model, Eq. (23), through load cycles (Fig. 11)."""

import numpy as np
import pytest

from clampband import derive, load_cycle, presets
from clampband.static import equilibrium, zero_load_state


@pytest.fixture(params=["specimen", "specimen-0.7", "baseline"])
def p(request):
    return presets.get(request.param)


def test_slopes_match_bilinear_compliance(p):
    c = derive(p)
    r = load_cycle(p, 0.9 * c.slip_capacity_N, points_per_phase=400)
    slopes = r.slopes()
    assert slopes["open"] == pytest.approx(2 * c.r0 / (2 * np.pi * p.R0 * c.k_r))
    assert slopes["closed"] == pytest.approx(2 * c.r0 / (2 * np.pi * p.R0 * (c.k_r + c.k_p)))
    opening = [i for i, s in enumerate(r.state) if s == "slip-opening"]
    dZ = np.diff(r.Z_R[opening[:-1]]) / np.diff(r.T[opening[:-1]])
    np.testing.assert_allclose(dZ[1:], slopes["open"], rtol=1e-9)
    closed = [i for i, s in enumerate(r.state) if s == "closed" and r.phase[i].startswith("comp")]
    dT = np.diff(r.T[closed])
    dZc = np.diff(r.Z_R[closed])[dT != 0] / dT[dT != 0]
    np.testing.assert_allclose(dZc, slopes["closed"], rtol=1e-6)


def test_cycle_phases_and_stick_after_reversal(p):
    c = derive(p)
    r = load_cycle(p, 0.9 * c.slip_capacity_N, points_per_phase=300)
    assert r.phase[0] == "tension-loading" and r.phase[-1] == "compression-unloading"
    unload = [i for i, ph in enumerate(r.phase) if ph == "tension-unloading"]
    # first points after the reversal stick: Z_R stays put (no jump)
    first = unload[1:6]
    assert all(r.state[i] == "stick" for i in first)
    np.testing.assert_allclose(r.Z_R[first], r.Z_R[unload[0]], rtol=0, atol=0)
    # loading and unloading differ (friction hysteresis)
    load = [i for i, ph in enumerate(r.phase) if ph == "tension-loading"]
    T_mid = 0.8 * r.load_max
    z_load = np.interp(T_mid, r.T[load], r.Z_R[load])
    z_unload = np.interp(T_mid, r.T[unload][::-1], r.Z_R[unload][::-1])
    assert z_unload > z_load


def test_zero_friction_has_no_hysteresis(p):
    q = p.replace(mu=0.0)
    r = load_cycle(q, 0.9 * derive(q).slip_capacity_N, points_per_phase=200)
    load = [i for i, ph in enumerate(r.phase) if ph == "tension-loading"]
    unload = [i for i, ph in enumerate(r.phase) if ph == "tension-unloading"]
    np.testing.assert_allclose(r.Z_R[unload][::-1], r.Z_R[load], atol=1e-15)


def test_contact_stick_range_is_set_valued(p):
    """ERRATA: between the closed and the open branch, Z_R = 0 (no jump)."""
    c = derive(p)
    r = load_cycle(p, 0.9 * c.slip_capacity_N, points_per_phase=2000)
    load = [i for i, ph in enumerate(r.phase) if ph == "tension-loading"]
    states = [r.state[i] for i in load]
    assert "contact-stick" in states  # the baseline's loading passes through it
    k = [i for i in load if r.state[i] == "contact-stick"]
    assert len(k) > 10
    assert np.all(r.Z_R[k] == 0.0)
    assert np.all((r.f_v[k] >= c.f_v_closed) & (r.f_v[k] <= c.f_v_opening))
    # Z_R along the loading path is continuous
    assert np.max(np.abs(np.diff(r.Z_R[load]))) < 5 * np.max(np.diff(r.T[load])) * r.slopes()[
        "open"]


def test_compression_is_blocked(p):
    c = derive(p)
    r = load_cycle(p, 0.9 * c.slip_capacity_N)
    comp = [i for i, ph in enumerate(r.phase) if ph.startswith("compression")]
    # full contact: only the (stiff) closed compliance from the zero-load state
    assert np.min(r.Z_R[comp]) == pytest.approx(
        r.Z_R_at_zero_load - r.load_max * r.slopes()["closed"], rel=1e-9)
    assert all(r.state[i] in ("closed", "slip-closing", "stick") for i in comp)


def test_zero_load_state_matches_eq23(p):
    c = derive(p)
    n = (c.t_r - c.t_f / 2) * c.p_s - 2 * (p.R1 - p.Rf0) * c.f_v_closed
    expect = n / (c.k_r + c.k_p) if n <= 0 else n / c.k_r
    assert zero_load_state(p) == pytest.approx(expect)


def test_extensometer_zeroed_each_cycle(p):
    c = derive(p)
    r = load_cycle(p, 0.9 * c.slip_capacity_N, points_per_phase=50, cycles=2)
    n = 4 * 50
    assert r.Z_R_extensometer[0] == 0.0 and r.Z_R_extensometer[n] == 0.0
    np.testing.assert_allclose(r.Z_R_extensometer[:n], r.Z_R[:n] - r.Z_R[0])


def test_warns_beyond_capacity():
    p = presets.get("specimen")
    with pytest.warns(UserWarning, match="slip capacity"):
        r = load_cycle(p, 9e3)
    assert r.warnings


def test_gap_case_gives_positive_zero_load():
    """A geometry whose preload opens the joint: Z_R(0) > 0.

    A thin flange (t0 = 5 mm) and a steep wedge (35 deg): the preload's moment about the
    rotation centre beats the closing wedge force (the numerator of Eq. (23) is > 0).
    """
    p = presets.get("baseline").replace(t0=0.005, R3=0.59, R2=0.6, alpha=35.0)
    c = derive(p)
    n = (c.t_r - c.t_f / 2) * c.p_s - 2 * (p.R1 - p.Rf0) * c.f_v_closed
    assert n > 0  # the preload's moment opens this joint ...
    j_state = zero_load_state(p)
    assert j_state > 0  # ... so the flanges stand open at zero load, on the open branch
    assert j_state == pytest.approx(n / c.k_r, rel=1e-12)
    # and the load cycle starts from that state
    r = load_cycle(p, 0.5 * c.slip_capacity_N, points_per_phase=20)
    assert r.Z_R_at_zero_load == pytest.approx(j_state, rel=1e-9)


def test_equilibrium_is_self_consistent():
    from clampband.static import _Joint

    p = presets.get("specimen")
    j = _Joint.of(p, derive(p))
    Z, state, f = equilibrium(j, 6e3, 0.0)
    assert state == "slip-opening" and Z == pytest.approx(j.numerator(6e3, f) / j.k_open)
