"""Sine specs: unit conversions, TOML, validation, and the compiled spec-sweep excitation."""

import math
from pathlib import Path

import numpy as np
import pytest

from clampband import examples
from clampband.sine.notching import LimitsError, load_limits
from clampband.sine.spec import (
    G0_M_S2,
    SineSpec,
    SpecError,
    acceleration_to_displacement,
    displacement_to_acceleration,
    g_to_m_s2,
    load_spec,
    m_s2_to_g,
    m_to_mm,
    mm_to_m,
    paper_spec,
    to_si,
)
from clampband.sine.swept import base_motion, spec_sweep_descriptor
from clampband.solvers.time_integration import (
    EXC_HARMONIC,
    EXC_LOGSWEEP,
    excitation,
    harmonic_excitation,
)

# the examples ship with the package (clampband/examples)
EXAMPLES = Path(examples.__file__).parent


def test_unit_conversions_round_trip():
    a = np.array([0.1, 0.8, 1.25, 20.0])
    np.testing.assert_allclose(m_s2_to_g(g_to_m_s2(a)), a, rtol=1e-15)
    assert g_to_m_s2(1.0) == G0_M_S2 == 9.80665
    d = np.array([0.01, 1.0, 12.4])
    np.testing.assert_allclose(m_to_mm(mm_to_m(d)), d, rtol=1e-15)
    f = np.array([2.0, 5.0, 63.0, 500.0])
    Z = mm_to_m(1.0)
    acc = displacement_to_acceleration(Z, f)
    np.testing.assert_allclose(acc, Z * (2 * np.pi * f) ** 2)
    np.testing.assert_allclose(acceleration_to_displacement(acc, f), Z, rtol=1e-14)
    # 1 mm at 500 Hz is about 1000 g: (2 pi 500)^2 1e-3 / 9.81 = 1006
    assert m_s2_to_g(displacement_to_acceleration(1e-3, 500.0)) == pytest.approx(1006.5, 1e-3)
    assert to_si(0.8, "g") == (0.8 * G0_M_S2, True)
    assert to_si(8.0, "m/s^2") == (8.0, True)
    assert to_si(5.0, "mm") == (5e-3, False)


def test_spec_levels_and_conversion_between_band_kinds():
    s = SineSpec.from_bands([(5, 6.3, 5.0, "mm"), (6.3, 100, 0.8, "g")])
    assert s.displacement_m(5.5) == pytest.approx(5e-3)
    assert s.acceleration_g(5.5) == pytest.approx(5e-3 * (2 * math.pi * 5.5) ** 2 / G0_M_S2)
    assert s.acceleration_g(50.0) == pytest.approx(0.8)
    assert s.displacement_m(50.0) == pytest.approx(0.8 * G0_M_S2 / (2 * math.pi * 50) ** 2)
    # 0.8 g at 6.3 Hz is 5.007 mm: the acceleration band starts just above the 5 mm band
    assert s.max_displacement_m() == pytest.approx(0.8 * G0_M_S2 / (2 * math.pi * 6.3) ** 2)
    assert s.max_displacement_m() > 5e-3
    assert s.max_displacement_m(10, 100) == pytest.approx(0.8 * G0_M_S2 / (2 * math.pi * 10) ** 2)
    # a band edge belongs to the lower band; just above it the upper band applies
    assert s.displacement_m(6.3) == pytest.approx(5e-3)
    assert s.acceleration_g(6.3 * (1 + 1e-12)) == pytest.approx(0.8)
    f = np.geomspace(5, 100, 50)
    np.testing.assert_allclose(s.displacement_m(f) * (2 * np.pi * f) ** 2,
                               s.acceleration_m_s2(f), rtol=1e-13)
    assert np.all(np.isfinite(s.acceleration_g(f)))


def test_paper_spec_is_constant_1mm():
    s = paper_spec()
    f = np.array([20.0, 130.0, 500.0, 600.0])
    np.testing.assert_allclose(s.displacement_m(f), 1e-3)
    np.testing.assert_allclose(s.acceleration_m_s2(f), 1e-3 * (2 * np.pi * f) ** 2)


