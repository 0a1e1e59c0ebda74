"""The exact solver's general path on the sector model, where its modes are ill-conditioned.

Eight identical sectors rocking under a lateral base motion: the combined states'
eigenvector matrices have condition numbers near 1e6, so the modal sums carry rounding
of some 1e-10 of the state's scale. Two failures came of it, both measured at 0.2 g:

* 49-53 Hz: an element's velocity set to 0 by its switch read -7e-12 m/s after another
  element's switch 6e-14 s later (the modal form's rounding), and the two switched back
  and forth (3000 zero-time switches, "too many contact/friction switches"). A segment
  far shorter than the fastest mode is now stepped by its Taylor series from the state.
* 44 Hz: the period map is noisy at 1e-7 of the scale (a perturbation of 1e-14 moves
  it that much, away from its linearisation), so Newton never met its 1e-9: the orbit
  is now accepted at the map's noise floor, with that noise and an error bound.

The independent check is the time integrator on the arc-tangent law at a small ``eps``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband.analysis.stepping import stepped_sine
from clampband.model.bending import bending_system
from clampband.model.excitation import HarmonicBase
from clampband.parameters import JointParameters
from clampband.solvers.base import Status, get_solver
from clampband.solvers.time_integration import TimeIntegrationSolver

EXACT = get_solver("exact")
P = JointParameters()
G = 9.80665
ACCEL_G = 0.2


def _amplitude(f):
    return ACCEL_G * G / (2.0 * math.pi * f) ** 2


@pytest.fixture(scope="module")
def eight():
    model = bending_system(P, 8, "lateral", 0.0)
    freqs = np.arange(43.0, 53.5, 1.0)
    points = stepped_sine(lambda f: EXACT(model.system, HarmonicBase(_amplitude(f))), freqs)
    return model, dict(zip(freqs, points))


def test_eight_sectors_rock_with_no_failed_point(eight):
    _model, points = eight
    bad = {f: (s.status.value, s.message) for f, s in points.items() if s.status.failed}
    assert not bad
    assert all(s.status is Status.PERIODIC and s.stable for s in points.values())


@pytest.mark.parametrize("f", [44.0, 50.0])
def test_the_rocking_agrees_with_the_time_method(eight, f):
    """Within 0.5 % of the time integrator at eps = 1e-6, started on the exact orbit."""
    _model, points = eight
    ss = points[f]
    ms = bending_system(P.replace(eps=1e-6), 8, "lateral", 0.0).system
    tt = TimeIntegrationSolver(ms, _amplitude(f)).solve(f, ss.x0)
    assert tt.ok and tt.period_multiple == ss.period_multiple
    rock, rock_t = 0.5 * np.ptp(ss.x[:, 1]), 0.5 * np.ptp(tt.x[:, 1])
    assert rock == pytest.approx(rock_t, rel=5e-3)


def test_an_orbit_at_the_noise_floor_says_so(eight):
    """Asked for 1e-12, below the map's noise at 44 Hz, Newton stalls: the orbit is taken
    where the residual is within ten times the measured noise, and it is the one the
    default tolerance finds, to within its error bound."""
    model, points = eight
    ref = points[44.0]
    ss = EXACT(model.system, HarmonicBase(_amplitude(44.0)), newton_tol=1e-12).solve(
        44.0, ref.x0)
    assert ss.status is Status.PERIODIC and ss.stable, ss.message
    e = ss.extra
    assert e["found_by"] == "Newton at the map's noise floor"
    assert 0.0 < e["newton_residual"] <= 10.0 * e["map_noise"] and e["map_noise"] < 1e-6
    assert e["orbit_error_bound"] == pytest.approx(
        e["newton_residual"] / (1.0 - ss.floquet_max_abs))
    rock, rock_ref = 0.5 * np.ptp(ss.x[:, 1]), 0.5 * np.ptp(ref.x[:, 1])
    assert rock == pytest.approx(rock_ref, rel=1e-5)
