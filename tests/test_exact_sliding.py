"""Sliding motion in the exact solver: stick-slip against closed forms, no zero-time loops.

The clamp band element, open, is a Coulomb slider: its force ``-a f_v(s) + F_w`` is a
constant ``F_m`` minus ``F_f sgn(u')`` with ``F_f = a (f_v+ - f_v-) / 2`` (Eq. (18)),
and while ``u' = 0`` it sticks with any force between. On a one-DOF spring-mass with
``u`` kept open, that is the textbook dry-friction oscillator: its free decay (slip
half-cycles of pi/omega, turning points 2 F_f/k closer to the centre each time, stuck
for good inside +-F_f/k) and Den Hartog's (1931) non-stop forced response are closed
forms that the exact solver must reproduce.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband.api import _params
from clampband.dynamics import DynamicSystem
from clampband.model import LinearStructure, MechanicalSystem
from clampband.model.excitation import HarmonicBase
from clampband.model.joint import STICK, ClampBandJoint
from clampband.solvers import _exact_kernels as K
from clampband.solvers.base import get_solver
from clampband.solvers.exact import ExactModel, _new_stats

EXACT = get_solver("exact")
OMEGA = 2.0 * math.pi  # natural frequency of the oscillator (rad/s): 1 Hz
U_C = 1.0  # centre of the motion (m): the element stays open (u > 0) throughout
BAND = 0.01  # F_f / k (m): the stick band's half-width


def _oscillator(band=BAND, base_force=0.0, zeta=0.0):
    """``m u'' + c u' + k u = k U_C - F_f sgn(u') + base_force k z_H`` through a clamp band
    element (``c = 2 zeta sqrt(k m)``)."""
    def joint(fw):
        return ClampBandJoint(dof="u", k_p=1e9, damping_closed=0.0, lever=1e-3, half_ps=1e3,
                              alpha_rad=math.radians(15.0), mu=0.1, eps=1e-6,
                              preload_moment=fw)
    j = joint(0.0)
    fvu, fvd = j.wedge_force(1.0), j.wedge_force(-1.0)
    friction = j.lever * (fvu - fvd) / 2.0
    k = friction / band
    m = k / OMEGA**2
    # F_w puts the slider's mean force at k U_C
    j = joint(k * U_C + j.lever * (fvu + fvd) / 2.0)
    c = 2.0 * zeta * math.sqrt(k * m)
    structure = LinearStructure(M=[[m]], C=[[c]], K=[[k]], base=[base_force * k],
                                dof_names=("u",))
    return MechanicalSystem(structure, (j,), name="dry-friction oscillator"), k


def _free_decay(p0, band=BAND):
    """Turning points (time, position about U_C) of the free decay from ``p0`` at rest."""
    t, p, out = 0.0, p0, [(0.0, p0)]
    while abs(p) > band:
        p = 2.0 * math.copysign(band, p) - p  # half a cycle about the shifted centre
        t += math.pi / OMEGA
        out.append((t, p))
    return out


def test_free_stick_slip_decay_matches_its_closed_form():
    system, _k = _oscillator()
    p0 = 0.0953
    turns = _free_decay(p0)
    assert len(turns) == 6  # five slip half-cycles, then stuck for good
    duration = turns[-1][0] + 1.5
    t, x, _f, codes = EXACT(system, excitation=HarmonicBase(0.0)).simulate(
        [(1.0, duration)], x0=[U_C + p0, 0.0], samples_per_period=4000)
    u, v = x[:, 0] - U_C, x[:, 1]
    for tt, pp in turns:
        i = int(round(tt * 4000))
        assert t[i] == pytest.approx(tt, abs=1e-12)
        assert u[i] == pytest.approx(pp, abs=1e-9)
        assert abs(v[i]) < 1e-7
    # slipping between the turning points, stuck after the last: u constant, code stick
    after = t > turns[-1][0] + 1e-3
    assert np.all(codes[after] == STICK)
    assert np.ptp(u[after]) == 0.0
    assert np.all(codes[(t > 1e-3) & (t < turns[-1][0] - 1e-3)] != STICK)
    # the energy taken by friction is F_f times the distance slid (k u^2 / 2 per turn)
    k_band = sum(abs(a[1] - b[1]) for a, b in zip(turns, turns[1:])) * BAND
    assert 0.5 * (p0**2 - turns[-1][1] ** 2) == pytest.approx(k_band, rel=1e-12)


def _den_hartog_amplitude(P_over_k, band, beta):
    """Den Hartog's non-stop steady amplitude of ``m x'' + k x + F sgn(x') = P cos(w t)``.

    ``X = (P/k) sqrt(V0^2 - (r U0)^2)``, ``V0 = 1/(1 - beta^2)``,
    ``U0 = sin(pi/beta) / (beta (1 + cos(pi/beta)))``, ``r = F/P``, ``beta = w/w_n``
    (J. P. Den Hartog, Trans. ASME 53, 1931, undamped case).
    """
    r = band / P_over_k
    V0 = 1.0 / (1.0 - beta**2)
    U0 = math.sin(math.pi / beta) / (beta * (1.0 + math.cos(math.pi / beta)))
    return P_over_k * math.sqrt(V0**2 - (r * U0) ** 2)


def _non_stop_amplitude(P_over_k, band, beta, zeta):
    """The amplitude of the symmetric non-stop orbit, in closed form.

    The oscillator is ``x'' + 2 zeta wn x' + wn^2 x = wn^2 (Z cos(w t + phi) - band
    sgn(x'))``; one slip half-period runs from the turning point ``(-X, 0)`` at t = 0 to
    ``(X, 0)`` at T/2.

    On it ``x = e^{-zeta wn t} (A cos wd t + B sin wd t) + Re(G (c - i s) e^{i w t}) - band``
    with ``c + i s = Z e^{i phi}`` (here with the sign making ``Z cos(w t + phi)``) and
    ``G = wn^2 / (wn^2 - w^2 + 2 i zeta wn w)``: four linear conditions on
    ``(A, B, X, c, s)`` and ``c^2 + s^2 = Z^2``.
    """
    wn = OMEGA
    w = beta * wn
    wd = wn * math.sqrt(1.0 - zeta**2)
    G = wn**2 / (wn**2 - w**2 + 2j * zeta * wn * w)
    h = math.pi / w  # half a period

    def rows(t):
        e = math.exp(-zeta * wn * t)
        ch, sh = math.cos(wd * t), math.sin(wd * t)
        # x and x' per unknown (A, B, c, s); Z cos(wt + phi) = Re((c + i s) e^{i w t})
        ew = np.exp(1j * w * t)
        xc, xs_ = (G * ew).real, (1j * G * ew).real
        vc, vs = (1j * w * G * ew).real, (-w * G * ew).real
        x = [e * ch, e * sh, xc, xs_]
        v = [e * (-zeta * wn * ch - wd * sh), e * (-zeta * wn * sh + wd * ch), vc, vs]
        return x, v

    x0, v0 = rows(0.0)
    xh, vh = rows(h)
    # unknowns (A, B, X, c, s): x(0) = -X, x'(0) = 0, x(h) = X, x'(h) = 0 (each with -band)
    E = np.array([[x0[0], x0[1], 1.0, x0[2], x0[3]],
                  [v0[0], v0[1], 0.0, v0[2], v0[3]],
                  [xh[0], xh[1], -1.0, xh[2], xh[3]],
                  [vh[0], vh[1], 0.0, vh[2], vh[3]]])
    rhs = np.array([band, 0.0, band, 0.0])
    up = np.linalg.lstsq(E, rhs, rcond=None)[0]
    nv = np.linalg.svd(E)[2][-1]
    # (c + l nc)^2 + (s + l ns)^2 = Z^2
    a = nv[3] ** 2 + nv[4] ** 2
    b = 2.0 * (up[3] * nv[3] + up[4] * nv[4])
    cc = up[3] ** 2 + up[4] ** 2 - P_over_k**2
    # of the two orbits, the one that slips upward over the whole half-period (x' > 0)
    for lam in np.roots([a, b, cc]).real:
        u = up + lam * nv
        inside = np.linspace(0.0, h, 401)[1:-1]
        v = [np.dot(rows(t)[1], [u[0], u[1], u[3], u[4]]) for t in inside]
        if u[2] > 0.0 and min(v) > 0.0:
            return float(u[2])
    raise AssertionError("no non-stop orbit at these parameters")


def test_the_non_stop_closed_form_is_den_hartogs_without_damping():
    for beta, r in [(0.8, 0.3), (1.4, 0.4), (2.5, 0.3)]:
        Z = BAND / r
        assert _non_stop_amplitude(Z, BAND, beta, 0.0) == pytest.approx(
            _den_hartog_amplitude(Z, BAND, beta), rel=1e-9)


@pytest.mark.parametrize("beta, r", [(0.8, 0.3), (1.4, 0.4), (2.5, 0.3)])
def test_forced_dry_friction_oscillator_matches_its_closed_form(beta, r):
    """Non-stop motion (two stops per period, none lasting) at three frequency ratios."""
    zeta = 0.02
    system, _k = _oscillator(BAND, base_force=1.0, zeta=zeta)
    Z = BAND / r  # P/k = Z_H: the base acts through the spring
    f = beta * OMEGA / (2.0 * math.pi)
    X = _non_stop_amplitude(Z, BAND, beta, zeta)
    ss = EXACT(system, excitation=HarmonicBase(Z), samples_per_period=20000).solve(
        f, x0=[U_C, X * 2.0 * math.pi * f])
    assert ss.ok, ss.message
    assert ss.period_multiple == 1 and ss.stable
    amp = 0.5 * float(np.ptp(ss.x[:, 0]))
    assert amp == pytest.approx(X, rel=1e-7)  # the samples miss the turning point by < dt
    # non-stop: no sample in stick, two reversals per period
    assert not np.any(np.asarray(ss.extra["state_codes"]) == STICK)
    assert ss.extra["switches_per_period"] == pytest.approx(2.0)


def _switch_walk(system, f, x, periods):
    """(time, old state, new state) of each switch over ``periods`` from ``x`` at phase 0."""
    model = ExactModel.of(system)
    fd = model.freq(f)
    st = model.classify(x, 0.0, fd[0])
    x = np.array(x, float)
    stats = _new_stats()
    phi = np.eye(4)
    ts, xs, codes = np.empty(0), np.empty((0, 4)), np.empty(0, np.int64)
    t, out = 0.0, []
    for _ in range(20000):
        # at most one switch per call (max_switches = 0): each call ends at a switch
        st2, _j, err, t2 = K.advance(model.D, fd, st, x, t, periods / f, False, phi, ts, 0,
                                     0.0, xs, codes, stats, 0, 1e-13, 1e-9, 10**8)
        if err == K.OK:
            return out
        out.append((t2, st, st2))
        st, t = st2, t2
    raise AssertionError("more than 20000 switches")


def test_stick_exit_makes_no_zero_time_loop():
    """paper-calibrated at 25 Hz after 24 Hz: the stick's end once looped S -> U -> S at one
    instant (the slip's z_r'' of rounding size read as a return), 2000 switches and out."""
    params = _params("paper-calibrated")
    system = DynamicSystem.from_params(params)
    solver = EXACT(system)
    x = None
    for f in (20.0, 21.0, 22.0, 23.0, 24.0):
        ss = solver.solve(f, x)
        assert ss.ok
        x = ss.x0
    walk = _switch_walk(system, 25.0, x, 3)
    assert walk  # it opens, sticks and closes
    same_instant = [(a, b) for a, b in zip(walk, walk[1:]) if b[0] - a[0] < 1e-12
                    and a[1] == b[2]]
    assert not same_instant
    ss = solver.solve(25.0, x)
    assert ss.ok, ss.message


def test_25_hz_in_a_sweep_agrees_with_the_time_method():
    """Within a stepped sine (where the 25 Hz point once failed), against the smoothed law
    at eps = 1e-6."""
    from clampband import sweep

    params = _params("paper-calibrated")
    freqs = np.arange(20.0, 31.0, 1.0)
    ex = sweep(params, freqs, direction="up", method="exact", parallel=False).to_xarray()
    tm = sweep(params.replace(eps=1e-6), freqs, direction="up", method="time",
               parallel=False).to_xarray()
    assert int(ex.attrs["failed_points"]) == 0
    a, b = ex["amplitude"].values[0], tm["amplitude"].values[0]
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b))


