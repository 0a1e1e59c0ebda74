"""Identification from a sine test: the model's FRF against closed forms, the recovery of
known parameters from synthetic test data, the posterior, the outputs and the errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from clampband import presets
from clampband.cli import main
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.identification import ForwardModel, identify, parse_noise
from clampband.identification.likelihood import (
    JUMP_PENALTY,
    jump_residuals,
    jumps,
)
from clampband.testdata import MeasuredFRF, write_uff

BASE = presets.get("baseline")
TRUTH = BASE.replace(S=22e3, xi=0.06)
FREQS = np.arange(80.0, 200.1, 4.0)
LEVELS = (1.0, 4.0)
NOISE = 0.02  # relative, on each part of the complex transmissibility


def _blank(f, level, direction="up"):
    return MeasuredFRF(frequency_hz=f, response=np.ones(f.size, complex), level_g=level,
                       direction=direction, channel="payload")


def synthetic(params=TRUTH, levels=LEVELS, noise=NOISE, seed=1):
    """Test data made by the model at ``params``, times (1 + complex noise)."""
    proto = [_blank(FREQS, lv) for lv in levels]
    pred = ForwardModel(params, ["S"], proto)([params.S])
    rng = np.random.default_rng(seed)
    out = []
    for d, h in zip(proto, pred.response):
        e = noise * (rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size))
        out.append(MeasuredFRF(frequency_hz=d.frequency_hz, response=h * (1 + e),
                               level_g=d.level_g, direction="up", channel="payload",
                               source="synthetic"))
    return out


@pytest.fixture(scope="module")
def data():
    return synthetic()


@pytest.fixture(scope="module")
def fitted(data):
    return identify(data, ["S", "xi"], BASE, sample=False)


def test_low_level_transmissibility_is_the_closed_joints_linear_frf():
    """Far below gap and slip onset the joint is the closed-state linear system of Eq.
    (22): H = [(K - w^2 M + i w C)^-1 (F + i w F_v)]_z, amplitude and phase."""
    f = np.arange(40.0, 400.1, 20.0)
    h = ForwardModel(BASE, ["S"], [_blank(f, 0.05)])([BASE.S]).response[0]
    ds = DynamicSystem.from_params(BASE)
    M, C, K = ds.matrices(closed=True)
    F, Fv = ds.base_forcing(), ds.base_velocity_forcing()
    w = 2 * np.pi * f
    want = np.array([np.linalg.solve(K - wi**2 * M + 1j * wi * C, F + 1j * wi * Fv)[0]
                     for wi in w])
    np.testing.assert_allclose(h, want, rtol=1e-8)


def test_the_resonance_moves_with_the_level():
    """What identifies the nonlinearity: the joint softens as the level rises."""
    f = np.arange(100.0, 200.1, 2.0)
    pred = ForwardModel(BASE, ["S"], [_blank(f, 1.0), _blank(f, 4.0)])([BASE.S])
    peaks = [f[np.nanargmax(np.abs(h))] for h in pred.response]
    assert peaks[1] < peaks[0] - 10


def test_least_squares_recovers_the_parameters(fitted):
    """The estimate lies within 4 of its standard deviations of the truth, and the noise
    estimate within 4 standard errors of the noise put in (RMS of 2 n residuals)."""
    for name, value, sd in zip(fitted.names, fitted.lsq.theta, fitted.lsq.sd):
        truth = getattr(TRUTH, name)
        assert sd > 0 and abs(value - truth) < 4 * sd, (name, value, truth, sd)
    n = 2 * FREQS.size * len(LEVELS)  # log-amplitude and phase residuals
    sigma = fitted.lsq.sigma["payload"]
    assert abs(sigma - NOISE) < 4 * NOISE / math.sqrt(2 * n)


def test_the_fit_with_given_noise_matches_the_estimated_one(data, fitted):
    given = identify(data, ["S", "xi"], BASE, noise=NOISE, sample=False)
    np.testing.assert_allclose(given.lsq.theta, fitted.lsq.theta, rtol=2e-3)
    # the Laplace sd scales with the noise assumed
    ratio = given.lsq.sd / fitted.lsq.sd
    np.testing.assert_allclose(ratio, NOISE / fitted.lsq.sigma["payload"], rtol=0.05)


def test_posterior_from_a_uff_file_covers_the_truth(tmp_path):
    """Test data made by the model at two levels with 3 % noise, written to UFF 58 and
    read back (pyuff): the 90 % credible intervals hold the true values and the
    least-squares estimate, and the posterior sd agrees with Laplace's within a factor 2.
    One noise seed, whose truth lies well inside (|z| < 0.5 for both unknowns in the
    benchmark), so that the check is of the machinery and not of the 10 % tail: the
    coverage over 20 seeds (about 90 %, within the binomial spread) is
    benchmarks/identification.py's."""
    from clampband.testdata import read_uff

    path = tmp_path / "synthetic.uff"
    write_uff(path, synthetic(noise=0.03, seed=1))
    data = read_uff(path)
    res = identify(data, ["S", "xi"], BASE, walkers=8, steps=60, seed=1)
    assert res.chain.n_failed == 0
    for row, lsq in zip(res.table(), res.lsq.theta):
        truth = getattr(TRUTH, row["name"])
        assert row["low_5"] <= truth <= row["high_95"], row
        assert row["low_5"] <= lsq <= row["high_95"], row
        assert 0.5 < row["sd"] / row["lsq_sd"] < 2, row
    d = res.diagnostics()
    assert set(d) >= {"tau", "ess", "rhat", "converged", "acceptance_fraction"}
    # the predictive band is ordered
    for i in range(len(data)):
        lo, mid, hi = res.predictive.band(i)
        assert np.all(lo <= mid + 1e-12) and np.all(mid <= hi + 1e-12)
    ds = res.to_xarray()
    assert {"samples", "median", "measured", "model_q50"} <= set(ds.data_vars)
    assert ds["frequency"].attrs["units"] == "Hz"


