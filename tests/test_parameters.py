"""Parameter validation: every bad input of issue 2 is refused with one line."""

import math

import pytest

from clampband import JointParameters, ParameterError, presets
from clampband.parameters import FIELDS, from_mapping, load_toml, parse_assignment, save_toml


def test_every_field_has_metadata():
    for name, f in FIELDS.items():
        assert f.unit and f.description and f.source, name


@pytest.mark.parametrize("name", ["M", "rho", "R1", "R0", "l_s", "t_s", "t0", "S", "E", "Z_H",
                                  "eps"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_refused(name, value):
    with pytest.raises(ParameterError, match=name):
        JointParameters().replace(**{name: value})


@pytest.mark.parametrize("value", [0.0, 0.5, 0.7, -0.1])
def test_poisson_range(value):
    with pytest.raises(ParameterError, match="nu"):
        JointParameters(nu=value)


@pytest.mark.parametrize("changes", [dict(R3=0.6005), dict(R2=0.603), dict(Rf0=0.608),
                                     dict(R1=0.63), dict(Rb=0.605)])
def test_radii_out_of_order(changes):
    with pytest.raises(ParameterError, match="out of order|sit on|inside the flange"):
        JointParameters(**changes)


def test_shell_must_sit_on_flange():
    with pytest.raises(ParameterError, match="R3"):
        JointParameters(R3=0.592)
    with pytest.raises(ParameterError, match="R2 = 0.597.*rectangular part"):
        JointParameters(R2=0.597)


def test_flange_wedged_to_nothing():
    with pytest.raises(ParameterError, match="t_f|taper"):
        JointParameters(t0=0.0005)


def test_self_locking_angle_refused():
    with pytest.raises(ParameterError, match="self-locking.*7.125"):
        JointParameters(alpha=7.0)
    JointParameters(alpha=7.2)  # just above: accepted


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_refused(value):
    with pytest.raises(ParameterError, match="finite"):
        JointParameters(S=value)


def test_modulus_in_mpa_hint():
    with pytest.raises(ParameterError, match="MPa"):
        JointParameters(E=71.7e6)


def test_unknown_symbol_suggests():
    with pytest.raises(ParameterError, match="did you mean 't0'"):
        parse_assignment("t00=3")
    with pytest.raises(ParameterError, match="did you mean 'alpha'"):
        from_mapping({"alpah": 15})


def test_message_is_one_line():
    with pytest.raises(ParameterError) as e:
        JointParameters(nu=0.6)
    assert "\n" not in str(e.value)


def test_toml_round_trip(tmp_path):
    p = JointParameters(t0=0.025, S=30e3)
    save_toml(p, tmp_path / "p.toml", provenance="test")
    assert load_toml(tmp_path / "p.toml") == p


def test_toml_unknown_symbol(tmp_path):
    (tmp_path / "bad.toml").write_text("[parameters]\nt00 = 0.02\n")
    with pytest.raises(ParameterError, match="t0"):
        load_toml(tmp_path / "bad.toml")


def test_specimen_is_scaled():
    b, s = presets.get("baseline"), presets.get("specimen")
    for name in ("R1", "R0", "t0", "l_s"):
        assert getattr(s, name) == pytest.approx(getattr(b, name) / 2.5)
    assert s.S == 400.0 and presets.get("specimen-0.7").S == 700.0
    assert s.alpha == b.alpha and s.mu == b.mu
