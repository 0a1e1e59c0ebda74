"""Nastran input: OP4 matrices and small BDF models, through pyNastran.

Checked against the built-in structures they describe (same matrices), closed forms
(cantilever and rod frequencies, the parallel-axis theorem, a rigid ring's inertia),
the Craig-Bampton reduction and the command line's one-line errors.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from clampband.errors import InputError
from clampband.structures.bdf_assembly import Deck, assemble
from clampband.structures.files import load_structure, save_npz

pytest.importorskip("pyNastran", reason="installed by .ci/run (pip install --no-deps)")


def _write(tmp_path, name: str, text: str):
    f = tmp_path / name
    f.write_text(text)
    return f


def _spacecraft_bdf(tmp_path):
    """The built-in spacecraft-beam example (an axial bar with masses) as Nastran cards."""
    L, ne, E, rho, A = 2.5, 10, 70e9, 2700.0, 0.011310
    masses = {2: 600.0, 5: 700.0, 8: 500.0, 10: 423.6575}  # node -> kg (z = 0.25 m * node)
    lines = ["SOL 103", "CEND", "BEGIN BULK", "PARAM,COUPMASS,1",
             f"MAT1,1,{E:.10e},,0.3,{rho:.10e}", f"PROD,1,1,{A:.10e}"]
    for i in range(ne + 1):
        lines.append(f"GRID,{i + 1},,0.,0.,{L * i / ne:.10e}")
    for e in range(ne):
        lines.append(f"CROD,{e + 1},1,{e + 1},{e + 2}")
    for node, m in masses.items():
        lines.append(f"CONM2,{100 + node},{node + 1},,{m:.10e}")
    lines += [f"SPC1,1,12456,1,THRU,{ne + 1}", "ENDDATA"]
    _write(tmp_path, "sc.bdf", "\n".join(lines) + "\n")
    return _write(tmp_path, "sc.toml", 'name = "spacecraft from BDF"\ninterface = ["1:3"]\n'
                  'modal_damping = [0.0, 0.02]\n[bdf]\nfile = "sc.bdf"\n')


def test_bdf_of_the_spacecraft_example_gives_its_matrices(tmp_path):
    ref = load_structure("spacecraft-beam")
    s = load_structure(_spacecraft_bdf(tmp_path))
    assert s.n_dofs == ref.n_dofs == 11
    assert s.dof_names[0] == "1.T3" and s.interface == (0,)
    np.testing.assert_allclose(s.K, ref.K, rtol=1e-12, atol=1e-12 * np.abs(ref.K).max())
    np.testing.assert_allclose(s.M, ref.M, rtol=1e-12, atol=1e-12 * np.abs(ref.M).max())
    assert s.mass == pytest.approx(ref.mass, rel=1e-12)
    np.testing.assert_allclose(s.natural_frequencies_hz(s.interface)[:3],
                               ref.natural_frequencies_hz(ref.interface)[:3], rtol=1e-10)


def test_bdf_payload_on_the_joint_equals_the_built_in_one(tmp_path):
    from clampband.parameters import JointParameters
    from clampband.structures.coupling import coupled_system

    p = JointParameters()
    a = coupled_system(p, payload=load_structure(_spacecraft_bdf(tmp_path)))
    b = coupled_system(p, payload="spacecraft-beam")
    sa, sb = a.system.structure, b.system.structure
    for x, y in ((sa.M, sb.M), (sa.K, sb.K), (sa.C, sb.C)):
        np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-10 * np.abs(y).max())


def _cantilever(tmp_path, n: int, coupled: bool, shear: bool = False):
    """A steel tube cantilever along z, ``n`` CBARs, root clamped but its axial DOF (the
    interface, held in fixed-interface modes)."""
    L, E, nu, rho = 2.0, 210e9, 0.3, 7800.0
    A, I = 2.0e-3, 3.0e-6
    lines = ["BEGIN BULK", f"MAT1,1,{E:.8e},,{nu},{rho:.8e}",
             f"PBAR,1,1,{A:.8e},{I:.8e},{I:.8e},{2 * I:.8e},,"
             + ("\n,,,,,,,,\n,0.5,0.5" if shear else "")]
    if coupled:
        lines.append("PARAM,COUPMASS,1")
    for i in range(n + 1):
        lines.append(f"GRID,{i + 1},,0.,0.,{L * i / n:.10e}")
    for e in range(n):
        lines.append(f"CBAR,{e + 1},1,{e + 1},{e + 2},1.,0.,0.")
    lines += ["SPC1,1,12456,1", "ENDDATA"]
    _write(tmp_path, "c.bdf", "\n".join(lines) + "\n")
    t = _write(tmp_path, "c.toml", 'interface = ["1:3"]\n[bdf]\nfile = "c.bdf"\n')
    return load_structure(t), (L, E, rho, A, I)


@pytest.mark.parametrize("coupled", [False, True])
def test_cbar_cantilever_against_the_closed_forms(tmp_path, coupled):
    errs = []
    for n in (10, 20):
        s, (L, E, rho, A, I) = _cantilever(tmp_path, n, coupled)
        f = s.natural_frequencies_hz(s.interface)
        bend = 1.875104 ** 2 / (2 * math.pi) * math.sqrt(E * I / (rho * A * L ** 4))
        axial = math.sqrt(E / rho) / (4 * L)
        # bending in both planes (a double root), then ... the first axial mode
        errs.append(abs(f[0] / bend - 1))
        assert f[1] == pytest.approx(f[0], rel=1e-9)
        fa = f[np.argmin(np.abs(f - axial))]
        assert fa == pytest.approx(axial, rel=0.01)
    assert errs[1] < errs[0] < 0.01  # converges with the mesh
    # the lumped model condenses the massless rotations, the coupled one only the
    # torsional rotations (no torsional inertia)
    assert s.n_dofs == (5 if coupled else 3) * 20 + 1


def test_cbar_shear_flexibility_lowers_the_frequency(tmp_path):
    s0, _ = _cantilever(tmp_path, 10, True)
    s1, _ = _cantilever(tmp_path, 10, True, shear=True)
    f0, f1 = s0.natural_frequencies_hz(s0.interface), s1.natural_frequencies_hz(s1.interface)
    assert f1[0] < f0[0] and f1[0] > 0.9 * f0[0]


def test_conm2_offset_and_inertia_follow_the_parallel_axis_theorem():
    m, r = 50.0, np.array([0.1, -0.2, 0.3])
    Icg = np.array([[2.0, -0.1, 0.0], [-0.1, 3.0, 0.2], [0.0, 0.2, 4.0]])
    d = Deck(name="t", grids={1: np.zeros(3)}, masses=[(1, 1, m, r, Icg)])
    a = assemble(d)
    Mg = a.M
    assert a.names == tuple(f"1.{c}" for c in ("T1", "T2", "T3", "R1", "R2", "R3"))
    np.testing.assert_allclose(Mg[3:, 3:], Icg + m * (r @ r * np.eye(3) - np.outer(r, r)),
                               rtol=1e-14)
    np.testing.assert_allclose(Mg[:3, :3], m * np.eye(3))
    # the static moment m r x: a unit rotation about x moves the CG by x_hat x r
    np.testing.assert_allclose(Mg[:3, 3], m * np.cross([1.0, 0, 0], r), atol=1e-14)


def test_rbe2_ring_is_rigid(tmp_path):
    R, m, k = 0.6, 10.0, 8
    lines = ["BEGIN BULK", "GRID,100,,0.,0.,0."]
    for i in range(k):
        t = 2 * math.pi * i / k
        lines += [f"GRID,{i + 1},,{R * math.cos(t):.12e},{R * math.sin(t):.12e},0.",
                  f"CONM2,{i + 11},{i + 1},,{m}"]
    # free field: eight fields a line, then a continuation
    lines += ["RBE2,50,100,123456,1,2,3,4,5", ",6,7,8", "ENDDATA"]
    _write(tmp_path, "ring.bdf", "\n".join(lines) + "\n")
    t = _write(tmp_path, "ring.toml", 'interface = ["100:3"]\n[bdf]\nfile = "ring.bdf"\n')
    s = load_structure(t)
    assert s.n_dofs == 6 and s.mass == pytest.approx(k * m, rel=1e-14)
    np.testing.assert_allclose(np.diag(s.M), [k * m] * 3 + [k * m * R ** 2 / 2] * 2
                               + [k * m * R ** 2], rtol=1e-12)
    # every ring DOF is recovered from the centre's motion
    assert len(s.recovery_names) == 6 * (k + 1)


def test_op4_written_by_pynastran_reads_back(tmp_path):
    from pyNastran.op4.op4 import write_op4

    ref = load_structure("two-mass")
    write_op4(str(tmp_path / "m.op4"), {"KAA": (2, ref.K), "MAA": (2, ref.M),
                                         "BAA": (2, ref.C)}, is_binary=False)
    t = _write(tmp_path, "m.toml", 'interface = [0]\ndof_names = ["m0", "m1"]\n'
               '[op4]\nfile = "m.op4"\ndamping = "BAA"\n')
    s = load_structure(t)
    for x, y in ((s.K, ref.K), (s.M, ref.M), (s.C, ref.C)):
        np.testing.assert_allclose(x, y, rtol=1e-15)
    assert s.dof_names == ref.dof_names and s.interface == ref.interface


def test_craig_bampton_of_a_bdf_model_keeps_the_launch_axis(tmp_path):
    from clampband.structures.craig_bampton import craig_bampton

    s, _ = _cantilever(tmp_path, 20, False)
    red = craig_bampton(s, 6)
    r = red.structure
    assert r.axial == (0,)
    assert r.mass == pytest.approx(s.mass, rel=1e-12)
    f_full = s.natural_frequencies_hz(s.interface)[:2]
    np.testing.assert_allclose(r.natural_frequencies_hz(r.interface)[:2], f_full, rtol=1e-9)
    save_npz(r, tmp_path / "cb.npz")
    back = load_structure(tmp_path / "cb.npz")
    assert back.axial == (0,) and back.mass == pytest.approx(r.mass, rel=1e-14)


@pytest.mark.parametrize("bulk, toml, needle", [
    ("GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nGRID,3,,1.,1.,0.\nGRID,4,,0.,1.,0.\n"
     "CQUAD4,1,1,1,2,3,4\nPSHELL,1,1,0.01\nMAT1,1,7e10,,0.3,2700.\n", 'interface = ["1:3"]',
     "cards not supported: CQUAD4, PSHELL"),
    ("GRID,1,,0.,0.,0.\nCONM2,1,1,,5.\n", 'interface = ["7:3"]', "7.T3: no such grid"),
    ("GRID,1,,0.,0.,0.\nCONM2,1,1,,5.\nSPC1,1,3,1\n", 'interface = ["1:3"]',
     "is constrained"),
    ("GRID,1,,0.,0.,0.\nCONM2,1,1,,5.\n", 'interface = ["1:9"]', "component 1-6"),
    ("GRID,1,,0.,0.,0.\nCONM2,1,1,,5.\n", 'interface = ["1:3"]\naxis = 4', "axis = 4"),
    ("GRID,1,,0.,0.,0.\nGRID,2,,0.,0.,1.\nCELAS2,1,1e6,1,3,2,3\nCONM2,1,2,,5.\n",
     'interface = ["1:3"]', "carries no mass"),
])
def test_bad_bdf_models_get_one_line(tmp_path, bulk, toml, needle):
    _write(tmp_path, "b.bdf", "BEGIN BULK\n" + bulk + "ENDDATA\n")
    t = _write(tmp_path, "b.toml", toml + '\n[bdf]\nfile = "b.bdf"\n')
    with pytest.raises(InputError, match="^structure b.toml: ") as exc:
        load_structure(t)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg


def test_bad_op4_inputs_get_one_line(tmp_path):
    from pyNastran.op4.op4 import write_op4

    write_op4(str(tmp_path / "m.op4"), {"KXX": (2, np.eye(2))}, is_binary=False)
    t = _write(tmp_path, "m.toml", 'interface = [0]\n[op4]\nfile = "m.op4"\n')
    with pytest.raises(InputError, match="stiffness = 'KAA': no such matrix in m.op4 "
                                         r"\(has: KXX\)"):
        load_structure(t)
    (tmp_path / "bad.op4").write_text("not an op4\n")
    with pytest.raises(InputError, match="read through a .toml"):
        load_structure(tmp_path / "bad.op4")


def test_structure_info_on_a_bdf_and_a_bad_one_from_the_cli(tmp_path):
    t = _spacecraft_bdf(tmp_path)
    run = [sys.executable, "-m", "clampband", "structure", "info", str(t)]
    ok = subprocess.run(run, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "1.T3" in ok.stdout
    _write(tmp_path, "b.bdf", "BEGIN BULK\nGRID,1,,0.,0.,0.\nCTRIA3,1,1,1,1,1\nENDDATA\n")
    bad = _write(tmp_path, "b.toml", 'interface = ["1:3"]\n[bdf]\nfile = "b.bdf"\n')
    r = subprocess.run(run[:-1] + [str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "CTRIA3" in r.stderr


def test_built_in_nastran_example_has_the_beam_examples_axial_modes():
    s, ref = load_structure("spacecraft-nastran"), load_structure("spacecraft-beam")
    assert s.mass == pytest.approx(ref.mass, rel=1e-12)
    f = s.natural_frequencies_hz(s.interface)
    for fa in ref.natural_frequencies_hz(ref.interface)[:3]:  # 85.7, 240, 365 Hz
        assert np.min(np.abs(f - fa)) < 1e-8 * fa
    # and its bending modes: two by two (the tube is round), below the axial one
    assert f[0] == pytest.approx(f[1], rel=1e-9) and f[0] < 0.5 * f[5]


def test_nastran_payload_responds_as_the_beam_it_writes():
    """On the joint, the stick model's top (grid 11, along the axis) moves as the axial
    beam's top: the bending DOFs are not excited by axial input."""
    from clampband.analysis.coupled import coupled_sweep
    from clampband.parameters import JointParameters

    p, f = JointParameters(), np.array([70.0, 100.0])
    a = coupled_sweep(p, f, payload="spacecraft-nastran", outputs=("payload.11.T3",),
                      method="exact")
    b = coupled_sweep(p, f, payload="spacecraft-beam", outputs=("payload.n10.u",),
                      method="exact")
    sa, sb = a.sweeps[0], b.sweeps[0]
    assert sa.converged.all() and sb.converged.all()
    np.testing.assert_allclose(sa.output_displacement_m[:, 0], sb.output_displacement_m[:, 0],
                               rtol=1e-6)
    np.testing.assert_allclose(sa.interface_force_N, sb.interface_force_N, rtol=1e-6)


