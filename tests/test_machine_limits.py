"""A job too big for the machine is refused before it starts, with one line and the numbers;
failed points of the structure and sector sweeps carry no numbers and CF status flags."""

import json
import resource
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest
import xarray as xr

from clampband import JointParameters
from clampband import resources as R
from clampband.cli import main
from clampband.errors import InputError
from clampband.structures.coupling import coupled_system
from clampband.structures.model import StructureModel


def _chain(n: int) -> StructureModel:
    """A free spring-mass chain of ``n`` DOFs, interface at the first (1000 kg in all)."""
    k = 1e8 * n
    K = np.zeros((n, n))
    i = np.arange(n - 1)
    K[i, i] += k
    K[i + 1, i + 1] += k
    K[i, i + 1] -= k
    K[i + 1, i] -= k
    return StructureModel(M=np.eye(n) * (1000.0 / n), K=K, interface=(0,),
                          dof_names=tuple(f"q{j}" for j in range(n)), name="chain")


def test_output_rows_take_memory_of_one_square_matrix():
    """The rows of the coupled system's DOFs are views of one identity: n^2, not n^3."""
    n = 400
    cm = coupled_system(JointParameters(), _chain(n))
    tracemalloc.start()
    rows = cm.output_rows()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(rows) >= n
    assert peak < 4 * 8 * (n + 1) ** 2  # n^3 would be 400 times more


def test_available_memory_follows_the_address_space_limit():
    """Under ``ulimit -v`` the room is the limit less what the process already maps."""
    limit = 3 * 2**30
    code = ("import resource; from clampband.resources import available_memory as a; "
            f"resource.setrlimit(resource.RLIMIT_AS, ({limit}, resource.RLIM_INFINITY)); "
            "print(a())")
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY and hard < limit:
        pytest.skip("the hard limit is below the test's")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    room = float(out)
    assert 0 < room < limit
    assert room <= R.available_memory() + 1.0


def test_solver_refuses_a_system_beyond_the_memory(monkeypatch):
    """The exact solver's measured n^2 cost against the memory there is: refused in one
    line naming the DOFs, the estimate and the room, before any computing."""
    from clampband.solvers.base import get_solver

    cm = coupled_system(JointParameters(), _chain(80))
    need = get_solver("exact").memory_bytes(cm.system.n_dofs)
    assert need == pytest.approx(1800.0 * 81 ** 2)
    monkeypatch.setattr(R, "available_memory", lambda: need)  # 80 % of it is usable
    with pytest.raises(InputError) as e:
        get_solver("exact")(cm.system, 1e-3)
    msg = str(e.value)
    assert "81 DOFs" in msg and "GiB of memory" in msg and "available" in msg
    assert "structure reduce" in msg and "\n" not in msg
    monkeypatch.setattr(R, "available_memory", lambda: 2 * need)
    get_solver("exact")(cm.system, 1e-3)  # fits: made


