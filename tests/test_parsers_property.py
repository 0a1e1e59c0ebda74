"""Property tests of the input parsers: any input gives a result or one
clear :class:`~clampband.errors.InputError` (a one-line message), never another
exception.

Covered: ``parse_assignment`` / ``JointParameters.replace`` / ``from_mapping``,
``load_toml`` on generated TOML text and bytes, ``parse_frequencies`` /
``check_frequencies``, the study grid parser ``parse_values``, and the sine spec
parsers (``SineSpec.from_bands``, ``spec_from_mapping``, ``load_spec``) and the
limits file. Examples are derandomised (the same on every run, as CI needs) and
no example database is written.

Every example is checked: a refusal must be one clear line, an accepted input must
give a well-formed result. And each property must see both: :func:`both_outcomes`
fails a property whose examples were all accepted or all refused (its checks of the
other outcome would then never have run).
"""

from __future__ import annotations

import datetime as dt
import functools
import math
from collections import Counter

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from clampband import JointParameters
from clampband.analysis.frf import check_frequencies, parse_frequencies
from clampband.errors import InputError
from clampband.parameters import FIELDS, from_mapping, load_toml, parse_assignment
from clampband.sine.notching import load_limits
from clampband.sine.spec import SineSpec, load_spec, spec_from_mapping
from clampband.studies.runner import parse_values

PROPS = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow,
                                        HealthCheck.function_scoped_fixture])

SYMBOLS = list(FIELDS)


#: outcomes of the examples of the property running now: "accepted" / "refused"
OUTCOMES: Counter = Counter()


def both_outcomes(test):
    """Run the property ``test`` and fail unless some example was accepted and some refused."""
    @functools.wraps(test)
    def run(*args, **kwargs):
        OUTCOMES.clear()
        test(*args, **kwargs)
        missing = sorted({"accepted", "refused"} - set(OUTCOMES))
        assert not missing, f"no example was {' or '.join(missing)}: add an @example"
    return run


def outcome(fn, *args, **kwargs):
    """Call ``fn``: its result, or the InputError it raised (checked to be one clear line)."""
    try:
        out = fn(*args, **kwargs)
    except InputError as exc:
        msg = str(exc)
        assert msg.strip(), "empty message"
        assert "\n" not in msg and "\r" not in msg, msg
        assert "Traceback" not in msg
        OUTCOMES["refused"] += 1
        return exc
    OUTCOMES["accepted"] += 1
    return out


def check_params(p):
    if isinstance(p, InputError):
        return
    assert isinstance(p, JointParameters)
    for name in FIELDS:
        v = getattr(p, name)
        assert type(v) is float and math.isfinite(v), (name, v)


# --- values ------------------------------------------------------------------------

numpy_scalars = st.one_of(
    st.floats(width=32, allow_nan=True).map(np.float32),
    st.floats(allow_nan=True).map(np.float64),
    st.integers(-2**63, 2**63 - 1).map(np.int64),
    st.booleans().map(np.bool_),
)
near_defaults = st.sampled_from(SYMBOLS).flatmap(
    lambda n: st.floats(0.0, 3.0).map(lambda f: float(JointParameters().to_dict()[n] * f)))
any_value = st.one_of(
    st.floats(), st.integers(), st.integers(-10**400, 10**400), st.booleans(), st.none(),
    st.text(max_size=20), numpy_scalars, near_defaults,
    st.lists(st.floats(), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(),
                                                       max_size=2),
)
symbol_or_junk = st.one_of(st.sampled_from(SYMBOLS), st.text(max_size=8))


@both_outcomes
@PROPS
@given(st.one_of(st.text(), st.builds(lambda s, v: f"{s}={v}", symbol_or_junk,
                                      st.one_of(st.text(max_size=12), st.floats().map(str))),
                 st.none(), st.integers()))
def test_parse_assignment_then_replace(text):
    r = outcome(parse_assignment, text)
    if isinstance(r, InputError):
        return
    name, value = r
    assert name in FIELDS and isinstance(value, float)
    p = outcome(JointParameters().replace, **{name: value})
    check_params(p)
    if isinstance(p, InputError):  # a single change is the one blamed
        assert str(p).startswith(f"parameter {name} = "), str(p)


