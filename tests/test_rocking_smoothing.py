"""The rocking sector model has its own converged friction smoothing.

The axial ``eps`` (1e-4 m/s) is converged for the paper's axial case only; a rocking
sector slides slowly, so under a lateral input the sector model's joint elements take
``eps_rocking`` (1e-6 m/s). Checked against a ten times smaller smoothing.
"""

from __future__ import annotations

import json

import pytest

from clampband import api
from clampband.cli import main
from clampband.model.bending import bending_system
from clampband.model.paper import paper_system
from clampband.parameters import JointParameters
from clampband.structures.coupling import coupled_bending_system, coupled_system

P = JointParameters()
FREQS = (30.0, 32.0, 34.0, 36.0, 38.0, 40.0)  # up to where 1e-4 m/s was 12 % off


@pytest.mark.parametrize("axes, expected", [("axial", "eps"), ("lateral", "eps_rocking"),
                                            ("both", "eps_rocking")])
def test_each_model_takes_its_smoothing(axes, expected):
    p = P.replace(eps=3e-5, eps_rocking=2e-7)
    assert {j.eps for j in bending_system(p, 8, axes).system.joints} == \
        {getattr(p, expected)}
    assert {j.eps for j in coupled_bending_system(p, None, None, 8, axes).system.joints} \
        == {getattr(p, expected)}
    for system in (paper_system(p), coupled_system(p, "two-mass").system):  # axial input
        assert {j.eps for j in system.joints} == {p.eps}


def _rocking_at_40_hz(p, sectors=16):
    sw = api.bending_sweep(p, FREQS, sectors, "lateral", accel_g=0.5, direction="up",
                           method="time").sweeps[0]
    assert all(sw.converged)
    return float(sw.rocking_deg[-1])


def test_the_rocking_default_is_converged_and_the_axial_one_is_not_there():
    ref = _rocking_at_40_hz(P.replace(eps_rocking=1e-7))
    assert abs(_rocking_at_40_hz(P) / ref - 1) < 5e-3  # measured 0.09 %
    assert abs(_rocking_at_40_hz(P.replace(eps_rocking=P.eps)) / ref - 1) > 0.05  # 11.8 %


def test_the_sweep_says_which_smoothing_it_used(capsys, tmp_path):
    out = tmp_path / "r.nc"
    argv = ["frf", "--freqs", "40", "--direction", "up", "--sectors", "4", "--input",
            "lateral", "--accel", "0.2", "--json", "--quiet"]
    assert main(argv + ["--out", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["eps_m_per_s"] == P.eps_rocking
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.attrs["eps_m_per_s"] == P.eps_rocking
    assert main(argv + ["--set", "eps_rocking=3e-6"]) == 0
    assert json.loads(capsys.readouterr().out)["eps_m_per_s"] == 3e-6
    assert main(argv + ["--method", "exact"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["eps_m_per_s"] is None  # no smoothing


def test_eps_rocking_is_checked_like_every_parameter(capsys):
    assert main(["params", "--set", "eps_rocking=-1"]) == 2
    err = capsys.readouterr().err
    assert "eps_rocking" in err and err.count("\n") == 1

