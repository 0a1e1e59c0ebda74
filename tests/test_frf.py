"""Stepped-sine sweeps, jumps, the jump in time, and the dynamic CLI."""

import json

import numpy as np
import pytest

from clampband import JointParameters
from clampband.analysis.frf import (
    detect_jumps,
    frequency_sweep,
    hysteresis_regions,
    parse_frequencies,
)
from clampband.analysis.response import jump_in_time
from clampband.cli import main


@pytest.fixture(scope="module")
def sweep():
    return frequency_sweep(JointParameters(), np.arange(190.0, 331.0, 5.0), direction="both")


def test_up_and_down_agree_outside_jump_regions(sweep):
    up = sweep.ascending("up", "amplitude")
    down = sweep.ascending("down", "amplitude")
    inside = np.zeros(up.size, bool)
    for a, b in sweep.hysteresis_hz:
        inside |= (sweep.frequency_hz >= a) & (sweep.frequency_hz <= b)
    np.testing.assert_allclose(up[~inside], down[~inside], rtol=1e-2)


def test_subharmonic_region_found_at_baseline(sweep):
    """The 1/2 subharmonic appears and dies inside 190-330 Hz at baseline.

    On this 5 Hz grid its steep onsets look like jumps: the time method reports them as
    the grid's candidates (confirming them is the exact method's default, see
    tests/test_trust_results.py, where they turn out to be continuous).
    """
    assert sweep.period_changes_hz
    k = sweep.ascending("up", "period_multiple")
    assert 2 in k and k[0] == 1 and k[-1] == 1
    a = sweep.ascending("up", "amplitude")
    assert sweep.jumps_hz and set(detect_jumps(sweep.frequency_hz, a, k)) <= set(
        sweep.jumps_hz)


def test_jump_detector_on_synthetic_data():
    f = np.arange(10.0)
    a = np.array([1, 1.1, 1.2, 1.3, 3.0, 3.1, 3.0, 2.9, 2.8, 2.7])
    assert detect_jumps(f, a) == [3.5]
    smooth = np.exp(-((f - 5) ** 2) / 8)
    assert detect_jumps(f, smooth) == []
    assert hysteresis_regions(f, a, np.where((f >= 4) & (f < 6), 1.3, a)) == [(4.0, 5.0)]


def test_linear_reference_in_result(sweep):
    i = np.argmin(np.abs(sweep.frequency_hz - 250.0))
    assert sweep.linear_amplitude[i] > 0 and sweep.linear_amplitude_paper[i] > 0


def test_exports(sweep, tmp_path):
    from clampband.io import save_dataset

    ds = sweep.to_xarray()
    assert ds["amplitude"].attrs["units"] == "m"
    for ext in ("nc", "csv", "json"):
        path = save_dataset(ds, tmp_path / f"frf.{ext}")
        assert path.stat().st_size > 100
    import xarray as xr

    back = xr.open_dataset(tmp_path / "frf.nc", engine="h5netcdf")
    np.testing.assert_allclose(back["amplitude"].values, ds["amplitude"].values)


@pytest.mark.parametrize("text,ok", [("20:600:1", 581), ("10,20,30", 3), ("5:5:1", 1)])
def test_parse_frequencies(text, ok):
    assert parse_frequencies(text).size == ok


@pytest.mark.parametrize("text,needle", [
    ("0:10:1", "must be > 0"), ("10:5:1", "reversed"), ("10:20:0", "step is 0"),
    ("1:200000:1", "at most 100000"), ("a,b", "not START"), ("", "empty"),
    ("10:nan:1", "finite"), ("-5,10", "must be > 0"),
])
def test_bad_frequencies(text, needle):
    with pytest.raises(ValueError, match=needle):
        parse_frequencies(text)


