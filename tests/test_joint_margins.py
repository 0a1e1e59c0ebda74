"""The joint's capacity in every dynamic result: the line load against closed forms and the
payload's force balance, the flags on both sides of their limits, the fields in JSON and
NetCDF, and the summary text."""

import json
import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.analysis.bending import bending_sweep
from clampband.analysis.coupled import coupled_steady_state, coupled_sweep
from clampband.analysis.frf import frequency_sweep
from clampband.analysis.joint_margins import JointLimits, frequency_ranges
from clampband.analysis.response import steady_response
from clampband.capacity import SectorRing
from clampband.cli import main
from clampband.coefficients import mean_flange_radius, opening_limit, slip_capacity_T_max
from clampband.dynamics import I_C, I_CB, I_CPR, DynamicSystem
from clampband.parameters import damping_code
from clampband.solvers.base import get_solver

P = JointParameters()


def test_limits_are_the_static_levels_and_the_flank_geometry():
    lim = JointLimits.of(P)
    assert lim.slip_out_N_per_m == pytest.approx(slip_capacity_T_max(P) / (2 * math.pi * P.R0))
    assert lim.gap_onset_N_per_m < lim.slip_onset_N_per_m < lim.slip_out_N_per_m
    # the V-segment pushed out by Z_R / (2 tan alpha) reaches R1 from Rf0
    assert lim.opening_limit_m == pytest.approx(
        2 * (0.6075 - 0.6026) * math.tan(math.radians(15.0)), rel=1e-12)
    assert opening_limit(P.replace(alpha=20.0)) > lim.opening_limit_m


def test_quasi_static_line_load_is_the_payloads_inertia_over_the_shells_circumference():
    """At 5 Hz (far below the 120 Hz resonance, the joint closed) the ring carries the
    payload's inertia M w^2 Z_H, amplified by 1 / (1 - (f/f_n)^2) < 0.3 %: the line load
    is that force over 2 pi R0 (the static convention). Damped on the velocity relative
    to the base, so that the damping adds no force of its own (the paper's model damps
    the absolute velocity: c 2 pi Rbar z' is then part of the load)."""
    Z = 1e-4
    p = P.replace(damping_model=damping_code("relative"))
    r = frequency_sweep(p, [5.0], direction="up", method="exact", excitation=Z)
    expected = P.M * (2 * math.pi * 5.0) ** 2 * Z / (2 * math.pi * P.R0)
    assert r.up.points[0].line_load_max == pytest.approx(expected, rel=5e-3)
    assert not r.margins("up").beyond_capacity.any()


def test_line_load_is_the_payloads_force_balance_along_the_orbit():
    """The largest line load of a steady state equals the largest of -(M z'' + damping
    force) / (2 pi R0), with z'' from differencing the orbit's velocity (not the model's
    force law), at a resonant point beyond capacity."""
    f = 120.0
    s = DynamicSystem.from_params(P)
    ss = get_solver("exact")(s).solve(f)
    assert ss.ok
    res = steady_response(P, f, "exact")
    t, v = ss.t, ss.x[:, 2]
    a = np.gradient(v, t)  # the samples are dense; the peak lies away from the switches
    w, Z = 2 * math.pi * f, s.excitation.amplitude_m
    zhd = Z * w * np.cos(w * t)
    L = 2 * math.pi * mean_flange_radius(P)
    damp = L * (s.P[I_C] * ss.x[:, 2] + s.P[I_CPR] * ss.x[:, 3] - s.P[I_CB] * zhd)
    T = -(P.M * a + damp)
    assert res.summary.line_load_max == pytest.approx(T.max() / (2 * math.pi * P.R0),
                                                      rel=5e-3)
    m = res.margins()
    assert bool(m.beyond_capacity) and float(m.margin_slip_out) < 0
    # the paper's 1 mm at 120 Hz: over ten times the slip-out level
    assert res.summary.line_load_max > 10 * m.limits.slip_out_N_per_m
    assert res.summary.opening_max == pytest.approx(2 * ss.x[:, 1].max())


def test_frf_flags_each_point_on_its_own_side_of_the_slip_out_level():
    r = frequency_sweep(P, [60.0, 120.0], direction="up", method="exact")
    m = r.margins("up")
    p = r.ascending("up", "line_load_max")
    np.testing.assert_array_equal(m.beyond_capacity, p > m.limits.slip_out_N_per_m)
    assert m.beyond_capacity.tolist() == [False, True]
    np.testing.assert_allclose(m.margin_slip_out, m.limits.slip_out_N_per_m - p)
    j = r.to_json()
    assert j["up"]["beyond_capacity"] == [False, True]
    assert j["beyond_capacity_points"] == 1
    assert j["capacity_limits"]["slip_out_N_per_m"] == m.limits.slip_out_N_per_m
    ds = r.to_xarray()
    assert ds["margin_slip_out"].attrs["units"] == "N/m"
    assert ds["beyond_capacity"].values.tolist() == [[0, 1]]
    assert ds.attrs["capacity_slip_out_N_per_m"] == m.limits.slip_out_N_per_m
    lines = r.capacity_lines()
    assert any("beyond the joint's capacity at 1 of 2 points (up 120 Hz)" in s for s in lines)