@both_outcomes
@PROPS
@given(st.sampled_from(SYMBOLS), any_value)
def test_replace_one_value(name, value):
    p = outcome(JointParameters().replace, **{name: value})
    check_params(p)
    if isinstance(p, InputError):
        assert str(p).startswith(f"parameter {name} = "), str(p)
    elif isinstance(value, bool | np.bool_) or isinstance(value, str):
        pytest.fail(f"{value!r} accepted as a number")


@both_outcomes
@PROPS
@given(st.dictionaries(st.sampled_from(SYMBOLS), st.one_of(near_defaults, any_value),
                       max_size=5))
def test_replace_and_construct_many(changes):
    p = outcome(JointParameters().replace, **changes)
    check_params(p)
    if isinstance(p, InputError):
        msg = str(p)
        assert msg.startswith("parameter ") and msg.split()[1] in FIELDS, msg
    q = outcome(JointParameters, **changes)
    check_params(q)
    assert isinstance(p, InputError) == isinstance(q, InputError)


@both_outcomes
@PROPS
@given(st.one_of(st.dictionaries(symbol_or_junk, any_value, max_size=4), any_value))
def test_from_mapping(values):
    check_params(outcome(from_mapping, values))


# --- TOML parameter files ----------------------------------------------------------

toml_scalar = st.one_of(
    st.floats(), st.integers(-2**63, 2**63 - 1), st.booleans(), st.text(max_size=10),
    st.datetimes(timezones=st.none()), st.dates(), near_defaults,
)
toml_value = st.one_of(toml_scalar, st.lists(toml_scalar, max_size=3))
toml_table = st.dictionaries(symbol_or_junk, toml_value, max_size=4)
toml_doc = st.dictionaries(
    st.one_of(symbol_or_junk, st.sampled_from(["parameters", "provenance", "parameter",
                                               "params", "limits"])),
    st.one_of(toml_value, toml_table), max_size=5)


@both_outcomes
@PROPS
@given(toml_doc)
def test_load_toml_generated_documents(tmp_path, doc):
    f = tmp_path / "p.toml"
    f.write_text(tomli_w.dumps(doc))
    check_params(outcome(load_toml, f))


@both_outcomes
@PROPS
@given(st.one_of(st.binary(max_size=60), st.text(max_size=60).map(str.encode),
                 st.builds(lambda s, v: f"{s} = {v}\n".encode(), symbol_or_junk,
                           st.sampled_from(["true", "1e3", "'x'", "[1]", "nan", "-inf",
                                            "2026-01-01", "{a = 1}", "0.02", "9" * 400]))))
def test_load_toml_arbitrary_bytes(tmp_path, raw):
    f = tmp_path / "p.toml"
    f.write_bytes(raw)
    check_params(outcome(load_toml, f))


def test_load_toml_folder_and_missing(tmp_path):
    for path in (tmp_path, tmp_path / "missing.toml"):
        assert isinstance(outcome(load_toml, path), InputError)


# --- frequency lists and study grids --------------------------------------------------

number_text = st.one_of(st.floats().map(repr), st.integers(-10**6, 10**6).map(str),
                        st.sampled_from(["", " ", "nan", "inf", "-0", "1e400", "1_000", "x"]))
freq_text = st.one_of(
    st.text(max_size=30),
    st.builds(lambda a, b, c: f"{a}:{b}:{c}", number_text, number_text, number_text),
    st.lists(number_text, max_size=5).map(",".join),
)


@both_outcomes
@PROPS
@given(freq_text)
def test_parse_frequencies(text):
    r = outcome(parse_frequencies, text)
    if not isinstance(r, InputError):
        assert r.ndim == 1 and r.size >= 1 and np.all(np.isfinite(r)) and np.all(r > 0)


@both_outcomes
@PROPS
@given(st.one_of(any_value, st.lists(any_value, max_size=4),
                 st.lists(st.floats(), max_size=6).map(np.array),
                 st.lists(st.floats(), min_size=4, max_size=4).map(
                     lambda v: np.array(v).reshape(2, 2))))
def test_check_frequencies(values):
    r = outcome(check_frequencies, values)
    if not isinstance(r, InputError):
        assert r.ndim == 1 and r.size >= 1 and np.all(np.isfinite(r)) and np.all(r > 0)


@both_outcomes
@PROPS
@given(st.sampled_from(SYMBOLS), freq_text)
def test_parse_values(symbol, text):
    r = outcome(parse_values, symbol, text)
    if not isinstance(r, InputError):
        assert r.size >= 1 and np.all(np.isfinite(r))


