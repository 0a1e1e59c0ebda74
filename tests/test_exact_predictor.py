"""The stepped sine's predictor and the compiled stepping loop of the exact solver.

A stepped sine starts each point from the previous one's orbit. Newton on that orbit's
period starts from it (extrapolated through the point before), and a stable orbit it
reaches is the point; anything else goes the settled way (``ExactSolver.solve_after``).
The references here are the settled path alone (``solve`` from the carried state), a
long time history of the exact solver, and the Python stepping loop against the
compiled one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband import presets
from clampband.analysis import stepping
from clampband.dynamics import DynamicSystem
from clampband.sine.spec import G0_M_S2
from clampband.sine.stepped import payload_line
from clampband.solvers.base import Status, carried_state, get_solver

EXACT = get_solver("exact")


def _settled_only(solver, freqs):
    """The stepped sine without the predictor: each point by ``solve`` from the carried
    state (the path every point took before the predictor)."""
    out, x = [], None
    for f in freqs:
        ss = solver.solve(float(f), x)
        out.append(ss)
        x = carried_state(ss)
    return out


def _amplitude(ss):
    return 0.5 * float(np.ptp(ss.x[:, 0])) if ss.ok else math.nan


@pytest.mark.parametrize("direction", ["up", "down"])
def test_the_predictor_lands_on_the_settled_orbits(direction):
    # baseline 20-600 Hz every 2 Hz: period 1, the period-2 window and its doublings
    system = DynamicSystem.from_params(presets.get("baseline"))
    freqs = np.arange(20.0, 600.1, 2.0)
    freqs = freqs if direction == "up" else freqs[::-1]
    solver = EXACT(system)
    new = list(stepping.stepped_sine(solver, freqs))
    old = _settled_only(solver, freqs)
    assert [s.period_multiple for s in new] == [s.period_multiple for s in old]
    a_new = np.array([_amplitude(s) for s in new])
    a_old = np.array([_amplitude(s) for s in old])
    # both are Newton-converged orbits (newton_tol 1e-9 of the state's scale)
    assert np.nanmax(np.abs(a_new - a_old) / a_old) < 1e-7
    # and the predictor saves most of the settling (measured: 3 periods a point
    # against 9 on the identification's sweeps)
    assert sum(s.periods_used for s in new) < 0.6 * sum(s.periods_used for s in old)


def test_a_point_the_settled_path_misses_converges_from_the_predictor():
    # paper-calibrated, down every 0.5 Hz: at 35.5 Hz the settled path's Newton stalls
    # at 4.3e-9 against a tolerance of 1e-9 ("no convergence"); from the 36 Hz orbit
    # it converges, stable, between its neighbours
    system = DynamicSystem.from_params(presets.get("paper-calibrated"))
    freqs = np.arange(37.0, 33.9, -0.5)
    solver = EXACT(system)
    new = list(stepping.stepped_sine(solver, freqs))
    assert all(s.ok and s.period_multiple == 1 for s in new)
    a = [_amplitude(s) for s in new]
    i = int(np.argmin(np.abs(freqs - 35.5)))
    assert min(a[i - 1], a[i + 1]) < a[i] < max(a[i - 1], a[i + 1])
    assert new[i].floquet_max_abs < 1.0


def test_the_compiled_loop_gives_the_python_loop_s_points():
    # 4 g at constant acceleration (an amplitude per frequency), both directions
    system = DynamicSystem.from_params(presets.get("baseline"))
    freqs = np.linspace(80.0, 220.0, 60)
    for order in (freqs, freqs[::-1]):
        w = 2.0 * np.pi * order
        amps = 4.0 * G0_M_S2 / w**2
        solver = stepping.amplitude_solver(EXACT, system, order, amps)
        ref = list(stepping.stepped_sine(solver, order))
        lines, ks = EXACT(system, float(amps[0])).payload_lines(order, amps)
        assert list(ks) == [s.period_multiple for s in ref]
        want = np.array([payload_line(s, wi) for s, wi in zip(ref, w)])
        assert np.max(np.abs(lines - want) / np.abs(want)) < 1e-12


def test_the_compiled_loop_hands_points_that_are_not_periodic_on():
    # kmax = 1 in the R3 = 0.590 period-2 window: the window's points have no stable
    # period-1 orbit and are not periodic (the loop gives them to solve_after); the
    # stepping goes on past them exactly as the Python loop does
    system = DynamicSystem.from_params(presets.get("baseline").replace(R3=0.590))
    freqs = np.arange(200.0, 312.1, 4.0)
    opts = dict(kmax=1, classify=False)
    ref = list(stepping.stepped_sine(EXACT(system, **opts), freqs))
    statuses = {s.status for s in ref}
    assert Status.PERIODIC in statuses and len(statuses) > 1  # both kinds present
    lines, ks = EXACT(system, **opts).payload_lines(freqs, np.full(freqs.size, 1e-3))
    assert list(ks) == [s.period_multiple for s in ref]
    ok = ks > 0
    assert np.all(np.isnan(lines[~ok]))
    want = np.array([payload_line(s, 2 * np.pi * f) for s, f in zip(ref, freqs)])[ok]
    assert np.max(np.abs(lines[ok] - want) / np.abs(want)) < 1e-12


def test_a_solver_at_another_amplitude_shares_its_set_up():
    system = DynamicSystem.from_params(presets.get("baseline"))
    first = EXACT(system, 1e-3)
    other = first.at_excitation(5e-4)
    assert other._model.D.LAM is first._model.D.LAM  # the modal data, not rebuilt
    a = other.solve(150.0)
    b = EXACT(system, 5e-4).solve(150.0)
    assert a.period_multiple == b.period_multiple
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-15)


def test_the_stepped_sine_stays_on_the_branch_the_trajectory_stays_on():
    # the beam payload, up every 2 Hz from 120 Hz: period 2 from 134 Hz. At 142 Hz the
    # settled path's period guess took a coexisting period-1 orbit after 199 periods;
    # the exact time history from the 140 Hz orbit, 800 periods at 142 Hz, ends on the
    # period-2 orbit the predictor reaches (its end state 4.6e-7 of the scale from it)
    from clampband.structures.coupling import coupled_system

    cm = coupled_system(presets.get("baseline"), "spacecraft-beam", None)
    solver = EXACT(cm.system, 1e-3)
    freqs = np.arange(120.0, 142.1, 2.0)
    pts = list(stepping.stepped_sine(solver, freqs))
    assert pts[-2].period_multiple == 2 and pts[-1].period_multiple == 2
    _t, x, _f, _c = solver.simulate([(142.0, 800 / 142.0)], pts[-2].x0, samples_per_period=2)
    starts = x[::2]
    scale = np.abs(starts[-50:]).max(axis=0)
    end = starts[-1]
    assert np.max(np.abs(end - starts[-2]) / scale) > 0.1  # not period 1
    assert np.max(np.abs(end - starts[-3]) / scale) < 1e-6  # period 2
    orbit = pts[-1].x0
    assert min(np.max(np.abs(end - orbit) / scale),
               np.max(np.abs(starts[-2] - orbit) / scale)) < 1e-5


def test_the_compiled_loop_takes_eq22_only():
    from clampband.errors import InputError
    from clampband.structures.coupling import coupled_system

    cm = coupled_system(presets.get("baseline"), "two-mass", None)
    with pytest.raises(InputError, match="payload_lines takes Eq. \\(22\\)"):
        EXACT(cm.system, 1e-3).payload_lines([100.0, 101.0], 1e-3)
