"""One circumference convention: Eq. (22) spreads the payload over 2 pi Rbar, so a force
per unit length of it times 2 pi Rbar is the total force; line loads compared with the
static levels are per unit length of 2 pi R0 (Eq. (5)). Each path gives the same force."""

import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.coefficients import dynamic_circumference, mean_flange_radius, static_line_load
from clampband.dynamics import I_C, I_CB, I_CPR, DynamicSystem
from clampband.model.bending import bending_system
from clampband.model.excitation import harmonic
from clampband.parameters import damping_code
from clampband.sine.stepped import interface_force, payload_acceleration
from clampband.solvers.base import get_solver

P = JointParameters()


def test_the_two_circumferences_differ_by_the_flange_offset():
    """The paper's m = M / (2 pi Rbar); Rbar > R0, so the conventions differ by 1.6 %."""
    s = DynamicSystem.from_params(P)
    assert dynamic_circumference(P) == pytest.approx(P.M / s.P[0], rel=1e-12)
    assert dynamic_circumference(P) == pytest.approx(2 * math.pi * mean_flange_radius(P))
    ratio = static_line_load(P, 1.0)
    assert ratio == pytest.approx(mean_flange_radius(P) / P.R0) and ratio > 1.01


@pytest.mark.parametrize("damping", ["paper", "constant", "relative", "modal"])
@pytest.mark.parametrize("f", [5.0, 120.0])
def test_interface_force_is_the_payloads_inertia_and_damping_force(damping, f):
    """Along the steady orbit T(t) = -(M z'' + damping force) at every sample, for every
    damping model: the force of the payload's own equation, not 2 pi R0 times it."""
    p = P.replace(damping_model=damping_code(damping))
    s = DynamicSystem.from_params(p)
    ss = get_solver("exact")(s).solve(f)
    assert ss.ok
    w = 2 * math.pi * f
    Z = s.excitation.amplitude_m
    zh, zhd = Z * np.sin(w * ss.t), Z * w * np.cos(w * ss.t)
    T = interface_force(s, ss.x, zh)
    a = payload_acceleration(s, ss.x, zh, zhd)
    L = dynamic_circumference(p)
    damp = L * (s.P[I_C] * ss.x[:, 2] + s.P[I_CPR] * ss.x[:, 3] - s.P[I_CB] * zhd)
    scale = np.abs(T).max()
    assert np.max(np.abs(T + p.M * a + damp)) < 1e-9 * scale
    if f == 5.0 and damping == "relative":
        # quasi-static and closed, damped on the velocity relative to the base: the load is
        # the payload's inertia, M a (the absolute-velocity models add c 2 pi Rbar z')
        assert scale == pytest.approx(p.M * np.abs(a).max(), rel=2e-3)


def test_sector_model_under_axial_input_carries_the_axisymmetric_force():
    """Eight sectors, axial input: 2 pi R0 / N times the sum of the sectors' line loads
    (the static convention) is the axisymmetric interface force, sample by sample."""
    f = 120.0
    s = DynamicSystem.from_params(P)
    ss = get_solver("exact")(s).solve(f)
    zh = s.excitation.amplitude_m * np.sin(2 * math.pi * f * ss.t)
    T = interface_force(s, ss.x, zh)
    model = bending_system(P, 8, "axial")
    sb = get_solver("exact")(model.system, harmonic(s.excitation.amplitude_m)).solve(f)
    assert sb.ok and sb.period_multiple == ss.period_multiple
    n = model.system.n_dofs
    zhb = s.excitation.amplitude_m * np.sin(2 * math.pi * f * sb.t)
    F = 2 * math.pi * P.R0 / 8 * model.line_loads(sb.x[:, :n], zhb).sum(axis=1)
    # the same orbit at the same samples (the sector model reduces to Eq. (22) exactly)
    assert np.max(np.abs(F - T)) < 1e-7 * np.abs(T).max()
