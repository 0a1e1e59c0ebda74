"""Exact solver: the compiled per-point pipeline keeps the behaviour of the Python one.

The reference numbers below were produced by the previous implementation
(per-point orchestration in Python, commit 2e82b28) on a stepped sweep through
both period-doubling regions of the baseline; the compiled pipeline must give
the same period multiples, statuses and periods integrated, and amplitudes to
1e-9 (it reproduces them to ~1e-12). That table is a regression guard, not
evidence: the orbits themselves are checked against an independent method, the
time integration of the smoothed law started on them
(:func:`test_orbits_are_those_of_the_time_integration`).
"""

from __future__ import annotations

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.solvers import _exact_kernels as K
from clampband.solvers import exact as E
from clampband.solvers.base import Status

# (f_hz, k, status, amplitude_m, periods_used) in sweep order (up, then down)
REFERENCE = [
    (100.0, 1, "PERIODIC", 0.0026221116803905793, 12),
    (210.0, 1, "PERIODIC", 0.0005287920958686359, 13),
    (212.0, 1, "PERIODIC", 0.0005141124221568535, 15),
    (213.0, 1, "PERIODIC", 0.0005070317595619092, 15),
    (214.0, 1, "NOT_PERIODIC", 0.0005184071579012752, 228),
    (215.0, 2, "PERIODIC", 0.0010279829466605431, 274),
    (216.0, 2, "PERIODIC", 0.0012605872264994937, 44),
    (250.0, 2, "PERIODIC", 0.0031446497235146035, 23),
    (300.0, 2, "PERIODIC", 0.000503881425441939, 30),
    (301.0, 2, "PERIODIC", 0.00043308251623095804, 20),
    (302.0, 2, "PERIODIC", 0.00032494609963258777, 18),
    (303.0, 1, "PERIODIC", 0.00020144033642411399, 19),
    (400.0, 1, "PERIODIC", 0.00010678586841580029, 13),
    (400.0, 1, "PERIODIC", 0.00010678586841580072, 4),
    (303.0, 1, "PERIODIC", 0.0002014403393996269, 21),
    (302.0, 1, "NOT_PERIODIC", 0.00020779110943939695, 218),
    (301.0, 1, "NOT_PERIODIC", 0.00032524529125228015, 262),
    (300.0, 2, "PERIODIC", 0.0005038814246910482, 22),
    (250.0, 2, "PERIODIC", 0.003144649723514598, 23),
    (216.0, 2, "PERIODIC", 0.0012605872264995403, 104),
    (215.0, 2, "PERIODIC", 0.0010279829466605943, 62),
    (214.0, 2, "PERIODIC", 0.0006573680145999889, 38),
    (213.0, 1, "PERIODIC", 0.0005070317595444434, 19),
    (212.0, 1, "PERIODIC", 0.0005141124220401339, 15),
    (210.0, 1, "PERIODIC", 0.0005287920956875898, 12),
    (100.0, 1, "PERIODIC", 0.0026221116800061563, 13),
]


@pytest.fixture(scope="module")
def baseline():
    return DynamicSystem.from_params(JointParameters())


#: the compiled pipeline alone (the Python flip search after it is tested below)
PIPELINE = {"flip_search": False}


@pytest.fixture(scope="module")
def sweep(baseline):
    x0, out = None, []
    for f, *_ in REFERENCE:
        ss = E.steady_state(baseline, f, x0, PIPELINE)
        out.append(ss)
        x0 = ss.x0
    return out


def test_flip_search_finds_the_orbit_the_other_sweep_direction_finds(baseline, sweep):
    """Just past a period doubling the compiled pipeline gives up (the trajectory leaves
    the unstable period-1 orbit too slowly); the flip search finds the stable period-2
    orbit there, and it is the one the sweep from the other side converged to."""
    by_f = {}
    for ss, (f, *_rest) in zip(sweep, REFERENCE):
        by_f.setdefault(f, []).append(ss)
    checked = 0
    for i, ss in enumerate(sweep):
        if ss.ok:
            continue
        f = ss.frequency_hz
        x0 = sweep[i - 1].x0
        found = E.steady_state(baseline, f, x0)
        assert found.ok and found.period_multiple == 2 and found.stable, f
        assert found.extra["found_by"].startswith("period-doubling")
        assert found.floquet_max_abs < 1.0
        other = [o for o in by_f[f] if o.ok and o.period_multiple == 2]
        assert other, f
        amp = 0.5 * np.ptp(found.x[:, 0])
        assert amp == pytest.approx(0.5 * np.ptp(other[0].x[:, 0]), rel=1e-7), f
        checked += 1
    assert checked == 3  # 214 Hz up, 302 and 301 Hz down


