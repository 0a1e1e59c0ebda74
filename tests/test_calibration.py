"""Calibration recovers known parameters and reports conflicting targets honestly."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import pytest

import clampband
from clampband import JointParameters, ParameterError, presets
from clampband.cli import main
from clampband.parameters import load_toml, save_toml
from clampband.studies.calibration import Target, calibrate
from clampband.studies.features import sweep_features
from clampband.studies.runner import resolve_method

CHEAP = {"f_min": 80.0, "f_max": 200.0, "step": 5.0, "refine_step": 0.5, "direction": "up"}


def test_recovers_known_values(tmp_path):
    truth = JointParameters(l_s=0.3, t0=0.026)
    feats = sweep_features(truth, resolve_method("auto"), CHEAP)
    targets = [Target("lin", "linear_resonance_hz", feats["linear_resonance_hz"], tol=1e-3),
               Target("prim", "resonance_hz", feats["resonance_hz"], tol=1e-3)]
    res = calibrate(targets, ["l_s", "t0"], settings=CHEAP, starts=1)
    assert res.all_met
    assert res.fitted["l_s"] == pytest.approx(0.3, rel=0.01)
    assert res.fitted["t0"] == pytest.approx(0.026, rel=0.03)
    assert res.start["t0"] == pytest.approx(0.02)  # it did move from the baseline
    path = res.save_preset(tmp_path / "fitted.toml")
    p = load_toml(path)
    assert p.l_s == res.fitted["l_s"] and p.t0 == res.fitted["t0"]
    prov = tomllib.loads(path.read_text())["provenance"]
    assert prov["targets"]["prim"]["met"] is True


def test_conflicting_targets_are_reported_not_forced():
    # the two conventions of Eq. (24) cannot both give 242 Hz with any l_s
    targets = [Target("printed", "linear_resonance_hz", 242.0),
               Target("paper", "linear_resonance_paper_hz", 242.0)]
    res = calibrate(targets, ["l_s"], settings=CHEAP, starts=1, max_nfev=10, sub_nfev=6)
    assert not res.all_met
    assert res.met["printed"] != res.met["paper"] or not any(res.met.values())
    assert any("can be met alone" in c or "conflicts" in c for c in res.conflicts)
    assert not res.unreachable


# --- calibrate writes only where --out says ----------------------------------------------

# the cheapest run the command allows: one unknown, one target, a 3-point grid, 1 fit step
CHEAP_CLI = ["calibrate", "--unknown", "l_s", "--target", "linear_resonance=242",
             "--band", "100:120:10", "--max-nfev", "1", "--starts", "1", "--no-explain",
             "--method", "exact", "--quiet"]


def _package_files() -> dict:
    """Every file of the installed package: names; mtime and bytes of the data files.

    (.py sources are compared by name only: other work may edit them while tests run.)
    """
    root = Path(clampband.__file__).parent
    out = {}
    for p in sorted(root.rglob("*")):
        if not p.is_file() or "__pycache__" in p.parts:
            continue
        key = str(p.relative_to(root))
        out[key] = None if p.suffix == ".py" else (p.stat().st_mtime_ns, p.read_bytes())
    return out


def test_calibrate_without_out_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = _package_files()
    code = main(CHEAP_CLI)
    out, err = capsys.readouterr()
    assert code == 0, err
    assert _package_files() == before  # the shipped paper-calibrated.toml is untouched
    assert list(tmp_path.iterdir()) == []
    assert "not saved" in out + err or "--out" in out + err


def test_calibrate_out_writes_there_and_preset_loads_by_path(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = _package_files()
    target = tmp_path / "sets" / "mine.toml"
    code = main([*CHEAP_CLI, "--out", str(target), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert _package_files() == before
    j = json.loads(out)
    assert j["preset"] == str(target) and target.is_file()
    p = presets.get(str(target))
    assert p.l_s == pytest.approx(j["fitted"]["l_s"])
    assert "provenance" in tomllib.loads(target.read_text())
    # the CLI's --preset takes the path too
    code = main(["params", "--preset", str(target), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["parameters"]["l_s"] == pytest.approx(p.l_s)


@pytest.mark.parametrize("args, match", [
    (["--out", "fit.nc"], "--out fit.nc: use a file name ending in .toml"),
    (["--out", "/proc/fit.toml"], "--out /proc/fit.toml: cannot"),
    (["--out", "fit.toml", "--no-save"], "contradict"),
])
def test_calibrate_bad_out_refused_before_computing(capsys, tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("clampband.studies.calibration.calibrate",
                        lambda *a, **k: pytest.fail("computed before checking --out"))
    code = main([*CHEAP_CLI, *args])
    _, err = capsys.readouterr()
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


def test_presets_by_path_and_unknown_name(tmp_path):
    f = tmp_path / "set.toml"
    save_toml(JointParameters(S=30e3), f)
    assert presets.get(f).S == 30e3 and presets.get(str(f)).S == 30e3
    assert presets.get("paper-calibrated") == load_toml(presets.path("paper-calibrated"))
    for name in ("no-such-preset", str(tmp_path / "missing.toml")):
        with pytest.raises(ParameterError) as exc:
            presets.get(name)
        msg = str(exc.value)
        assert "\n" not in msg and "baseline" in msg and "paper-calibrated" in msg, msg


def test_calibrate_text_has_no_nan_for_a_target_not_shown(capsys, tmp_path, monkeypatch):
    """A jump the 100-120 Hz band cannot show: 'none (not shown by the model)', no residual."""
    monkeypatch.chdir(tmp_path)
    args = [a for a in CHEAP_CLI if a != "--quiet"]
    code = main([*args, "--target", "jump_412=412"])
    out, err = capsys.readouterr()
    assert code == 0, err
    line = next(s for s in out.splitlines() if s.strip().startswith("jump_412"))
    assert "not shown by the model" in line and "residual" not in line, line
    assert not re.search(r"\bnan\b", out.lower()), out
