"""The swept sine and the attractor search on the sector model."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from clampband import presets
from clampband.analysis.bending import bending_sweep
from clampband.attractors import JointModel, find_attractors
from clampband.attractors.sectors import SectorModel
from clampband.cli import main
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model.bending import bending_system
from clampband.sine.spec import SineSpec
from clampband.sine.swept import _steady_start, bending_swept_sine, swept_sine
from clampband.solvers.time_integration import TimeIntegrationSolver

P = presets.get("baseline")
#: lateral 1 g, 3 sectors: the exact stepped sine up and down differ between 34.5 and
#: 34.8 Hz (measured): two stable responses coexist there
COEXIST = dict(sectors=3, accel_g=1.0, frequency_hz=34.65)


def _sector_state(x4, N):
    """The sector model's state with every sector in the axisymmetric state ``x4``."""
    return np.concatenate([[x4[0], 0.0], np.full(N, x4[1]), [x4[2], 0.0], np.full(N, x4[3])])


# --- the swept sine -----------------------------------------------------------------------

def test_swept_axial_sectors_equal_the_axisymmetric_swept_sine():
    """N sectors under axial input, all alike, sweep as Eq. (22) does (same start; the
    sectors' contact switches are located one by one, hence 1e-6, not round-off)."""
    spec = SineSpec.from_bands([(30.0, 45.0, 1.0, "mm")], name="axial")
    x4 = _steady_start(DynamicSystem.from_params(P), spec, 30.0)
    ax = swept_sine(P, spec, 8.0, "up", x0=x4)
    N = 4
    b = bending_swept_sine(P, spec, N, "axial", 8.0, "up", x0=_sector_state(x4, N))
    sw = b.sweeps[0]
    np.testing.assert_allclose(sw.freqs, ax.frequency_hz, rtol=1e-13)
    line = ax["tension_max_N"] / (2 * math.pi * P.R0)  # p = T / (2 pi R0)
    for i in range(N):
        np.testing.assert_allclose(sw.line_load_max[:, i], line, rtol=1e-6,
                                   atol=1e-6 * np.max(np.abs(line)))
        np.testing.assert_allclose(sw.opening_max[:, i], 2.0 * ax["zr_max_m"],
                                   atol=5e-6 * np.max(np.abs(2.0 * ax["zr_max_m"])))
    # no rocking beyond round-off growing (the sectors stay alike; above ~70 Hz the
    # symmetric response loses stability to rocking, a parametric resonance, measured)
    assert np.radians(np.max(sw.rocking_deg)) * P.R0 < 1e-6 * np.min(sw.z_amplitude_m)
    assert np.max(sw.moment_amplitude_Nm) < 1e-6 * np.max(line) * P.R0 ** 2


def test_slow_lateral_sweep_agrees_with_the_stepped_sine():
    """Below the rocking resonance (no jumps there) the per-cycle envelope of a
    8 oct/min lateral sweep is the steady response within 1 % (measured: 0.2 %)."""
    spec = SineSpec.from_bands([(22.0, 38.0, 0.3, "g")], name="lateral")
    b = bending_swept_sine(P, spec, 3, "lateral", 8.0, "up")
    sw = b.sweeps[0]
    assert sw.attrs["cycles"] > 100 and np.all(np.diff(sw.freqs) > 0)
    fs = np.array([25.0, 30.0, 35.0])
    st = bending_sweep(P, fs, 3, "lateral", acceleration_g=0.3).sweeps[0]
    assert st.converged.all()
    for j, f in enumerate(fs):
        i = int(np.argmin(np.abs(sw.freqs - f)))
        assert abs(sw.freqs[i] - f) < 0.1
        assert sw.rocking_deg[i] == pytest.approx(st.rocking_deg[j], rel=0.01)
        assert sw.line_load_max[i].max() == pytest.approx(st.line_load_max[j].max(), rel=0.01)
        assert sw.input_g[i] == pytest.approx(0.3)
    # the lateral base acceleration is the only input: it rocks the payload
    assert np.all(sw.rocking_deg > 1e-4)


def test_swept_both_directions_and_outputs():
    spec = SineSpec.from_bands([(30.0, 32.0, 0.3, "g")], name="short")
    b = bending_swept_sine(P, spec, 3, "both", 8.0, "both")
    assert [sw.direction for sw in b.sweeps] == ["up", "down"]
    for sw in b.sweeps:
        assert sw.freqs.size > 10 and np.all(np.diff(sw.freqs) > 0)
        assert sw.line_load_max.shape == (sw.freqs.size, 3)
        assert np.all(sw.z_amplitude_m > 0) and np.all(sw.rocking_deg > 0)  # both axes
    j = b.to_json()
    assert [s["direction"] for s in j["sweeps"]] == ["up", "down"]
    ds = b.to_xarray()
    assert ds["down_rocking"].attrs["units"] == "deg"
    assert ds["up_line_load_max"].dims == ("up_frequency", "sector")


