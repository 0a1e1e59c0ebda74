"""The time solver's Rosenbrock schemes (setting ``scheme``): ode23s and RODAS4.

RODAS4's order on a smooth linear problem against its closed form (fixed steps,
the error ratio when the step is halved), its agreement with ode23s on Eq. (22)'s
steady states and on the sector model's rocking, and bad input of the setting.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from clampband import JointParameters
from clampband.analysis.bending import G0
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model.bending import bending_system
from clampband.model.excitation import harmonic
from clampband.solvers import time_integration as TI
from clampband.solvers.time_integration import TimeIntegrationSolver, steady_state

P = JointParameters()
N_JP = TI.N_JP


def _linear_kernel():
    """A 2-DOF linear oscillator (1.1 and 2.9 Hz) in the kernel layout, its one joint element
    without effect, driven through all three base inputs (z_H, dz_H/dt, d2z_H/dt2)."""
    S = TI.kernel_system(DynamicSystem.from_params(P)).copy()
    n, m, oK, oC, ob, ov, of, oj, od, op = TI._offsets(S)
    assert (n, m) == (2, 1)
    w1, w2 = 2 * math.pi * 1.1, 2 * math.pi * 2.9
    S[oK:oK + 4] = [w1 * w1 + 3.0, -3.0, -4.0, w2 * w2 + 4.0]
    S[oC:oC + 4] = [0.3, -0.1, -0.1, 0.5]
    S[ob:ob + 2] = [w1 * w1, 0.0]
    S[ov:ov + 2] = [0.2, 0.1]
    S[of:of + 2] = [0.5, -1.0]
    S[oj:oj + 2] = 0.0  # the element's force does not enter
    oa = op + m * N_JP
    S[oa] = 1.0  # the base acceleration enters
    S[oa + 1:oa + 3] = [0.0, -0.7]
    return S


def _closed_form(S, E, y0, t):
    """``y' = J y + g(t)`` exactly (matrix exponential of the system with the excitation's
    sine, cosine and 1 as states)."""
    N = y0.size
    J0 = np.empty((N, N))
    TI._base_jacobian(S, J0)
    w = E[2]
    out = np.empty(N)
    g = []
    for tt in (0.0, 0.25 * 2 * math.pi / w, 0.5 * 2 * math.pi / w):
        TI.state_derivative(tt, np.zeros(N), S, np.ones(1, np.bool_), 0, E, np.empty(1), out)
        g.append(out.copy())
    g0, gc = 0.5 * (g[0] + g[2]), 0.5 * (g[0] - g[2])
    gs = g[1] - g0
    A = np.zeros((N + 3, N + 3))
    A[:N, :N] = J0
    A[:N, N], A[:N, N + 1], A[:N, N + 2] = gs, gc, g0
    A[N, N + 1], A[N + 1, N] = w, -w  # (sin, cos)' = (w cos, -w sin)
    z0 = np.concatenate([y0, [0.0, 1.0, 1.0]])
    return (expm(A * t) @ z0)[:N]


def _fixed_steps(S, E, y0, t_end, steps, scheme):
    N = y0.size
    n = N // 2
    y = y0.copy()
    J0 = np.empty((N, N))
    TI._base_jacobian(S, J0)
    J = J0.copy()
    closed = np.ones(1, np.bool_)
    a = {k: np.empty(N) for k in ("F0", "k1", "k2", "k3", "ynew", "F1", "F2", "Tv", "tmp")}
    W, piv, x2 = np.empty((n, n)), np.empty(n, np.int64), np.empty(n)
    U, L, force = np.empty((6, N)), TI.sparse_index(S), np.empty(1)
    h = t_end / steps
    for k in range(steps):
        t = k * h
        TI.state_derivative(t, y, S, closed, 0, E, force, a["F0"])
        TI._step(scheme, t, y, h, a["F0"], J, S, closed, 0, E, a["k1"], a["k2"], a["k3"],
                 a["ynew"], a["F1"], a["F2"], W, piv, a["Tv"], a["tmp"], force, x2, L, U)
        y = a["ynew"].copy()
    return y


@pytest.mark.parametrize("scheme, order", [(1, 4), (0, 2)])
def test_order_of_convergence_on_a_linear_problem(scheme, order):
    """Halving the step divides the error at t = 1 s by 2^order (RODAS4: 4, ode23s: 2)."""
    S = _linear_kernel()
    E = TI.harmonic_excitation(1.0, 1.7, 0.3)
    y0 = np.array([0.2, -0.1, 0.0, 0.5])
    exact = _closed_form(S, E, y0, 1.0)
    err = [np.max(np.abs(_fixed_steps(S, E, y0, 1.0, k, scheme) - exact)) for k in (80, 160, 320)]
    ratios = [err[0] / err[1], err[1] / err[2]]
    assert all(0.75 * 2**order < r < 1.3 * 2**order for r in ratios), (err, ratios)
    if scheme == 1:
        assert err[2] < 1e-5 * np.max(np.abs(exact))


def test_error_estimate_of_rodas4_is_of_third_order():
    """The embedded estimate (``u_6``) of one step falls as ``h^4``."""
    S = _linear_kernel()
    E = TI.harmonic_excitation(1.0, 1.7, 0.3)
    y0 = np.array([0.2, -0.1, 0.0, 0.5])
    N = y0.size
    est = []
    for h in (0.02, 0.01):
        J0 = np.empty((N, N))
        TI._base_jacobian(S, J0)
        F0 = np.empty(N)
        TI.state_derivative(0.0, y0, S, np.ones(1, np.bool_), 0, E, np.empty(1), F0)
        err = np.empty(N)
        TI._rodas_step(0.0, y0, h, F0, J0.copy(), S, np.ones(1, np.bool_), 0, E,
                       np.empty((6, N)), np.empty(N), np.empty(N), np.empty(N),
                       np.empty((2, 2)), np.empty(2, np.int64), np.empty(N), np.empty(N),
                       np.empty(1), np.empty(2), TI.sparse_index(S), err)
        est.append(np.max(np.abs(err)))
    assert 10.0 < est[0] / est[1] < 24.0


@pytest.mark.parametrize("f", [60.0, 171.0, 300.0])
def test_rodas4_agrees_with_ode23s_on_eq22_steady_states(f):
    """Eq. (22) (gapping at 171 and 300 Hz): the same period and amplitudes within 1e-3, the
    tolerance of the time solver's step-size convergence test."""
    system = DynamicSystem.from_params(P)
    a = steady_state(system, f)
    b = steady_state(system, f, settings={"scheme": "rodas4"})
    assert a.ok and b.ok and a.period_multiple == b.period_multiple
    for j in (0, 1):
        assert 0.5 * np.ptp(b.x[:, j]) == pytest.approx(0.5 * np.ptp(a.x[:, j]), rel=1e-3)