# --- sine specs and limits -------------------------------------------------------------

units = st.one_of(st.sampled_from(["g", "m/s^2", "m/s2", "mm", "m"]), st.text(max_size=4),
                  st.integers())
level = st.one_of(st.floats(), st.integers(-10**400, 10**400), st.booleans(),
                  st.text(max_size=4), st.floats(0.01, 20.0))
edge = st.one_of(st.floats(0.5, 2000.0), st.floats(), st.integers(-5, 10**6), st.booleans())
band_row = st.tuples(edge, edge, level, units)


@both_outcomes
@PROPS
@given(st.one_of(st.lists(band_row, max_size=4),
                 st.lists(st.one_of(band_row, st.tuples(edge), st.text(max_size=3),
                                    st.none()), max_size=3),
                 any_value))
@example([(5.0, 100.0, 1.0, "g"), (100.0, 2000.0, 10.0, "m/s^2")])
def test_spec_from_bands(rows):
    s = outcome(SineSpec.from_bands, rows)
    if not isinstance(s, InputError):
        assert all(b.level_si > 0 and b.f_hi_hz > b.f_lo_hz > 0 for b in s.bands)


band_table = st.dictionaries(
    st.one_of(st.sampled_from(["f_lo_hz", "f_hi_hz", "level", "unit"]), st.text(max_size=5)),
    st.one_of(edge, level, units), max_size=5)
spec_doc = st.dictionaries(
    st.one_of(st.sampled_from(["name", "description", "band", "bands"]),
              st.text(max_size=6)),
    st.one_of(st.text(max_size=8), st.integers(), st.lists(band_table, max_size=3),
              band_table), max_size=4)


@both_outcomes
@PROPS
@given(spec_doc)
@example({"name": "qualification", "band": [
    {"f_lo_hz": 5.0, "f_hi_hz": 100.0, "level": 1.0, "unit": "g"},
    {"f_lo_hz": 100.0, "f_hi_hz": 2000.0, "level": 2.0, "unit": "g"}]})
def test_spec_from_mapping_and_toml(tmp_path, doc):
    s = outcome(spec_from_mapping, doc)
    if not isinstance(s, InputError):
        assert s.bands and all(b.level_si > 0 and b.f_hi_hz > b.f_lo_hz > 0 for b in s.bands)
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):  # not representable in TOML
        return
    f = tmp_path / "s.toml"
    f.write_text(text)
    t = outcome(load_spec, f)
    # the file says what the mapping says
    assert isinstance(t, InputError) == isinstance(s, InputError)
    if not isinstance(t, InputError):
        assert t.bands == s.bands


limits_doc = st.dictionaries(
    st.one_of(st.sampled_from(["payload_g", "interface_force_kN", "zr_max_mm", "limits",
                               "limit", "name"]), st.text(max_size=5)),
    st.one_of(st.floats(), st.integers(-10**400, 10**400), st.booleans(), st.text(max_size=4),
              st.dictionaries(st.sampled_from(["payload_g", "zr_max_m", "x"]),
                              st.one_of(st.floats(), st.booleans()), max_size=2)),
    max_size=4)


@both_outcomes
@PROPS
@given(limits_doc)
@example({"limits": {"payload_g": 1.5, "zr_max_m": 1e-4}})
def test_limits_toml(tmp_path, doc):
    f = tmp_path / "l.toml"
    f.write_text(tomli_w.dumps(doc))
    lim = outcome(load_limits, f)
    if not isinstance(lim, InputError):
        values = [lim.payload_g, lim.interface_force_N, lim.zr_max_m]
        assert any(v is not None for v in values)
        assert all(v is None or (math.isfinite(v) and v > 0) for v in values)


def test_datetime_values_are_refused(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(tomli_w.dumps({"parameters": {"S": dt.datetime(2026, 1, 1)}}))
    assert "date/time" in str(outcome(load_toml, f))


def test_a_property_that_never_accepts_fails():
    def refuse(n):
        raise InputError(f"n = {n} refused")

    @both_outcomes
    @settings(max_examples=5, deadline=None, derandomize=True, database=None)
    @given(st.integers())
    def one_sided(n):
        outcome(refuse, n)

    with pytest.raises(AssertionError, match="no example was accepted"):
        one_sided()
