"""Solver settings are checked: unknown keys refused (naming the valid ones), values
type- and range-checked with one-line messages, NumPy scalars accepted.
Also: ``import clampband`` and the contact laws do not import numba (a fast start)."""

import subprocess
import sys

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.solvers import exact, time_integration
from clampband.solvers.base import get_solver
from clampband.solvers.hbm import HarmonicBalance, check_hbm_arguments

SYSTEM = DynamicSystem.from_params(JointParameters())


@pytest.mark.parametrize("method", ["time", "exact"])
@pytest.mark.parametrize("settings, match", [
    ({"bogus": 1}, r"setting 'bogus' is not known .*valid: .*kmax"),
    ({"kmax": 0}, r"kmax = 0 is outside the allowed range"),
    ({"kmax": 1.5}, r"kmax = 1.5 is not an integer"),
    ({"kmax": True}, r"kmax = True is not an integer"),
    ({"samples_per_period": "256"}, r"samples_per_period = '256' is not an integer"),
    ({"max_steps": -5}, r"max_steps = -5 is outside"),
    ("kmax=2", r"expected a mapping"),
])
def test_bad_settings_are_refused(method, settings, match):
    with pytest.raises(InputError, match=match) as exc:
        get_solver(method)(SYSTEM, **settings) if isinstance(settings, dict) else \
            get_solver(method).check_options(settings)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("settings, match", [
    ({"tol": -1}, r"tol = -1 is outside the allowed range \(0, 1\)"),
    ({"rtol": float("nan")}, r"rtol = nan is outside"),
    ({"atol": 0.0}, r"atol = 0 is outside"),
    ({"mode": 7}, r"mode = 7 is not known; allowed: 0, 1"),
    ({"max_wall_s": 0}, r"max_wall_s = 0 is outside"),
    ({"newton_tol": 1e-9}, r"'newton_tol' is not known"),  # an exact-solver key
])
def test_bad_time_settings(settings, match):
    with pytest.raises(InputError, match=match):
        time_integration.steady_state(SYSTEM, 120.0, None, settings)


@pytest.mark.parametrize("settings, match", [
    ({"tol": -1}, r"'tol' is not known.*valid: "),  # the time solver's key: refused, listed
    ({"rtol": 1e-5}, r"'rtol' is not known"),
    ({"newton_tol": -1e-9}, r"newton_tol = -1e-09 is outside"),
    ({"max_retries": -1}, r"max_retries = -1 is outside"),
])
def test_bad_exact_settings(settings, match):
    with pytest.raises(InputError, match=match):
        exact.steady_state(SYSTEM, 120.0, None, settings)
    with pytest.raises(InputError, match=match):
        exact.periodic_map(SYSTEM, 120.0, SYSTEM.static_state(), 1, settings)
    with pytest.raises(InputError, match=match):
        exact.simulate(SYSTEM, 120.0, None, 0.01, settings=settings)


def test_time_history_settings_are_checked():
    with pytest.raises(InputError, match="'bogus' is not known"):
        time_integration.simulate(SYSTEM, [(120.0, 0.01)], settings={"bogus": 1})
    with pytest.raises(InputError, match="schedule entry"):
        time_integration.simulate(SYSTEM, [(120.0, -1.0)])


def test_numpy_scalars_are_numbers():
    a = time_integration.steady_state(SYSTEM, np.float64(120.0), None,
                                      {"kmax": np.int64(4), "tol": np.float32(1e-5),
                                       "rtol": np.float64(3e-5)})
    b = time_integration.steady_state(SYSTEM, 120.0)
    assert a.ok and np.array_equal(a.x, b.x)
    c = exact.steady_state(SYSTEM, np.int64(120), None,
                           {"kmax": np.int32(4), "newton_tol": np.float64(1e-9)})
    d = exact.steady_state(SYSTEM, 120.0)
    assert c.ok and np.array_equal(c.x, d.x)