def test_prediction_at_a_named_level(data):
    res = identify(data, ["S"], BASE.replace(xi=0.06), sample=False, predict_level_g=2.0)
    sweeps = res.predictive.sweeps
    assert len(sweeps) == len(data) + 2
    assert [s.direction for s in sweeps[-2:]] == ["up", "down"]
    band = res.predictive.band(len(data))
    # at 2 g the peak lies between the 1 g and 4 g peaks
    f = sweeps[-1].frequency_hz
    peaks = [f[np.nanargmax(np.abs(d.response))] for d in data]
    peak2 = f[np.nanargmax(band[1])]
    assert min(peaks) <= peak2 <= max(peaks)


def test_jump_residuals_have_a_fixed_length_and_measure_in_grid_steps():
    f = np.arange(100.0, 120.1, 1.0)
    h = np.where(f < 110, 5.0, 1.0).astype(complex)  # a jump between 109 and 110 Hz
    assert jumps(f, h) == [(109.5, 1.0)]
    hm = np.where(f < 112, 5.0, 1.0).astype(complex)
    r = jump_residuals(jumps(f, hm), jumps(f, h))
    np.testing.assert_allclose(r, [2.0, 0.0])  # 2 steps late; no extra model jump
    r = jump_residuals([], jumps(f, h))  # the model shows no jump
    np.testing.assert_allclose(r, [JUMP_PENALTY, 0.0])
    r = jump_residuals([(60.5, 1.0), (109.5, 1.0)], jumps(f, h))  # one extra
    np.testing.assert_allclose(r, [0.0, JUMP_PENALTY])


@pytest.mark.parametrize("kwargs, text", [
    ({"unknowns": ["Q"]}, "not a parameter"),
    ({"unknowns": ["rho"]}, "is a parameter the identification"),
    ({"unknowns": ["S", "S"]}, "named twice"),
    ({"unknowns": ["S", "xi"], "walkers": 3}, "walkers"),
    ({"unknowns": ["S"], "noise": "payload=abc"}, "not a number"),
    ({"unknowns": ["S"], "noise": 2.0}, "must be in (0, 1)"),
])
def test_bad_input_is_one_line(data, kwargs, text):
    with pytest.raises(InputError) as exc:
        identify(data[:1], kwargs.pop("unknowns"), BASE, **kwargs)
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_an_accelerance_record_is_refused(data):
    d = data[0]
    acc = MeasuredFRF(frequency_hz=d.frequency_hz, response=d.response, level_g=1.0,
                      direction="up", channel="payload", kind="accelerance")
    with pytest.raises(InputError, match="transmissibility"):
        identify([acc], ["S"], BASE, sample=False)