def test_sweep_matches_previous_implementation(sweep):
    for ss, (f, k, status, amp, periods) in zip(sweep, REFERENCE):
        assert ss.frequency_hz == f
        # a failed point has period 0 (it was once saved here with k = 1)
        k = k if status == "PERIODIC" else 0
        assert (ss.period_multiple, ss.status.name, ss.periods_used) == (k, status, periods), f
        assert 0.5 * np.ptp(ss.x[:, 0]) == pytest.approx(amp, rel=1e-9), f
        assert np.all(np.isfinite(ss.x))


def test_orbits_are_those_of_the_time_integration(baseline, sweep):
    # each stable orbit of the sweep, given to the time solver (another integrator, the
    # arc-tangent law with eps = 1e-4 m/s) as its start, is the orbit it settles on:
    # same period multiple, amplitude within 1e-3 (measured: below 5e-4), 3e-3 beside a
    # period doubling (|multiplier| > 0.95: 1.5e-3 at 302 and 214 Hz, where the
    # smoothing moves the bifurcation)
    from clampband.solvers.base import get_solver

    time = get_solver("time")(baseline)
    checked = 0
    for ss in sweep:
        if not (ss.ok and ss.stable):
            continue
        ts = time.solve(ss.frequency_hz, x0=ss.x0)
        assert ts.period_multiple == ss.period_multiple, ss.frequency_hz
        amp = 0.5 * np.ptp(ss.x[:, 0])
        rel = 3e-3 if ss.floquet_max_abs > 0.95 else 1e-3
        assert 0.5 * np.ptp(ts.x[:, 0]) == pytest.approx(amp, rel=rel), ss.frequency_hz
        checked += 1
    assert checked >= 18


def test_failure_messages_and_flags(sweep):
    bad = [ss for ss in sweep if not ss.ok]
    assert bad and all(ss.status is Status.NOT_PERIODIC for ss in bad)
    for ss in bad:
        assert ss.message.startswith("no stable periodic orbit with k <= 4 after ")
        assert "unstable orbit, max |multiplier| = " in ss.message
        assert ss.stable is None and ss.floquet_max_abs is None
        # no period; one period of the trajectory kept as a diagnostic time history
        assert ss.period_multiple == 0 and len(ss.t) == 256
        assert set(ss.extra) == {"state_codes", "steps", "diagnostic_samples"}


def test_samples_equal_closed_form_simulation(baseline, sweep):
    """The samples (recurrence inside segments) agree with ``simulate`` (closed form per sample)."""
    for ss in sweep:
        if not ss.ok:
            continue
        k = ss.period_multiple
        t, x, codes = E.simulate(baseline, ss.frequency_hz, ss.x0, k / ss.frequency_hz)
        n = len(ss.t)
        np.testing.assert_allclose(t[:n], ss.t, rtol=1e-12)
        scale = np.abs(ss.x).max(axis=0)
        assert np.all(np.abs(x[:n] - ss.x) <= 1e-9 * scale), ss.frequency_hz
        assert np.array_equal(codes[:n], ss.extra["state_codes"])


def test_extra_keys_and_multipliers(baseline, sweep):
    ss = next(s for s in sweep if s.ok and s.period_multiple == 2)
    assert set(ss.extra) >= {"multipliers", "switches_per_period", "stick_phases", "grazing",
                             "grazing_events", "grazing_near_misses", "min_transversality",
                             "newton_iterations", "newton_residual", "closure", "stick_zr_min",
                             "state_codes", "k_residuals", "steps"}
    _, M = E.periodic_map(baseline, ss.frequency_hz, ss.x0, 2)
    mu = np.sort_complex(np.linalg.eigvals(M))
    np.testing.assert_allclose(np.sort_complex(np.array(ss.extra["multipliers"])), mu,
                               atol=1e-9)
    assert ss.floquet_max_abs == pytest.approx(np.abs(mu).max(), rel=1e-9)


def test_compiled_newton_matches_numpy_solve():
    rng = np.random.default_rng(3)
    for _ in range(20):
        M = rng.normal(size=(4, 4))
        F = rng.normal(size=4)
        dx = np.empty(4)
        assert K.solve4(M, F, dx)
        np.testing.assert_allclose(dx, np.linalg.solve(M - np.eye(4), F), rtol=1e-10)
    assert not K.solve4(np.eye(4), np.ones(4), np.empty(4))  # M - I singular


def test_settle_periods_must_be_positive(baseline):
    with pytest.raises(ValueError, match="settle_periods"):
        E.steady_state(baseline, 100.0, settings=dict(settle_periods=0))
