"""The joint's capacity in every sine-test result: line load, margins, flags, text."""

import json
import math
import re

import numpy as np
import pytest

from clampband import JointParameters
from clampband.analysis.joint_margins import JointLimits
from clampband.cli import main
from clampband.coefficients import derive
from clampband.dynamics import DynamicSystem
from clampband.sine.spec import SineSpec, paper_spec
from clampband.sine.stepped import joint_capacities, stepped_sine, verdict
from clampband.sine.swept import bending_swept_sine, swept_sine
from clampband.solvers.base import get_solver

P = JointParameters()
LIM = JointLimits.of(P)
MARGIN_KEYS = ("line_load_max_N_per_m", "margin_gap_onset_N_per_m",
               "margin_slip_onset_N_per_m", "margin_slip_out_N_per_m", "beyond_capacity",
               "beyond_small_displacement")
MARGIN_VARS = ("margin_gap_onset", "margin_slip_onset", "margin_slip_out", "beyond_capacity",
               "beyond_small_displacement")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_capacities_in_newtons_are_the_static_levels_times_2_pi_R0():
    """One source of the levels: the N of the sine results are JointLimits' N/m."""
    caps = joint_capacities(DynamicSystem.from_params(P))
    L0 = 2 * math.pi * P.R0
    assert caps.slip_capacity_N == pytest.approx(derive(P).slip_capacity_N, rel=1e-12)
    assert caps.slip_capacity_N == pytest.approx(LIM.slip_out_N_per_m * L0, rel=1e-12)
    assert caps.gap_onset_N == pytest.approx(LIM.gap_onset_N_per_m * L0, rel=1e-12)
    assert caps.slip_onset_N == pytest.approx(LIM.slip_onset_N_per_m * L0, rel=1e-12)
    assert LIM.gap_onset_N_per_m < LIM.slip_onset_N_per_m < LIM.slip_out_N_per_m


def test_line_load_from_the_shell_law_and_from_the_payload_force_balance():
    """The largest line load of a stepped-sine point at 60 Hz, 0.3 mm (between gap onset
    and slip onset: the rings touch without pressing), recomputed from its steady state:
    by the shell's tension ``k_s ((z - z_H)/2 - z_r)`` over ``2 pi Rbar`` and by the
    payload's balance ``T = -(M z'' + c 2 pi Rbar z')``, each a total force over ``2 pi R0``."""
    f, Z = 60.0, 0.3e-3
    r = stepped_sine(P, paper_spec(Z, 50.0, 70.0), [f])
    m = r.margins()
    sysz = DynamicSystem.from_params(P).with_amplitude(Z)
    ss = get_solver("exact")(sysz).solve(f, r.states_x0[0])
    assert ss.ok and len(ss.t) >= 128
    c = derive(P)
    x, w = ss.x, 2 * math.pi * f
    zh = Z * np.sin(w * ss.t)
    shell = c.k_s * ((x[:, 0] - zh) / 2 - x[:, 1]) * 2 * math.pi * c.Rbar  # total, N
    assert m.line_load_max[0] == pytest.approx(shell.max() / (2 * math.pi * P.R0), rel=1e-6)
    # the payload's balance, z'' by a periodic central difference of z'
    dt = ss.t[1] - ss.t[0]
    zdd = (np.roll(x[:, 2], -1) - np.roll(x[:, 2], 1)) / (2 * dt)
    length = P.M / c.m  # 2 pi Rbar, the circumference of the payload's mass per length
    balance = -(P.M * zdd + c.c * length * x[:, 2])
    assert m.line_load_max[0] == pytest.approx(balance.max() / (2 * math.pi * P.R0), rel=1e-3)
    # the margins are the levels less that line load; the opening is Z_R = 2 z_r
    assert m.margin_gap_onset[0] == pytest.approx(LIM.gap_onset_N_per_m - m.line_load_max[0])
    assert m.margin_slip_out[0] == pytest.approx(LIM.slip_out_N_per_m - m.line_load_max[0])
    assert m.opening_max[0] == pytest.approx(2 * x[:, 1].max(), abs=1e-15)
    # the old margins in N are the same numbers times 2 pi R0
    assert r["gap_margin_N"][0] == pytest.approx(m.margin_gap_onset[0] * 2 * math.pi * P.R0)
    assert r["slip_margin_N"][0] == pytest.approx(m.margin_slip_out[0] * 2 * math.pi * P.R0)


