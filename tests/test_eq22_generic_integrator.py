"""The nonlinear Eq. (22) integrated by a generic integrator, against the solvers.

Eq. (22) is written out here as the paper prints it, with the contact law of
Eq. (15) (``k_p`` and the closed damping for ``z_r <= 0``), the wedge of Eq. (18)
and the arc-tangent friction of Sec. 3.3, and integrated by
:func:`scipy.integrate.solve_ivp` (DOP853), the contact switch located as an
event. This shares no code with the project's integrators: only the coefficients
(``eq22_coefficients``) come from clampband. The time solver's steady state,
started from its own ``x0``, must be reproduced over its period, and must repeat.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.model import paper_system
from clampband.model.paper import eq22_coefficients
from clampband.solvers.base import get_solver

P0 = JointParameters()
E = eq22_coefficients(P0)
Z_H = 1e-3  # m, the paper's base amplitude (Sec. 5.1)


def wedge_f_v(closed: bool, v: float) -> float:
    """Eq. (18): ``(p_s/2) cot(alpha)`` closed, else the sliding wedge with friction
    direction ``(2/pi) arctan(v/eps)`` (N/m)."""
    ca, sa = math.cos(E.alpha_rad), math.sin(E.alpha_rad)
    if closed:
        return E.half_ps * ca / sa
    s = (2.0 / math.pi) * math.atan(v / E.eps)
    return E.half_ps * (ca + s * E.mu * sa) / (sa - s * E.mu * ca)


def eq22(t, y, omega, closed, z_h=Z_H):
    """``dy/dt`` of Eq. (22), ``y = (z, z_r, z', z_r')``, in one contact state, under
    ``z_H = z_h sin(omega t)``."""
    z, zr, v, vr = y
    zh = z_h * math.sin(omega * t)
    kp = E.k_p if closed else 0.0
    cr = E.c_r_closed if closed else E.c_r_open
    a = (E.k_s / 2.0 * zh - E.c * v - E.k_s / 2.0 * z + E.k_s * zr) / E.m
    ar = (-E.k_s * E.r0 / 2.0 * zh - E.lever * wedge_f_v(closed, vr) + E.preload_moment
          - cr * vr + E.k_s * E.r0 / 2.0 * z - (E.k_r + kp + E.k_s * E.r0) * zr) / E.m_r
    return [v, vr, a, ar]


def integrate(x0, t_end, omega, t_eval, z_h=Z_H):
    """Eq. (22) from ``x0`` over ``[0, t_end]``, restarted at each contact switch."""
    t0, y0 = 0.0, np.asarray(x0, float)
    closed = y0[1] <= 0.0
    ts, ys = [], []
    while t0 < t_end:
        def gap(t, y, omega, closed, z_h):
            return y[1]

        gap.terminal = True
        gap.direction = 1.0 if closed else -1.0  # the crossing that leaves this state
        want = t_eval[(t_eval >= t0) & (t_eval <= t_end)]
        sol = solve_ivp(eq22, (t0, t_end), y0, method="DOP853", rtol=1e-11, atol=1e-15,
                        args=(omega, closed, z_h), events=gap, t_eval=want)
        if len(sol.t):
            ts.append(sol.t)
            ys.append(np.asarray(sol.y).T)
        if sol.status != 1:  # reached t_end
            assert sol.status == 0, sol.message
            break
        t0, y0 = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
        y0[1] = 0.0
        closed = not closed
        t_eval = t_eval[t_eval > t0]
    return np.concatenate(ts), np.vstack(ys)


def orbit_error(f, system=None, z_h=Z_H, **settings):
    """Largest difference (per state component, in units of its largest value) between
    the time solver's steady state at ``f`` and Eq. (22) integrated from its ``x0``
    (``system``: default Eq. (22) packed, :class:`DynamicSystem`)."""
    system = DynamicSystem.from_params(P0) if system is None else system
    ss = get_solver("time")(system, excitation=z_h, **settings).solve(f)
    assert ss.ok
    T = ss.period_multiple / f
    t, x = integrate(ss.x0, T, 2.0 * math.pi * f, np.append(ss.t, T), z_h)
    # not trivially close: the payload moves, and the flange opens and closes
    assert 0.5 * np.ptp(x[:, 0]) > 1e-4
    assert x[:, 1].max() > 0.0 > x[:, 1].min()
    scale = np.abs(ss.x).max(axis=0)
    # the orbit sample by sample, and its return to the start (a steady state)
    return np.maximum(np.abs(x[:-1] - ss.x).max(axis=0), np.abs(x[-1] - ss.x0)) / scale


@pytest.mark.parametrize("f", [60.0, 122.0, 300.0])
def test_time_solver_steady_state_is_eq22_as_printed(f):
    err = orbit_error(f)
    # measured 1e-5 .. 1.6e-4 on the displacements and velocities, 3e-3 on the
    # flange's velocity (a fast variable: 52 kHz in contact), at rtol = atol = 3e-5
    assert np.all(err[:3] < 1e-3) and err[3] < 1e-2, err
    # and it converges to the generic integrator's orbit with the solver's tolerance
    # (measured: 4.3 to 4.7 times closer for 10 times tighter)
    tight = orbit_error(f, rtol=3e-6, atol=3e-6)
    assert np.all(tight < err / 3.0), (tight, err)


def test_the_assembled_form_and_the_excitation_too():
    # Eq. (22) as an assembly (MechanicalSystem), and under half the base amplitude
    # (the excitation is the solver's: another amplitude, another orbit)
    err = orbit_error(122.0, system=paper_system(P0))
    assert np.all(err[:3] < 1e-3) and err[3] < 1e-2, err
    err = orbit_error(122.0, z_h=0.5 * Z_H)
    assert np.all(err[:3] < 1e-3) and err[3] < 1e-2, err


def test_a_wrong_equation_is_seen():
    # the same comparison with the shell coupling's sign flipped in the flange row fails
    f = 122.0
    ss = get_solver("time")(DynamicSystem.from_params(P0)).solve(f)
    global E
    good = E
    try:
        E = replace(good, r0=-good.r0)
        t, x = integrate(ss.x0, 1.0 / f, 2.0 * math.pi * f, np.append(ss.t, 1.0 / f))
    finally:
        E = good
    scale = np.abs(ss.x).max(axis=0)
    assert np.abs(x[:-1] / scale - ss.x / scale).max() > 1e-2
