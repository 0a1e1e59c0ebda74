"""Real structures on both sides of the joint: files, Craig-Bampton, coupling."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from clampband.analysis.coupled import coupled_sweep
from clampband.cli import main
from clampband.errors import InputError
from clampband.model.paper import paper_system
from clampband.parameters import JointParameters
from clampband.solvers.base import get_solver
from clampband.structures.beams import beam_structure
from clampband.structures.coupling import coupled_system, rigid_payload
from clampband.structures.craig_bampton import craig_bampton
from clampband.structures.files import load_structure, save_npz
from clampband.structures.model import StructureModel

P = JointParameters()


def _amplitude(system, f, Z=1e-3):
    ss = get_solver("time")(system, Z).solve(f)
    assert ss.ok, ss.message
    return 0.5 * np.ptp(ss.x[:, 0])


# --- coupling ---------------------------------------------------------------------------

@pytest.mark.parametrize("damping", [0, 1, 2])
def test_one_dof_payload_is_the_built_in_model(damping):
    p = P.replace(damping_model=damping)
    a = coupled_system(p, rigid_payload(p)).system
    b = paper_system(p)
    for x, y in zip(a.all_closed(), b.all_closed()):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=0)
    for k in ("base", "base_velocity", "base_acceleration"):
        np.testing.assert_allclose(getattr(a.structure, k), getattr(b.structure, k),
                                   rtol=1e-12, atol=0)
    if damping == 0:
        for f in (100.0, 300.0):
            assert _amplitude(a, f) == pytest.approx(_amplitude(b, f), rel=1e-10)


def test_stiff_two_mass_chain_converges_to_the_rigid_payload():
    e_c = rigid_payload(P).C[0, 0]
    ref = _amplitude(paper_system(P), 100.0)
    errs = []
    for k in (1e10, 1e11, 1e12):  # the chain mode at 0.66, 2.1, 6.6 kHz
        chain = {"masses_kg": [P.M / 2, P.M / 2], "springs_N_m": [k],
                 "absolute_dampers_N_s_m": [e_c / 2, e_c / 2]}
        from clampband.structures.beams import chain_structure

        s = chain_structure(chain)
        errs.append(abs(_amplitude(coupled_system(P, s).system, 100.0) / ref - 1))
    assert errs[2] < errs[1] < errs[0]
    assert errs[2] < 1e-3


def test_adapter_moves_the_response_and_a_stiff_one_is_the_rigid_base():
    ref = _amplitude(paper_system(P), 100.0)
    errs = []
    for E in (7e12, 7e13):  # 100 and 1000 times aluminium's modulus
        stiff = {"motion": "axial", "length_m": 0.5, "elements": 2, "E_Pa": E,
                 "rho_kg_m3": 2700.0, "area_m2": 0.01, "interface": "top", "base": "bottom",
                 "modal_damping": [0.02]}
        a = coupled_system(P, None, beam_structure(stiff, "stiff adapter")).system
        errs.append(abs(_amplitude(a, 100.0) / ref - 1))
    assert errs[1] < errs[0] and errs[1] < 3e-3
    soft = coupled_system(P, None, "adapter-beam").system
    assert abs(_amplitude(soft, 100.0) / ref - 1) > 1e-3


def test_coupled_sweep_outputs_and_transmissibility():
    r = coupled_sweep(P, [60.0, 80.0], payload="two-mass", outputs=("payload.m1",),
                      amplitude_m=1e-5)
    sw = r.sweeps[0]
    assert all(s == "periodic" for s in sw.status)
    tr = r.transmissibility(sw, "payload.m1")
    assert np.all(tr > 0) and np.all(np.isfinite(tr))
    d = r.to_json()
    assert len(d["sweeps"][0]["payload.m1.transmissibility"]) == 2
    with pytest.raises(InputError, match="no DOF"):
        coupled_sweep(P, [60.0], payload="two-mass", outputs=("payload.nope",))


def test_mechanism_is_refused():
    free = StructureModel(M=np.eye(2), K=np.zeros((2, 2)), interface=(0,), name="loose")
    with pytest.raises(InputError, match="mechanism"):
        coupled_system(P, free)


# --- Craig-Bampton ----------------------------------------------------------------------

def _bar(elements=40):
    return beam_structure({"length_m": 2.0, "elements": elements, "E_Pa": 70e9,
                           "rho_kg_m3": 2700.0, "area_m2": 0.01}, "bar")


def test_craig_bampton_frequencies_against_the_full_model_and_the_closed_form():
    s = _bar()
    full = s.natural_frequencies_hz(s.interface)
    red = craig_bampton(s, 6)
    # the kept fixed-interface modes are the full model's
    np.testing.assert_allclose(red.mode_frequencies_hz, full[:6], rtol=1e-10)
    # a fixed-free bar: f_n = (2 n - 1) / (4 L) sqrt(E / rho)
    c = math.sqrt(70e9 / 2700.0)
    closed = np.array([(2 * n - 1) / (4 * 2.0) * c for n in (1, 2, 3)])
    np.testing.assert_allclose(full[:3], closed, rtol=3e-3)
    # free-free modes of the reduced model converge to the full model's as modes are added
    ff = s.natural_frequencies_hz()[1:3]
    errs = [np.abs(craig_bampton(s, k).structure.natural_frequencies_hz()[1:3] / ff - 1).max()
            for k in (2, 4, 8)]
    assert errs[2] < errs[1] < errs[0] and errs[2] < 1e-3


def test_effective_mass_fraction_grows_to_one():
    s = load_structure("spacecraft-beam")
    fr = [craig_bampton(s, k).effective_mass_fraction for k in (1, 3, 9)]
    assert fr[0] < fr[1] < fr[2] <= 1.0 + 1e-9
    assert fr[2] > 0.999999
    assert craig_bampton(s, 3).structure.mass == pytest.approx(s.mass, rel=1e-9)


def test_modal_truncation_converges_in_the_response():
    s = load_structure("spacecraft-beam")
    f, Z = 120.0, 2e-4
    ref = coupled_sweep(P, [f], payload=s, amplitude_m=Z,
                        method="exact").sweeps[0].displacement_m[0, 0]
    errs = []
    for k in (1, 2, 5):
        red = craig_bampton(s, k).structure
        a = coupled_sweep(P, [f], payload=red, amplitude_m=Z,
                          method="exact").sweeps[0].displacement_m[0, 0]
        errs.append(abs(a / ref - 1))
    assert errs[2] < errs[0]
    assert errs[2] < 1e-3


# --- files ------------------------------------------------------------------------------

def test_npz_round_trip(tmp_path):
    s = load_structure("spacecraft-beam")
    path = tmp_path / "s.npz"
    save_npz(s, path)
    t = load_structure(path)
    np.testing.assert_array_equal(t.M, s.M)
    np.testing.assert_array_equal(t.K, s.K)
    assert t.interface == s.interface and t.dof_names == s.dof_names
    assert t.modal_damping == s.modal_damping


def test_matrix_market_manifest(tmp_path):
    from scipy.io import mmwrite

    s = _bar(6)
    mmwrite(tmp_path / "M.mtx", s.M)
    mmwrite(tmp_path / "K.mtx", s.K)
    (tmp_path / "bar.toml").write_text('interface = [0]\nmodal_damping = [0.02]\n'
                                      '[matrices]\nM = "M.mtx"\nK = "K.mtx"\n')
    t = load_structure(tmp_path / "bar.toml")
    np.testing.assert_allclose(t.M, s.M, rtol=1e-14)
    np.testing.assert_allclose(t.K, s.K, rtol=1e-14)


def test_checked_matrices():
    with pytest.raises(InputError, match="not symmetric"):
        StructureModel(M=[[1.0, 0.1], [0.0, 1.0]], K=np.zeros((2, 2)), interface=(0,))
    with pytest.raises(InputError, match="positive definite"):
        StructureModel(M=[[1.0, 0.0], [0.0, 0.0]], K=np.zeros((2, 2)), interface=(0,))
    with pytest.raises(InputError, match="semi-definite"):
        StructureModel(M=np.eye(2), K=[[1.0, 0.0], [0.0, -1.0]], interface=(0,))
    with pytest.raises(InputError, match="out of range"):
        StructureModel(M=np.eye(2), K=np.eye(2), interface=(2,))


def test_bad_files(tmp_path):
    np.savez(tmp_path / "nok.npz", M=np.eye(2), interface=[0])
    with pytest.raises(InputError, match=r"nok.npz: missing array 'K'"):
        load_structure(tmp_path / "nok.npz")
    np.savez(tmp_path / "shape.npz", M=np.eye(2), K=np.eye(3), interface=[0])
    with pytest.raises(InputError, match=r"shape.npz: K: shape"):
        load_structure(tmp_path / "shape.npz")
    np.savez(tmp_path / "idx.npz", M=np.eye(2), K=np.eye(2), interface=[5])
    with pytest.raises(InputError, match=r"idx.npz: interface index 5 out of range"):
        load_structure(tmp_path / "idx.npz")
    (tmp_path / "m.op4").write_text("x")
    with pytest.raises(InputError, match="Nastran"):
        load_structure(tmp_path / "m.op4")


# --- CLI --------------------------------------------------------------------------------

def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_structure_info_and_reduce(tmp_path, capsys):
    code, out, _ = _run(capsys, "structure", "info", "spacecraft-beam", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["interface"] == ["n0.u"] and d["mass_kg"] == pytest.approx(2300.0, rel=1e-6)
    cb = tmp_path / "cb.npz"
    code, out, _ = _run(capsys, "structure", "reduce", "spacecraft-beam", "--modes", "3",
                        "--out", str(cb), "--json")
    assert code == 0 and json.loads(out)["reduced_dofs"] == 4
    assert load_structure(cb).n_dofs == 4


@pytest.mark.parametrize("args", [["structure", "info", "missing.npz"],
                                  ["structure", "reduce", "two-mass", "--modes", "9", "--out",
                                   "x.npz"],
                                  ["frf", "--freqs", "60:80:10", "--payload", "two-mass",
                                   "--output", "payload.nope"],
                                  ["frf", "--freqs", "60:80:10", "--payload", "two-mass",
                                   "--sectors", "4", "--input", "lateral"]])
def test_cli_bad_structures_exit_2(args, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(capsys, *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x.npz").exists()


def test_cli_frf_payload_json(capsys):
    code, out, err = _run(capsys, "frf", "--freqs", "60,80", "--payload", "two-mass",
                          "--direction", "up", "--output", "payload.m1", "--json", "--quiet")
    assert code == 0, err
    sw = json.loads(out)["sweeps"][0]
    assert len(sw["payload.m1.transmissibility"]) == 2


def test_reduced_model_reports_the_physical_dofs(tmp_path):
    """A Craig-Bampton payload keeps its recovery: the top node is an output, and its
    response approaches the full model's as modes are added; the .npz keeps it."""
    s = load_structure("spacecraft-beam")
    f, Z = 60.0, 2e-5
    full = coupled_sweep(P, [f], payload=s, outputs=("payload.n10.u",), amplitude_m=Z,
                         method="exact")
    a_full = full.sweeps[0].output_displacement_m[0, 0]
    errs = []
    for k in (1, 4):
        red = craig_bampton(s, k).structure
        save_npz(red, tmp_path / f"cb{k}.npz")
        r = coupled_sweep(P, [f], payload=tmp_path / f"cb{k}.npz", amplitude_m=Z,
                          method="exact")
        assert r.outputs == ("payload.n0.u", "payload.n10.u")
        errs.append(abs(r.sweeps[0].output_displacement_m[0, 1] / a_full - 1))
    assert errs[1] < errs[0] and errs[1] < 1e-3


