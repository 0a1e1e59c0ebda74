"""Structures on the joint under bending (the sector model between structures), and
studies on the coupled system (``study --payload/--adapter``)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from scipy.linalg import eigh

from clampband.cli import main
from clampband.errors import InputError
from clampband.model.bending import bending_system
from clampband.model.paper import eq22_coefficients
from clampband.parameters import JointParameters
from clampband.solvers.base import get_solver
from clampband.solvers.time_integration import harmonic_excitation, kernel_system, state_derivative
from clampband.structures.beams import beam_structure
from clampband.structures.coupling import coupled_bending_system, coupled_system
from clampband.structures.model import StructureModel

P = JointParameters()

PLANAR = """\
name = "planar test beam"
[beam]
motion = "{motion}"
length_m = 2.5
elements = 2
E_Pa = 70e9
G_Pa = 26e9
rho_kg_m3 = 2700.0
area_m2 = 0.011310
I_m4 = 2.0358e-3
interface = "bottom"
modal_damping = [0.02]
[[beam.mass]]
z_m = 1.25
mass_kg = 2200.0
I_kg_m2 = 1000.0
"""


@pytest.fixture
def planar(tmp_path):
    path = tmp_path / "planar.toml"
    path.write_text(PLANAR.format(motion="planar"))
    return str(path)


def _run(capsys, *args):
    old = sys.argv
    try:
        code = main(list(args))
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    return code, out, err


def _rhs(system, y, t=1.3e-3, f=120.0, Z=1e-3):
    """``dy/dt`` of the compiled time solver's model (closed state from the DOFs' signs)."""
    S = kernel_system(system)
    n = system.n_dofs
    closed = np.array([y[d] <= 0.0 for d in system.joint_dofs])
    out = np.empty(2 * n)
    state_derivative(t, y, S, closed, 0, harmonic_excitation(Z, f), np.empty(system.n_joints),
                     out)
    return out


def _rigid_body(p: JointParameters) -> StructureModel:
    """A single rigid body at the separation plane, built here from M, I_cg, h_cg (DOFs
    axial, lateral, slope), with the paper's payload damping spread over the ring."""
    e = eq22_coefficients(p)
    L = p.M / e.m
    M, h = p.M, p.h_cg
    return StructureModel(M=[[M, 0, 0], [0, M, M * h], [0, M * h, p.I_cg + M * h * h]],
                          K=np.zeros((3, 3)), C=np.diag([e.c * L, 0.0, e.c * L * p.R0 ** 2 / 2]),
                          interface=(0,), dof_names=("cg.u", "cg.v", "cg.rot"), name="rigid")


# --- the rigid payload is the bending model -----------------------------------------------

@pytest.mark.parametrize("axes", ["lateral", "axial", "both"])
@pytest.mark.parametrize("N", [3, 8])
@pytest.mark.parametrize("damping", [0, 2])
def test_rigid_body_payload_is_bending_system(axes, N, damping):
    """With ``phi = -rot`` the coupled sector model of a rigid body is bending_system."""
    p = P.replace(damping_model=damping, I_cg=900.0, h_cg=1.7)
    ref = bending_system(p, N, axes, direction_deg=10.0)
    for payload in (_rigid_body(p), None):  # by hand, and the default rigid payload
        cm = coupled_bending_system(p, payload, None, N, axes, direction_deg=10.0)
        assert cm.system.n_dofs == ref.system.n_dofs == N + 2
        S = np.eye(N + 2)
        S[1, 1] = -1.0
        a, b = ref.system.structure, cm.system.structure
        for x, y in ((a.M, S @ b.M @ S), (a.C, S @ b.C @ S), (a.K, S @ b.K @ S),
                     (a.base, S @ b.base), (a.base_velocity, S @ b.base_velocity),
                     (a.base_acceleration, S @ b.base_acceleration),
                     (ref.line_load_rows, cm.line_load_rows @ S),
                     (ref.line_load_base, cm.line_load_base),
                     (ref.opening_rows, cm.opening_rows)):
            x, y = np.asarray(x, float), np.asarray(y, float)
            assert np.max(np.abs(x - y)) <= 1e-10 * max(np.max(np.abs(x)), 1e-300)
        for ja, jb in zip(ref.system.joints, cm.system.joints):
            assert (ja.k_p, ja.damping_closed, ja.half_ps, ja.preload_moment, ja.lever) == \
                (jb.k_p, jb.damping_closed, jb.half_ps, jb.preload_moment, jb.lever)
    # the compiled right-hand sides at a state with open and closed sectors
    rng = np.random.default_rng(3)
    y = np.concatenate([[3e-4, 2e-4], rng.normal(0, 2e-6, N), rng.normal(0, 1e-2, N + 2)])
    Sy = np.concatenate([np.diag(S), np.diag(S)])
    d_ref, d = _rhs(ref.system, y), _rhs(cm.system, Sy * y)
    np.testing.assert_allclose(Sy * d, d_ref, rtol=1e-10, atol=1e-10 * np.abs(d_ref).max())