def test_op4_with_the_interface_grids_other_components_held(tmp_path):
    """A model whose interface grid is free, written to OP4 and read with ``held`` = its
    lateral and bending components, is the model with them constrained by an SPC."""
    from importlib import resources

    from pyNastran.op4.op4 import write_op4

    from clampband.structures.nastran import bdf_structure

    text = (resources.files("clampband") / "examples" / "spacecraft_stick.bdf").read_text()
    assert "SPC1,1,12456,1\n" in text
    _write(tmp_path, "free.bdf", text.replace("SPC1,1,12456,1\n", "").replace("SPC = 1\n", ""))
    _write(tmp_path, "spc.bdf", text.replace("SPC1,1,12456,1\n", "SPC1,1,1245,1\n"))
    free, ref = (bdf_structure({"bdf": {"file": f}, "interface": ["1:3"]},
                               tmp_path / "x.toml", f) for f in ("free.bdf", "spc.bdf"))
    assert free.n_dofs == ref.n_dofs + 4
    write_op4(str(tmp_path / "free.op4"), {"KAA": (2, free.K), "MAA": (2, free.M)},
              is_binary=False)
    held = [i for i, s in enumerate(free.dof_names) if s in ("1.T1", "1.T2", "1.R1", "1.R2")]
    names = ", ".join(f'"{s}"' for s in free.dof_names)
    t = _write(tmp_path, "h.toml", f"interface = [{free.interface[0]}]\nheld = {held}\n"
               f"dof_names = [{names}]\naxial = {list(free.axial)}\n"
               '[op4]\nfile = "free.op4"\n')
    s = load_structure(t)
    assert s.dof_names == ref.dof_names and s.axial == ref.axial
    for a, b in ((s.M, ref.M), (s.K, ref.K)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
    with pytest.raises(InputError, match="held DOFs .* are interface or base DOFs"):
        load_structure(_write(tmp_path, "bad.toml", f"interface = [{held[0]}]\n"
                              f"held = [{held[0]}]\n[op4]\nfile = \"free.op4\"\n"))


def test_cbar_planes_follow_the_orientation_vector(tmp_path):
    """Plane 1 (I1) is the plane of the bar and its orientation vector: a bar along z with
    v along x bends in x with I1, in y with I2; I1 = 4 I2 doubles the x frequency."""
    I2 = 3.0e-6
    lines = ["BEGIN BULK", "MAT1,1,2.1e11,,0.3,7800.",
             f"PBAR,1,1,2.0e-3,{4 * I2:.6e},{I2:.6e},{2 * I2:.6e}", "PARAM,COUPMASS,1"]
    for i in range(11):
        lines.append(f"GRID,{i + 1},,0.,0.,{0.2 * i:.4f}")
    for e in range(10):
        lines.append(f"CBAR,{e + 1},1,{e + 1},{e + 2},1.,0.,0.")
    lines += ["SPC1,1,12456,1", "ENDDATA"]
    _write(tmp_path, "o.bdf", "\n".join(lines) + "\n")
    s = load_structure(_write(tmp_path, "o.toml", 'interface = ["1:3"]\n[bdf]\nfile = "o.bdf"\n'))
    from scipy.linalg import eigh

    keep = [i for i in range(s.n_dofs) if i not in s.interface]
    lam, vec = eigh(s.K[np.ix_(keep, keep)], s.M[np.ix_(keep, keep)])
    names = [s.dof_names[i] for i in keep]
    tip_x, tip_y = names.index("11.T1"), names.index("11.T2")
    first_y = [j for j in range(6) if abs(vec[tip_y, j]) > 10 * abs(vec[tip_x, j])][0]
    first_x = [j for j in range(6) if abs(vec[tip_x, j]) > 10 * abs(vec[tip_y, j])][0]
    assert first_y < first_x
    assert math.sqrt(lam[first_x] / lam[first_y]) == pytest.approx(2.0, rel=1e-9)


def test_a_nastran_structure_survives_the_study_cache_record():
    """Studies carry structures as records (their cache keys): the launch axis too."""
    from clampband.studies.runner import structure_from_record, structure_record

    s = load_structure("spacecraft-nastran")
    back = structure_from_record(structure_record(s))
    assert back.axial == s.axial and back.mass == pytest.approx(s.mass, rel=1e-14)
    np.testing.assert_array_equal(back.rigid_axial(), s.rigid_axial())