def test_hbm_branch_of_a_coupled_payload_against_the_time_solver(capsys):
    """Continuation (HBM, linear DOFs condensed) of the two-mass payload on the joint agrees
    with the time solver's stepped sine; the CLI runs it."""
    from clampband import api

    bs = api.branches(P, 100.0, 140.0, "hbm", 10, follow_subharmonics=False,
                      payload="two-mass")
    b = bs.branches[0]
    i = int(np.argmin(np.abs(b.value - 120.0)))
    t = coupled_sweep(P, [float(b.value[i])], payload="two-mass").sweeps[0]
    assert b.amplitude[i] == pytest.approx(t.displacement_m[0, 0], rel=1e-2)
    # shooting on the exact return map of the coupled system: the same branch
    sh = api.branches(P, 100.0, 140.0, "shooting", follow_subharmonics=False,
                      payload="two-mass").branches[0]
    j = int(np.argmin(np.abs(sh.value - b.value[i])))
    assert abs(sh.value[j] - b.value[i]) < 1.0
    assert sh.amplitude[j] == pytest.approx(np.interp(sh.value[j], b.value, b.amplitude),
                                            rel=2e-2)
    with pytest.raises(InputError, match="allowed: hbm, shooting"):
        api.branches(P, 100.0, 140.0, "nope", payload="two-mass")
    code, out, err = _run(capsys, "branch", "--payload", "two-mass", "--from", "100", "--to",
                          "120", "-H", "5", "--json", "--quiet")
    assert code == 0, err
    assert json.loads(out)["branches"]
    code, out, err = _run(capsys, "branch", "--payload", "two-mass", "--method", "shooting",
                          "--from", "100", "--to", "120", "--json", "--quiet")
    assert code == 0, err
    assert json.loads(out)["method"] == "shooting" and json.loads(out)["branches"]