@pytest.mark.parametrize("frequency", ["120", None, -5.0, float("inf"), True])
def test_bad_frequency_is_input_error(frequency):
    for method in ("time", "exact"):
        with pytest.raises(InputError, match="frequency_hz"):
            get_solver(method)(SYSTEM).solve(frequency)


def test_bad_x0_is_input_error():
    for method in ("time", "exact"):
        for x0 in ([0.0, 0.0], "rest", [0.0, "a", 0.0, 0.0]):
            with pytest.raises(InputError, match="x0"):
                get_solver(method)(SYSTEM).solve(120.0, x0)
    with pytest.raises(InputError, match="x0"):
        exact.steady_state(SYSTEM, 120.0, [0.0, np.nan, 0.0, 0.0])
    # the time solver integrates a non-finite state and reports it diverged
    ss = time_integration.steady_state(SYSTEM, 120.0, [0.0, np.nan, 0.0, 0.0])
    assert ss.status.name == "DIVERGED" and ss.period_multiple == 0 and len(ss.x0) == 0


def test_unknown_method():
    with pytest.raises(InputError, match="method = .bogus. is not known; allowed: exact, hbm, t"):
        get_solver("bogus")


@pytest.mark.parametrize("H, k, n_time", [(0, 1, None), (True, 1, None), (2.0, 1, None),
                                          ("3", 1, None), (3, 7, None), (3, 1, 5)])
def test_hbm_arguments_refused(H, k, n_time):
    with pytest.raises(InputError, match="must be an integer"):
        check_hbm_arguments(H, k, n_time)
    with pytest.raises(InputError):
        HarmonicBalance(SYSTEM, H, k, n_time)


def test_hbm_numpy_integers_and_solve_settings():
    hb = HarmonicBalance(SYSTEM, np.int64(3), np.int32(1))
    assert hb.H == 3 and hb.k == 1
    Q = np.zeros(hb.n_unknowns)
    for tol, max_iter, match in ((-1.0, 5, "tol = -1 is outside"),
                                 (1e-9, 0, "max_iter = 0 is outside"),
                                 (1e-9, 2.5, "max_iter = 2.5 is not an integer")):
        with pytest.raises(InputError, match=match):
            hb.solve(Q, 100.0, tol=tol, max_iter=max_iter)
    sol = hb.solve(Q, 100.0, tol=np.float64(1e-3), max_iter=np.int64(1))
    assert sol.iterations <= 1


def test_contact_array_laws_match_the_kernels():
    from clampband import contact
    from clampband.model import _law_kernels as CK

    p = JointParameters()
    hp, ca, sa = contact._wedge_constants(p)
    assert contact.ATAN == CK.ATAN and contact.SIGN == CK.SIGN
    zr = np.array([-1e-6, 0.0, 1e-6, 1e-6, 1e-6])
    v = np.array([0.3, -0.2, 1e-7, -3e-6, 0.0])
    for name, mode in contact.REGULARISATIONS.items():
        got = contact.wedge_force(zr, v, p, name)
        want = [CK.wedge_force_kernel(a, b, hp, ca, sa, p.mu, p.eps, mode) for a, b in zip(zr, v)]
        assert np.allclose(got, want, rtol=1e-14, atol=0)
    assert contact.wedge_force_slip(p, 1.0) == pytest.approx(
        CK.wedge_force_slip_kernel(1.0, hp, ca, sa, p.mu), rel=1e-15)


