"""Responses that are not periodic, named by their evidence (solvers/nonperiodic.py).

Past a Neimark-Sacker bifurcation (a complex pair of Floquet multipliers leaving the
unit circle) the response is quasi-periodic: its Poincaré points circle an invariant
curve at a rotation number that, near the bifurcation, is the critical multiplier's
argument over 2 pi, and its largest Lyapunov exponent is zero. The beam payload on the
clamp band has such a window at 390-415 Hz (its period-1 orbit's pair |m| = 1.001 to
1.027). A periodic orbit that Newton cannot converge on is not renamed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband.analysis.stepping import stepped_sine
from clampband.api import _params
from clampband.dynamics import DynamicSystem
from clampband.model.excitation import HarmonicBase
from clampband.solvers import nonperiodic as NP
from clampband.solvers.base import Status, get_solver
from clampband.structures.coupling import coupled_system
from clampband.structures.files import load_structure

EXACT = get_solver("exact")


@pytest.fixture(scope="module")
def beam_window():
    cm = coupled_system(_params("baseline"), load_structure("spacecraft-beam"), None)
    solver = EXACT(cm.system, HarmonicBase(1e-3))
    freqs = [380.0, 385.0, 390.0, 395.0, 400.0]
    return solver, dict(zip(freqs, stepped_sine(solver, freqs)))


def test_past_a_neimark_sacker_point_the_response_is_quasi_periodic(beam_window):
    solver, ss = beam_window
    assert ss[380.0].ok and ss[385.0].ok
    for f in (390.0, 395.0, 400.0):
        s = ss[f]
        assert s.status is Status.QUASI_PERIODIC, (f, s.status, s.message)
        assert not s.status.failed and not s.ok  # named, not failed, not a steady state
        assert s.period_multiple == 0 and s.stable is None
        assert {"lyapunov_per_s", "rotation_number", "poincare_points"} <= set(s.extra)
        # independent: the unstable period-1 orbit's critical pair is complex, |m| > 1,
        # and its argument over 2 pi is the torus's rotation number near the bifurcation
        ok, _x, mult, _a = solver.shoot(f, s.x0, 1)
        assert ok
        crit = mult[int(np.argmax(np.abs(mult)))]
        assert abs(crit) > 1.0 and abs(crit.imag) > 0.1
        rho = abs(np.angle(crit)) / (2.0 * math.pi)
        assert abs(s.extra["rotation_number"]) == pytest.approx(rho, rel=5e-3), f


def test_quasi_periodic_points_are_not_failed_points(beam_window):
    """A sweep counts them apart: named, and not failed."""
    from clampband import coupled_sweep

    resp = coupled_sweep("baseline", [385.0, 390.0, 395.0], payload="spacecraft-beam",
                         method="exact")
    assert resp.failed_points() == []
    statuses = [s for sw in resp.sweeps for s in sw.status]
    assert statuses == ["periodic", "quasi-periodic", "quasi-periodic"]


def test_cli_names_them_and_exits_0(capsys):
    from clampband.cli import main

    code = main(["frf", "--freqs", "385:395:5", "--payload", "spacecraft-beam", "--method",
                 "exact", "--direction", "up", "--quiet"])
    out, err = capsys.readouterr()
    assert code in (0, None), err
    assert "quasi-periodic" in out and "did not converge" not in err


def test_a_periodic_orbit_newton_cannot_close_is_not_renamed():
    """An impossible Newton tolerance: the orbit is periodic, the failure is numerical,
    and the Poincaré points' recurrence says so (no 'still transient' verdict)."""
    system = DynamicSystem.from_params(_params("baseline"))
    ss = EXACT(system, newton_tol=1e-300, flip_search=False).solve(200.0)
    assert ss.status is Status.NO_CONVERGENCE and ss.status.failed


def test_lyapunov_of_a_linear_map_is_its_spectral_radius():
    """Benettin on a constant Jacobian: log of its dominant eigenvalue's modulus per period."""
    rng = np.random.default_rng(3)
    Q = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    M = Q @ np.diag([0.9, -0.5, 0.3, 0.1]) @ Q.T
    # the first steps' transient (the start vector's other components) biases the mean
    # by O(1/N): 4000 steps
    lam, quarters = NP.lyapunov([M] * 4000, np.ones(4), 0.01)
    assert lam * 0.01 == pytest.approx(math.log(0.9), rel=1e-2)
    assert np.allclose(quarters[1:] * 0.01, math.log(0.9), rtol=1e-6)


# --- chaos: Shaw and Holmes's piecewise-linear oscillator -------------------------------

