"""The study and calibrate commands: JSON shapes and one-line errors (exit 2)."""

from __future__ import annotations

import json
import time

import pytest

from clampband.cli import main


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err):
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error:"), err


@pytest.mark.parametrize("args, match", [
    (["study", "run", "--grid", "alfa=10:20:1", "--serial"], "unknown parameter 'alfa'"),
    (["study", "run", "--grid", "alpha=20:10:1", "--serial"], "empty range"),
    (["study", "run", "--grid", "alpha", "--serial"], "SYM=START:STOP:STEP"),
    (["study", "wedge", "--alpha", "10:20:0", "--serial"], "empty range"),
    (["study", "preload", "--S", "", "--serial"], "empty"),
    (["study", "uq", "--samples", "0", "--serial"], "--samples 0"),
    (["study", "uq", "--samples", "-3", "--serial"], "--samples -3"),
    (["calibrate", "--unknown", "R9", "--no-save"], "unknown parameter 'R9'"),
    (["calibrate", "--target", "foo=3", "--no-save"], "unknown target"),
])
def test_bad_input_is_one_line_exit_2(capsys, args, match):
    code, out, err = run(capsys, *args)
    one_line_error(code, err)
    assert match in err
    assert out == ""


def test_bad_distribution_file(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[inputs.mu]\ndistribution = "uniform"\nlow = 0.2\nhigh = 0.1\n')
    code, _, err = run(capsys, "study", "uq", "--samples", "4", "--inputs", str(f), "--serial")
    one_line_error(code, err)
    assert "low = 0.2 must be < high = 0.1" in err


def test_unreachable_scheduler_is_quick(capsys, monkeypatch):
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    code, _, err = run(capsys, "study", "wedge", "--alpha", "12,14",
                       "--scheduler", "tcp://127.0.0.1:9")
    one_line_error(code, err)
    assert "cannot reach the Dask scheduler" in err
    assert time.perf_counter() - t0 < 15
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://127.0.0.1:9")
    code, _, err = run(capsys, "study", "preload", "--S", "20e3")
    one_line_error(code, err)


def test_wedge_json_follows_fig15_trend(capsys, tmp_path):
    code, out, err = run(capsys, "study", "wedge", "--alpha", "11,19", "--band", "80:200:5",
                         "--serial", "--no-cache", "--json", "--plot", str(tmp_path / "w.png"))
    assert code == 0, err
    j = json.loads(out)
    assert set(j) == {"alpha_deg", "resonance_hz", "resonance_amplitude_m", "status",
                      "n_failed_points"}
    assert j["status"] == ["ok"] * len(j["alpha_deg"])
    assert j["alpha_deg"] == [11.0, 19.0]
    # Fig. 15: the resonance frequency falls and the amplitude rises with alpha
    assert j["resonance_hz"][1] < j["resonance_hz"][0]
    assert j["resonance_amplitude_m"][1] > j["resonance_amplitude_m"][0]
    assert (tmp_path / "w.png").stat().st_size > 1000


def test_preload_json_and_plot(capsys, tmp_path):
    png = tmp_path / "fig16.png"
    nc = tmp_path / "fig16.nc"
    code, out, err = run(capsys, "study", "preload", "--S", "10e3,40e3", "--freqs", "60,500",
                         "--serial", "--no-cache", "--json", "--plot", str(png),
                         "--out", str(nc))
    assert code == 0, err
    j = json.loads(out)
    assert set(j) == {"S_N", "frequency_hz", "amplitude_m", "status", "n_failed_points"}
    assert j["frequency_hz"] == [60.0, 500.0]
    assert len(j["amplitude_m"]) == 2 and len(j["amplitude_m"][0]) == 2
    assert png.stat().st_size > 1000
    import xarray as xr

    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds["amplitude_m"].attrs["units"] == "m"


def test_uq_cli_small(capsys, tmp_path):
    f = tmp_path / "in.toml"
    f.write_text('seed = 2\n[inputs.S]\ndistribution = "normal"\nmean = 25e3\nstd = 2e3\n')
    code, out, err = run(capsys, "study", "uq", "--samples", "2", "--inputs", str(f),
                         "--band", "100:150:10", "--serial", "--no-cache", "--json",
                         "--plot", str(tmp_path / "uq.png"))
    assert code == 0, err
    j = json.loads(out)
    assert j["samples"] in (2, 2 * (1 + 2))
    assert "resonance_hz" in j["features"]


def test_study_json_and_table_carry_each_case_status():
    """A partial case says so in the JSON (status, failed points) and in its table row."""
    import xarray as xr

    from clampband.cli.study_cmd import _marked
    from clampband.studies.paper_studies import preload_json, wedge_json

    partial = "partial: 3 of 117 steady states did not converge (left out of the features)"
    ds = xr.Dataset({"resonance_hz": ("alpha", [123.5, 122.9]),
                     "resonance_amplitude_m": ("alpha", [6.4e-3, 6.5e-3]),
                     "status": ("alpha", ["ok", partial]),
                     "n_failed_points": ("alpha", [0, 3])}, coords={"alpha": [10.0, 11.0]})
    j = wedge_json(ds)
    assert j["status"] == ["ok", partial] and j["n_failed_points"] == [0, 3]
    assert _marked("ok") == "" and partial in _marked(partial)
    pre = xr.Dataset({"amplitude_m": (("S", "frequency"), [[1e-3, 2e-3], [1.1e-3, 2.1e-3]]),
                      "status": ("S", [partial, "ok"]), "n_failed_points": ("S", [1, 0])},
                     coords={"S": [10e3, 20e3], "frequency": [60.0, 120.0]})
    jp = preload_json(pre)
    assert jp["status"] == [partial, "ok"] and jp["n_failed_points"] == [1, 0]
