"""UQ input parsing, sampling and Sobol indices."""

from __future__ import annotations

import numpy as np
import pytest

from clampband import examples
from clampband.studies import uq
from clampband.studies.features import StudyError
from clampband.studies.runner import run_study

EXAMPLE = examples.path("uq")


def test_example_file_is_the_builtin_default():
    assert uq.parse_inputs(EXAMPLE) == uq.parse_inputs(None)


@pytest.mark.parametrize("body, match", [
    ('[inputs.S]\ndistribution = "normal"\nmean = 25e3\nstd = -1', "std"),
    ('[inputs.mu]\ndistribution = "uniform"\nlow = 0.2\nhigh = 0.1', "low"),
    ('[inputs.t0]\ndistribution = "lognormal"\nmedian = 0\nsigma = 0.1', "median"),
    ('[inputs.alpha]\ndistribution = "normal"\nmean = 8\nstd = 1', "valid range"),
    ('[inputs.alpha]\ndistribution = "beta"\na = 1', "allowed"),
    ('[inputs.S]\ndistribution = "normal"\nmean = 25e3', "needs 'std'"),
])
def test_bad_distributions(body, match):
    with pytest.raises(StudyError, match=match):
        uq.parse_inputs(body + "\n")


def test_unknown_symbol_and_sample_count():
    with pytest.raises(ValueError, match="unknown parameter"):
        uq.parse_inputs('[inputs.Q]\ndistribution = "uniform"\nlow = 1\nhigh = 2\n')
    d, _ = uq.parse_inputs(None)
    with pytest.raises(StudyError, match="positive"):
        uq.draw(d, 0)


def test_monte_carlo_matches_the_distribution():
    d, _ = uq.parse_inputs('[inputs.S]\ndistribution = "normal"\nmean = 25e3\nstd = 2e3\n')
    X, sobol = uq.draw(d, 4000, seed=3, sobol=False)
    assert not sobol
    assert abs(X[:, 0].mean() - 25e3) < 150 and abs(X[:, 0].std() - 2e3) < 150


def test_sobol_indices_of_a_small_study():
    pytest.importorskip("SALib")
    d, seed = uq.parse_inputs('[inputs.t0]\ndistribution = "uniform"\nlow = 0.015\nhigh = 0.03\n'
                              '[inputs.mu]\ndistribution = "uniform"\nlow = 0.1\nhigh = 0.15\n')
    st = uq.uq_study(d, 8, seed, settings={"f_min": 90.0, "f_max": 170.0, "step": 10.0,
                                            "refine_step": 1.0})
    assert len(st) == 8 * (2 + 2)
    ds, summary = uq.summarise(run_study(st, backend="serial", cache=False).dataset, d,
                               features=("resonance_hz",))
    st_idx = summary["sobol"]["resonance_hz"]["ST"]
    # the open-joint flange stiffness k_r depends on t0, not on mu: t0 dominates
    assert st_idx[0] > 0.5 and st_idx[0] > 5 * abs(st_idx[1])
    assert ds["sobol_ST"].dims == ("feature", "input")
    assert np.isfinite(summary["features"]["resonance_hz"]["std"])
