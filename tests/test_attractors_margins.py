"""The joint's capacity in every attractor result: line load, opening, margins, flags.

Few samples throughout: the paper-calibrated joint at 412 Hz has a stable 1/3
subharmonic (k = 3) beside the period-1 response, both found from 4 samples.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from clampband import api, presets
from clampband.attractors import find_attractors
from clampband.attractors.diagram import attractor_diagram
from clampband.attractors.ode_model import duffing
from clampband.attractors.worst_case import worst_case_response
from clampband.capacity import JointStatics
from clampband.cli import main
from clampband.coefficients import mean_flange_radius, shell_stiffness_k_s

MARGINS = ("line_load_max_N_per_m", "opening_max_m", "margin_gap_onset_N_per_m",
           "margin_slip_onset_N_per_m", "margin_slip_out_N_per_m", "beyond_capacity",
           "beyond_small_displacement")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def calibrated():
    return presets.get("paper-calibrated")


@pytest.fixture(scope="module")
def at412(calibrated):
    return find_attractors(api.joint_model(calibrated), 412.0, samples=4, kmax=6, seed=3)


def test_line_load_is_the_shell_law_on_the_stored_orbit(calibrated, at412):
    """Recomputed from each orbit's samples: the shell's tension k_s ((z - z_H)/2 - z_r)
    with z_H at the sample's phase (spp uniform samples a period from phase 0), times
    Rbar / R0; the opening 2 max z_r; the margins against JointStatics' levels."""
    p = calibrated
    assert sorted(a.period_multiple for a in at412.attractors) == [1, 3]
    k_s, to_R0 = shell_stiffness_k_s(p), mean_flange_radius(p) / p.R0
    Z_H = 1e-3
    lv = JointStatics(p).levels
    for a in at412.attractors:
        x = a.steady_state.x
        spp = len(x) // a.period_multiple
        zh = Z_H * np.sin(2.0 * math.pi * np.arange(len(x)) / spp)
        line = k_s * (0.5 * (x[:, 0] - zh) - x[:, 1]) * to_R0
        assert a.line_load_max == pytest.approx(line.max(), rel=1e-9)
        assert a.opening_max == pytest.approx(2.0 * x[:, 1].max(), rel=1e-12)
        assert a.rotation_max is None  # the axisymmetric model does not rock
        m = a.margins()
        assert float(m.margin_slip_out) == pytest.approx(lv.ultimate - line.max(), rel=1e-9)
        assert float(m.margin_gap_onset) == pytest.approx(lv.gap_onset - line.max(), rel=1e-9)
    # the sector model's own line-load rows (N = 1, axial) give the same numbers
    sec = find_attractors(api.sector_model(p, 1, "axial"), 412.0, samples=4, kmax=6, seed=3)
    for a, b in zip(at412.attractors, sec.attractors):
        assert a.period_multiple == b.period_multiple
        assert b.line_load_max == pytest.approx(a.line_load_max, rel=1e-6)
        assert b.opening_max == pytest.approx(a.opening_max, rel=1e-6)


def test_flags_per_attractor(at412):
    """At 1 mm both responses exceed slip-out; only the subharmonic opens beyond the flank."""
    by_k = {a.period_multiple: a for a in at412.attractors}
    assert bool(by_k[1].margins().beyond_capacity) and bool(by_k[3].margins().beyond_capacity)
    assert bool(by_k[3].margins().beyond_small_displacement)
    assert not bool(by_k[1].margins().beyond_small_displacement)
    lines = at412.capacity_lines()
    assert len(lines) == 2 and "2 of 2 attractors" in lines[0]
    k3 = at412.attractors.index(by_k[3])
    assert f"1 of 2 attractors (#{k3})" in lines[1] and "leaves the flank" in lines[1]


def test_paper_base_motion_is_beyond_capacity_a_small_one_is_not(capsys):
    big = json.loads(run(capsys, "attractors", "--freq", "120", "--samples", "4", "--json",
                         "--quiet"))
    small = json.loads(run(capsys, "attractors", "--freq", "120", "--samples", "4", "--json",
                           "--quiet", "--set", "Z_H=1e-5"))
    assert big["attractors"] and small["attractors"]
    assert all(a["beyond_capacity"] and a["margin_slip_out_N_per_m"] < 0
               for a in big["attractors"])
    assert big["beyond_capacity_attractors"] == list(range(len(big["attractors"])))
    for a in small["attractors"]:
        assert not a["beyond_capacity"] and not a["beyond_small_displacement"]
        assert a["margin_slip_out_N_per_m"] > 0
    assert small["beyond_capacity_attractors"] == []
    assert small["capacity_limits"]["slip_out_N_per_m"] == pytest.approx(
        big["capacity_limits"]["slip_out_N_per_m"])