def test_the_papers_spec_drives_the_joint_beyond_capacity_a_scaled_one_does_not():
    """The paper's 1 mm, 20-600 Hz: the line load exceeds slip-out around the resonance
    (and the opening the flank); at 2 % of it nowhere."""
    spec = paper_spec()
    grid = np.geomspace(20, 600, 25)
    full = stepped_sine(P, spec, grid).margins()
    assert full.beyond_capacity.any() and not full.beyond_capacity.all()
    assert np.all(full.margin_slip_out[full.beyond_capacity] < 0)
    assert full.beyond_small_displacement.any()
    low = stepped_sine(P, spec.scaled(0.02), grid).margins()
    assert np.all(np.isfinite(low.line_load_max))
    assert not low.beyond_capacity.any() and not low.beyond_small_displacement.any()
    assert np.all(low.margin_slip_out > 0)
    # the swept sine, per cycle, through the resonance: the same verdict
    sw = swept_sine(P, paper_spec(1e-3, 115.0, 125.0), 8.0, "up")
    ms = sw.margins()
    assert ms.beyond_capacity.all()
    np.testing.assert_allclose(ms.line_load_max, sw["tension_max_N"] / (2 * math.pi * P.R0),
                               rtol=1e-12)
    lines = sw.capacity_lines("swept up")
    assert lines and lines[0].startswith("beyond the joint's capacity at")
    assert not swept_sine(P, paper_spec(0.02e-3, 115.0, 125.0), 8.0, "up").margins() \
        .beyond_capacity.any()


def test_sector_swept_sine_margins_and_flags():
    """Axial input on 3 sectors at 1 mm through the resonance: beyond capacity in every
    cycle; a lateral 0.3 g sweep is not. Fields in JSON and NetCDF."""
    b = bending_swept_sine(P, paper_spec(1e-3, 115.0, 125.0), 3, "axial", 8.0, "up")
    m = b.margins(b.sweeps[0])
    assert m.beyond_capacity.all() and m.beyond_small_displacement.all()
    assert b.capacity_lines()[0].startswith("beyond the joint's capacity")
    lat = bending_swept_sine(P, SineSpec.from_bands([(30.0, 32.0, 0.3, "g")]), 3, "lateral",
                             8.0, "up")
    ml = lat.margins(lat.sweeps[0])
    assert not ml.beyond_capacity.any() and lat.capacity_lines() == []
    np.testing.assert_allclose(ml.rotation_max, np.radians(lat.sweeps[0].rocking_deg))
    assert lat.levels["ultimate"] == LIM.slip_out_N_per_m
    j = lat.to_json()
    assert j["capacity_limits"] == LIM.to_json() and j["beyond_capacity_points"] == 0
    sw = j["sweeps"][0]
    n = len(sw["frequency_hz"])
    assert all(len(sw[k]) == n for k in MARGIN_KEYS)
    ds = lat.to_xarray()
    for v in MARGIN_VARS:
        assert ds[f"up_{v}"].dims == ("up_frequency",)
        assert ds[f"up_{v}"].attrs["units"] and ds[f"up_{v}"].attrs["long_name"]
    assert ds.attrs["capacity_slip_out_N_per_m"] == LIM.slip_out_N_per_m


