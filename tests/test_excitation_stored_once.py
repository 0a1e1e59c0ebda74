"""The base excitation is stored once, apart from the joint.

``JointParameters`` describes the joint; the amplitude ``Z_H`` is the excitation's
(:class:`~clampband.model.excitation.HarmonicBase`), carried by a ``DynamicSystem``
and mirrored into its packed ``P`` for the kernels in one place only.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from clampband import JointParameters
from clampband.cli import main
from clampband.dynamics import I_ZH, DynamicSystem
from clampband.errors import InputError
from clampband.model.excitation import (
    EXCITATION_FIELDS,
    PAPER_AMPLITUDE_M,
    PAPER_EXCITATION,
    HarmonicBase,
)
from clampband.parameters import FIELDS, ParameterError, load_toml
from clampband.solvers.base import get_solver
from clampband.studies.runner import Study, run_study

P0 = JointParameters()


def test_the_joint_has_no_excitation_field():
    assert "Z_H" not in FIELDS and "Z_H" in EXCITATION_FIELDS
    assert "Z_H" not in P0.to_dict()
    with pytest.raises(ParameterError, match="not a joint parameter"):
        P0.replace(Z_H=2e-3)


def test_a_parameter_file_with_Z_H_is_refused_in_one_line(tmp_path):
    f = tmp_path / "old.toml"
    f.write_text("S = 20000.0\nZ_H = 0.001\n")
    with pytest.raises(ParameterError) as err:
        load_toml(f)
    msg = str(err.value)
    assert "\n" not in msg and "Z_H" in msg and "not a joint parameter" in msg


def test_the_system_carries_its_excitation_and_P_mirrors_it():
    s = DynamicSystem.from_params(P0)
    assert s.excitation == PAPER_EXCITATION and s.amplitude_m == PAPER_AMPLITUDE_M == 1e-3
    assert s.P[I_ZH] == s.amplitude_m
    t = s.with_amplitude(2e-3)
    assert t.excitation == HarmonicBase(2e-3) and t.P[I_ZH] == 2e-3
    assert t.params is s.params  # the joint is unchanged: no re-derivation
    np.testing.assert_array_equal(np.delete(t.P, I_ZH), np.delete(s.P, I_ZH))
    u = DynamicSystem.from_params(P0, excitation=HarmonicBase(2e-3))
    np.testing.assert_array_equal(u.P, t.P)


def test_a_system_whose_P_disagrees_with_its_excitation_is_refused():
    s = DynamicSystem.from_params(P0)
    P = s.P.copy()
    P[I_ZH] = 2e-3
    with pytest.raises(InputError, match="differs from its excitation"):
        DynamicSystem(params=s.params, P=P, rest=s.rest)  # excitation: the paper's 1 mm


def test_a_solver_given_an_excitation_runs_the_system_under_it():
    s = DynamicSystem.from_params(P0)
    solver = get_solver("exact")(s, excitation=2e-3)
    assert solver.system.amplitude_m == 2e-3 and solver.excitation.amplitude_m == 2e-3
    assert get_solver("exact")(s).excitation is s.excitation


@pytest.mark.parametrize("method", ["exact", "time", "hbm"])
def test_the_excitation_reaches_every_solver(method):
    """With the joint closed (1 and 2 nm) Eq. (22) is linear: twice the excitation, twice the
    response; the default is the paper's 1 mm, bit for bit the explicit one."""
    base = DynamicSystem.from_params(P0, excitation=1e-9)
    a = get_solver(method)(base).solve(171.0)
    b = get_solver(method)(base, excitation=2e-9).solve(171.0)
    assert a.ok and b.ok
    amp = [0.5 * np.ptp(ss.x[:, 0]) for ss in (a, b)]
    assert amp[1] == pytest.approx(2.0 * amp[0], rel=1e-6)
    if method == "exact":
        d = get_solver(method)(DynamicSystem.from_params(P0)).solve(122.0)
        e = get_solver(method)(DynamicSystem.from_params(P0, excitation=1e-3)).solve(122.0)
        np.testing.assert_array_equal(d.x, e.x)


def test_a_study_grid_over_Z_H_varies_the_excitation_not_the_joint():
    st = Study.grid_study({"Z_H": [1e-9, 2e-9]}, "steady", {"freqs": [171.0]},
                          method="exact")
    assert [e.amplitude_m for _, e in st.cases()] == [1e-9, 2e-9]
    assert all(p == P0 for p in st.parameter_sets())
    ds = run_study(st, backend="serial", cache=False).dataset
    assert ds["Z_H"].attrs["units"] == "m"
    a = ds["amplitude_m"].values.ravel()
    assert a[1] == pytest.approx(2.0 * a[0], rel=1e-6)


def test_cli_set_Z_H_is_the_excitation(capsys):
    assert main(["simulate", "--freq", "171", "--json", "--set", "Z_H=2e-9"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["Z_H_m"] == 2e-9 and out["zr_max_m"] < 0.0  # closed: linear
    assert main(["simulate", "--freq", "171", "--json", "--set", "Z_H=1e-9"]) == 0
    half = json.loads(capsys.readouterr().out)
    assert out["amplitude_m"] == pytest.approx(2.0 * half["amplitude_m"], rel=1e-6)
    assert main(["params", "--json", "--set", "Z_H=2e-3"]) == 0
    assert json.loads(capsys.readouterr().out)["excitation"]["Z_H"] == 2e-3


def test_cli_Z_H_on_a_command_without_excitation_is_one_line(capsys):
    assert main(["static", "--set", "Z_H=2e-3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has no base excitation" in err
    assert main(["static", "--set", "Z_H=1e-3"]) == 2  # even at the paper's value
    assert "has no base excitation" in capsys.readouterr().err
    assert main(["simulate", "--freq", "100", "--set", "Z_H=abc"]) == 2
    assert "Z_H" in capsys.readouterr().err
