"""The front door: clampband.steady_state / sweep / branches / simulate / attractors."""

from __future__ import annotations

import numpy as np
import pytest

import clampband
from clampband import JointParameters, presets
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.solvers import exact


def test_exported_from_the_package():
    for name in ("steady_state", "sweep", "branches", "simulate", "find_attractors",
                 "attractor_map"):
        assert name in clampband.__all__ and callable(getattr(clampband, name))


def test_steady_state_is_the_exact_solver_from_rest():
    p = JointParameters()
    r = clampband.steady_state(p, 300.0)
    ss = exact.steady_state(DynamicSystem.from_params(p), 300.0)
    assert r.steady.period_multiple == ss.period_multiple == 2
    np.testing.assert_allclose(r.steady.x0, ss.x0, rtol=0, atol=1e-15)
    # a preset name is the same parameter set
    r2 = clampband.steady_state("baseline", 300.0)
    assert r2.summary.amplitude == r.summary.amplitude


@pytest.mark.parametrize("call, needle", [
    (lambda: clampband.steady_state("baseline", 300.0, method="rk4"), "method"),
    (lambda: clampband.steady_state(42, 300.0), "params"),
    (lambda: clampband.steady_state("baseline", -1.0), "frequency"),
    (lambda: clampband.simulate("baseline", 120.0), "duration_s"),
    (lambda: clampband.simulate("baseline", [(120.0, 0.1)], 0.1), "duration_s"),
    (lambda: clampband.simulate("baseline", [(120.0, -0.1)]), "duration"),
    (lambda: clampband.simulate("baseline", [], None), "schedule"),
    (lambda: clampband.simulate("baseline", 120.0, 0.1, x0=[1, 2]), "x0"),
])
def test_bad_input_names_the_argument(call, needle):
    with pytest.raises(InputError, match=needle):
        call()


def test_simulate_schedule_is_phase_continuous():
    """Two steps at the same frequency are one run: the schedule keeps the phase."""
    one = clampband.simulate("baseline", 150.0, 0.04)
    two = clampband.simulate("baseline", [(150.0, 0.02), (150.0, 0.02)])
    n = min(len(one.t), len(two.t))
    scale = np.abs(one.x).max(axis=0)
    assert np.max(np.abs(one.x[:n] - two.x[:n]) / scale) < 1e-9
    assert set(np.unique(two.contact_state)) <= {0, 1, 2, 3}


def test_simulate_exact_and_time_agree():
    """Independent methods: the piecewise-exact solution and the time integration of the
    smoothed law (eps -> 0) give the same transient from rest."""
    a = clampband.simulate("baseline", 120.0, 0.1, method="exact", samples_per_period=32)
    b = clampband.simulate("baseline", 120.0, 0.1, method="time", samples_per_period=32)
    n = min(len(a.t), len(b.t))
    np.testing.assert_allclose(a.t[:n], b.t[:n], atol=1e-12)
    amp = np.abs(a.x[:n, 0]).max()
    assert np.max(np.abs(a.x[:n, 0] - b.x[:n, 0])) < 0.01 * amp


def test_time_history_labelled_data_and_plot(tmp_path):
    h = clampband.simulate("baseline", 120.0, 0.02)
    ds = h.to_xarray()
    assert ds["z"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
    assert "flag_meanings" in ds["contact_state"].attrs
    import matplotlib

    matplotlib.use("Agg")
    out = tmp_path / "h.png"
    fig = h.plot(path=str(out))
    assert out.stat().st_size > 1000 and fig is not None


def test_attractors_front_door_matches_the_search():
    from clampband.attractors import JointModel, find_attractors

    a = clampband.find_attractors("paper-calibrated", 412.0, samples=12)
    b = find_attractors(JointModel(presets.get("paper-calibrated")), 412.0, samples=12)
    assert [x.period_multiple for x in a.attractors] == [x.period_multiple
                                                         for x in b.attractors]
    assert np.array_equal(a.labels, b.labels)


def test_sweep_front_door():
    fr = clampband.sweep("baseline", [100.0, 110.0, 120.0], direction="up")
    assert fr.method == "exact" and fr.up is not None and fr.down is None
    assert np.all(np.isfinite(fr.up.array("amplitude")))


def test_attractor_set_has_the_two_methods(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    res = clampband.find_attractors("paper-calibrated", 412.0, samples=8)
    ds = res.to_xarray()
    assert ds.sizes["attractor"] == len(res.attractors) and ds.sizes["sample"] == 8
    assert ds["amplitude"].attrs["units"] == "m"
    assert list(ds["period_multiple"].values) == [a.period_multiple for a in res.attractors]
    out = tmp_path / "a.png"
    res.plot(path=str(out))
    assert out.stat().st_size > 1000
