"""Branches of Eq. (22): shooting (exact map) vs HBM vs time integration; bifurcations vs sweeps."""

import numpy as np
import pytest

from clampband import JointParameters
from clampband.analysis.branches import (
    HBMProblem,
    ShootingProblem,
    frequency_response_branches,
    hbm_start,
    start_from_time,
)
from clampband.analysis.continuation import ContinuationSettings, continue_branch
from clampband.cli import main


@pytest.fixture(scope="module")
def shooting_set():
    return frequency_response_branches(JointParameters(), 190.0, 320.0, "shooting")


def test_shooting_finds_the_subharmonic_region_of_the_sweeps(shooting_set):
    """Sweeps (time solver, 1 Hz steps): period doubling ~213.5 Hz, period-2 dies ~302.5 Hz."""
    pds = shooting_set.period_doublings_hz
    assert any(abs(v - 213.5) <= 1.0 for v in pds), pds
    assert any(abs(v - 302.5) <= 1.0 for v in pds), pds
    k2 = [b for b in shooting_set.branches if b.period_multiple == 2]
    assert k2 and "reconnected" in k2[0].end_reason
    main_b = shooting_set.branches[0]
    mid = (main_b.value > 230) & (main_b.value < 290)
    assert not main_b.stable[mid].any()  # period-1 unstable between the doublings
    assert k2[0].stable[(k2[0].value > 230) & (k2[0].value < 290)].all()


def test_hbm_shooting_and_time_agree_on_stable_parts():
    p = JointParameters()
    f = 150.0
    ss = start_from_time(p, f)
    amp_t = 0.5 * np.ptp(ss.x[:, 0])
    hp = HBMProblem(p, 20, stability=False)
    br = continue_branch(hp, hbm_start(hp, ss), f / 100, (1.4, 1.6),
                         ContinuationSettings(max_steps=3))
    amp_h = br.amplitude[0]
    sp = ShootingProblem(p)
    bs = continue_branch(sp, ss.x0 / sp.scale, f / 100, (1.4, 1.6),
                         ContinuationSettings(max_steps=3))
    amp_s = bs.amplitude[0]
    # HBM truncation at H = 20 < 0.2 %; atan (eps = 1e-4) vs set-valued friction ~0.3 %
    assert abs(amp_h - amp_t) / amp_t < 3e-3
    assert abs(amp_s - amp_t) / amp_t < 5e-3
    assert bs.stable[0]


def test_continuation_in_ZH_grows_from_the_linear_response():
    """Z_H is the excitation's (not the joint's): continuation in it from 10 um to 1 mm."""
    p = JointParameters()
    f = 122.0
    ss = start_from_time(p, f, excitation=1e-5)
    prob = ShootingProblem(p, parameter="Z_H", frequency_hz=f, excitation=1e-5)
    br = continue_branch(prob, ss.x0 / prob.scale, 1.0, (1.0, 100.0),
                         ContinuationSettings(ds=0.05, ds_max=2.0, max_steps=400))
    assert br.value[-1] >= 1e-3 * 0.99
    ratio = br.amplitude / br.value
    assert ratio[0] < ratio[-1]  # the joint opens: softer, closer to resonance at 122 Hz


def test_cli_branch_errors_exit_2(capsys):
    assert main(["branch", "--from", "300", "--to", "200"]) == 2
    assert main(["branch", "--harmonics", "0"]) == 2
    assert main(["branch", "--method", "shooting", "--harmonics", "5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 3


def test_cli_branch_json(capsys):
    import json

    assert main(["branch", "--method", "shooting", "--from", "200", "--to", "230",
                 "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"branches", "folds_hz", "period_doublings_hz"} <= set(out)
    b = out["branches"][0]
    assert b["period_multiple"] == 1 and len(b["frequency_hz"]) == len(b["stable"])