def test_jump_in_time_runs():
    sim = jump_in_time(JointParameters(), 300.0, 310.0, hold_s=0.05)
    seg = sim.segment_amplitudes()
    assert len(seg) == 3 and all(np.isfinite(seg))
    # 300 Hz (period 2, larger) and 310 Hz (period 1, smaller) differ
    assert seg[0] > 1.3 * seg[1]
    json.dumps(sim.to_json())


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_simulate_json(capsys, tmp_path):
    code, out, _ = run(capsys, "simulate", "--freq", "300", "--json", "--plot",
                       str(tmp_path / "f12.png"), "--out", str(tmp_path / "f12.nc"))
    assert code == 0
    d = json.loads(out)
    for key in ("frequency_hz", "period_multiple", "amplitude_m", "mean_m", "zr_min_m",
                "zr_max_m", "harmonics"):
        assert key in d
    assert d["period_multiple"] == 2
    assert any(abs(h["order"] - 0.5) < 1e-12 for h in d["harmonics"])
    assert (tmp_path / "f12.png").exists() and (tmp_path / "f12.nc").exists()


def test_cli_frf_json(capsys, tmp_path):
    code, out, _ = run(capsys, "frf", "--freqs", "100,150,300", "--direction", "both", "--json",
                       "--out", str(tmp_path / "frf.csv"), "--plot", str(tmp_path / "f13.png"))
    assert code == 0
    d = json.loads(out)
    assert d["frequency_hz"] == [100.0, 150.0, 300.0]
    for side in ("up", "down"):
        assert set(d[side]) >= {"amplitude_m", "mean_m", "period_multiple"}
    assert "jumps_hz" in d and len(d["linear"]["amplitude_m"]) == 3


@pytest.mark.parametrize("argv,needle", [
    (["frf", "--freqs", "0:10:1"], "> 0"),
    (["frf", "--freqs", "10:5:1"], "reversed"),
    (["frf", "--freqs", "10:20:0"], "step is 0"),
    (["frf", "--freqs", "1:200000:1"], "100000"),
    (["frf", "--freqs", "100", "--method", "magic"], "method"),
    (["simulate", "--freq", "-3"], "--freq"),
    (["simulate", "--freq", "nan"], "--freq"),
    (["simulate", "--freq", "100", "--set", "Z_H=0"], "Z_H"),
    (["simulate", "--freq", "100", "--set", "Z_H=-1e-3"], "Z_H"),
    (["jump", "--f1", "300", "--f2", "-1"], "--f2"),
])
def test_cli_dynamic_bad_input(capsys, tmp_path, argv, needle):
    out_file = tmp_path / "out.nc"
    code, out, err = run(capsys, *argv, "--out", str(out_file))
    assert code == 2, err
    assert needle in err and err.count("\n") == 1
    assert not out_file.exists()


def test_identified_contact_changes_the_model(tmp_path, capsys):
    """An identified law enters Eq. (22) through R_f, r_c and k_p."""
    from clampband.dynamics import I_A, I_KP, I_R0, DynamicSystem
    from clampband.fe.identified import IdentifiedContact

    p = JointParameters()
    law = IdentifiedContact(z_r=np.array([1e-6, 1e-4, 1e-3]), R_f=np.full(3, 0.6027),
                            r_c=np.full(3, 5e-4), k_p=5.6e8, k_p_eq14=1.97e9, Rf0=p.Rf0)
    base, ident = DynamicSystem.from_params(p), DynamicSystem.from_params(p, law)
    assert ident.P[I_KP] == 5.6e8 and base.P[I_KP] > 1e9
    assert ident.P[I_A] == pytest.approx(p.R1 - 0.6027 - 5e-4)
    assert ident.P[I_R0] == pytest.approx(base.P[I_R0] - 5e-4)
    path = law.save(tmp_path / "law.json")
    code = main(["simulate", "--freq", "100", "--method", "exact", "--contact", str(path),
                 "--json"])
    out, _ = capsys.readouterr()
    code0 = main(["simulate", "--freq", "100", "--method", "exact", "--json"])
    out0, _ = capsys.readouterr()
    assert code == code0 == 0
    assert json.loads(out)["amplitude_m"] != pytest.approx(json.loads(out0)["amplitude_m"],
                                                           rel=1e-6)
    code = main(["simulate", "--freq", "100", "--contact", str(tmp_path / "none.json")])
    assert code == 2