@pytest.mark.parametrize("name", ["sine_spec_acceptance.toml", "sine_spec_qualification.toml"])
def test_example_specs_load_and_round_trip(name, tmp_path):
    s = load_spec(EXAMPLES / name)
    assert "ILLUSTRATIVE" in s.description
    f = np.geomspace(s.f_min_hz, s.f_max_hz, 40)
    p = tmp_path / "again.toml"
    p.write_text(s.to_toml())
    s2 = load_spec(p)
    np.testing.assert_allclose(s2.acceleration_g(f), s.acceleration_g(f), rtol=1e-12)


BAD = [
    ([(5, 10, 1, "g"), (8, 20, 1, "g")], "band 2 (8-20 Hz): overlaps band 1"),
    ([(10, 20, 1, "g"), (5, 10, 1, "g")], "band 2 (5-10 Hz): bands are not sorted"),
    # the level as written, in the unit written (not converted to m/s^2)
    ([(5, 10, -1, "g")], "band 1 (5-10 Hz): level -1 g must be > 0"),
    ([(5, 10, -0.8, "g")], "band 1 (5-10 Hz): level -0.8 g must be > 0"),
    ([(5, 10, 1, "g"), (10, 20, 0, "mm")], "band 2 (10-20 Hz): level 0 mm must be > 0"),
    ([(5, 10, 1, "gee")], "band 1 (5-10 Hz): unit 'gee' is not known"),
    ([(5, 10, 1, "g"), (12, 20, 1, "g")], "band 2 (12-20 Hz): gap after band 1"),
    ([(10, 5, 1, "g")], "band 1 (10-5 Hz): f_hi_hz must be > f_lo_hz"),
    ([(0, 5, 1, "g")], "band 1 (0-5 Hz): f_lo_hz must be > 0"),
    ([(5, 10, "x", "g")], "band 1: level = 'x' is not a number"),
    ([], "no bands"),
]


@pytest.mark.parametrize("rows,message", BAD)
def test_bad_specs_one_line_naming_the_band(rows, message):
    with pytest.raises(SpecError) as exc:
        SineSpec.from_bands(rows)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_bad_toml(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "g"\n'
                 '[[band]]\nf_lo_hz = 10\nf_hi_hz = 20\nlevel = 1\n')
    with pytest.raises(SpecError, match="band 2: missing unit"):
        load_spec(p)
    p.write_text('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "G"\n')
    with pytest.raises(SpecError, match="band 1 .*unit 'G' is not known"):
        load_spec(p)
    p.write_text('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "g"\nlvl = 2\n')
    with pytest.raises(SpecError, match="unknown key 'lvl'"):
        load_spec(p)
    p.write_text("name = 'x'\n")
    with pytest.raises(SpecError, match="no \\[\\[band\\]\\]"):
        load_spec(p)
    with pytest.raises(SpecError, match="does not exist"):
        load_spec(tmp_path / "missing.toml")


BAND = '[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "g"\n'


@pytest.mark.parametrize("text,message", [
    # a mistyped key, a boolean level, a non-text name were once accepted
    ("nmae = 'x'\n" + BAND, "unknown key 'nmae'; did you mean 'name'?"),
    ("[band2]\nx = 1\n" + BAND, "unknown key 'band2'; did you mean 'band'?"),
    (BAND.replace("level = 1", "level = true"), "band 1: level = true is not a number"),
    (BAND.replace("level = 1", "level = '1'"), "band 1: level = '1' is not a number"),
    ("name = 3\n" + BAND, "name = 3 is not a string"),
    (BAND.replace("level = 1", "level = -0.8"), "band 1 (5-10 Hz): level -0.8 g must be > 0"),
])
def test_spec_toml_is_strict(tmp_path, text, message):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(SpecError) as exc:
        load_spec(p)
    assert message in str(exc.value) and str(p) in str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("text,message", [
    ("[limit]\npayload_g = 1\n", "unknown section [limit]; did you mean [limits]?"),
    ("payload_g = 1\n[limits]\nzr_max_mm = 1\n", "key 'payload_g' is outside the [limits]"),
    ("[limits]\npayload_g = true\n", "limit payload_g = true is not a number"),
    ("[limits]\npayload = 1\n", "unknown limit 'payload'; did you mean 'payload_g'?"),
])
def test_limits_toml_is_strict(tmp_path, text, message):
    p = tmp_path / "l.toml"
    p.write_text(text)
    with pytest.raises(LimitsError) as exc:
        load_limits(p)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_shipped_limits_still_load():
    assert load_limits(EXAMPLES / "sine_limits.toml").payload_g == 1.5


