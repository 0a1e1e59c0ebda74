"""pyHarm (pyharm-os 1.2.2, in its own venv) and clampband's HBM agree on the shared system.

The system both express (benchmarks/peer_pyharm.py): Eq. (22) with mu = 0, the
flange damping held at its closed value, k_p as a penalty unilateral gap. The
period-1 amplitudes must agree within 0.5 % at 100, 122 and 400 Hz. Skips only
when the venv cannot be built (no registry, pip failure). Runs by default: with
the venv in place it takes about 15 s (the venv is built once per machine, about
a minute and a half, in ~/.cache/clampband-bench or $CLAMPBAND_PYHARM_VENV).
"""

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "peer_pyharm.py"


@pytest.fixture(scope="module")
def peer():
    spec = importlib.util.spec_from_file_location("peer_pyharm", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ok, why = mod.ensure_venv()
    if not ok:
        pytest.skip(f"pyHarm venv cannot be built: {why}")
    return mod


def test_pyharm_and_clampband_amplitudes_agree(peer):
    from clampband import JointParameters
    from clampband.solvers.hbm import HarmonicBalance

    params = JointParameters().replace(mu=0.0)
    system = peer.constant_damping_system(params)
    H, f1, f2 = 10, 90.0, 410.0
    job = peer.pyharm_job(system, H, f1, f2, HarmonicBalance(system, H).N, repeat=1)
    res = peer.run_pyharm(job)
    assert res["points"] > 20
    branch, prob = peer.clampband_branch(params, system, H, f1, f2)
    checks = peer.agreement(prob, branch, res)
    assert [round(f) for f, *_ in checks] == [100, 122, 400]
    for f, ours, theirs, rel in checks:
        assert abs(f - round(f)) < 2.0
        assert rel < peer.TOLERANCE, (f, ours, theirs)


def test_constant_damping_system_is_what_pyharm_is_given(peer):
    import numpy as np

    from clampband import JointParameters
    from clampband.dynamics import I_CRC, I_CRO, DynamicSystem

    params = JointParameters().replace(mu=0.0)
    paper = DynamicSystem.from_params(params)
    const = peer.constant_damping_system(params)
    assert const.P[I_CRO] == const.P[I_CRC] == paper.P[I_CRC] != paper.P[I_CRO]
    job = peer.pyharm_job(const, 5, 20.0, 600.0, 256)
    # q = -z_r: the coupling terms change sign, the diagonal does not
    K = np.array(job["K"])
    Kp = paper.matrices(closed=False)[2]
    assert K[0, 1] == -Kp[0, 1] and K[1, 1] == Kp[1, 1]
    assert np.array(job["C"])[1, 1] == paper.P[I_CRC]
    with pytest.raises(ValueError, match="mu = 0"):
        peer.pyharm_job(DynamicSystem.from_params(JointParameters()), 5, 20.0, 600.0, 256)
