"""``clampband sine``: JSON contract, files, bad input -> one line, exit 2."""

import json
import tomllib
from pathlib import Path

import pytest

from clampband import examples
from clampband.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_stepped_with_limits_json_plot_and_netcdf(capsys, tmp_path):
    png, nc = tmp_path / "s.png", tmp_path / "s.nc"
    code, out, _ = run(capsys, "sine", "--spec", examples.path("qualification"),
                       "--stepped", "--limits", examples.path("default"), "--json",
                       "--points-per-octave", "12", "--plot", png, "--out", nc, "--quiet")
    assert code == 0
    d = json.loads(out)
    keys = {"frequency_hz", "input_g", "payload_g", "interface_force_N", "zr_max_m",
            "slip_margin_N", "notched_input_g", "gap_margin_N", "amplification"}
    assert keys <= set(d)
    n = len(d["frequency_hz"])
    assert all(len(d[k]) == n for k in keys)
    assert d["notching"]["notches"] and "swept" not in d
    assert d["spec"]["name"] == "illustrative-qualification" and len(d["spec"]["bands"]) == 2
    assert max(d["notched_response"]["payload_g"]) <= 1.5 * (1 + 1e-9)
    assert png.stat().st_size > 10_000
    import xarray as xr

    ds = xr.open_dataset(nc, engine="h5netcdf")
    assert ds["payload_g"].attrs["units"] == "g" and "notched_input_g" in ds


def test_swept_json(capsys, tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('name = "short"\n[[band]]\nf_lo_hz = 20.0\nf_hi_hz = 24.0\nlevel = 0.5\n'
                    'unit = "g"\n')
    code, out, _ = run(capsys, "sine", "--spec", spec, "--sweep-rate", "8", "--json",
                       "--direction", "up", "--quiet")
    assert code == 0
    d = json.loads(out)
    sw = d["swept"]["up"]
    assert sw["rate_oct_per_min"] == 8.0 and sw["cycles"] == 43
    assert abs(max(sw["payload_g"]) / max(d["payload_g"]) - 1) < 0.02
    code, out, _ = run(capsys, "sine", "--spec", spec, "--sweep-rate", "8", "--quiet",
                       "--direction", "up")
    assert code == 0 and "swept sine up 8 oct/min" in out


@pytest.mark.parametrize("body,needle", [
    ('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "gs"\n', "band 1 (5-10 Hz): unit"),
    ('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = 1\nunit = "g"\n'
     '[[band]]\nf_lo_hz = 9\nf_hi_hz = 20\nlevel = 1\nunit = "g"\n', "band 2 (9-20 Hz): overlaps"),
    ('[[band]]\nf_lo_hz = 5\nf_hi_hz = 10\nlevel = -2\nunit = "mm"\n', "must be > 0"),
])
def test_bad_spec_one_line_exit_2(capsys, tmp_path, body, needle):
    spec = tmp_path / "bad.toml"
    spec.write_text(body)
    code, out, err = run(capsys, "sine", "--spec", spec, "--stepped")
    assert code == 2 and out == ""
    assert needle in err and err.count("\n") == 1


@pytest.mark.parametrize("args,needle", [
    (["--sweep-rate", "0"], "--sweep-rate"),
    (["--out", "x.csv"], "--out"),
    (["--plot", "x.jpg"], "--plot"),
    (["--limits", "/nonexistent/l.toml"], "does not exist"),
    (["--limits", "strict"], "known: default"),
])
def test_bad_options(capsys, args, needle):
    code, _, err = run(capsys, "sine", "--spec", "paper", "--stepped", *args)
    assert code == 2 and needle in err and err.count("\n") == 1


def test_shipped_examples_by_name_from_any_folder(capsys, tmp_path, monkeypatch):
    """``--spec acceptance --limits default`` work outside the repository root."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "sine", "--spec", "acceptance", "--limits", "default",
                         "--stepped", "--points-per-octave", "4", "--json", "--quiet")
    assert code == 0, err
    d = json.loads(out)
    assert d["spec"]["name"] == "illustrative-acceptance" and "notching" in d
    code, out, _ = run(capsys, "sine", "--spec", "qualification", "--stepped",
                       "--points-per-octave", "4", "--json", "--quiet")
    assert code == 0 and json.loads(out)["spec"]["name"] == "illustrative-qualification"


def test_unknown_spec_name_lists_the_known_ones_in_one_line(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "sine", "--spec", "acceptence", "--stepped")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "--spec acceptence" in err and "known: paper, acceptance, qualification" in err


def test_a_spec_path_still_works_and_wins_over_a_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "acceptance").write_text('name = "mine"\n[[band]]\nf_lo_hz = 20.0\n'
                                         'f_hi_hz = 24.0\nlevel = 0.5\nunit = "g"\n')
    code, out, _ = run(capsys, "sine", "--spec", "acceptance", "--stepped", "--json",
                       "--points-per-octave", "4", "--quiet")
    assert code == 0 and json.loads(out)["spec"]["name"] == "mine"


def test_examples_are_package_data_only():
    """The examples ship inside the package (package-data), with no copy at the top."""
    for name in examples.names():
        assert examples.path(name).is_file(), name
    assert set(examples.names("spec")) == {"acceptance", "qualification"}
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "examples/*.toml" in data["tool"]["setuptools"]["package-data"]["clampband"]
    assert not list(ROOT.glob("examples/*.toml"))
