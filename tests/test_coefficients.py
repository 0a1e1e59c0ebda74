"""Derived coefficients: closed forms, quadrature, dimensional scaling."""

import math

import numpy as np
import pytest
from scipy import integrate

from clampband import JointParameters, derive, presets, section
from clampband import coefficients as co


@pytest.fixture
def p():
    return JointParameters()


def _quad_section(p, f):
    """int int f(r, z) dz dr over the flange section, by scipy dblquad."""
    return integrate.dblquad(lambda z, r: f(r, z), p.R3, p.R1,
                             lambda r: -float(section.flange_thickness(r, p)) / 2,
                             lambda r: float(section.flange_thickness(r, p)) / 2,
                             epsabs=1e-16, epsrel=1e-11)[0]


@pytest.mark.parametrize("alpha", [10.0, 15.0, 20.0])
def test_section_integrals_against_quadrature(alpha):
    p = JointParameters(alpha=alpha)
    sec = section.flange_section(p)
    assert sec.area == pytest.approx(_quad_section(p, lambda r, z: 1.0), rel=1e-9)
    assert sec.I_r == pytest.approx(
        _quad_section(p, lambda r, z: z * z), rel=1e-8)
    assert sec.I_p == pytest.approx(
        _quad_section(p, lambda r, z: (p.R1 - r) ** 2 + z * z), rel=1e-8)


def test_thickness_profile(p):
    assert section.flange_thickness(p.R3, p) == p.t0
    assert section.flange_section(p).t_f == pytest.approx(
        p.t0 - 2 * (p.Rf0 - p.R2) * math.tan(math.radians(7.5)))


def test_the_section_is_computed_once_for_all_coefficients(p, monkeypatch):
    # derive() integrates the flange section once and hands it to each coefficient
    calls = []
    real = co.flange_section
    monkeypatch.setattr(co, "flange_section", lambda q: calls.append(q) or real(q))
    d = co.derive(p)
    assert len(calls) == 1
    # the coefficients alone (computing the section themselves) are the same numbers
    assert d.k_r == co.flange_stiffness_k_r(p) and d.r0 == co.lever_r0(p)
    assert d.c_r_closed == co.damping_c_r(p, True) and d.m_r == co.flange_mass_m_r(p)


def test_beta_has_units_of_inverse_length(p):
    b = co.attenuation_beta(p)
    assert b == pytest.approx((3 * (1 - 0.33**2)) ** 0.25 / math.sqrt(0.594 * 0.008))


def test_self_lock_angle():
    assert math.degrees(co.self_lock_angle(0.125)) == pytest.approx(7.125, abs=5e-4)


def test_slip_capacity_closed_form(p):
    a = math.radians(15)
    expect = 2 * math.pi * 0.594 * (25e3 / 0.623) / 2 * (
        (math.cos(a) + 0.125 * math.sin(a)) / (math.sin(a) - 0.125 * math.cos(a)))
    assert co.slip_capacity_T_max(p) == pytest.approx(expect, rel=1e-12)
    assert co.slip_capacity_T_max(p) / p.S == pytest.approx(21.65, abs=0.01)
    # ERRATA: 8.7 and 15.2 kN at the specimen's preloads
    assert co.slip_capacity_T_max(presets.get("specimen")) == pytest.approx(8.66e3, rel=2e-3)
    assert co.slip_capacity_T_max(presets.get("specimen-0.7")) == pytest.approx(15.16e3,
                                                                                  rel=2e-3)


def test_eq24_linear_resonance_and_discrepancy(p):
    """Eq. (24) as printed gives 171.7 Hz; the paper's 242 Hz is sqrt(k_s/m)."""
    assert co.linear_resonance_hz(p) == pytest.approx(171.7, abs=0.05)
    assert co.linear_resonance_hz(p, shell_factor=1.0) == pytest.approx(242.8, abs=0.05)
    assert co.linear_resonance_hz(p, 1.0) / co.linear_resonance_hz(p) == pytest.approx(
        math.sqrt(2))


def test_damping_is_fraction_of_critical(p):
    c = derive(p)
    assert c.c / (2 * math.sqrt(c.k_s / 2 * c.m)) == pytest.approx(p.xi)
    assert c.c_r_closed > c.c_r_open > 0


def test_wedge_forces_ordered(p):
    c = derive(p)
    assert c.f_v_closing < c.f_v_closed < c.f_v_opening
    assert c.f_v_closed == pytest.approx(c.p_s / 2 / math.tan(math.radians(15)))


LENGTHS = ("R1", "R0", "Rf0", "Rb", "l_s", "t_s", "R2", "R3", "t0")


def test_dimensional_scaling():
    """All lengths / 2.5 scale each coefficient by its power of length."""
    s = 2.5
    b = JointParameters()
    q = b.replace(**{n: getattr(b, n) / s for n in LENGTHS})
    cb, cq = derive(b), derive(q)
    powers = {"A": 2, "I_r": 4, "I_p": 4, "Rbar": 1, "dR": 1, "beta": -1, "t_f": 1, "m": -1,
              "m_r": 3, "k_s": 0, "k_r": 1, "k_p": 1, "r0": 1, "t_r": 1, "p_s": -1}
    for name, n in powers.items():
        assert getattr(cq, name) == pytest.approx(getattr(cb, name) * s ** (-n), rel=1e-10), name


def test_kp_much_larger_than_kr(p):
    """Sec. 3.2: 'the value of this additional stiffness is much larger than k_r'."""
    c = derive(p)
    assert c.k_p > 100 * c.k_r


def test_contact_law_branches(p):
    from clampband.contact import contact_stiffness, friction_force, wedge_force

    c = derive(p)
    np.testing.assert_allclose(contact_stiffness([-1e-6, 0.0, 1e-6], p), [c.k_p, c.k_p, 0.0])
    fv = wedge_force([1e-6, 1e-6, 1e-6, -1e-6], [10.0, -10.0, 0.0, 10.0], p)
    np.testing.assert_allclose(fv, [c.f_v_opening, c.f_v_closing, c.f_v_closed, c.f_v_closed],
                               rtol=1e-3)
    exact = wedge_force([1e-6, 1e-6], [1e-9, -1e-9], p, regularisation="sign")
    np.testing.assert_allclose(exact, [c.f_v_opening, c.f_v_closing], rtol=1e-12)
    assert friction_force(-1e-6, 1.0, p) == 0.0
    with pytest.raises(ValueError, match="regularisation"):
        wedge_force(1e-6, 1.0, p, regularisation="tanh")


def test_radial_balance_eq17(p):
    """f_n, f_f of Eqs. (16)-(17) satisfy 2 (f_n sin a - f_f cos a) = p_s."""
    from clampband.contact import normal_and_friction

    a = math.radians(15)
    for v in (-1.0, -1e-4, 0.0, 1e-4, 1.0):
        fn, ff = normal_and_friction(1e-6, v, p)
        assert 2 * (fn * math.sin(a) - ff * math.cos(a)) == pytest.approx(derive(p).p_s)
