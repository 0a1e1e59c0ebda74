"""Parameter validation: every bad input is refused with one line naming it."""

import math

import numpy as np
import pytest

from clampband import JointParameters, ParameterError, presets
from clampband.parameters import FIELDS, from_mapping, load_toml, parse_assignment, save_toml


def test_every_field_has_metadata():
    for name, f in FIELDS.items():
        assert f.unit and f.description and f.source, name


@pytest.mark.parametrize("name", ["M", "rho", "R1", "R0", "l_s", "t_s", "t0", "S", "E", "eps"])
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


# --- numbers are numbers, bools and strings are not, messages name them ---------------

@pytest.mark.parametrize("build", [
    lambda v: JointParameters().replace(S=v),
    lambda v: JointParameters(S=v),
    lambda v: from_mapping({"S": v}),
])
@pytest.mark.parametrize("value", [True, False, np.bool_(True), "abc", "20e3", None, [1.0]])
def test_non_numbers_refused_naming_the_parameter(build, value):
    with pytest.raises(ParameterError) as exc:
        build(value)
    msg = str(exc.value)
    assert msg.startswith("parameter S = ") and "not a number" in msg, msg
    assert "(0, inf) N" in msg and "\n" not in msg


def test_replace_string_names_the_parameter():
    with pytest.raises(ParameterError, match=r"parameter alpha = 'abc' is not a number; "
                                             r"allowed \(0, 90\) deg"):
        JointParameters().replace(alpha="abc")
    with pytest.raises(ParameterError, match=r"parameter alpha = 'abc' is not a number"):
        parse_assignment("alpha=abc")


@pytest.mark.parametrize("value", [np.int64(30000), np.float32(30000.0), np.float64(3e4),
                                   np.int32(30000), 30000])
def test_numpy_scalars_are_numbers(value):
    for p in (JointParameters().replace(S=value), JointParameters(S=value),
              from_mapping({"S": value})):
        assert p.S == 30000.0 and type(p.S) is float


# --- the changed parameter is blamed; alpha in radians is spotted ---------------------

def test_geometry_blames_the_changed_parameter():
    with pytest.raises(ParameterError) as exc:
        JointParameters().replace(t_s=0.7)
    msg = str(exc.value)
    assert msg.startswith("parameter t_s = 0.7 m: the shell wall"), msg
    # the tighter of both wall constraints, with the parameters it depends on
    assert "allowed 0 < t_s <= 0.012 m with R0 = 0.594 m, R2 = 0.6 m, R3 = 0.585 m" in msg
    with pytest.raises(ParameterError, match=r"^parameter t_s = 0\.7 m"):
        JointParameters(t_s=0.7)
    with pytest.raises(ParameterError, match=r"^parameter R0 = 0\.5 m.*allowed 0\.589 <= R0 "
                                             r"<= 0\.596 m"):
        JointParameters().replace(R0=0.5)


def test_blame_prefers_the_change_that_broke_it():
    # R3 = 0.58 alone is fine; t_s = 0.7 is what breaks the wall constraint
    with pytest.raises(ParameterError, match=r"^parameter t_s = 0\.7 m"):
        JointParameters().replace(R3=0.58, t_s=0.7)
    with pytest.raises(ParameterError, match=r"^parameter R2 = 0\.597 m"):
        JointParameters().replace(t_s=0.008, R2=0.597)


@pytest.mark.parametrize("kwargs", [dict(alpha=0.26), dict(alpha=0.26, mu=0.3)])
def test_alpha_in_radians_hint(kwargs):
    with pytest.raises(ParameterError) as exc:
        JointParameters().replace(**kwargs)
    msg = str(exc.value)
    assert "alpha is in degrees, 0.26 looks like radians (= 14.9 deg)" in msg, msg
    with pytest.raises(ParameterError) as exc:
        JointParameters().replace(alpha=7.0)  # degrees, just below the locking angle
    assert "radians" not in str(exc.value)