def test_cli_json_and_netcdf_carry_the_margins(capsys, tmp_path):
    import xarray as xr

    nc = tmp_path / "s.nc"
    code, out, _ = run(capsys, "sine", "--spec", "paper", "--stepped", "--points-per-octave",
                       "4", "--json", "--out", nc, "--quiet")
    assert code == 0
    d = json.loads(out)
    n = len(d["frequency_hz"])
    for part in (d, d["stepped_down"]):
        assert all(len(part[k]) == n for k in MARGIN_KEYS)
        assert part["capacity_limits"] == LIM.to_json()
        assert part["beyond_capacity_points"] == sum(part["beyond_capacity"]) > 0
    assert d["slip_onset_N"] == pytest.approx(LIM.slip_onset_N_per_m * 2 * math.pi * P.R0)
    ds = xr.open_dataset(nc, engine="h5netcdf")
    for v in ("line_load_max", *MARGIN_VARS):
        assert ds[v].dims == ("direction", "frequency")
        assert ds[v].attrs["units"] in ("N/m", "1") and ds[v].attrs["long_name"]
    assert ds["line_load_max"].attrs["units"] == "N/m"
    assert int(ds["beyond_capacity"].sum()) > 0
    for k, v in LIM.attrs().items():
        assert ds.attrs[k] == pytest.approx(v)


def test_verdict_is_read_from_the_number_shown():
    f = np.array([10.0, 20.0, 30.0, 40.0])
    assert verdict(f, [5e3, 2e3, 3e3, np.nan], 0.0, "min", 1e3, "kN", "gaps at",
                   "never gaps") == "2 kN at 20 Hz (never gaps)"
    assert verdict(f, [5e3, -2e3, -1e3, 4e3], 0.0, "min", 1e3, "kN", "gaps at",
                   "never gaps") == "-2 kN at 20 Hz (gaps at 20-30 Hz)"
    # a tiny negative margin still shows its sign
    assert verdict(f, [5e3, -0.04, 3e3, 4e3], 0.0, "min", 1e3, "kN", "gaps at",
                   "never gaps") == "-4e-05 kN at 20 Hz (gaps at 20 Hz)"
    assert verdict(f, [-1e-4, 2e-9, 0.0, 1e-8], 1e-9, "max", 1e-3, "mm", "opens at",
                   "never opens") == "1e-05 mm at 40 Hz (opens at 20 Hz, 40 Hz)"
    assert verdict(f, [np.nan] * 4, 0.0, "min", 1.0, "N", "x", "y").startswith("n/a")


def _margin_lines(out):
    """``(margin shown (kN), says never gaps)`` of every "min margin to gap onset" line."""
    found = re.findall(r"min margin to gap onset (\S+) kN at \S+ Hz \(([^)]*)\)", out)
    return [(float(v), said == "never gaps") for v, said in found]


@pytest.mark.parametrize("spec,limits", [("qualification", "default"), ("paper", None)])
def test_text_says_never_gaps_only_beside_a_positive_gap_margin(capsys, spec, limits):
    """The shipped qualification spec takes the contact pressure off the rings (gap margin
    negative) while z_r stays at zero; the text says it gaps. Its notched response, and
    the paper's spec, are checked alike."""
    args = ["--limits", limits] if limits else []
    code, out, _ = run(capsys, "sine", "--spec", spec, "--stepped", "--points-per-octave", "6",
                       *args)
    assert code == 0
    found = _margin_lines(out)
    assert len(found) == (3 if limits else 2)
    for value, never in found:
        assert never == (value > 0), out
    if spec == "qualification":
        assert found[0][0] < 0 and not found[0][1]  # stepped up: gaps
        assert "never opens by more than 1 nm" in out  # z_r: its own verdict, its number
        assert found[-1][1]  # notched: within every level
        assert "limits: payload acceleration 1.5 g, interface load 40 kN, joint opening z_r " \
               "0.001 mm" in out
        assert "{" not in out and "beyond the joint's capacity" not in out
    else:
        assert "beyond the joint's capacity at" in out and "slips out at" in out
        assert "beyond the small-displacement range at" in out
    assert "joint: gap onset 14.57 kN/m (tension 54.39 kN)" in out
