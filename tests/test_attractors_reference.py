"""Known-answer cases of the attractor analysis, on the reference oscillators.

The reference numbers were found with :mod:`clampband.attractors.ode_model` itself
(RK4, 256 steps per period, converged to < 1e-7 relative, tests/test_ode_model.py)
and checked here at model level (continuation of the orbit, stepped sweeps) before
the search and the diagram are checked against them:

(a) hardening Duffing ``x'' + 0.2 x' + x + x^3 = cos(2 pi f t)``: three period-1
    responses in (0.26027, 0.35223) Hz (first-order harmonic balance: 0.2603-0.351);
    at 0.3 Hz stable amplitudes 2.00334 and 0.40741 and an unstable one between.
(b) bilinear ``x'' + 0.05 x' + g(x) = cos(2 pi f t)``, ``k1 = 1``, ``k2 = 4``
    (bilinear frequency 0.2122 Hz): a 1/3 subharmonic (amplitude 0.11008 at 0.70 Hz =
    3.3 x 0.2122) coexisting with the period-1 response (0.05684). Its stable part ends
    at a smooth fold at 0.71315 Hz and at a nonsmooth turning point (the number of
    switch crossings changes, no multiplier at +1) at 0.60666 Hz.
(c) unforced damped double well ``x'' + 0.2 x' - x + x^3 = 0``: two equilibria x = +-1,
    exchanged by ``(x, v) -> (-x, -v)``, a symmetry of the map at every phase; over a box
    symmetric about the origin each basin share is exactly 1/2. (With forcing, the
    symmetry ``x(t) -> -x(t + T/2)`` maps phase-0 basins onto phase-T/2 basins, so the
    phase-0 shares are not known exactly: unforced on purpose.)
(d) Duffing ``x'' + 0.05 x' + x + x^3 = 2 cos(2 pi f t)``: the 1/3 subharmonic lies on an
    isolated branch (isola) between folds at 0.51018 and 0.95608 Hz, stable from fold to
    fold on one side, unstable on the other; at 0.7 Hz it coexists with two period-1
    responses (amplitudes 5.099 and 0.109). Subharmonic isolas of the Duffing oscillator:
    e.g. Hayashi, Nonlinear Oscillations in Physical Systems (1964), ch. 6.
"""

import numpy as np
import pytest

from clampband.analysis.branches import default_settings
from clampband.analysis.continuation import continue_branch
from clampband.attractors.model import poincare_points
from clampband.attractors.ode_model import bilinear, duffing

# (a)
DUFFING_A = dict(c=0.2, k=1.0, k3=1.0, F=1.0)
A_FREQ = 0.3
A_AMPLITUDES = (2.003343, 0.407410)
A_FOLDS = (0.260267, 0.352232)
# (b)
BILINEAR_B = dict(c=0.05, k1=1.0, k2=4.0, F=1.0)
B_FREQ = 0.70
B_SUB_AMPLITUDE = 0.110084
B_P1_AMPLITUDE = 0.056838
B_FOLDS = (0.60666, 0.71315)  # lower: nonsmooth turning point, upper: fold
# (c)
DOUBLE_WELL_C = dict(c=0.2, k=-1.0, k3=1.0, F=0.0)
C_FREQ = 0.3  # unforced: only the sampling period of the map
# (d)
DUFFING_D = dict(c=0.05, k=1.0, k3=1.0, F=2.0)
D_FREQ = 0.7
D_FOLDS = (0.51018, 0.95608)


def _orbit(model, f, k, seeds):
    for x in seeds:
        ss = model.steady_state(f, x, k)
        if ss.ok and ss.period_multiple == k:
            return ss
    raise AssertionError(f"no period-{k} orbit from the seeds at {f} Hz")


def _sobol(model, f, n=32, seed=1):
    from scipy.stats import qmc

    c, h = model.box(f)
    return c + h * (2 * qmc.Sobol(2, seed=seed).random(n) - 1)


def _stepped_ends(model, start, k, step):
    """Frequencies between which a stepped sweep along the period-k orbit ``start`` jumps
    off, upward and downward (each sweep starts from the previous orbit's x0)."""
    out = []
    for d in (step, -step):
        ss, f = start, start.frequency_hz
        while True:
            nxt = model.steady_state(f + d, ss.x0, k)
            if not (nxt.ok and nxt.period_multiple == k):
                out.append((min(f, f + d), max(f, f + d)))
                break
            ss, f = nxt, f + d
    return out  # [upper bracket, lower bracket]


