"""Every solver call has a budget; a failed point carries no steady-state numbers."""

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import SolverError
from clampband.solvers import exact, time_integration
from clampband.solvers.base import Status, SteadyState

BASE = DynamicSystem.from_params(JointParameters())
STIFF = DynamicSystem.from_params(JointParameters().replace(eps=1e-9))  # ~1e5 steps/period


def check_contract(ss: SteadyState):
    """A converged point has finite samples and a period; a failed one has neither."""
    if ss.ok:
        assert ss.status is Status.PERIODIC
        assert ss.period_multiple >= 1
        assert len(ss.x) > 0 and np.all(np.isfinite(ss.x))
        assert np.all(np.isfinite(ss.x0))
    else:
        assert ss.period_multiple == 0
        assert ss.stable is None and ss.floquet_max_abs is None
        assert len(ss.x0) in (0, 4) and np.all(np.isfinite(ss.x0))
        assert ss.message


def test_time_wall_budget():
    # the clock starts after a first-run compilation, so this holds on a cold cache too
    ss = time_integration.steady_state(STIFF, 120.0, None, {"max_wall_s": 0.2, "chunk": 4})
    assert ss.status is Status.BUDGET_EXHAUSTED
    assert ss.status.value == "computation budget exhausted"
    check_contract(ss)
    assert "120 Hz" in ss.message and "wall-clock budget of 0.2 s" in ss.message
    assert "--method exact" in ss.message and "larger eps" in ss.message
    assert "max_wall_s" in ss.message and "\n" not in ss.message
    assert ss.extra["wall_s"] < 60.0  # one chunk past the budget (a loaded machine)
    with pytest.raises(SolverError, match=r"^computation budget exhausted at 120 Hz"):
        ss.raise_for_status()


def test_time_step_budget():
    ss = time_integration.steady_state(BASE, 120.0, None, {"max_steps": 20_000})
    assert ss.status is Status.BUDGET_EXHAUSTED
    check_contract(ss)
    assert ss.extra["steps"] == 20_000
    assert "step budget of 20000 integrator steps (setting max_steps)" in ss.message
    assert "120 Hz" in ss.message and "raise max_steps" in ss.message


def test_default_budget_does_not_touch_a_normal_point():
    a = time_integration.steady_state(BASE, 120.0)
    assert a.ok and a.extra["steps"] < time_integration.MAX_STEPS_DEFAULT / 100
    b = time_integration.steady_state(BASE, 120.0, None, {"max_steps": 10**12,
                                                          "max_wall_s": 1e6})
    assert np.array_equal(a.x, b.x)  # the budget changes nothing while it lasts


def test_time_history_budget():
    with pytest.raises(SolverError, match=r"at 120 Hz: step budget of 5000 .*max_steps"):
        time_integration.simulate(BASE, [(120.0, 0.1)], settings={"max_steps": 5000})
    with pytest.raises(SolverError, match=r"at 120 Hz: wall-clock budget of 0.2 s"):
        time_integration.simulate(STIFF, [(120.0, 20.0)], settings={"max_wall_s": 0.2})


def test_time_history_in_chunks_is_unchanged(monkeypatch):
    # a segment longer than SIMULATE_CHUNK_PERIODS is integrated in chunks (wall checks
    # between them): the same history to within the integrator's tolerance
    sched = [(150.0, 100 / 150.0), (160.0, 50 / 160.0)]
    monkeypatch.setattr(time_integration, "SIMULATE_CHUNK_PERIODS", 10**9)
    t1, x1, f1 = time_integration.simulate(BASE, sched, samples_per_period=8)
    monkeypatch.setattr(time_integration, "SIMULATE_CHUNK_PERIODS", 16)
    t2, x2, f2 = time_integration.simulate(BASE, sched, samples_per_period=8)
    assert np.array_equal(t1, t2) and np.array_equal(f1, f2)
    assert np.max(np.abs(x1 - x2)) < 1e-6 * np.max(np.abs(x1))


def test_exact_step_budget():
    ss = exact.steady_state(BASE, 150.0, None, {"max_steps": 50})
    assert ss.status is Status.BUDGET_EXHAUSTED
    check_contract(ss)
    assert "150 Hz" in ss.message and "max_steps" in ss.message
    with pytest.raises(SolverError, match="step budget of 50 bounded steps"):
        exact.simulate(BASE, 150.0, None, 0.1, settings={"max_steps": 50})


def test_exact_failed_point_has_no_period():
    # xi = 0, mu = 0: no stable orbit at 250 Hz (was returned with period 1). The orbit
    # Newton finds is neutral (|m| = 1 - 7.5e-15), not an attractor; the trajectory is
    # chaotic (a conservative system: 1 per period over 2000 periods)
    undamped = DynamicSystem.from_params(JointParameters().replace(xi=0.0, mu=0.0))
    ss = exact.steady_state(undamped, 250.0, None, {"max_retries": 0})
    assert ss.status in (Status.NO_CONVERGENCE, Status.NOT_PERIODIC, Status.CHAOTIC)
    assert ss.period_multiple == 0 and not ss.ok
    check_contract(ss)
    assert ss.extra["diagnostic_samples"]


@pytest.mark.parametrize("settings", [{"max_retries": 0, "max_newton": 1}, {"kmax": 1,
                                      "max_newton": 1, "max_retries": 0}])
def test_exact_small_bounds_fail_cleanly(settings):
    ss = exact.steady_state(BASE, 302.0, None, settings)
    check_contract(ss)


def test_time_not_periodic_is_flagged():
    ss = time_integration.steady_state(BASE, 120.0, None, {"max_periods": 8, "min_periods": 8,
                                                           "tol": 1e-12})
    assert ss.status is Status.NOT_PERIODIC
    check_contract(ss)
    assert "not a steady state" in ss.message


@pytest.mark.parametrize("f", [60.0, 120.0, 302.0])
def test_ok_points_keep_the_contract(f):
    for solver in (time_integration.steady_state, exact.steady_state):
        check_contract(solver(BASE, f))


def test_failed_steady_state_is_normalised():
    ss = SteadyState(frequency_hz=100.0, period_multiple=1, t=np.empty(0), x=np.empty((0, 4)),
                     x0=np.empty(0), status=Status.NO_CONVERGENCE, stable=True,
                     floquet_max_abs=0.5)
    assert ss.period_multiple == 0 and ss.stable is None and ss.floquet_max_abs is None


def test_cli_simulate_budget_exits_1_with_one_line(capsys):
    from clampband.cli import main

    code = main(["simulate", "--freq", "120", "--method", "time", "--set", "eps=1e-9",
                 "--budget", "0.5"])
    out, err = capsys.readouterr()
    assert code == 1
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("compiling")]
    assert len(lines) == 1, err
    assert "120 Hz" in lines[0] and "budget" in lines[0] and "--method exact" in lines[0]
    assert "amplitude" not in out


@pytest.mark.parametrize("argv, match", [
    (["simulate", "--freq", "120", "--method", "exact", "--rtol", "1e-5"], "--rtol"),
    (["simulate", "--freq", "120", "--method", "time", "--budget", "-1"], "--budget"),
    (["simulate", "--freq", "120", "--budget", "5"], "--budget"),  # the default is exact
    (["frf", "--freqs", "100,110", "--method", "exact", "--budget", "5"], "--budget"),
])
def test_cli_accuracy_options_are_method_aware(capsys, argv, match):
    from clampband.cli import main

    code = main(argv)
    _, err = capsys.readouterr()
    assert code == 2
    assert match in err and len(err.strip().splitlines()) == 1
