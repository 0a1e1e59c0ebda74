"""Calibration recovers known parameters and reports conflicting targets honestly."""

from __future__ import annotations

import tomllib

import pytest

from clampband import JointParameters
from clampband.parameters import load_toml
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