def test_noise_text():
    assert parse_noise("estimate").estimated and parse_noise(None).estimated
    assert parse_noise("0.03").sigma == {"*": 0.03}
    assert parse_noise("a=0.01,b=0.02").sigma == {"a": 0.01, "b": 0.02}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_identify_from_a_uff_file(capsys, tmp_path, data):
    path = tmp_path / "test.uff"
    write_uff(path, data)
    out = tmp_path / "fit.json"
    code, text, err = run(capsys, "identify", "--data", path, "--unknowns", "S,xi",
                          "--lsq-only", "--json", "--quiet", "--out", out,
                          "--plot-frf", tmp_path / "frf.png")
    assert code == 0, err
    js = json.loads(text)
    vals = {row["name"]: row["lsq"] for row in js["table"]}
    assert abs(vals["S"] / TRUTH.S - 1) < 0.02 and abs(vals["xi"] / TRUTH.xi - 1) < 0.05
    assert out.exists() and (tmp_path / "frf.png").exists()


@pytest.mark.parametrize("args, text", [
    (["--unknowns", "Q"], "not a parameter"),
    (["--unknowns", "S", "--lsq-only", "--plot", "c.png"], "--plot draws the posterior"),
    (["--unknowns", "S", "--predict-level", "abc"], "--predict-level"),
])
def test_cli_bad_input_exits_2_in_one_line(capsys, tmp_path, data, args, text):
    path = tmp_path / "test.uff"
    write_uff(path, data)
    code, out, err = run(capsys, "identify", "--data", path, *args)
    assert code == 2, err
    assert text in err and len(err.strip().splitlines()) == 1, err


def test_report_gains_the_identified_section(tmp_path, data):
    from clampband.report.reproduce import reproduce
    from clampband.report.sections import table1

    res = reproduce(BASE, tmp_path / "report", sections=[table1], quick=True,
                    test_data=data, identify_options={"unknowns": ("S", "xi"), "walkers": 4,
                                                      "steps": 10})
    sec = {s.key: s for s in res.sections}["identified"]
    assert sec.error is None, sec.error
    assert "posterior" in sec.verdict  # 10 steps: "NOT converged", said
    html = (tmp_path / "report" / "index.html").read_text()
    assert "Identified from the test" in html and "identified-table" in html
    assert (tmp_path / "report" / "data" / "identified.nc").exists()
    assert (tmp_path / "report" / "figures" / "identified_corner.png").exists()


def test_frf_out_uff_writes_the_sweep_and_identifies_back(capsys, tmp_path):
    """``frf --out model.uff``: the payload transmissibility of the constant-displacement
    sweep, up and down, as UFF 58; fitted back (``S`` started 15 % off) it gives the
    parameter set that made it."""
    import clampband
    from clampband.testdata import read_uff

    path = tmp_path / "model.uff"
    code, _, err = run(capsys, "frf", "--freqs", "100:160:5", "--set", "S=22e3", "--out",
                       path, "--quiet")
    assert code == 0, err
    recs = read_uff(path)
    assert [r.direction for r in recs] == ["up", "down"]
    assert all(r.displacement_m == 1e-3 and r.level_g is None for r in recs)
    want = clampband.sweep(BASE.replace(S=22e3), np.arange(100.0, 160.1, 5.0))
    np.testing.assert_allclose(recs[0].response, want.transmissibility("up"), rtol=1e-10)
    res = identify(recs, ["S"], BASE.replace(S=25e3), noise=0.01, sample=False)
    assert abs(res.lsq.theta[0] / 22e3 - 1) < 1e-3


def test_frf_out_uff_refuses_the_other_models(capsys, tmp_path):
    code, _, err = run(capsys, "frf", "--freqs", "20:30:5", "--sectors", "4", "--input",
                       "lateral", "--accel", "0.1", "--out", tmp_path / "m.uff")
    assert code == 2 and "axisymmetric" in err