# --- model-level checks of the reference numbers ---------------------------------------

def test_reference_a_duffing_three_responses():
    model = duffing(**DUFFING_A)
    found = sorted({round(model.describe(model.steady_state(A_FREQ, x, 1).x)["amplitude"], 5)
                    for x in _sobol(model, A_FREQ, 16)})
    assert np.allclose(sorted(A_AMPLITUDES), found, rtol=1e-5)
    pb = model.continuation_problem(1)
    ss = model.steady_state(0.1, [0.0, 0.0], 1)
    br = continue_branch(pb, ss.x0 / pb.scale, pb.scaled(0.1), (pb.scaled(0.1),
                         pb.scaled(0.5)), default_settings("shooting"))
    folds = sorted(p.value for p in br.special if p.kind == "fold")
    assert np.allclose(folds, A_FOLDS, atol=2e-5)
    unstable = br.value[~br.stable]
    assert len(unstable) and A_FOLDS[0] < unstable.min() and unstable.max() < A_FOLDS[1]


def test_reference_b_bilinear_subharmonic():
    model = bilinear(**BILINEAR_B)
    sub = _orbit(model, B_FREQ, 3, _sobol(model, B_FREQ))
    p1 = _orbit(model, B_FREQ, 1, [[0.05, 0.0]])
    assert model.describe(sub.x)["amplitude"] == pytest.approx(B_SUB_AMPLITUDE, rel=1e-5)
    assert model.describe(p1.x)["amplitude"] == pytest.approx(B_P1_AMPLITUDE, rel=1e-5)
    up, down = _stepped_ends(model, sub, 3, 0.001)
    assert up[0] <= B_FOLDS[1] <= up[1] and down[0] <= B_FOLDS[0] <= down[1]


def test_reference_d_isola_is_bounded_by_two_folds():
    model = duffing(**DUFFING_D)
    sub = _orbit(model, D_FREQ, 3, _sobol(model, D_FREQ))
    up, down = _stepped_ends(model, sub, 3, 0.002)
    # within a step of the fold the slow transient can end the sweep one step early
    assert up[0] <= D_FOLDS[1] <= up[1] + 0.002 and down[0] - 0.002 <= D_FOLDS[0] <= down[1]
    # continuation from the stable orbit: through the upper fold, along the unstable
    # part to the lower fold and back onto the stable part, never leaving the interval
    pb = model.continuation_problem(3)
    br = continue_branch(pb, sub.x0 / pb.scale, pb.scaled(D_FREQ),
                         (pb.scaled(0.2), pb.scaled(3.0)), default_settings("shooting"))
    folds = sorted({round(p.value, 4) for p in br.special if p.kind == "fold"})
    assert np.allclose(folds, D_FOLDS, atol=2e-4)
    assert D_FOLDS[0] - 1e-4 < br.value.min() and br.value.max() < D_FOLDS[1] + 1e-4
    assert (~br.stable).any() and br.stable[-1]


# --- search and diagram ------------------------------------------------------------------

def test_duffing_both_stable_responses_and_shares():
    from clampband.attractors.search import find_attractors

    model = duffing(**DUFFING_A)
    res = find_attractors(model, A_FREQ, samples=32, kmax=2, seed=1)
    amps = [a.amplitude for a in res.attractors]
    assert np.allclose(amps, A_AMPLITUDES, rtol=1e-5)  # sorted largest first
    assert all(a.stable and a.period_multiple == 1 for a in res.attractors)
    assert sum(a.basin_count for a in res.attractors) + res.not_settled == res.samples
    assert sum(a.basin_fraction for a in res.attractors) + \
        res.not_settled / res.samples == pytest.approx(1.0)
    assert all(a.basin_count > 0 for a in res.attractors)


def test_duffing_unstable_response_by_continuation_between_folds():
    from clampband.attractors.diagram import attractor_diagram

    model = duffing(**DUFFING_A)
    d = attractor_diagram(model, [0.24, 0.30, 0.38], samples=16, kmax=1, seed=1)
    folds = [f for f in d.folds_hz if 0.25 < f < 0.36]
    assert np.allclose(sorted(folds), A_FOLDS, atol=1e-4)
    b = next(b for b in d.branches if b.period_multiple == 1 and (~b.stable).any())
    unstable = b.value[~b.stable]
    assert A_FOLDS[0] < unstable.min() and unstable.max() < A_FOLDS[1]
    near = np.abs(b.value - A_FREQ) < 0.02
    amps = b.amplitude[near & ~b.stable]
    assert len(amps) and np.all((amps > A_AMPLITUDES[1]) & (amps < A_AMPLITUDES[0]))