def test_json_and_netcdf_carry_the_margins(calibrated, at412, tmp_path):
    import xarray as xr

    j = at412.to_json()
    for a in j["attractors"]:
        assert set(MARGINS) <= set(a)
    assert set(j["capacity_limits"]) == {"gap_onset_N_per_m", "slip_onset_N_per_m",
                                         "slip_out_N_per_m", "opening_limit_m",
                                         "rotation_limit_rad"}
    ds = at412.to_xarray()
    assert ds["margin_slip_out"].attrs["units"] == "N/m"
    assert ds["opening_max"].dims == ("attractor",) and "capacity_slip_out_N_per_m" in ds.attrs

    # over frequency: the diagram (slots without an attractor NaN) and the worst case
    d = attractor_diagram(api.joint_model(calibrated), [380.0, 412.0], samples=4, kmax=6,
                          seed=3, continue_branches=False)
    dj = json.loads(json.dumps(d.to_json(), allow_nan=False))
    assert dj["beyond_capacity_hz"] == [380.0, 412.0]
    assert len(dj["largest_line_load_max_N_per_m"]) == 2
    assert all(set(MARGINS) <= set(a) for s in dj["per_frequency"] for a in s["attractors"])
    path = tmp_path / "diagram.nc"
    d.to_xarray().to_netcdf(path)
    with xr.open_dataset(path) as nc:
        assert nc["line_load_max"].dims == ("frequency", "slot")
        assert nc["beyond_capacity"].attrs["units"] == "1"
        k = nc["period_multiple"].values
        assert np.all(np.isnan(nc["margin_slip_out"].values[k == 0]))
        assert np.all(np.isfinite(nc["margin_slip_out"].values[k > 0]))
        assert nc.attrs["capacity_opening_limit_m"] == pytest.approx(
            at412.limits.opening_limit_m)
    wc = worst_case_response(calibrated, [380.0, 412.0], samples=4, seed=3)
    wj = wc.to_json()
    assert wj["line_load_max_N_per_m"] == pytest.approx(dj["largest_line_load_max_N_per_m"])
    assert wj["beyond_capacity"] == [True, True] and wj["units"]["opening_max_m"] == "m"
    assert "margin_slip_out" in wc.to_xarray() and wc.capacity_lines()


def test_sector_model_carries_rotation_in_rad(calibrated, capsys):
    """Lateral input (no axial base term): the largest line load of any sector from the
    model's rows, the largest |phi|, in the JSON and on the CLI's attractor line."""
    model = api.sector_model(presets.get("baseline"), 3, "lateral")
    res = find_attractors(model, 60.0, samples=2, kmax=6, seed=0)
    a = res.attractors[0]
    q = a.steady_state.x[:, :model.system.n_dofs]
    assert a.line_load_max == pytest.approx(model.bending.line_loads(q, 0.0).max(), rel=1e-12)
    assert a.rotation_max == pytest.approx(np.abs(q[:, 1]).max(), rel=1e-12)
    j = res.to_json(model)["attractors"][0]
    assert set(MARGINS) | {"rotation_max_rad"} <= set(j)
    assert j["rotation_max_rad"] >= math.radians(j["rocking_deg"]) > 0
    assert j["margin_slip_out_N_per_m"] == pytest.approx(
        res.limits.slip_out_N_per_m - a.line_load_max)
    ds = res.to_xarray()
    assert ds["rotation_max"].attrs["units"] == "rad"
    text = run(capsys, "attractors", "--freq", "60", "--samples", "2", "--sectors", "3",
               "--input", "lateral", "--quiet")
    assert "(sector 1), Z_R max" in text and "slip-out margin" in text


def test_cli_summary_names_the_margins_and_where(capsys):
    text = run(capsys, "attractors", "--freq", "120", "--samples", "4", "--quiet")
    assert "slip-out margin" in text and "BEYOND CAPACITY" in text
    assert "beyond the joint's capacity: 1 of 1 attractors (#0)" in text
    small = run(capsys, "attractors", "--freq", "120", "--samples", "4", "--quiet",
                "--set", "Z_H=1e-5")
    assert "slip-out margin" in small and "beyond the joint's capacity" not in small
    rng = run(capsys, "attractors", "--freqs", "100:120:20", "--samples", "2", "--quiet")
    assert "smallest slip-out margin" in rng
    assert "beyond the joint's capacity: 2 of 2 attractors (100-120 Hz)" in rng


def test_a_model_without_a_joint_has_no_margins():
    res = find_attractors(duffing(c=0.2, F=1.0), 0.5, samples=4, kmax=1)
    assert res.limits is None and res.margins() is None and res.capacity_lines() == []
    assert "margin_slip_out_N_per_m" not in res.to_json()["attractors"][0]
    assert "line_load_max" not in res.to_xarray()
