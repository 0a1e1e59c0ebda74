"""Attractors of the clamp band joint (exact solver): search, basins, diagram, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clampband import presets
from clampband.attractors import JointModel, find_attractors
from clampband.attractors.basins import basin_map, parse_grid
from clampband.attractors.diagram import attractor_diagram
from clampband.attractors.model import poincare_points
from clampband.attractors.search import wilson_interval
from clampband.cli import main
from clampband.errors import InputError
from clampband.solvers import exact


@pytest.fixture(scope="module")
def calibrated():
    return JointModel(presets.get("paper-calibrated"))


@pytest.fixture(scope="module")
def at412(calibrated):
    return find_attractors(calibrated, 412.0, samples=48, kmax=6, seed=3)


def test_wilson_interval_closed_forms():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and 0.25 < hi < 0.35  # 0 of 10: upper bound z^2 / (n + z^2) = 0.278
    assert hi == pytest.approx(1.959963984540054**2 / (10 + 1.959963984540054**2))
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(1 - hi) and 0.40 < lo < 0.41


def test_subharmonic_coexists_with_the_from_rest_response(at412):
    """At 412 Hz the calibrated joint has a stable 1/3 subharmonic beside the period-1
    response that a sweep from rest finds (the paper's jump region)."""
    ks = [a.period_multiple for a in at412.attractors]
    assert sorted(ks) == [1, 3]
    amps = [a.amplitude for a in at412.attractors]
    assert amps == sorted(amps, reverse=True)  # largest first
    rest = at412.attractors[at412.from_rest]
    assert rest.period_multiple == 1
    big = at412.attractors[0]
    assert big.period_multiple == 3 and big.amplitude > 5 * rest.amplitude
    assert all(a.stable and a.floquet_max_abs < 1 for a in at412.attractors)
    # shares and the unsettled ones add up to one
    total = sum(a.basin_count for a in at412.attractors) + at412.not_settled
    assert total == at412.samples
    assert sum(a.basin_fraction for a in at412.attractors) + \
        at412.not_settled / at412.samples == pytest.approx(1.0)
    for a in at412.attractors:
        assert a.basin_ci[0] <= a.basin_fraction <= a.basin_ci[1]


def test_each_attractor_is_an_exact_orbit(at412, calibrated):
    """The reported orbit returns to itself under the exact k T map (not a recurrence)."""
    for a in at412.attractors:
        x, _ = exact.periodic_map(calibrated.system, 412.0, a.points[0], a.period_multiple)
        scale = np.maximum(np.abs(a.steady_state.x).max(axis=0), 1e-12)
        assert np.max(np.abs(x - a.points[0]) / scale) < 1e-6


def test_period_three_orbit_met_at_its_three_phases_is_one_attractor(at412, calibrated):
    sub = next(a for a in at412.attractors if a.period_multiple == 3)
    phases = poincare_points(sub.steady_state)
    assert phases.shape == (3, 4)
    # the three phases are distinct states ...
    assert np.min([np.max(np.abs(phases[i] - phases[j])) for i in range(3)
                   for j in range(i)]) > 1e-6
    # ... and all three lead to the one attractor
    res = find_attractors(calibrated, 412.0, kmax=6, initial_states=phases)
    threes = [a for a in res.attractors if a.period_multiple == 3]
    assert len(threes) == 1 and threes[0].basin_count == 3


def test_same_seed_same_result_other_seed_other_design(calibrated):
    a = find_attractors(calibrated, 430.0, samples=16, kmax=6, seed=7)
    b = find_attractors(calibrated, 430.0, samples=16, kmax=6, seed=7)
    c = find_attractors(calibrated, 430.0, samples=16, kmax=6, seed=8)
    assert np.array_equal(a.labels, b.labels)
    assert np.array_equal(a.initial_states, b.initial_states)
    assert [x.amplitude for x in a.attractors] == [x.amplitude for x in b.attractors]
    assert not np.array_equal(a.initial_states, c.initial_states)


def test_threads_do_not_change_the_result(calibrated):
    a = find_attractors(calibrated, 420.0, samples=16, kmax=6, seed=1, workers=1)
    b = find_attractors(calibrated, 420.0, samples=16, kmax=6, seed=1, workers=2)
    assert np.array_equal(a.labels, b.labels)


def test_basin_map_labels_every_cell(calibrated):
    bm = basin_map(calibrated, 412.0, grid=(6, 5), samples=16, kmax=6)
    assert bm.labels.shape == (5, 6)
    assert set(np.unique(bm.labels)) <= set(range(-1, len(bm.attractors)))
    assert sum(bm.shares()) + np.mean(bm.labels < 0) == pytest.approx(1.0)
    # every grid cell's initial state is the grid value on the two axes
    X = bm.result.initial_states
    assert np.allclose(X[:6, 0], bm.x) and np.allclose(X[::6, 1], bm.y)


@pytest.mark.parametrize("text, ok", [("60x40", (60, 40)), ("3X3", (3, 3)), ("1x5", None),
                                      ("ax5", None), ("5", None)])
def test_parse_grid(text, ok):
    if ok is None:
        with pytest.raises(InputError):
            parse_grid(text)
    else:
        assert parse_grid(text) == ok


def test_diagram_continues_the_subharmonic_branch_to_its_fold(calibrated):
    """The 1/3 subharmonic branch found at 445-455 Hz folds near 461 Hz; past the fold
    the response of a sweep on the branch must drop to period 1."""
    d = attractor_diagram(calibrated, [445.0, 455.0, 465.0], samples=12, kmax=6)
    subs = [b for b in d.branches if b.period_multiple == 3]
    assert subs, d.notes
    folds = [f for b in subs for f in b.points("fold")]
    assert any(455 < f < 470 for f in folds)
    fold = max(f for f in folds if 455 < f < 470)
    # independent check: a stepped sweep started on the branch stays on it below the
    # fold and leaves it above
    a = next(x for x in d.sets[1].attractors if x.period_multiple == 3)
    x = a.points[0]
    below = calibrated.steady_state(fold - 0.2, x, 6)
    assert below.ok and below.period_multiple == 3
    above = calibrated.steady_state(fold + 0.3, below.x0, 6)
    assert above.ok and above.period_multiple == 1
    js = d.to_json(calibrated)
    assert js["coexisting"] and js["branches"]


def test_box_respects_contact(calibrated):
    rest = calibrated.steady_state(412.0, calibrated.rest_state(), 6)
    c, h = calibrated.box(412.0, rest)
    zr_lo = c[1] - h[1]
    assert zr_lo < 0 and abs(zr_lo) < 1e-4  # penetration: micrometres, not millimetres
    assert np.all(h > 0)


@pytest.mark.parametrize("args, needle", [
    (["--freq", "400", "--kmax", "0"], "kmax"),
    (["--freq", "400", "--samples", "0"], "samples"),
    (["--freq", "-5"], "--freq"),
    (["--freq", "400", "--basin-axes", "z,q"], "--basin-axes"),
    (["--freq", "400", "--basin-grid", "1x1"], "--basin-grid"),
    (["--freqs", "400:300:10"], ""),
    (["--freq", "400", "--continue"], "--continue"),
    ([], "exactly one"),
])
def test_cli_bad_input_exit_2(args, needle, capsys):
    assert main(["attractors", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and needle in err[0]


def test_cli_one_frequency_json(capsys):
    code = main(["attractors", "--preset", "paper-calibrated", "--freq", "412",
                 "--samples", "16", "--json", "--quiet"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frequency_hz"] == 412.0 and out["samples"] == 16
    a = out["attractors"]
    assert a and {"period_multiple", "amplitude_m", "mean_m", "zr_min_m", "zr_max_m",
                   "stable", "floquet_max_abs", "basin_fraction", "basin_ci"} <= set(a[0])
    assert [x["amplitude_m"] for x in a] == sorted((x["amplitude_m"] for x in a),
                                                   reverse=True)