def test_bilinear_subharmonic_search_folds_and_stepped_sweep():
    from clampband.attractors.diagram import attractor_diagram
    from clampband.attractors.search import find_attractors

    model = bilinear(**BILINEAR_B)
    res = find_attractors(model, B_FREQ, samples=32, kmax=3, seed=1)
    by_k = {a.period_multiple: a for a in res.attractors}
    assert set(by_k) == {1, 3}
    assert by_k[3].amplitude == pytest.approx(B_SUB_AMPLITUDE, rel=1e-5)
    assert by_k[1].amplitude == pytest.approx(B_P1_AMPLITUDE, rel=1e-5)
    d = attractor_diagram(model, [0.60, 0.70, 0.72], samples=16, kmax=3, seed=1)
    b3 = [b for b in d.branches if b.period_multiple == 3]
    assert b3
    turns = sorted(p.value for b in b3 for p in b.special if p.kind in ("fold", "corner"))
    up, down = _stepped_ends(model, by_k[3].steady_state, 3, 0.0005)
    assert any(up[0] - 1e-4 <= f <= up[1] + 1e-4 for f in turns)
    assert any(down[0] - 1e-4 <= f <= down[1] + 1e-4 for f in turns)


def test_period3_orbit_from_its_three_phases_is_one_attractor():
    from clampband.attractors.search import find_attractors

    model = bilinear(**BILINEAR_B)
    sub = _orbit(model, B_FREQ, 3, _sobol(model, B_FREQ))
    pts = poincare_points(sub)
    res = find_attractors(model, B_FREQ, kmax=3, initial_states=pts, seed=1)
    k3 = [a for a in res.attractors if a.period_multiple == 3]
    assert len(k3) == 1 and k3[0].basin_count == 3


def test_same_seed_same_result():
    from clampband.attractors.search import find_attractors

    model = bilinear(**BILINEAR_B)
    r1, r2 = (find_attractors(model, B_FREQ, samples=16, kmax=3, seed=7) for _ in range(2))
    assert np.array_equal(r1.labels, r2.labels)
    assert np.array_equal(r1.initial_states, r2.initial_states)
    assert [a.amplitude for a in r1.attractors] == [a.amplitude for a in r2.attractors]
    r3 = find_attractors(model, B_FREQ, samples=16, kmax=3, seed=8)
    assert not np.array_equal(r1.initial_states, r3.initial_states)


def test_symmetric_double_well_share_interval_covers_one_half():
    from clampband.attractors.search import find_attractors

    model = duffing(**DOUBLE_WELL_C)
    centre, _ = model.box(C_FREQ)
    assert np.all(centre == 0.0)  # the box is symmetric under (x, v) -> (-x, -v)
    res = find_attractors(model, C_FREQ, samples=128, kmax=1, seed=1)
    assert sorted(round(a.mean, 9) for a in res.attractors) == [-1.0, 1.0]
    assert res.not_settled == 0
    for a in res.attractors:
        lo, hi = a.basin_ci
        assert lo <= 0.5 <= hi


def test_isola_closes():
    from clampband.attractors.diagram import attractor_diagram

    model = duffing(**DUFFING_D)
    d = attractor_diagram(model, [0.5, 0.7, 1.0], samples=16, kmax=3, seed=1)
    b3 = [b for b in d.branches if b.period_multiple == 3]
    assert len(b3) == 1
    assert b3[0].extra.get("closed"), b3[0].end_reason
    folds = sorted({round(p.value, 4) for p in b3[0].special if p.kind == "fold"})
    assert np.allclose(folds, D_FOLDS, atol=2e-4)