def test_rodas4_rocking_of_the_sector_model_is_the_fine_ode23s_one():
    """16 sectors, 45 Hz, 0.5 g (gapping on one side): RODAS4 at the default tolerances is
    within 1e-4 of ode23s at tolerances 300x tighter, and takes fewer steps than ode23s."""
    f = 45.0
    bm = bending_system(P, 16, "lateral")
    Z = 0.5 * G0 / (2 * math.pi * f) ** 2
    rock = {}
    steps = {}
    for key, opts in (("rodas4", {"scheme": "rodas4"}), ("ode23s", {}),
                      ("fine", {"rtol": 1e-7, "atol": 1e-7})):
        sol = TimeIntegrationSolver(bm.system, harmonic(Z), extrapolate=True, **opts)
        ss = sol.solve(f)
        assert ss.ok and ss.period_multiple == 1
        rock[key] = 0.5 * np.ptp(ss.x[:, bm.system.dof_names.index("phi")])
        steps[key] = ss.extra["steps"]
    assert rock["rodas4"] == pytest.approx(rock["fine"], rel=1e-4)
    assert steps["rodas4"] < 0.5 * steps["ode23s"]


@pytest.mark.parametrize("bad", ["rk4", "RODAS4", 1, None, True])
def test_bad_scheme_is_one_line_naming_the_setting_and_the_allowed_values(bad):
    for call in (lambda: TI.check_time_settings({"scheme": bad}),
                 lambda: TimeIntegrationSolver(DynamicSystem.from_params(P), scheme=bad),
                 lambda: TimeIntegrationSolver.check_options({"scheme": bad})):
        with pytest.raises(InputError) as exc:
            call()
        msg = str(exc.value)
        assert "\n" not in msg
        assert "scheme" in msg and repr(bad) in msg and "ode23s, rodas4" in msg


def test_scheme_setting_is_known_and_defaults_to_ode23s():
    assert TI.DEFAULTS["scheme"] == "ode23s"
    assert TI.check_time_settings(None)["scheme"] == "ode23s"
    assert TimeIntegrationSolver.check_options({"scheme": "rodas4"})["scheme"] == "rodas4"
    assert TimeIntegrationSolver(DynamicSystem.from_params(P)).options["scheme"] == "ode23s"


@pytest.mark.parametrize("scheme", ["ode23s", "rodas4"])
def test_extrapolating_steady_state_is_the_last_period_tested(scheme, monkeypatch):
    """With ``extrapolate`` the samples are those of the last period the return map passed
    on: no period is integrated after it (one period a point fewer), and they start at
    ``x0`` and end where the integration did."""
    f = 45.0
    bm = bending_system(P, 16, "lateral")
    Z = 0.5 * G0 / (2 * math.pi * f) ** 2
    events = []
    run, test = TI.Integrator.run, TI._return_map_period

    def counted_run(self, n_periods, *args, **kwargs):
        out = run(self, n_periods, *args, **kwargs)
        events.append(("run", n_periods, self.y.copy()))
        return out

    def counted_test(*args):
        k = test(*args)
        events.append(("test", k, None))
        return k

    monkeypatch.setattr(TI.Integrator, "run", counted_run)
    monkeypatch.setattr(TI, "_return_map_period", counted_test)
    ss = TimeIntegrationSolver(bm.system, harmonic(Z), extrapolate=True, scheme=scheme).solve(f)
    assert ss.ok and ss.period_multiple == 1
    assert events[-1][:2] == ("test", 1)  # the last thing done: the return map passed
    assert np.array_equal(ss.x[0], ss.x0)
    end = [e for e in events if e[0] == "run"][-1][2]
    np.testing.assert_allclose(end, ss.x0, rtol=0, atol=1e-4 * np.abs(ss.x0).max())
    assert sum(e[1] for e in events if e[0] == "run") == ss.periods_used