def test_compiled_spec_sweep_matches_numpy_and_its_derivative():
    """The EXC_SPEC_SWEEP kernel: z_H = Z(f(t)) sin(phi(t)), dz_H/dt by finite differences."""
    from clampband.sine.notching import notched_spec

    s = SineSpec.from_bands([(5, 6.3, 5.0, "mm"), (6.3, 40, 0.8, "g"), (40, 100, 0.5, "g")])
    ramp = notched_spec(s, [5.0, 7.0, 20.0, 100.0], g_to_m_s2(np.array([0.6, 0.8, 0.3, 0.5])))
    for spec, direction in ((s, 1.0), (s, -1.0), (ramp, 1.0)):
        r = direction * math.log(2) * 2.0 / 60.0
        f0 = 5.0 if direction > 0 else 100.0
        E = spec_sweep_descriptor(spec, f0, r, spec.max_displacement_m())
        t = np.linspace(0.0, 60.0 * math.log2(20) / 2.0 * 0.999, 2001)
        zh_np, _ph, _f = base_motion(spec, t, f0, r)
        zk = np.array([excitation(ti, E) for ti in t])
        np.testing.assert_allclose(zk[:, 0], zh_np, rtol=1e-9, atol=1e-15)
        h = 1e-6
        fd = np.array([(excitation(ti + h, E)[0] - excitation(ti - h, E)[0]) / (2 * h)
                       for ti in t[1:-1]])
        scale = np.max(np.abs(zk[:, 1]))
        assert np.max(np.abs(fd - zk[1:-1, 1])) < 1e-4 * scale


def test_existing_excitation_kinds_unchanged():
    E = harmonic_excitation(2e-3, 50.0, 0.3)
    assert E[0] == EXC_HARMONIC
    zh, zhd = excitation(0.01, E)
    w = 2 * math.pi * 50
    assert zh == pytest.approx(2e-3 * math.sin(w * 0.01 + 0.3))
    assert zhd == pytest.approx(2e-3 * w * math.cos(w * 0.01 + 0.3))
    E = np.array([EXC_LOGSWEEP, 1e-3, 0.0, 0.0, 10.0, 0.05])
    t = 3.0
    ph = 2 * math.pi * 10 * (math.exp(0.05 * t) - 1) / 0.05
    zh, zhd = excitation(t, E)
    assert zh == pytest.approx(1e-3 * math.sin(ph))
    assert zhd == pytest.approx(1e-3 * 2 * math.pi * 10 * math.exp(0.05 * t) * math.cos(ph))


def test_discontinuities_at_band_edges():
    assert load_spec(EXAMPLES / "sine_spec_acceptance.toml").discontinuities() == []
    s = SineSpec.from_bands([(5, 6.3, 5.0, "mm"), (6.3, 100, 0.8, "g"), (100, 150, 0.5, "g")])
    jumps = s.discontinuities()
    assert [f for f, _ in jumps] == [6.3, 100.0]
    assert jumps[0][1] == pytest.approx(0.8 * G0_M_S2 / (2 * math.pi * 6.3) ** 2 / 5e-3 - 1)
    assert jumps[1][1] == pytest.approx(-0.375)
