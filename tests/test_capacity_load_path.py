"""The capacity envelope follows the load path: F first, then M in increments.

A sector whose line load turns back on the way continues on Eq. (23) from its state at
the turn. Checked against an independent stepping that carries each sector's Z_R
through Eq. (23)'s one-step equilibrium directly (no laws, no turn detection), and
against the monotone assumption it replaces.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from clampband.capacity import SectorRing, capacity_envelope
from clampband.parameters import JointParameters
from clampband.static import equilibrium

P = JointParameters()


def _stepped_ultimate(ring: SectorRing, F: float, beta_end: float, steps: int) -> float:
    """The moment at which the most loaded sector reaches slip-out, by plain stepping."""
    st = ring.statics
    j, circ, k_s = st.joint, st.circumference, st.coefficients.k_s
    p_F = F / circ
    Z = np.full(ring.sectors, st.Z_R(p_F, st.Z0))
    ult = st.levels.ultimate

    def load(w, Z_prev):  # w = 2 p / k_s + Z_R(p) from the state Z_prev, solved for p
        def g(p):
            return 2.0 * p / k_s + equilibrium(j, p * circ, Z_prev)[0] - w
        return brentq(g, -50 * ult, 50 * ult, xtol=1e-9, rtol=1e-13)

    def loads(z, beta):
        return np.array([load(z + ring.R0 * c * beta, Zi) for c, Zi in zip(ring.cos, Z)])

    w_F = 2.0 * p_F / k_s + Z[0]
    prev = None
    for b in np.linspace(0.0, beta_end, steps + 1)[1:]:
        z = brentq(lambda z, b=b: ring.dL * loads(z, b).sum() - F, w_F - 2 * ring.R0 * b,
                   w_F + 2 * ring.R0 * b, xtol=1e-15, rtol=1e-13)
        p = loads(z, b)
        M = ring.dL * ring.R0 * float((p * ring.cos).sum())
        if p.max() >= ult:
            (M0, p0) = prev
            t = (ult - p0) / (p.max() - p0)
            return M0 + t * (M - M0)
        prev = (M, p.max())
        Z = np.array([equilibrium(j, pi * circ, Zi)[0] for pi, Zi in zip(p, Z)])
    raise AssertionError("slip-out not reached")


def test_the_path_matches_plain_stepping_and_differs_from_monotone():
    ring = SectorRing(P, 32)
    F, ult = 300e3, ring.statics.levels.ultimate
    (M_path,), turned = ring.path_threshold_moments(F, [ult])
    M_mono = ring.threshold_moment(F, ult)
    assert turned == 2
    assert M_path / M_mono - 1 == pytest.approx(-3.1e-3, abs=5e-4)  # measured -0.314 %
    # the rotation at slip-out, from the linear ring, bounds the stepping
    k = 1.0 / (2.0 / ring.statics.coefficients.k_s
               + ring.statics.joint.two_r0 / ring.statics.joint.k_closed)
    beta_end = 5.0 * M_mono / (k * math.pi * ring.R0 ** 3)  # the ring softens: up to 5x
    M_ref = _stepped_ultimate(ring, F, beta_end, 300)
    assert M_path == pytest.approx(M_ref, rel=1e-4)  # measured 7e-6
    assert abs(M_mono / M_ref - 1) > 2e-3


@pytest.mark.parametrize("F", [0.0, 100e3, -100e3, 500e3])
def test_where_no_turn_matters_the_path_is_the_monotone_law(F):
    ring = SectorRing(P, 32)
    lv = ring.statics.levels
    levels = [lv.gap_onset, lv.slip_onset, lv.ultimate]
    path, _ = ring.path_threshold_moments(F, levels)
    for m, L in zip(path, levels):
        mono = ring.threshold_moment(F, L)
        assert (math.isnan(m) and math.isnan(mono)) or m == pytest.approx(mono, rel=1e-9)


def test_the_envelope_says_where_the_path_changes_it():
    env = capacity_envelope(P, 32, axial_N=[0.0, 300e3])
    assert env.moment["ultimate"][1] < env.moment_monotone["ultimate"][1]
    assert env.moment["ultimate"][0] == pytest.approx(env.moment_monotone["ultimate"][0],
                                                      rel=1e-9)
    assert any("turn back" in n and "-0.31%" in n for n in env.notes), env.notes
    d = env.to_json()
    assert d["sectors_turned"][1] == 2 and "moment_ultimate_monotone_Nm" in d


def test_the_distribution_follows_the_same_path():
    """``static --moment``: the line loads at the path's ultimate reach slip-out exactly,
    carry F and M, and the monotone ultimate lies beyond it."""
    ring = SectorRing(P, 32)
    F, ult = 300e3, ring.statics.levels.ultimate
    (M_path,), _ = ring.path_threshold_moments(F, [ult])
    d = ring.distribution(F, M_path)
    # the two paths' increments differ (their own scales): 1.4e-6 measured
    assert d.line_load.max() == pytest.approx(ult, rel=1e-5)
    assert ring.dL * d.line_load.sum() == pytest.approx(F, rel=1e-9)
    assert ring.moment_of(d.line_load) == pytest.approx(M_path, rel=1e-9)
    assert ring.distribution(F, ring.threshold_moment(F, ult)).line_load.max() > ult
