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