def test_every_constraint_message_names_the_blamed_parameter():
    for change in (dict(R3=0.6005), dict(R2=0.603), dict(Rf0=0.608), dict(R1=0.63),
                   dict(Rb=0.605), dict(R3=0.592), dict(R2=0.597), dict(t0=0.0005),
                   dict(alpha=7.0), dict(mu=0.5), dict(alpha=60.0, t0=0.003)):
        name = next(iter(change))
        with pytest.raises(ParameterError) as exc:
            JointParameters().replace(**change)
        msg = str(exc.value)
        assert msg.startswith(f"parameter {name} = "), msg
        assert "allowed" in msg and "\n" not in msg


# --- strict parameter TOML --------------------------------------------------------------

@pytest.mark.parametrize("text, needle", [
    ("S = true\n", "parameter S = true (a boolean) is not a number; allowed (0, inf) N"),
    ("[parameters]\nS = 'abc'\n", "parameter S = 'abc' (a string) is not a number"),
    ("[parameters]\nS = [1, 2]\n", "parameter S = an array is not a number"),
    ("S = 2026-01-01\n", "parameter S = 2026-01-01 (a date/time) is not a number"),
    ("[parameter]\nS = 20e3\n", "unknown section [parameter]; did you mean [parameters]?"),
    ("[params]\nS = 20e3\n", "unknown section [params]; did you mean [parameters]?"),
    ("S = 20e3\n[parameters]\nt0 = 0.02\n", "key 'S' is outside the [parameters] table"),
    ("[parameters]\nS = 20e3\n[parameters.extra]\nx = 1\n", "unknown parameter 'extra'"),
    ("parameters = 3\n", "'parameters' = 3 must be a table"),
    ("[parameters]\nS = -1\n", "parameter S = -1 N is outside the allowed range"),
    ("[parameters]\nt_s = 0.7\n", "parameter t_s = 0.7 m: the shell wall"),
])
def test_toml_strict(tmp_path, text, needle):
    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as exc:
        load_toml(f)
    msg = str(exc.value)
    assert needle in msg and f"parameter file '{f}'" in msg and "\n" not in msg, msg


def test_toml_layouts_accepted(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("S = 20e3\nt0 = 0.021\n")
    assert load_toml(f) == JointParameters(S=20e3, t0=0.021)
    f.write_text("[provenance]\ntext = 'x'\n[provenance.sub]\na = 1\n[parameters]\nS = 20000\n")
    assert load_toml(f) == JointParameters(S=20e3)
    assert load_toml(presets.path("paper-calibrated")) == presets.get("paper-calibrated")


@pytest.mark.parametrize("setup, needle", [
    (lambda p: p.write_bytes(b"S = 2e4 # \xe9t\xe9\n"), "is not UTF-8 text (byte 0xe9"),
    (lambda p: p.mkdir(), "is a folder, not a file"),
    (lambda p: p.write_text("S = = 1\n"), "is not valid TOML"),
    (lambda p: None, "does not exist"),
])
def test_toml_file_problems_one_line(tmp_path, setup, needle):
    f = tmp_path / "p.toml"
    setup(f)
    with pytest.raises(ParameterError) as exc:
        load_toml(f)
    msg = str(exc.value)
    assert needle in msg and str(f) in msg and "\n" not in msg, msg


def test_toml_bom_accepted(tmp_path):
    f = tmp_path / "p.toml"
    f.write_bytes(b"\xef\xbb\xbfS = 20000.0\n")
    assert load_toml(f).S == 20e3


def test_cli_config_bool_exit_2(tmp_path, capsys):
    from clampband.cli import main

    f = tmp_path / "p.toml"
    f.write_text("S = true\n")
    code = main(["params", "--config", str(f), "--json"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "S = true (a boolean) is not a number" in err
    assert len(err.strip().splitlines()) == 1
    code = main(["params", "--set", "t_s=0.7", "--json"])
    out, err = capsys.readouterr()
    assert code == 2 and "parameter t_s = 0.7 m" in err and "R3 = 0.585 m" in err