def test_small_base_motion_is_within_capacity_everywhere():
    r = frequency_sweep(P, [60.0, 120.0, 200.0], direction="up", method="exact",
                        excitation=1e-5)
    m = r.margins("up")
    assert not m.beyond_capacity.any() and not m.beyond_small_displacement.any()
    assert np.all(m.margin_slip_out > 0)
    assert r.capacity_lines() == []


def test_a_huge_base_motion_is_beyond_the_small_displacement_range():
    """``Z_H`` = 1 m opens the joint far beyond the flank: the point is flagged, the
    limit named."""
    r = frequency_sweep(P, [60.0], direction="up", method="exact", excitation=1.0)
    m = r.margins("up")
    assert r.up.points[0].opening_max > 10 * m.limits.opening_limit_m
    assert m.beyond_small_displacement.tolist() == [True]
    assert any("opening above" in s and "leaves the flank" in s for s in r.capacity_lines())


def test_failed_points_carry_no_margins_and_no_flags():
    m = JointLimits.of(P).assess([np.nan, 2e5], [np.nan, 1e-3])
    assert m.beyond_capacity.tolist() == [False, True]
    assert m.to_json()["margin_slip_out_N_per_m"][0] is None


def test_frequency_ranges_join_consecutive_points():
    f = [10, 20, 30, 40, 50]
    assert frequency_ranges(f, [True, True, False, False, True]) == "10-20 Hz, 50 Hz"
    assert frequency_ranges(f[::-1], [True, True, False, False, False]) == "40-50 Hz"
    assert frequency_ranges(f, [False] * 5) == ""


def test_sector_model_flags_capacity_and_rotation():
    """Lateral rocking at 1e6 g: the line load, opening and rotation are all beyond their
    limits; at 0.01 g none is."""
    big = bending_sweep(P, [40.0], 8, "lateral", acceleration_g=1e6, method="exact")
    m = big.margins(big.sweeps[0])
    assert m.beyond_capacity.tolist() == [True]
    assert m.beyond_rotation.tolist() == [True] and m.beyond_opening.tolist() == [True]
    text = " ".join(big.capacity_lines())
    assert "rotation above 0.1 rad" in text and "slides out" in text
    small = bending_sweep(P, [40.0], 8, "lateral", acceleration_g=0.01, method="exact")
    sm = small.margins(small.sweeps[0])
    assert not sm.beyond_capacity.any() and not sm.beyond_small_displacement.any()
    # the most loaded sector's line load, and its margin as the JSON gives it
    d = small.to_json()["sweeps"][0]
    assert d["line_load_max_N_per_m"][0] == pytest.approx(small.sweeps[0].line_load_max.max())
    assert d["margin_slip_out_N_per_m"][0] == pytest.approx(
        sm.limits.slip_out_N_per_m - small.sweeps[0].line_load_max.max())
    ds = small.to_xarray()
    assert "beyond_capacity" in ds and ds["line_load_max"].dims[-1] == "sector"


def test_coupled_sweep_and_steady_state_carry_the_margins():
    """Between structures: the same line load in the sweep and the single steady state,
    beyond capacity at the default 1 mm near the coupled resonance."""
    sw = coupled_sweep(P, [140.0], payload="two-mass", method="exact")
    ss = coupled_steady_state(P, 140.0, payload="two-mass", method="exact")
    m = sw.margins(sw.sweeps[0])
    assert m.line_load_max[0] == pytest.approx(ss.line_load_max, rel=1e-6)
    assert bool(ss.margins().beyond_capacity) == bool(m.beyond_capacity[0])
    j = sw.to_json()["sweeps"][0]
    assert "margin_slip_out_N_per_m" in j and "beyond_capacity" in j
    assert "beyond_capacity" in sw.to_xarray()
    assert ss.to_json()["capacity_limits"]["slip_out_N_per_m"] > 0


def test_static_moment_far_beyond_capacity_is_flagged():
    ring = SectorRing(P, 32)
    big, small = ring.distribution(0.0, 1e12), ring.distribution(0.0, 1e4)
    assert big.beyond_capacity and big.beyond_small_displacement
    assert not small.beyond_capacity and not small.beyond_small_displacement
    assert big.to_json()["beyond_small_displacement"] is True


def test_cli_summaries_name_where_the_joint_is_beyond_capacity(capsys):
    def run(*argv):
        rc = main(list(argv))
        out = capsys.readouterr().out
        assert rc == 0, out
        return out

    frf = ["frf", "--freqs", "60,120", "--direction", "up", "--method", "exact", "--quiet"]
    assert "beyond the joint's capacity at 1 of 2 points (up 120 Hz)" in run(*frf)
    assert json.loads(run(*frf, "--json"))["up"]["beyond_capacity"] == [False, True]
    out = run("simulate", "--freq", "120", "--method", "exact")
    assert "margins to gap onset" in out and "slides out" in out
    assert "beyond the small-displacement range" in run("static", "--moment", "1e12")