def test_per_frequency_amplitudes_and_the_sine_command(capsys):
    """A sine spec's amplitude changes with the frequency; with the joint closed the
    transmissibility does not depend on it. The sine command runs on a structure."""
    f = [40.0, 45.0]
    a = coupled_sweep(P, f, payload="two-mass", amplitude_m=[1e-6, 3e-6])
    b = coupled_sweep(P, f, payload="two-mass", amplitude_m=1e-6)
    np.testing.assert_allclose(a.sweeps[0].base_amplitude_m, [1e-6, 3e-6])
    for o in a.outputs:
        np.testing.assert_allclose(a.transmissibility(a.sweeps[0], o),
                                   b.transmissibility(b.sweeps[0], o), rtol=2e-3)
    code, out, err = _run(capsys, "sine", "--spec", "acceptance", "--payload", "two-mass",
                          "--points-per-octave", "4", "--direction", "up", "--json", "--quiet")
    assert code == 0, err
    d = json.loads(out)
    assert d["spec"] and len(d["sweeps"][0]["payload.m1.transmissibility"]) > 10


def test_simulate_a_coupled_payload(capsys, tmp_path):
    """simulate --payload: the steady period; exact and time solvers agree on it."""
    from clampband import api

    a = api.coupled_steady_state(P, 80.0, "two-mass", method="exact")
    b = api.coupled_steady_state(P, 80.0, "two-mass", method="time")
    assert a.ok and b.ok
    np.testing.assert_allclose(np.ptp(a.output_q, axis=0), np.ptp(b.output_q, axis=0),
                               rtol=5e-3)
    nc = tmp_path / "s.nc"
    code, out, err = _run(capsys, "simulate", "--freq", "80", "--payload", "two-mass",
                          "--json", "--out", str(nc))
    assert code == 0, err
    assert json.loads(out)["output_amplitude_m"] and nc.stat().st_size > 0