def test_swept_bad_input():
    spec = SineSpec.from_bands([(20.0, 40.0, 0.3, "g")])
    for kw, word in ((dict(sectors=2), "sectors"), (dict(input_axes="radial"), "input"),
                     (dict(rate_oct_per_min=0.0), "rate"), (dict(direction="sideways"),
                                                            "direction"),
                     (dict(f_lo_hz=10.0), "spec"), (dict(x0=[0.0, 1.0]), "x0")):
        args = dict(sectors=3, input_axes="lateral") | kw
        with pytest.raises(InputError, match=word):
            bending_swept_sine(P, spec, **args)


# --- the attractor search -----------------------------------------------------------------

def test_attractors_one_sector_axial_reproduce_the_axisymmetric_search():
    p = presets.get("paper-calibrated")
    a = find_attractors(JointModel(p), 412.0, 12, 6, 0, workers=1)
    b = find_attractors(SectorModel(p, 1, "axial"), 412.0, 12, 6, 0)
    np.testing.assert_allclose(b.box_half_width, a.box_half_width, rtol=1e-10)
    np.testing.assert_array_equal(b.labels, a.labels)
    assert [x.period_multiple for x in b.attractors] == [x.period_multiple
                                                         for x in a.attractors] == [3, 1]
    for x, y in zip(a.attractors, b.attractors):
        assert y.amplitude == pytest.approx(x.amplitude, rel=1e-9)
        assert y.floquet_max_abs == pytest.approx(x.floquet_max_abs, rel=1e-6)
        scale = np.max(np.abs(x.points), axis=0)
        assert np.max(np.abs(y.points - x.points) / scale) < 1e-7


def test_attractors_of_the_sector_model_are_confirmed_by_the_time_solver():
    c = COEXIST
    model = SectorModel(P, c["sectors"], "lateral", accel_g=c["accel_g"])
    res = find_attractors(model, c["frequency_hz"], 8, 2, 0)
    assert len(res.attractors) >= 2  # the large and the small response coexist
    rock = [a.describe["rocking_deg"] for a in res.attractors]
    assert rock[0] > 2.0 * rock[-1]
    # the time solver (arc-tangent friction, eps small: close to the set-valued law)
    # started on each attractor stays on it
    ms = bending_system(P.replace(eps=1e-6), c["sectors"], "lateral").system
    f = c["frequency_hz"]
    for a in res.attractors:
        assert a.steady_state.ok and a.stable and a.floquet_max_abs < 1.0
        d = a.describe
        assert {"rocking_deg", "line_load_max_N_per_m", "opening_max_m", "z_amplitude_m",
                "moment_amplitude_Nm"} <= set(d)
        ss = TimeIntegrationSolver(ms, model.amplitude(f)).solve(f, a.points[0])
        assert ss.ok and ss.period_multiple == a.period_multiple
        n = ms.n_dofs
        assert math.degrees(0.5 * np.ptp(ss.x[:, 1])) == pytest.approx(d["rocking_deg"],
                                                                       rel=0.02)
        pmax = bending_system(P, c["sectors"], "lateral").line_loads(ss.x[:, :n], 0.0).max()
        assert pmax == pytest.approx(d["line_load_max_N_per_m"], rel=0.02)
    j = res.to_json(model)["attractors"][0]
    assert j["rocking_deg"] == rock[0] and "amplitude_rad" in j
    ds = res.to_xarray()
    assert ds["amplitude"].attrs["units"] == "rad" and "line_load_max_N_per_m" in ds


def test_sector_model_bad_input():
    with pytest.raises(InputError, match="sectors"):
        SectorModel(P, 2, "lateral")
    with pytest.raises(InputError, match="31"):
        SectorModel(P, 40, "lateral")
    with pytest.raises(InputError, match="acceleration"):
        SectorModel(P, 3, "lateral", accel_g=-1.0)
    with pytest.raises(InputError, match="not both"):
        SectorModel(P, 3, "lateral", amplitude_m=1e-4, accel_g=1.0)


# --- CLI ----------------------------------------------------------------------------------