def test_one_sector_is_the_coupled_axisymmetric_model():
    cm = coupled_bending_system(P, "two-mass", "adapter-beam", 1, "axial")
    ref = coupled_system(P, "two-mass", "adapter-beam")
    for x, y in zip(cm.system.all_closed(), ref.system.all_closed()):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(InputError, match="sectors >= 3"):
        coupled_bending_system(P, "two-mass", None, 1, "lateral")


# --- flexible structures -------------------------------------------------------------------

def test_stiff_beam_payload_converges_to_the_rigid_payload():
    """A planar beam carrying M, I_cg at h_cg: as it stiffens, the coupled rocking
    frequency (joint closed) converges to the rigid payload's, error ~ 1 / stiffness.

    The lowest frequency comes from the flexibility form ``M v = (1/w^2) K v`` (its
    largest eigenvalue): the beam's nodes are nearly massless, so ``M`` is nearly
    singular and ``eigh(K, M)`` resolves its lowest eigenvalue only to about
    ``eps lambda_max / lambda_min`` (3.6e-4 instead of 1.6e-4 at 1e4 on some CPUs' BLAS
    kernels), while ``K`` is well conditioned (cond 4e5 at the stiffest)."""
    def lowest_hz(M, K):
        return 1.0 / np.sqrt(eigh(M, K, eigvals_only=True)[-1]) / (2 * math.pi)

    M, C, K, _ = bending_system(P, 8, "lateral").system.all_closed()
    f_rigid = lowest_hz(M, K)
    errors = []
    for scale in (10.0, 1e2, 1e3, 1e4):
        spec = dict(motion="planar", length_m=P.h_cg, elements=2, E_Pa=70e9 * scale,
                    G_Pa=26e9 * scale, rho_kg_m3=1e-3, area_m2=0.0113, I_m4=2e-3,
                    mass=[dict(z_m=P.h_cg, mass_kg=P.M, I_kg_m2=P.I_cg)])
        cm = coupled_bending_system(P, beam_structure(spec, "stiff beam"), None, 8, "lateral")
        M, C, K, _ = cm.system.all_closed()
        errors.append(abs(lowest_hz(M, K) - f_rigid) / f_rigid)
    assert all(b < 0.2 * a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 2e-4 and errors[0] > 1e-2  # flexible at first: the test can fail


def test_axial_input_on_sectors_equals_the_coupled_axisymmetric_model(tmp_path, planar):
    """Axial input only: the sector model of a planar beam on an adapter moves as the
    axisymmetric model of the same beam's axial bar (equations and a steady state)."""
    bar = tmp_path / "bar.toml"
    bar.write_text(PLANAR.format(motion="axial"))
    ref = coupled_system(P, str(bar), "adapter-beam").system
    N = 4
    cm = coupled_bending_system(P, planar, "adapter-beam", N, "axial", direction_deg=25.0)
    sec = cm.system
    assert cm.rotation is not None  # the beam rocks freely: nothing holds it
    n_r, n_s = ref.n_dofs, sec.n_dofs
    rng = np.random.default_rng(7)
    for zr in (-3e-7, 4e-6):  # closed and open sectors
        q = np.append(rng.normal(0, 1e-4, n_r - 1), zr)
        v = np.append(rng.normal(0, 1e-2, n_r - 1), 5e-3)
        y_ref = np.concatenate([q, v])
        y = np.zeros(2 * n_s)
        for j, nm in enumerate(ref.dof_names):
            idx = [sec.dof_names.index(f"z_r{i}") for i in range(1, N + 1)] \
                if nm == "z_r" else [sec.dof_names.index(nm)]
            y[idx], y[np.add(idx, n_s)] = q[j], v[j]
        d_ref, d = _rhs(ref, y_ref), _rhs(sec, y)
        scale = np.abs(d_ref).max()
        for j, nm in enumerate(ref.dof_names):
            names = [f"z_r{i}" for i in range(1, N + 1)] if nm == "z_r" else [nm]
            for s in names:
                i = sec.dof_names.index(s)
                assert abs(d[n_s + i] - d_ref[n_r + j]) <= 1e-10 * scale
        other = [i for i, s in enumerate(sec.dof_names)
                 if s.endswith((".v", ".rot"))]
        assert np.max(np.abs(d[n_s + np.array(other)])) <= 1e-10 * scale  # no rocking
    a = get_solver("exact")(ref, 2e-4).solve(150.0)
    b = get_solver("exact")(sec, 2e-4).solve(150.0)
    assert a.ok and b.ok
    ia, ib = ref.dof_names.index("payload.n2.u"), sec.dof_names.index("payload.n2.u")
    assert 0.5 * np.ptp(b.x[:, ib]) == pytest.approx(0.5 * np.ptp(a.x[:, ia]), rel=1e-6)


def test_lateral_input_enters_through_the_structure(planar):
    """The planar beam's lateral interface DOF moves with x_H: a rigid lateral translation
    of the beam loads nothing but inertia (K and C annihilate it), and the lateral input
    is the beam's own -K_fv, -C_fv, -M_fv."""
    cm = coupled_bending_system(P, planar, None, 4, "lateral")
    names = cm.system.dof_names
    assert "payload.n0.v" not in names and "payload.n0.rot" in names
    assert cm.interface_dofs == {"axial": "n0.u", "lateral": "n0.v", "rotation": "n0.rot"}
    s = cm.system.structure
    v = np.array([1.0 if nm.endswith(".v") else 0.0 for nm in names])
    # with every lateral DOF at x_H = 1 the beam translates rigidly: no elastic force
    np.testing.assert_allclose(s.K @ v - s.base, 0.0, atol=1e-9 * np.abs(s.K).max())
    assert np.all(s.base_acceleration[[names.index(n) for n in names
                                       if n.startswith("z_r")]] == 0.0)


# --- bad input ------------------------------------------------------------------------------

def test_bad_input_is_one_line(planar):
    with pytest.raises(InputError, match="no rotation DOF at the interface"):
        coupled_bending_system(P, "spacecraft-beam", None, 4, "lateral")
    with pytest.raises(InputError, match="sectors"):
        coupled_bending_system(P, planar, None, 2, "lateral")
    with pytest.raises(InputError, match="is not a DOF"):
        coupled_bending_system(P, planar, None, 4, "lateral", payload_dofs=("n0.u", "x", None))
    with pytest.raises(InputError, match="input"):
        coupled_bending_system(P, planar, None, 4, "sideways")


@pytest.mark.parametrize("args", [
    ["frf", "--freqs", "30,34", "--sectors", "4", "--input", "lateral", "--payload",
     "spacecraft-beam", "--out", "x.nc"],
    ["frf", "--freqs", "30,34", "--sectors", "4", "--input", "both", "--payload",
     "two-mass", "--out", "x.nc"],
    ["frf", "--freqs", "30", "--sectors", "4", "--input", "lateral", "--payload",
     "PLANAR", "--output", "payload.nope", "--out", "x.nc"],
    ["study", "run", "--grid", "S=20e3,25e3", "--analysis", "static", "--payload",
     "two-mass", "--serial", "--no-cache", "--out", "x.nc"],
    ["study", "run", "--grid", "M=2000,2300", "--analysis", "steady", "--payload",
     "two-mass", "--serial", "--no-cache", "--out", "x.nc"],
    ["study", "preload", "--S", "20e3", "--payload", "missing.npz", "--serial", "--no-cache",
     "--out", "x.nc"]])
def test_cli_bad_input_exit_2(args, planar, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = [planar if a == "PLANAR" else a for a in args]
    code, out, err = _run(capsys, *args)
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x.nc").exists()
    if "static" in args:
        assert "static" in err
    if "spacecraft-beam" in args:
        assert "rotation" in err


# --- the command line -----------------------------------------------------------------------

def test_cli_frf_sectors_payload(planar, capsys, tmp_path):
    out_nc = tmp_path / "r.nc"
    code, out, err = _run(capsys, "frf", "--freqs", "30,34", "--sectors", "4", "--input",
                          "lateral", "--accel", "0.3", "--payload", planar, "--method",
                          "exact", "--direction", "up", "--json", "--quiet", "--out",
                          str(out_nc))
    assert code == 0, err
    d = json.loads(out)
    sw = d["sweeps"][0]
    assert d["sectors"] == 4 and d["outputs"] == ["payload.n0.u", "payload.n2.v"]
    assert all(r > 0 for r in sw["rocking_deg"]) and len(sw["line_load_max_N_per_m"]) == 2
    assert all(t > 0 for t in sw["payload.n2.v.transmissibility"])
    import xarray as xr

    with xr.open_dataset(out_nc) as ds:
        assert ds["output_acceleration"].shape == (1, 2, 2)


def test_study_with_payload_runs_on_the_coupled_system(capsys):
    """``study run --payload``: each case's features are the coupled system's."""
    from clampband import api

    code, out, err = _run(capsys, "study", "run", "--grid", "S=20e3,25e3", "--analysis",
                          "steady", "--freqs", "60", "--payload", "two-mass", "--serial",
                          "--no-cache", "--method", "exact", "--json", "--quiet")
    assert code == 0, err
    ds = json.loads(out)["dataset"]
    amp = np.array(ds["data_vars"]["amplitude_m"]["data"])[:, 0]
    assert ds["attrs"]["payload"] == "two-mass"
    for S, a in zip((20e3, 25e3), amp):
        ref = api.coupled_steady_state(P.replace(S=S), 60.0, "two-mass", method="exact",
                                       outputs=("payload.m0",))
        assert a == pytest.approx(0.5 * np.ptp(ref.output_q[:, 0]), rel=1e-9)
    rigid = api.coupled_steady_state(P.replace(S=20e3), 60.0, method="exact")
    assert abs(amp[0] - 0.5 * np.ptp(rigid.output_q[:, 0])) > 1e-3 * amp[0]


def test_structures_are_part_of_the_cache_key():
    from clampband.studies.cache import case_key
    from clampband.studies.runner import Study, with_structures

    st = Study.grid_study({"S": [20e3]}, "steady", {"freqs": [60.0]}, method="exact")
    a = with_structures(st, "two-mass")
    s2 = a.structures["payload"]
    b = with_structures(st, StructureModel(M=s2.M * 1.001, K=s2.K, C=s2.C,
                                           interface=s2.interface, dof_names=s2.dof_names,
                                           name="two-mass"))
    keys = {case_key(x.descriptions()[0]) for x in (st, a, b)}
    assert len(keys) == 3
    assert "structures" not in st.descriptions()[0]  # the paper's cases keep their keys
