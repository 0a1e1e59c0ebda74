"""CLI: params and static commands, JSON contract, bad input -> one line, exit 2."""

import json
import subprocess
import sys

import pytest

from clampband.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("preset", ["baseline", "specimen"])
def test_params_json(capsys, preset):
    code, out, _ = run(capsys, "params", "--preset", preset, "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) >= {"parameters", "derived", "checks"}
    assert set(d["derived"]) >= {"A", "I_r", "I_p", "beta", "m", "m_r", "k_s", "k_r", "k_p",
                                 "r0", "t_r", "t_f", "c", "c_r_open", "c_r_closed"}
    assert d["checks"]["self_lock_angle_deg"] == pytest.approx(7.125, abs=1e-3)
    assert d["parameters"]["alpha"] == 15.0


def test_set_overrides(capsys):
    code, out, _ = run(capsys, "params", "--set", "t0=0.025", "--set", "alpha=12", "--json")
    d = json.loads(out)
    assert d["parameters"]["t0"] == 0.025 and d["parameters"]["alpha"] == 12.0
    # a changed value is not credited to the paper's table; an unchanged one is
    assert d["sources"]["alpha"].startswith("this run's value") and "15" in d["sources"]["alpha"]
    assert not d["sources"]["S"].startswith("this run's value")


def test_config_file(capsys, tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[parameters]\nS = 30000.0\n")
    code, out, _ = run(capsys, "params", "--config", str(f), "--json")
    assert json.loads(out)["parameters"]["S"] == 30000.0


@pytest.mark.parametrize("preset,load", [("specimen", "8e3"), ("specimen-0.7", "15e3")])
def test_static_json_and_plot(capsys, tmp_path, preset, load):
    png = tmp_path / "fig11.png"
    code, out, err = run(capsys, "static", "--preset", preset, "--load-max", load, "--json",
                         "--plot", str(png))
    assert code == 0
    d = json.loads(out)
    for key in ("T_N", "Z_R_m", "Z_R_extensometer_m", "phase", "slip_capacity_N",
                "Z_R_at_zero_load_m"):
        assert key in d
    assert len(d["T_N"]) == len(d["Z_R_m"]) == len(d["phase"])
    assert png.stat().st_size > 10_000


def test_static_warns_past_capacity(capsys):
    code, out, err = run(capsys, "static", "--preset", "specimen", "--load-max", "9e3", "--json")
    assert code == 0 and "slip capacity" in err
    json.loads(out)  # stdout is still one JSON object


@pytest.mark.parametrize("argv,needle", [
    (["params", "--set", "nu=0.7"], "nu"),
    (["params", "--set", "t00=1"], "did you mean 't0'"),
    (["params", "--set", "E=71.7e6"], "MPa"),
    (["params", "--set", "alpha=5"], "self-locking"),
    (["params", "--set", "S=nan"], "finite"),
    (["params", "--set", "R3=0.7"], "R3"),
    (["params", "--preset", "nope"], "unknown preset"),
    (["static", "--load-max", "-1"], "load_max"),
    (["static", "--bogus"], "bogus"),
])
def test_bad_input_one_line_exit_2(capsys, tmp_path, argv, needle):
    png = tmp_path / "x.png"
    code, out, err = run(capsys, *argv, "--plot", str(png)) if argv[0] == "static" else run(
        capsys, *argv)
    assert code == 2
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert not png.exists()


def test_subprocess_exit_code_no_traceback():
    r = subprocess.run([sys.executable, "-m", "clampband", "params", "--set", "nu=0.9"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stdout == "" and "Traceback" not in r.stderr and r.stderr.startswith("error:")