def test_reference_a_folds_by_independent_methods():
    """The recorded Duffing folds, confirmed (1) by stepped sweeps along each stable
    response, which drop off between two steps bracketing a fold, and (2) to first
    order by the one-harmonic balance ((k - m w^2 + 3/4 k3 A^2)^2 + (c w)^2) A^2 = F^2,
    whose turning points in w lie within 1 % (0.1 % and 0.3 % measured)."""
    model = duffing(**DUFFING_A)
    p = DUFFING_A
    big, small = (None, None)
    for x in _sobol(model, A_FREQ, 16):
        ss = model.steady_state(A_FREQ, x, 1)
        a = model.describe(ss.x)["amplitude"]
        if a > 1.0:
            big = ss
        else:
            small = ss
    step = 0.0005
    for ss, d, fold in ((big, step, A_FOLDS[1]), (small, -step, A_FOLDS[0])):
        a0 = model.describe(ss.x)["amplitude"]
        f = ss.frequency_hz
        while True:
            nxt = model.steady_state(f + d, ss.x0, 1)
            a1 = model.describe(nxt.x)["amplitude"]
            if abs(a1 - a0) > 0.3 * max(a0, a1):
                break
            ss, f, a0 = nxt, f + d, a1
        lo, hi = sorted((f, f + d))
        assert lo - step <= fold <= hi + step  # the slow transient near a fold: one step
    # one-harmonic balance: w^2 as a function of A on both sides of the backbone
    m, c, k, k3, F = (p.get(n, 1.0) for n in ("m", "c", "k", "k3", "F"))
    A = np.linspace(0.05, 4.0, 40000)
    w_folds = []
    for sign in (+1, -1):
        w = np.sqrt(np.maximum(k / m, 1e-9)) * np.ones_like(A)
        for _ in range(50):  # w^2 = (k + 3/4 k3 A^2 -+ sqrt((F/A)^2 - (c w)^2)) / m
            disc = (F / A) ** 2 - (c * w) ** 2
            w = np.sqrt(np.maximum((k + 0.75 * k3 * A ** 2 - sign * np.sqrt(
                np.maximum(disc, 0.0))) / m, 1e-12))
        ok = disc > 0
        f = w[ok] / (2 * np.pi)
        turn = np.nonzero(np.diff(np.sign(np.diff(f))))[0]
        w_folds.extend(f[turn + 1])
    hb = sorted(v for v in w_folds if v > 0.01)  # measured: 0.26002 and 0.35108 Hz
    assert len(hb) >= 2
    assert min(abs(v - A_FOLDS[1]) for v in hb) < 0.01 * A_FOLDS[1]
    assert min(abs(v - A_FOLDS[0]) for v in hb) < 0.01 * A_FOLDS[0]


# --- the reference numbers against an independent integrator -----------------------------

def _settled(rhs, f, x0, periods, k):
    """Half peak-to-peak of x over the last ``k`` periods of ``periods``, and the distance
    between the phase-0 states one period and ``k`` periods apart (scipy's DOP853)."""
    from scipy.integrate import solve_ivp

    T = 1.0 / f
    sol = solve_ivp(rhs, (0.0, periods * T), x0, method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    x = sol.sol(np.linspace((periods - k) * T, periods * T, 4000))[0]
    end = sol.sol(periods * T)
    return (0.5 * np.ptp(x), np.linalg.norm(end - sol.sol((periods - 1) * T)),
            np.linalg.norm(end - sol.sol((periods - k) * T)))


def test_reference_numbers_are_those_of_scipy():
    # (a): from rest, the small response; from (-3, 0), the large one (both period 1)
    w = 2.0 * np.pi * A_FREQ
    a = DUFFING_A

    def duffing_a(t, y):
        return [y[1], a["F"] * np.cos(w * t) - a["c"] * y[1] - a["k"] * y[0]
                - a["k3"] * y[0] ** 3]

    for x0, amp in (((0.0, 0.0), A_AMPLITUDES[1]), ((-3.0, 0.0), A_AMPLITUDES[0])):
        got, one, _ = _settled(duffing_a, A_FREQ, x0, 300, 1)
        assert one < 1e-8 and got == pytest.approx(amp, abs=5e-6)  # the table has 6 digits
    # (b): from rest, the 1/3 subharmonic (period 3, not 1)
    b = BILINEAR_B
    wb = 2.0 * np.pi * B_FREQ

    def bilinear_b(t, y):
        k = b["k1"] if y[0] < 0.0 else b["k2"]
        return [y[1], b["F"] * np.cos(wb * t) - b["c"] * y[1] - k * y[0]]

    got, one, three = _settled(bilinear_b, B_FREQ, (0.0, 0.0), 1500, 3)
    assert one > 1e-2 and three < 1e-7
    assert got == pytest.approx(B_SUB_AMPLITUDE, abs=5e-6)