# --- points beside bifurcations --------------------------------------------------------

@pytest.fixture(scope="module")
def r3_window():
    """The 1/2 subharmonic window of R3 = 0.590 m (a subcritical doubling near 209.7 Hz,
    a supercritical one near 299.6 Hz) swept both ways on three grids."""
    from clampband import sweep

    params = _params("baseline").replace(R3=0.590)
    return {h: sweep(params, np.arange(195.0, 310.0 + 1e-9, h), method="exact",
                     parallel=False) for h in (1.0, 0.5, 0.1)}


@pytest.mark.parametrize("h", [1.0, 0.5, 0.1])
def test_a_period_2_window_has_no_failed_point_and_both_ends_located(r3_window, h):
    r = r3_window[h]
    assert not r.failed_points()
    pds = r.bifurcations["period_doublings_hz"]
    folds = r.bifurcations["folds_hz"]
    # both ends, the same on every grid (located to 0.01 Hz by shooting), each once
    ref = r3_window[0.1].bifurcations["period_doublings_hz"]
    assert len(pds) == 2 and np.allclose(pds, ref, atol=0.05), (h, pds, ref)
    assert len(folds) == 1 and folds[0] < pds[0], folds  # below the subcritical doubling
    # independently, the stepped sine changes period there: going up where the period-1
    # branch flips (both doublings), going down where the period-2 branch folds (the
    # lower end's hysteresis) and where it is born at the upper doubling
    f = r.frequency_hz

    def changes(direction):
        k = r.ascending(direction, "period_multiple")
        return 0.5 * (f[1:] + f[:-1])[np.diff(k) != 0]

    def near(p, c):
        return np.min(np.abs(c - p)) <= h / 2 + 0.02  # a step, and the 0.01 Hz location

    assert all(near(p, changes("up")) for p in pds), (changes("up"), pds)
    assert near(folds[0], changes("down")) and near(pds[1], changes("down")), \
        (changes("down"), folds, pds)


def test_shoot_refuses_a_shorter_orbit_run_twice():
    """Past the doubling that closes the window, Newton on the 2T map falls onto the
    period-1 orbit: that is not a period-2 orbit (the locator's branch ends there)."""
    params = _params("baseline").replace(R3=0.590)
    solver = EXACT(DynamicSystem.from_params(params))
    ss = solver.solve(305.0)
    assert ss.ok and ss.period_multiple == 1
    ok1, x1, _m, _a = solver.shoot(305.0, ss.x0, 1)
    ok2, _x2, _m2, _a2 = solver.shoot(305.0, ss.x0, 2)
    assert ok1 and not ok2


def test_wedge_study_cases_are_complete_beside_doublings():
    """alpha = 10 and 11 deg once left 2 and 12 points beside the doubling near 218 Hz
    unconverged (the stable period-2 orbit lay 0.6 of the state's scale from the
    unstable period-1 one, ~600 periods of slow escape away)."""
    from clampband import wedge_study

    ds = wedge_study("baseline", [10.0, 11.0], method="exact").dataset
    assert list(ds["status"].values) == ["ok", "ok"]
    assert float(ds["n_failed_points"].sum()) == 0.0