def test_cli_refuses_a_payload_beyond_the_memory(tmp_path, monkeypatch, capsys):
    s = _chain(120)
    path = tmp_path / "chain.npz"
    np.savez(path, M=s.M, K=s.K, interface=np.array([0]))
    monkeypatch.setattr(R, "available_memory", lambda: 1e6)
    out_nc = tmp_path / "o.nc"
    code = main(["frf", "--freqs", "100", "--method", "exact", "--payload", str(path),
                 "--out", str(out_nc), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1 and "needs about" in err and "available" in err
    assert not out_nc.exists()


def test_study_workers_beyond_the_machine_are_refused(capsys):
    """Thousands of local workers exhaust the open files (then Dask hangs): refused."""
    from clampband.studies.backends import max_local_workers

    code = main(["study", "wedge", "--workers", "10000", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "workers = 10000" in err and f"1 to {max_local_workers()}" in err


@pytest.mark.parametrize("model", [["--payload", "two-mass"], ["--sectors", "4"]])
def test_failed_points_of_structure_and_sector_sweeps_carry_no_numbers(model, tmp_path,
                                                                       capsys):
    """A point whose budget runs out: period multiple null / NaN, status a CF flag."""
    out_nc = tmp_path / "o.nc"
    code = main(["frf", "--freqs", "100,200", "--direction", "up", "--method", "time",
                 "--budget", "0.001", *model, "--json", "--out", str(out_nc), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 1 and "Traceback" not in err
    d = json.loads(out)
    sw = d["sweeps"][0]
    assert sw["status"] == ["computation budget exhausted"] * 2
    # each failed point says why, as the axisymmetric sweep's do
    assert [f["frequency_hz"] for f in d["failed"]] == [100.0, 200.0]
    assert all("budget" in f["message"] and "Hz" in f["message"] for f in d["failed"])
    assert sw["period_multiple"] == [None, None]
    ds = xr.open_dataset(out_nc)
    assert np.all(np.isnan(ds["period_multiple"].values))
    meanings = ds["status"].attrs["flag_meanings"].split()
    flags = list(ds["status"].attrs["flag_values"])
    codes = np.ravel(ds["status"].values)
    assert [meanings[flags.index(int(c))] for c in codes] == ["budget_exhausted"] * 2
    ds.close()


def test_branch_not_followed_to_its_end_exits_1_after_its_outputs(monkeypatch, tmp_path,
                                                                 capsys):
    """A branch stopped by the step limit (as by a failed corrector) is written with its
    reason and ``ended_early``, and the command says so and exits 1 (not 0)."""
    from dataclasses import replace

    from clampband.analysis import branches as BR

    real = BR.default_settings
    monkeypatch.setattr(BR, "default_settings", lambda m: replace(real(m), max_steps=3))
    out_json = tmp_path / "b.json"
    code = main(["branch", "--from", "100", "--to", "110", "--no-subharmonics",
                 "--json", "--quiet", "--out", str(out_json)])
    out, err = capsys.readouterr()
    assert code == 1 and err.count("\n") == 1
    assert "ended before a bound" in err and "step limit (3)" in err
    b = json.loads(out)["branches"][0]
    assert b["ended_early"] is True and b["end_reason"].startswith("step limit")
    assert out_json.exists()
    # followed to the bound: exit 0, not ended early
    monkeypatch.setattr(BR, "default_settings", real)
    code = main(["branch", "--from", "100", "--to", "110", "--no-subharmonics",
                 "--json", "--quiet"])
    out, _ = capsys.readouterr()
    assert code == 0 and json.loads(out)["branches"][0]["ended_early"] is False


def test_a_long_job_says_how_long_before_it_starts(monkeypatch):
    """The solver's cost measured against the size (benchmarks/size_scaling.py), scaled by
    this machine's speed: one line on stderr before a job estimated beyond the threshold."""
    import io

    from clampband.analysis import stepping
    from clampband.solvers.base import get_solver

    cls = get_solver("exact")
    cm = coupled_system(JointParameters(), _chain(80))
    each = cls.seconds_per_frequency(cm.system.n_dofs)
    assert each > 0
    out = io.StringIO()
    monkeypatch.setattr(stepping, "ANNOUNCE_ABOVE_S", 0.0)
    total = stepping.announce_estimate(cls, cm.system, 40, "coupled sweep", True, out)
    assert total == pytest.approx(40 * each)
    line = out.getvalue()
    assert line.count("\n") == 1 and "40 steady states of 81 DOFs" in line
    assert "about" in line and "structure reduce" in line
    quiet = io.StringIO()
    stepping.announce_estimate(cls, cm.system, 40, "coupled sweep", False, quiet)
    assert quiet.getvalue() == ""
    monkeypatch.setattr(stepping, "ANNOUNCE_ABOVE_S", 1e9)  # a short job: nothing said
    stepping.announce_estimate(cls, cm.system, 40, "coupled sweep", True, quiet)
    assert quiet.getvalue() == ""


def test_the_coupled_sweep_announces_its_estimate(monkeypatch, capsys, tmp_path):
    from clampband.analysis import stepping

    path = tmp_path / "chain.npz"
    s = _chain(60)
    np.savez(path, M=s.M, K=s.K, interface=np.array([0]),
             modal_damping=np.array([0.0, 0.02]))
    monkeypatch.setattr(stepping, "ANNOUNCE_ABOVE_S", 0.0)
    code = main(["frf", "--freqs", "100", "--payload", str(path), "--method", "exact",
                 "--direction", "up"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "coupled sweep: 1 steady state of 61 DOFs with method 'exact': about" in err