def test_a_parameter_the_data_cannot_identify_keeps_its_prior():
    """Far below slip onset the wedge friction mu does not enter the response (the closed
    joint's linear FRF): its posterior is its uniform prior (sd within 30 % of the
    prior's), xi's is narrow, and the summary says which is which."""
    f = np.arange(100.0, 220.1, 6.0)
    h = ForwardModel(TRUTH, ["S"], [_blank(f, 0.05)])([TRUTH.S]).response[0]
    d = [MeasuredFRF(frequency_hz=f, response=h, level_g=0.05, direction="up",
                     channel="payload")]
    res = identify(d, ["xi", "mu"], BASE, noise=0.02, walkers=8, steps=60, seed=2)
    rows = {r["name"]: r for r in res.table()}
    assert rows["xi"]["identified"] and rows["xi"]["sd_over_prior"] < 0.1
    assert not rows["mu"]["identified"]
    assert 0.7 < rows["mu"]["sd_over_prior"] < 1.3
    text = "\n".join(res.summary_lines())
    assert text.count("not identified by the data") == 1


def test_report_verdict_follows_its_numbers():
    from clampband.report.identified import identified_text, verdict

    rows = [{"name": "xi", "identified": True, "sd_over_prior": 0.02},
            {"name": "mu", "identified": False, "sd_over_prior": 0.97}]
    v = verdict({"converged": True}, 0, rows)
    assert v.startswith("posterior converged") and "not identified" in v and "mu" in v
    assert "xi" not in v
    assert verdict({"converged": False, "note": "run longer"}, 2, rows[:1]).startswith(
        "posterior NOT converged")
    assert identified_text(rows[0]).startswith("yes (posterior sd 2 %")
    assert identified_text(rows[1]).startswith("no: the posterior is its prior (posterior sd 97")
    assert verdict({}, 0) == "least-squares estimate only (no posterior sampled)"


def _lab_file(path, func_type=4, num=12, den=12):
    """A UFF 58 file as a test lab's software writes it (pyuff directly)."""
    import pyuff

    x = FREQS if func_type != 1 else np.arange(0.0, 0.1, 0.001)
    data = (np.ones(x.size, complex) if func_type != 1 else np.sin(100 * x))
    rec = pyuff.prepare_58(binary=0, id1="Sine test run 12", id2="NONE", id3="NONE",
                           id4="NONE", id5="NONE", func_type=func_type, rsp_node=101,
                           rsp_dir=3, ref_node=1, ref_dir=3, abscissa_spacing=1,
                           abscissa_spec_data_type=18 if func_type != 1 else 17,
                           ordinate_spec_data_type=num, orddenom_spec_data_type=den,
                           data=data, x=x)
    pyuff.UFF(str(path)).write_sets([rec], mode="overwrite")
    return path


@pytest.mark.parametrize("kind, extra, text", [
    ("time", [], "time data (function type 1)"),
    ("accelerance", [], "accelerance record"),
    ("channel", ["--channel", "202+X"], "202+X"),
])
def test_cli_bad_test_files_exit_2_in_one_line(capsys, tmp_path, kind, extra, text):
    path = _lab_file(tmp_path / "lab.uff", func_type=1 if kind == "time" else 4,
                     den=13 if kind == "accelerance" else 12)
    code, out, err = run(capsys, "identify", "--data", f"{path}@1g", "--unknowns", "S",
                         "--lsq-only", *extra)
    assert code == 2, err
    assert text in err and len(err.strip().splitlines()) == 1, err
    assert not out


def test_dask_processes_give_the_chain_of_the_threads(data):
    """The sampler's evaluations on a local Dask cluster (the study backend, processes)
    give the same chain as on threads, bit for bit (same seed, ordered map)."""
    pytest.importorskip("distributed")
    from clampband.studies.backends import DaskBackend

    with DaskBackend(n_workers=2) as be:
        dask = identify(data, ["S", "xi"], BASE, walkers=4, steps=3, draws=2, backend=be)
    threads = identify(data, ["S", "xi"], BASE, walkers=4, steps=3, draws=2)
    np.testing.assert_array_equal(dask.chain.samples, threads.chain.samples)
    np.testing.assert_array_equal(dask.predictive.quantiles.quantiles,
                                  threads.predictive.quantiles.quantiles)