def test_craig_bampton_of_a_planar_beam_keeps_its_interface_rotation():
    """The interface node's lateral and rotation DOFs stay boundary DOFs, so a reduced planar
    payload still rocks on the sector model, at the full model's closed-joint frequency."""
    from scipy.linalg import eigh

    from clampband.structures.beams import beam_structure
    from clampband.structures.coupling import coupled_bending_system
    from clampband.structures.craig_bampton import craig_bampton

    spec = dict(motion="planar", length_m=2.5, elements=10, E_Pa=70e9, G_Pa=26e9,
                rho_kg_m3=2700.0, area_m2=0.01131, I_m4=2.0358e-3,
                mass=[dict(z_m=1.25, mass_kg=2200.0, I_kg_m2=1000.0)])
    full = beam_structure(spec, "planar")
    red = craig_bampton(full, 6).structure
    assert red.dof_names[:3] == ("n0.u", "n0.v", "n0.rot") and red.interface == (0,)

    def first_hz(s):
        M, _, K, _ = coupled_bending_system(P, s, None, 8, "lateral").system.all_closed()
        return np.sqrt(eigh(K, M, eigvals_only=True)[:2]) / (2 * np.pi)

    np.testing.assert_allclose(first_hz(red), first_hz(full), rtol=1e-6)


def test_hbm_start_at_a_small_friction_smoothing_is_corrected_through_coarser_ones():
    """At eps = 1e-6 m/s and H = 5 the balance's Newton stalls from the time solver's
    orbit (residual 1e-3): corrected at 1e-4, then 1e-5 m/s first, the branch starts at
    the system's own smoothing, and agrees with the exact solver (no smoothing)."""
    from clampband import api

    p = P.replace(eps=1e-6)
    bs = api.branches(p, 100.0, 102.0, "hbm", 5, follow_subharmonics=False,
                      payload="two-mass")
    b = bs.branches[0]
    assert not b.ended_early and b.end_reason.startswith("reached the bound"), b.end_reason
    ex = coupled_sweep(p, [float(b.value[0])], payload="two-mass", method="exact").sweeps[0]
    assert b.amplitude[0] == pytest.approx(ex.displacement_m[0, 0], rel=2e-2)