def _bilinear(beta, zeta):
    """``x'' + 2 zeta x' + x + (beta - 1) x H(-x) = sin(w t)`` (Shaw and Holmes, J. Sound
    Vib. 90, 1983): one DOF whose clamp band element, with no wedge force, is a spring of
    stiffness ``beta - 1`` in contact (``x <= 0``)."""
    from clampband.model.joint import ClampBandJoint
    from clampband.model.structure import LinearStructure
    from clampband.model.system import MechanicalSystem

    j = ClampBandJoint(dof="u", k_p=beta - 1.0, damping_closed=0.0, lever=1.0, half_ps=0.0,
                       alpha_rad=math.radians(15.0), mu=0.0, eps=1e-6, preload_moment=0.0)
    st = LinearStructure(M=[[1.0]], C=[[2.0 * zeta]], K=[[1.0]], base=[1.0], dof_names=("u",))
    return MechanicalSystem(st, (j,), name="bilinear oscillator")


W_CHAOS = 2.7  # rad/s, stiffness ratio 100, zeta = 0.01: inside the chaotic band 2.67-2.79


@pytest.fixture(scope="module")
def chaotic():
    system = _bilinear(100.0, 0.01)
    solver = EXACT(system, HarmonicBase(1.0))
    return system, solver, solver.solve(W_CHAOS / (2.0 * math.pi))


def test_a_chaotic_oscillator_is_named_chaotic(chaotic):
    _system, _solver, ss = chaotic
    assert ss.status is Status.CHAOTIC, (ss.status, ss.message)
    assert not ss.status.failed and not ss.ok and ss.period_multiple == 0
    lam = ss.extra["lyapunov_per_s"]
    assert lam / (W_CHAOS / (2.0 * math.pi)) > NP.CHAOS_PER_PERIOD
    assert ss.extra["lyapunov_spread_per_s"] < lam  # every quarter positive
    assert "chaotic: largest Lyapunov exponent" in ss.message


def test_its_exponent_agrees_with_benettin_on_the_time_integrator(chaotic):
    """Independent: two nearby trajectories of the time integrator (Rosenbrock steps with
    located contact events; no variational equations, no saltation matrices), their
    distance renormalised each period. A chaotic exponent's finite-time estimate spreads
    (blocks of 4000 periods: 3 % here), so both runs are long: 20000 exact periods, 4000
    integrated ones."""
    from clampband.solvers import time_integration as TI
    from clampband.solvers.exact_assembled import _new_stats

    system, solver, ss = chaotic
    f = W_CHAOS / (2.0 * math.pi)
    gp, stats = solver._general, _new_stats()
    x = ss.x0
    scale = gp.scales(np.vstack([x, gp.map(x, 1, f, stats)[0]]), f)
    tangent, logs = NP.Tangent(scale), []
    for _ in range(20000):
        x, M = gp.map(x, 1, f, stats)
        logs.append(tangent.push(M))
    exact, _q = NP.exponent(logs, 1.0 / f)

    plant = TI.Plant(system, 1.0)
    s = TI.check_time_settings(dict(rtol=1e-8, atol=1e-8, scheme="rodas4"))
    d0 = 1e-8
    a = TI.Integrator(plant, f, ss.x0, s)
    b = TI.Integrator(plant, f, ss.x0 + d0 * scale / math.sqrt(2.0), s)
    logs = []
    for _ in range(4000):
        a.run(1)
        b.run(1)
        d = (b.y - a.y) / scale
        n = float(np.linalg.norm(d))
        logs.append(math.log(n / d0))
        b.y, b.t = a.y + (d0 / n) * d * scale, a.t
        b.closed = plant.closed(b.y)
    integrated = float(np.mean(logs)) * f
    assert exact > 0.0 and integrated > 0.0
    assert exact == pytest.approx(integrated, rel=0.10), (exact / f, integrated / f)


def test_the_exponent_of_a_stable_orbit_is_negative_and_its_multiplier_s():
    """On a stable period-1 orbit Benettin's exponent is log |m_max| / T (its Floquet
    multipliers), and negative."""
    from clampband.solvers.exact_assembled import _new_stats

    solver = EXACT(_bilinear(100.0, 0.01), HarmonicBase(1.0))
    f = 2.0 / (2.0 * math.pi)
    ss = solver.solve(f)
    assert ss.ok and ss.period_multiple == 1 and ss.stable
    gp, stats = solver._general, _new_stats()
    x = ss.x0
    scale = gp.scales(np.vstack([x, gp.map(x, 1, f, stats)[0]]), f)
    tangent = NP.Tangent(scale)
    logs = [tangent.push(gp.map(x, 1, f, stats)[1]) for _ in range(400)]
    lam, quarters = NP.exponent(logs, 1.0 / f)
    assert lam < 0.0 and np.all(quarters < 0.0)
    assert lam / f == pytest.approx(math.log(ss.floquet_max_abs), rel=2e-2)


def test_a_sweep_counts_chaotic_points_apart():
    solver = EXACT(_bilinear(100.0, 0.01), HarmonicBase(1.0))
    w = np.array([2.0, 2.7, 2.75])
    statuses = [s.status for s in stepped_sine(solver, w / (2.0 * math.pi))]
    assert statuses == [Status.PERIODIC, Status.CHAOTIC, Status.CHAOTIC]
    assert not any(s.failed for s in statuses)