def test_import_and_params_do_not_import_numba():
    code = ("import sys, clampband, clampband.contact\n"
            "from clampband import JointParameters\n"
            "from clampband.contact import wedge_force_slip\n"
            "wedge_force_slip(JointParameters(), 1.0)\n"
            "from clampband.cli import main\n"
            "assert main(['params']) == 0\n"
            "assert 'numba' not in sys.modules, 'numba imported'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_compile_message_once_per_cold_cache(tmp_path, monkeypatch, capsys):
    from clampband.solvers import kernels

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernels, "_pending", set())
    monkeypatch.setattr(kernels.atexit, "register", lambda fn: None)
    assert not kernels.kernels_cached("time")
    assert kernels.announce_compilation("time", "exact")
    assert capsys.readouterr().err.strip() == kernels.MESSAGE
    kernels._write_markers()  # what the exit handler does
    assert kernels.kernels_cached("time") and kernels.kernels_cached("exact")
    assert not kernels.announce_compilation("time")
    assert capsys.readouterr().err == ""
    assert kernels.marker_path("time").parent == tmp_path
    assert not kernels.kernels_cached("hbm")
    assert kernels.announce_compilation("hbm", quiet=True)
    assert capsys.readouterr().err == ""


# --- the solver contract ----------------------------------------------------------------
@pytest.mark.parametrize("method", ["exact", "time", "hbm"])
def test_every_solver_follows_the_contract(method):
    from clampband.solvers.base import REGISTRY, SteadyState, SteadyStateSolver

    cls = get_solver(method)
    assert issubclass(cls, SteadyStateSolver) and REGISTRY[method] is cls
    assert set(cls.DEFAULTS) == set(cls.OPTIONS)
    # an unknown option is refused with the list of valid ones
    with pytest.raises(InputError, match=r"'bogus' is not known .*valid: ") as exc:
        cls(SYSTEM, bogus=1)
    for key in cls.OPTIONS:
        assert key in str(exc.value)
    ss = cls(SYSTEM).solve(120.0)
    assert isinstance(ss, SteadyState) and ss.ok and ss.period_multiple == 1
    assert ss.x.shape[1] == 4 and np.allclose(ss.x[0], ss.x0)
    assert (ss.stable is not None) == cls.computes_stability


def test_solvers_agree_through_the_contract():
    # harmonic balance (arc-tangent law, H = 10) against the exact solver at 100 Hz
    amps = {m: 0.5 * np.ptp(get_solver(m)(SYSTEM).solve(100.0).x[:, 0])
            for m in ("exact", "hbm")}
    assert abs(amps["hbm"] / amps["exact"] - 1.0) < 2e-3


def test_hbm_solver_steps_from_its_last_solution():
    solver = get_solver("hbm")(SYSTEM)
    a = solver.solve(110.0)
    b = solver.solve(112.0, a.x0)
    cold = get_solver("hbm")(SYSTEM).solve(112.0)
    assert b.ok and b.extra["iterations"] < cold.extra["iterations"]
    assert np.allclose(b.x, cold.x, atol=1e-9)


def test_hbm_options_are_checked():
    with pytest.raises(InputError, match="n_time = 8: must be 0"):
        get_solver("hbm")(SYSTEM, harmonics=10, n_time=8)
    with pytest.raises(InputError, match="period_multiple = 9 is outside"):
        get_solver("hbm")(SYSTEM, period_multiple=9)


def test_no_analysis_branches_on_a_solver_name():
    import pathlib
    import re

    src = pathlib.Path(__file__).resolve().parents[1] / "src" / "clampband" / "analysis"
    pat = re.compile(r"method\s*[!=]=\s*[\"'](exact|time)[\"']")
    hits = [f"{p.name}: {ln.strip()}" for p in src.glob("*.py")
            for ln in p.read_text().splitlines() if pat.search(ln)]
    assert not hits, hits


def test_simulate_through_the_contract():
    from clampband.solvers.base import solver_names

    assert solver_names("simulates") == ["exact", "time"]
    with pytest.raises(InputError, match="method = 'hbm' gives no time histories; allowed: "
                                         "exact, time"):
        get_solver("hbm")(SYSTEM).simulate([(100.0, 0.01)])
    for method in ("exact", "time"):
        t, x, f, codes = get_solver(method)(SYSTEM).simulate([(100.0, 0.02), (120.0, 0.01)])
        assert x.shape == (len(t), 4) and np.all(np.isfinite(x))
        assert set(np.unique(f)) == {100.0, 120.0}
        assert (codes is not None) == get_solver(method).resolves_contact_states