def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_sine_lateral_swept_json_nc_plot(tmp_path, capsys):
    import xarray as xr

    spec = tmp_path / "lat.toml"
    spec.write_text('name = "lat"\n[[band]]\nf_lo_hz = 25.0\nf_hi_hz = 40.0\nlevel = 0.3\n'
                    'unit = "g"\n')
    nc, png = tmp_path / "s.nc", tmp_path / "s.png"
    code, out, err = _run(capsys, "sine", "--spec", str(spec), "--axis", "lateral",
                          "--sectors", "3", "--sweep-rate", "8", "--points-per-octave", "4",
                          "--direction", "up", "--json", "--quiet", "--out", str(nc),
                          "--plot", str(png))
    assert code == 0, err
    d = json.loads(out)
    up = d["swept"]["up"]
    n = len(up["frequency_hz"])
    assert n > 100 and len(up["rocking_deg"]) == len(up["line_load_max_N_per_m"]) == n
    assert d["sweeps"][0]["rocking_deg"][0] == pytest.approx(up["rocking_deg"][0], rel=0.02)
    with xr.open_dataset(nc) as ds:
        assert ds["swept_up_rocking"].sizes["swept_up_frequency"] == n
        assert ds["swept_up_line_load_max"].dims == ("swept_up_frequency", "sector")
        assert "rocking" in ds  # the stepped sine beside it
    assert png.stat().st_size > 1000


def test_cli_attractors_sector_json(capsys):
    c = COEXIST
    code, out, err = _run(capsys, "attractors", "--freq", str(c["frequency_hz"]),
                          "--sectors", str(c["sectors"]), "--input", "lateral", "--accel",
                          str(c["accel_g"]), "--samples", "4", "--kmax", "2", "--json",
                          "--quiet")
    assert code == 0, err
    d = json.loads(out)
    assert d["sectors"] == 3 and d["input"] == "lateral" and d["response"] == "phi"
    assert len(d["attractors"]) >= 2
    for a in d["attractors"]:
        assert a["rocking_deg"] > 0 and a["line_load_max_N_per_m"] > 0


@pytest.mark.parametrize("args", [
    ["sine", "--spec", "acceptance", "--axis", "lateral", "--sectors", "3",
     "--sweep-rate", "0"],
    ["sine", "--spec", "acceptance", "--axis", "both", "--sectors", "3", "--sweep-rate",
     "0.01"],
    ["attractors", "--freq", "30", "--sectors", "2", "--input", "lateral"],
    ["attractors", "--freq", "30", "--sectors", "40", "--input", "lateral"],
    ["attractors", "--freq", "30", "--sectors", "3", "--input", "lateral", "--accel", "-1"],
    ["attractors", "--freq", "30", "--sectors", "1", "--input", "lateral"],
    ["attractors", "--freq", "30", "--sectors", "3", "--basin-axes", "z,z_r"]])
def test_cli_bad_input_exit_2(args, capsys, monkeypatch):
    # a cold numba cache announces its compiling first: bad input must be refused before
    from clampband.solvers import kernels

    monkeypatch.setattr(kernels, "announce_compilation",
                        lambda *a, **k: print("compiling solver kernels", file=sys.stderr))
    code, out, err = _run(capsys, *args)
    assert code == 2
    assert out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_attractor_figures_label_a_rocking_response_in_degrees():
    """The diagram's axis follows the sets' response unit: rad (rocking) shown in deg."""
    import types

    import matplotlib

    matplotlib.use("Agg")
    from clampband.plotting.attractors import plot_diagram

    att = types.SimpleNamespace(period_multiple=1, amplitude=1e-3, basin_fraction=1.0)
    sets = [types.SimpleNamespace(attractors=[att], response_unit=u) for u in ("rad",)]
    d = types.SimpleNamespace(branches=[], frequencies_hz=np.array([30.0]), sets=sets,
                              samples=8, kmax=2)
    ax = plot_diagram(d)
    assert ax.get_ylabel() == "rocking amplitude (deg)"
    assert ax.lines[0].get_ydata()[0] == pytest.approx(1e-3 * 180 / np.pi)
    sets[0].response_unit = "m"
    assert plot_diagram(d).get_ylabel() == "payload amplitude (mm)"


def test_sector_continuation_problem_is_zero_on_an_attractor():
    """The sector model's shooting problem (continuation, ``--continue``): its residual
    vanishes on a found attractor and its multipliers are the attractor's."""
    c = COEXIST
    model = SectorModel(P, c["sectors"], "lateral", accel_g=c["accel_g"])
    f = c["frequency_hz"]
    a = find_attractors(model, f, 8, 2, 0).attractors[0]
    pb = model.continuation_problem(a.period_multiple)
    y, lam = a.steady_state.x0 / pb.scale, pb.scaled(f)
    R, J, Rl = pb.evaluate(y, lam)
    assert np.max(np.abs(R)) < 1e-6 and J.shape == (pb.n, pb.n) and np.all(np.isfinite(Rl))
    mon = pb.monitor(y, lam)
    assert np.max(np.abs(mon["multipliers"])) == pytest.approx(a.floquet_max_abs, rel=1e-6)
    assert mon["rocking_deg"] == pytest.approx(a.describe["rocking_deg"], rel=1e-6)
