"""The front door: clampband.steady_state / sweep / branches / simulate / attractors."""

from __future__ import annotations

import numpy as np
import pytest

import clampband
from clampband import JointParameters, presets
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.solvers.base import get_solver


def test_exported_from_the_package():
    for name in ("steady_state", "sweep", "branches", "simulate", "find_attractors",
                 "attractor_map"):
        assert name in clampband.__all__ and callable(getattr(clampband, name))


def test_steady_state_agrees_with_the_time_integration():
    # two methods: the exact piecewise solution (the front door's default) and the time
    # integration of the smoothed law; past the period doubling at 300 Hz both give the
    # 1/2 subharmonic, amplitudes 1.7e-5 apart (measured)
    p = JointParameters()
    r = clampband.steady_state(p, 300.0)
    ts = get_solver("time")(DynamicSystem.from_params(p)).solve(300.0)
    assert r.steady.period_multiple == ts.period_multiple == 2
    assert r.summary.amplitude == pytest.approx(0.5 * np.ptp(ts.x[:, 0]), rel=1e-4)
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


def test_attractors_front_door_finds_what_the_time_integration_keeps():
    # at 412 Hz the calibrated joint has two coexisting stable orbits (period 1 and 3);
    # the time integration of the smoothed law, started on each, stays on it
    p = presets.get("paper-calibrated")
    a = clampband.find_attractors("paper-calibrated", 412.0, samples=12)
    assert sorted(x.period_multiple for x in a.attractors) == [1, 3]
    assert len(a.labels) == 12
    for x in a.attractors:
        ts = get_solver("time")(DynamicSystem.from_params(p)).solve(412.0, x0=x.points[0])
        assert ts.period_multiple == x.period_multiple
        assert x.amplitude == pytest.approx(0.5 * np.ptp(ts.x[:, 0]), rel=1e-3)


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


def test_a_registered_solver_is_taken_by_the_front_door():
    # a solver added with @register is a method of the front door like the built-in ones
    from clampband.solvers.base import REGISTRY, register
    from clampband.solvers.time_integration import TimeIntegrationSolver

    @register
    class TightTime(TimeIntegrationSolver):
        name = "time-tight"
        DEFAULTS = {**TimeIntegrationSolver.DEFAULTS, "rtol": 3e-6, "atol": 3e-6}

    try:
        r = clampband.steady_state("baseline", 122.0, method="time-tight")
        loose = clampband.steady_state("baseline", 122.0, method="time")
        assert r.steady.ok and r.summary.amplitude != loose.summary.amplitude
        assert r.summary.amplitude == pytest.approx(loose.summary.amplitude, rel=1e-3)
        fr = clampband.sweep("baseline", [120.0, 122.0], direction="up", method="time-tight")
        assert fr.method == "time-tight"
    finally:
        REGISTRY.pop("time-tight", None)
    with pytest.raises(InputError, match="method = 'time-tight' is not known"):
        clampband.steady_state("baseline", 122.0, method="time-tight")
