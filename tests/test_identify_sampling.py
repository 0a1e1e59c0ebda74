"""The generic Bayesian-sampling layer (clampband.identification.sampling) and its figures.

Posterior moments are checked against closed forms within 4 Monte-Carlo standard
errors computed from the chain's own effective sample size (ESS), so the tolerances
follow from the run, not from chosen numbers.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from clampband.errors import InputError
from clampband.identification.sampling import (
    Chain,
    LogNormal,
    LogUniform,
    Normal,
    Parameterisation,
    PredictiveBands,
    Uniform,
    Unknown,
    autocorr_time,
    predictive_bands,
    priors_from_toml,
    sample_posterior,
    split_rhat,
)
from clampband.io import save_dataset

K = 4.0  # standard errors allowed

# --- a 2-D correlated Gaussian likelihood under wide uniform priors ---------------------

MEAN = np.array([1.0, -2.0])
SD = np.array([0.5, 2.0])
RHO = 0.8
COV = np.array([[SD[0] ** 2, RHO * SD[0] * SD[1]], [RHO * SD[0] * SD[1], SD[1] ** 2]])
PREC = np.linalg.inv(COV)


def gauss2(theta):
    r = np.asarray(theta) - MEAN
    return -0.5 * r @ PREC @ r


def wide_priors():
    return Parameterisation([Unknown("a", "m", Uniform(-20.0, 20.0)),
                             Unknown("b", "N/m", Uniform(-40.0, 40.0))])


@pytest.fixture(scope="module")
def chain2():
    return sample_posterior(gauss2, wide_priors(), MEAN + [0.1, -0.2], walkers=32,
                            steps=2000, seed=1)


def test_correlated_gaussian_moments_within_monte_carlo_error(chain2):
    d = chain2.diagnostics()
    ess = d["ess"]
    assert np.all(np.isfinite(ess)) and np.all(ess > 500)
    s = {r["name"]: r for r in chain2.summary()}
    for i, name in enumerate(("a", "b")):
        se_mean = SD[i] / math.sqrt(ess[i])
        se_sd = SD[i] / math.sqrt(2.0 * ess[i])
        assert abs(s[name]["mean"] - MEAN[i]) < K * se_mean, name
        assert abs(s[name]["sd"] - SD[i]) < K * se_sd, name
        # the 5 and 95 % quantiles of a normal are mean -/+ z sd; the standard error of
        # a quantile is sqrt(q (1 - q)) / pdf(z) * sd / sqrt(ESS), of their distance sqrt(2)
        # times that (the two tails nearly independent)
        z = stats.norm.ppf(0.95)
        se_width = math.sqrt(2 * 0.05 * 0.95) / stats.norm.pdf(z) * SD[i] / math.sqrt(ess[i])
        assert abs(s[name]["high"] - s[name]["low"] - 2 * z * SD[i]) < K * se_width, name
    se_rho = (1.0 - RHO ** 2) / math.sqrt(ess.min())
    corr = chain2.correlation()
    assert corr.shape == (2, 2)
    assert abs(corr[0, 1] - RHO) < K * se_rho
    assert s["a"]["unit"] == "m" and s["b"]["unit"] == "N/m"
    # the MAP sample is the one of the largest log posterior, near the mode
    i = np.unravel_index(np.argmax(chain2.log_prob), chain2.log_prob.shape)
    assert np.allclose([s["a"]["map"], s["b"]["map"]], chain2.samples[i])
    assert abs(s["a"]["map"] - MEAN[0]) < SD[0]


def test_diagnostics_of_a_converged_chain(chain2):
    d = chain2.diagnostics()
    n, w = chain2.samples.shape[:2]
    assert np.all(np.isfinite(d["tau"])) and np.all(d["tau"] > 0)
    assert np.allclose(d["ess"], n * w / d["tau"])
    assert d["converged"] and n > 50 * d["tau"].max()
    assert 0.2 < d["acceptance_fraction"] < 0.9
    assert np.all(np.abs(d["rhat"] - 1.0) < 0.05)
    assert d["steps_kept"] == n and d["walkers"] == w
    # the default burn-in: twice the largest tau of the whole chain, at most half of it
    assert 0 < chain2.burn <= 1000 and chain2.samples.shape[0] == 2000 - chain2.burn
    assert chain2.n_failed == 0 and chain2.n_calls == 32 * 2001
    assert chain2.flat().shape == (n * w, 2)


def test_a_short_chain_is_not_converged_and_says_why():
    ch = sample_posterior(gauss2, wide_priors(), MEAN, walkers=8, steps=60, seed=3)
    d = ch.diagnostics()
    assert not d["converged"]
    assert "run longer" in d["note"] and "\n" not in d["note"]


# --- a 1-D Gaussian likelihood times a normal prior: conjugate ---------------------------

def test_normal_prior_times_gaussian_likelihood_gives_the_conjugate_posterior():
    a, s = 1.0, 0.5  # likelihood N(a, s^2)
    m, t = 0.0, 1.0  # prior N(m, t^2)
    var = 1.0 / (1.0 / s ** 2 + 1.0 / t ** 2)
    mean = var * (a / s ** 2 + m / t ** 2)
    ch = sample_posterior(lambda th: -0.5 * ((th[0] - a) / s) ** 2,
                          [Unknown("x", "", Normal(m, t))], [0.7], walkers=16, steps=2000,
                          seed=2)
    ess = ch.diagnostics()["ess"][0]
    r = ch.summary()[0]
    sd = math.sqrt(var)
    assert abs(r["mean"] - mean) < K * sd / math.sqrt(ess)
    assert abs(r["sd"] - sd) < K * sd / math.sqrt(2.0 * ess)


# --- bounds: truncated priors ------------------------------------------------------------

def test_truncated_prior_keeps_samples_and_calls_inside_its_bounds():
    lo, hi = -0.5, 1.0
    seen = []

    def flat(theta):
        seen.append(float(theta[0]))
        return 0.0

    prior = Normal(0.0, 1.0, low=lo, high=hi)
    ch = sample_posterior(flat, [Unknown("x", "", prior)], [0.98], walkers=12, steps=1500,
                          seed=4)
    seen = np.array(seen)
    assert seen.size == ch.n_calls > 0
    assert seen.min() >= lo and seen.max() <= hi
    assert ch.samples.min() >= lo and ch.samples.max() <= hi
    # the posterior is the truncated prior itself
    ref = stats.truncnorm(lo, hi)
    ess = ch.diagnostics()["ess"][0]
    assert abs(ch.summary()[0]["mean"] - ref.mean()) < K * ref.std() / math.sqrt(ess)


def test_start_outside_the_priors_is_one_line():
    with pytest.raises(InputError) as e:
        sample_posterior(gauss2, wide_priors(), [25.0, 0.0])
    msg = str(e.value)
    assert "\n" not in msg and "start" in msg and "a = 25" in msg and "[-20, 20]" in msg


# --- R-hat, by hand ----------------------------------------------------------------------

def test_split_rhat_near_one_for_mixed_walkers_and_large_for_stuck_groups():
    rng = np.random.default_rng(5)
    mixed = rng.standard_normal((500, 20, 2))
    rhat = split_rhat(mixed)
    assert rhat.shape == (2,) and np.all(np.abs(rhat - 1.0) < 0.01)
    stuck = mixed.copy()
    stuck[:, 10:, 0] += 5.0  # half the walkers elsewhere in parameter 0
    rhat = split_rhat(stuck)
    assert rhat[0] > 1.1 and abs(rhat[1] - 1.0) < 0.01
    # a drift inside each walker shows through the split halves
    drift = mixed + np.linspace(0.0, 3.0, 500)[:, None, None]
    assert np.all(split_rhat(drift) > 1.1)
    # the formula: within and between variances of the 2 x walkers half-chains
    x = rng.standard_normal((9, 3))
    halves = np.concatenate([x[:4], x[5:]], axis=1)
    w = halves.var(axis=0, ddof=1).mean()
    b = 4 * halves.mean(axis=0).var(ddof=1)
    assert split_rhat(x)[0] == pytest.approx(math.sqrt((3 / 4 * w + b / 4) / w))
    with pytest.raises(InputError):
        split_rhat(np.zeros((3, 4, 1)))


def test_tau_of_independent_draws_is_about_one():
    rng = np.random.default_rng(6)
    tau = autocorr_time(rng.standard_normal((2000, 16, 2)))
    assert np.all((tau > 0.7) & (tau < 1.4))


# --- failures of the likelihood ----------------------------------------------------------

def test_nan_and_floating_point_errors_count_as_failed_and_minus_inf():
    failed = {"nan": 0, "raise": 0}

    def fragile(theta):
        x = theta[0]
        if x > 1.0:
            failed["nan"] += 1
            return math.nan
        if x < -1.0:
            failed["raise"] += 1
            raise FloatingPointError("overflow")
        return -0.5 * x * x

    ch = sample_posterior(fragile, [Unknown("x", "", Uniform(-5.0, 5.0))], [0.0], walkers=8,
                          steps=400, seed=7)
    assert failed["nan"] > 0 and failed["raise"] > 0
    assert ch.n_failed == failed["nan"] + failed["raise"]
    assert ch.samples.min() >= -1.0 and ch.samples.max() <= 1.0
    assert np.all(np.isfinite(ch.log_prob))


def test_minus_inf_everywhere_at_the_start_is_one_line():
    with pytest.raises(InputError) as e:
        sample_posterior(lambda th: -math.inf, wide_priors(), [0.0, 0.0], walkers=4, steps=5)
    assert "\n" not in str(e.value) and "start" in str(e.value)


# --- settings ----------------------------------------------------------------------------

def test_too_few_walkers_is_one_line_naming_the_minimum():
    with pytest.raises(InputError) as e:
        sample_posterior(gauss2, wide_priors(), MEAN, walkers=3, steps=10)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("walkers 3") and "at least 4" in msg


@pytest.mark.parametrize("kwargs, word", [
    ({"steps": 0}, "steps"), ({"steps": 2.5}, "steps"), ({"thin": 0}, "thin"),
    ({"burn": 10, "steps": 10}, "burn"), ({"burn": -1}, "burn"), ({"walkers": True}, "walkers"),
    ({"start_scale": [0.1, -1.0]}, "start_scale"), ({"start_cov": np.eye(3)}, "start_cov"),
    ({"start_cov": -np.eye(2)}, "start_cov"), ({"map_fn": 3}, "map_fn"),
])
def test_bad_settings_are_one_line(kwargs, word):
    with pytest.raises(InputError) as e:
        sample_posterior(gauss2, wide_priors(), MEAN, **{"walkers": 4, "steps": 10, **kwargs})
    assert "\n" not in str(e.value) and word in str(e.value)


def test_progress_burn_thin_and_the_seed():
    calls = []
    kw = dict(walkers=6, steps=40, burn=10, thin=3, seed=11)
    ch = sample_posterior(gauss2, wide_priors(), MEAN, progress=lambda d, t: calls.append((d, t)),
                          **kw)
    assert calls == [(i, 40) for i in range(1, 41)]
    assert ch.samples.shape == (10, 6, 2) and ch.log_prob.shape == (10, 6)
    assert ch.burn == 10 and ch.thin == 3 and ch.acceptance_fraction.shape == (6,)
    again = sample_posterior(gauss2, wide_priors(), MEAN, **kw)
    other = sample_posterior(gauss2, wide_priors(), MEAN, **{**kw, "seed": 12})
    assert np.array_equal(ch.samples, again.samples)
    assert not np.array_equal(ch.samples, other.samples)


def test_start_cov_ball():
    ch = sample_posterior(gauss2, wide_priors(), MEAN, walkers=8, steps=200, burn=0,
                          start_cov=COV, seed=13)
    first = ch.samples[0]
    assert first.std(axis=0).min() > 0.1  # a ball of the posterior's size, not 1e-3
    assert np.all(np.abs(first - MEAN) < 6 * SD)


# --- map_fn --------------------------------------------------------------------------------

def test_map_fn_is_used_and_gives_the_same_chain():
    calls = []

    def counting_map(fn, items):
        items = list(items)
        calls.append(len(items))
        return [fn(x) for x in items]

    kw = dict(walkers=8, steps=50, burn=0, seed=8)
    ref = sample_posterior(gauss2, wide_priors(), MEAN, **kw)
    mapped = sample_posterior(gauss2, wide_priors(), MEAN, map_fn=counting_map, **kw)
    assert len(calls) > 50 and sum(calls) == 8 * 51  # the start, then every move
    assert np.array_equal(ref.samples, mapped.samples)
    assert np.array_equal(ref.log_prob, mapped.log_prob)
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = sample_posterior(gauss2, wide_priors(), MEAN,
                                    map_fn=lambda f, it: list(pool.map(f, it)), **kw)
    assert np.array_equal(ref.samples, threaded.samples)


def test_a_map_fn_losing_results_is_one_line():
    with pytest.raises(InputError) as e:
        sample_posterior(gauss2, wide_priors(), MEAN, walkers=4, steps=5,
                         map_fn=lambda f, it: [f(x) for x in list(it)[:-1]])
    assert "map_fn" in str(e.value) and "\n" not in str(e.value)


# --- priors --------------------------------------------------------------------------------

@pytest.mark.parametrize("prior, ref", [
    (Uniform(0.29, 0.31), stats.uniform(0.29, 0.02)),
    (LogUniform(0.01, 10.0), stats.loguniform(0.01, 10.0)),
    (Normal(0.05, 0.02), stats.norm(0.05, 0.02)),
    (Normal(0.05, 0.02, low=0.0, high=0.06), stats.truncnorm(-2.5, 0.5, 0.05, 0.02)),
    (Normal(0.0, 1.0, low=4.0), stats.truncnorm(4.0, np.inf)),  # far in the upper tail
    (LogNormal(0.05, 0.5), stats.lognorm(0.5, scale=0.05)),
])
def test_priors_agree_with_scipy(prior, ref):
    lo, hi = prior.bounds
    u = np.array([0.001, 0.1, 0.5, 0.9, 0.999])
    x = ref.ppf(u)
    assert np.allclose(prior.ppf(u), x, rtol=1e-9)
    assert np.allclose(prior.cdf(x), u, rtol=1e-9)
    assert np.allclose(prior.logpdf(x), ref.logpdf(x), rtol=1e-9)
    assert isinstance(prior.logpdf(float(x[2])), float)
    outside = [v for v in (lo - 1.0, hi + 1.0) if np.isfinite(v)] + [-1.0] * (lo >= 0)
    assert all(prior.logpdf(v) == -np.inf for v in outside)
    draws = prior.sample(np.random.default_rng(9), 4000)
    assert draws.min() >= lo and draws.max() <= hi
    assert stats.kstest(draws, ref.cdf).pvalue > 1e-4
    assert np.isfinite(prior.width) and prior.width > 0
    assert prior.describe().startswith(prior.kind)


@pytest.mark.parametrize("make, words", [
    (lambda: Uniform(0.31, 0.29, name="R2"), ["'R2'", "0.31", "low < high"]),
    (lambda: Uniform(0.0, math.inf, name="R2"), ["'R2'", "high", "finite"]),
    (lambda: Uniform("a", 1.0), ["low", "'a'", "not a number"]),
    (lambda: Normal(0.0, -1.0, name="xi"), ["'xi'", "sd -1", "sd > 0"]),
    (lambda: Normal(math.nan, 1.0, name="xi"), ["'xi'", "mean"]),
    (lambda: Normal(0.0, 1.0, low=2.0, high=1.0, name="xi"), ["'xi'", "low 2", "high 1"]),
    (lambda: Normal(0.0, 1e-3, low=1.0, name="xi"), ["'xi'", "no probability"]),
    (lambda: LogNormal(-1.0, 0.5, name="xi"), ["'xi'", "median -1", "median > 0"]),
    (lambda: LogNormal(1.0, 0.0, name="xi"), ["'xi'", "sigma_log 0"]),
    (lambda: LogUniform(0.0, 1.0, name="k"), ["'k'", "low 0", "positive"]),
    (lambda: Parameterisation([Unknown("a", "", Uniform(0, 1))] * 2), ["'a'", "twice"]),
    (lambda: Parameterisation([]), ["at least one"]),
])
def test_bad_priors_are_one_line(make, words):
    with pytest.raises(InputError) as e:
        make()
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_unknown_names_its_prior_and_parameterisation_maps():
    par = Parameterisation([Unknown("R2", "m", Uniform(0.29, 0.31)),
                            Unknown("xi", "", LogNormal(0.05, 0.5))])
    assert par.priors[0].name == "R2" and par.names == ("R2", "xi")
    assert par.describe() == ["R2 [m]: uniform(0.29, 0.31)",
                              "xi: lognormal(median=0.05, sigma_log=0.5)"]
    theta = par.sample_prior(np.random.default_rng(10), 100)
    assert theta.shape == (100, 2)
    u = par.to_unit(theta)
    assert np.all((u >= 0) & (u <= 1))
    assert np.allclose(par.from_unit(u), theta, rtol=1e-9)
    assert par.log_prior([0.30, 0.05]) == pytest.approx(
        math.log(50.0) + stats.lognorm(0.5, scale=0.05).logpdf(0.05))
    assert par.log_prior([0.32, 0.05]) == -math.inf


def test_priors_from_toml():
    bounds = {"R2": (0.28, 0.32), "xi": (0.005, 0.3), "k": (1e6, 1e8)}
    priors = priors_from_toml(
        {"R2": {"prior": "uniform", "low": 0.29, "high": 0.31},
         "xi": {"prior": "lognormal", "median": 0.05, "sigma_log": 0.5},
         "k": {"prior": "loguniform", "high": 5e7}},
        ["R2", "xi", "k", "mu"], {**bounds, "mu": (0.1, 0.3)})
    assert [p.name for p in priors] == ["R2", "xi", "k", "mu"]
    assert priors[0] == Uniform(0.29, 0.31) and priors[1] == LogNormal(0.05, 0.5)
    assert priors[2] == LogUniform(1e6, 5e7)  # the default low
    assert priors[3] == Uniform(0.1, 0.3)  # no entry: the default bounds
    trunc = priors_from_toml({"xi": {"prior": "normal", "mean": 0.05, "sd": 0.02,
                                     "low": 0.0}}, ["xi"], bounds)[0]
    assert trunc == Normal(0.05, 0.02, low=0.0) and trunc.bounds == (0.0, math.inf)
    # they go straight to the sampler, named
    ch = sample_posterior(lambda th: 0.0, priors[:2], [0.30, 0.05], walkers=4, steps=20)
    assert ch.names == ("R2", "xi")


@pytest.mark.parametrize("mapping, words", [
    ({"R2": {"prior": "gamma"}}, ["'R2'", "'gamma'", "uniform, loguniform, normal, lognormal"]),
    ({"R2": {"prior": "uniform", "lo": 0.29}}, ["'R2'", "'lo'", "prior, low, high"]),
    ({"R2": {"prior": "normal", "mean": 0.3}}, ["'R2'", "'sd' missing"]),
    ({"R2": {"prior": "normal", "mean": "0.3", "sd": 0.1}}, ["'R2'", "mean", "not a number"]),
    ({"R2": {"prior": "lognormal", "median": 0.3, "sigma_log": 0.1, "low": 0}},
     ["'low'", "prior, median, sigma_log"]),
    ({"R3": {"prior": "uniform"}}, ["'R3'", "allowed R2, xi"]),
    ({"R2": 0.3}, ["'R2'", "expected a table"]),
    ({"xi": {"prior": "uniform", "low": 0.1}}, ["'xi'", "no default bounds"]),
    ({"R2": {"prior": "uniform", "low": 0.4}}, ["'R2'", "low 0.4", "high 0.32"]),
])
def test_priors_from_toml_errors_are_one_line(mapping, words):
    with pytest.raises(InputError) as e:
        priors_from_toml(mapping, ["R2", "xi"], {"R2": (0.28, 0.32)})
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


# --- predictive bands ----------------------------------------------------------------------

def test_predictive_bands_are_numpy_quantiles_of_the_draws():
    rng = np.random.default_rng(14)
    flat = rng.normal(size=(300, 2))
    x = np.linspace(0.0, 1.0, 7)

    def line(theta):
        return theta[0] + theta[1] * x

    calls = []
    # every sample drawn once (no replacement): the draws' order does not matter
    bands = predictive_bands(line, flat, n_draws=300, seed=1,
                             map_fn=lambda f, it: calls.append(1) or list(map(f, it)))
    assert isinstance(bands, PredictiveBands) and calls == [1]
    ref = np.quantile(flat[:, :1] + flat[:, 1:] * x, [0.05, 0.5, 0.95], axis=0)
    assert bands.quantiles.shape == (3, 7) and bands.levels == (0.05, 0.5, 0.95)
    assert np.allclose(bands.quantiles, ref)
    assert np.allclose(bands.band(0.5), ref[1])
    assert bands.n_nan == 0 and bands.n_draws == 300

    def holes(theta):
        y = line(theta)
        if theta[0] > 1.0:
            y[0] = np.nan
        return y

    bands = predictive_bands(holes, flat, n_draws=300, quantiles=(0.5,))
    keep = flat[:, 0] <= 1.0
    assert bands.n_nan == int(np.sum(~keep))
    assert np.isclose(bands.quantiles[0, 0], np.median(flat[keep, 0]))
    assert np.isclose(bands.quantiles[0, 3], np.median(flat[:, 0] + flat[:, 1] * x[3]))
    # fewer draws: a seeded subset
    a = predictive_bands(line, flat, n_draws=20, seed=3)
    b = predictive_bands(line, flat, n_draws=20, seed=3)
    assert a.n_draws == 20 and np.array_equal(a.quantiles, b.quantiles)
    with pytest.raises(InputError):
        predictive_bands(lambda th: np.zeros(int(th[0] > 0) + 1), flat, n_draws=50)


# --- the Dataset ---------------------------------------------------------------------------

def test_chain_to_xarray_round_trips_through_netcdf(chain2, tmp_path):
    ds = chain2.to_xarray()
    n, w = chain2.samples.shape[:2]
    assert dict(ds.sizes) == {"step": n, "walker": w, "parameter": 2}
    assert ds["samples"].dims == ("step", "walker", "parameter")
    assert ds["log_prob"].dims == ("step", "walker")
    assert ds["acceptance_fraction"].dims == ("walker",)
    assert list(ds["unit"].values) == ["m", "N/m"]
    for key, v in ds.attrs.items():
        assert isinstance(v, int | float | str), key
    assert ds.attrs["converged"] == 1 and ds.attrs["burn"] == chain2.burn
    path = save_dataset(ds, tmp_path / "chain.nc")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        back = back.load()
    assert np.array_equal(back["samples"].values, chain2.samples)
    assert back.attrs["units"] == '{"a": "m", "b": "N/m"}'
    again = Chain.from_xarray(back)
    assert again.names == chain2.names and again.units == chain2.units
    assert (again.burn, again.thin, again.n_failed) == (chain2.burn, chain2.thin, 0)
    assert np.array_equal(again.log_prob, chain2.log_prob)


# --- figures -------------------------------------------------------------------------------

def test_corner_and_trace_plots_write_pngs(chain2, tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from clampband.plotting.posterior import corner_plot, trace_plot

    path = tmp_path / "corner.png"
    fig = corner_plot(chain2.flat()[::10], list(chain2.names), units=list(chain2.units),
                      truths=list(MEAN), path=path)
    assert isinstance(fig, Figure) and path.stat().st_size > 1000
    assert any("a [m]" in a.get_xlabel() for a in fig.axes)
    plt.close(fig)
    path = tmp_path / "trace.png"
    fig = trace_plot(chain2.samples[::10], list(chain2.names), path=path,
                     log_prob=chain2.log_prob[::10])
    assert isinstance(fig, Figure) and path.stat().st_size > 1000 and len(fig.axes) == 3
    plt.close(fig)
