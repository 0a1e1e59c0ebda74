"""Bad input ends in one line naming the input, its value and what is allowed.

At the command line: exit code 2, nothing on stdout that is not the one JSON object,
no traceback and no output file, before any computation. In the library: an
:class:`~clampband.errors.InputError` with a one-line message. The cases are the
inputs that once slipped through: structure files (empty or unknown keys, values
shown as TOML, complex matrices, two damping descriptions, Matrix Market headers),
attractor searches (seed, options, sizes, a model with nothing to dissipate), lists
and paths on the command line, options that do not combine, and pyNastran's output.
"""

from __future__ import annotations

import json
import shutil
import time
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from test_cli_files import LONG_FRF, run_cli

from clampband import JointParameters, api
from clampband import resources as R
from clampband.attractors import search
from clampband.attractors.model import OrbitModel
from clampband.errors import InputError
from clampband.parameters import ParameterError
from clampband.solvers.base import Status, SteadyState
from clampband.structures.files import load_structure

EXAMPLES = Path(str(resources.files("clampband") / "examples"))


def one_line_exit_2(rc, out, err, *needles):
    """Exit 2, one line on stderr holding every needle, no traceback, no stdout."""
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert out == ""
    return lines[0]


def one_line_error(exc_info, *needles):
    msg = str(exc_info.value)
    assert "\n" not in msg, msg
    for needle in needles:
        assert needle in msg, msg
    return msg


def _nastran_copy(tmp_path, toml_text: str) -> Path:
    """The spacecraft stick model's BDF beside a TOML describing it."""
    shutil.copy(EXAMPLES / "spacecraft_stick.bdf", tmp_path / "spacecraft_stick.bdf")
    f = tmp_path / "s.toml"
    f.write_text(toml_text)
    return f


def _structure_info(path, capsys):
    return run_cli(["structure", "info", str(path)], capsys)


MK = dict(M=np.diag([2.0, 1.0]), K=np.array([[2e4, -1e4], [-1e4, 1e4]]))


# --- structure files ------------------------------------------------------------------
def test_empty_nastran_interface_is_named(tmp_path, capsys):
    pytest.importorskip("pyNastran")
    f = _nastran_copy(tmp_path, 'interface = []\n[bdf]\nfile = "spacecraft_stick.bdf"\n')
    one_line_exit_2(*_structure_info(f, capsys), "interface", "[]", "allowed")


BEAM = ('[beam]\nlength_m = 1.0\nelements = 2\nE_Pa = 70e9\nrho_kg_m3 = 2700.0\n'
        'area_m2 = 0.01\n')


@pytest.mark.parametrize("text, needles", [
    (BEAM + "bogus = 1\n", ["bogus", "[beam]", "allowed", "length_m"]),
    (BEAM + "[[beam.mass]]\nz_m = 0.5\nmass_kg = 10.0\nweight = 3\n",
     ["weight", "[[beam.mass]]", "mass_kg"]),
    ("spc = 42\n" + BEAM, ["spc", "allowed", "name"]),
    ("interface = [0]\n" + BEAM, ["interface", "[beam]"]),
    ('spc = 42\n[chain]\nmasses_kg = [1.0, 1.0]\nsprings_N_m = [1e4]\n', ["spc"]),
    ('[chain]\nmasses_kg = [1.0]\nspring = 3\n', ["spring", "[chain]", "masses_kg"]),
    ('interface = [0]\nextra = 1\n[matrices]\nM = "M.mtx"\nK = "K.mtx"\n',
     ["extra", "modal_damping"]),
    ('interface = [0]\n[matrices]\nM = "M.mtx"\nK = "K.mtx"\nD = "C.mtx"\n',
     ["'D'", "[matrices]", "C"]),
    ('interface = ["1:3"]\nspc = 1\n[bdf]\nfile = "x.bdf"\n', ["spc", "[bdf]"]),
    ('interface = ["1:3"]\n[bdf]\nfile = "x.bdf"\nsubcase = 1\n', ["subcase", "spc"]),
    ('interface = [0]\n[op4]\nfile = "x.op4"\nstifness = "KAA"\n',
     ["stifness", "stiffness"]),
    ('interface = [0]\nspc = 3\n[op4]\nfile = "x.op4"\n', ["spc", "held"]),
], ids=["beam", "beam mass", "top level beam", "beam interface at top level",
        "top level chain", "chain", "top level matrices", "matrices", "top level bdf", "bdf",
        "op4", "top level op4"])
def test_unknown_structure_keys_refused(tmp_path, capsys, text, needles):
    f = tmp_path / "s.toml"
    f.write_text(text)
    line = one_line_exit_2(*_structure_info(f, capsys), *needles)
    assert "unknown key" in line


def test_unknown_npz_array_refused(tmp_path, capsys):
    f = tmp_path / "s.npz"
    np.savez(f, **MK, interface=[0], modal_dampng=[0.02])
    one_line_exit_2(*_structure_info(f, capsys), "modal_dampng", "did you mean "
                    "'modal_damping'", "allowed")


def test_the_examples_hold_only_known_keys(capsys):
    for name in ("spacecraft-beam", "adapter-beam", "two-mass", "spacecraft-planar"):
        assert load_structure(name).n_dofs > 0


def test_toml_values_are_shown_as_written(tmp_path, capsys):
    pytest.importorskip("pyNastran")
    f = _nastran_copy(tmp_path, 'interface = [true]\n[bdf]\nfile = "spacecraft_stick.bdf"\n')
    line = one_line_exit_2(*_structure_info(f, capsys), "interface", "true")
    assert "np." not in line and "True" not in line


def test_boolean_index_is_not_dof_1(tmp_path, capsys):
    from scipy.io import mmwrite

    mmwrite(tmp_path / "M.mtx", MK["M"])
    mmwrite(tmp_path / "K.mtx", MK["K"])
    f = tmp_path / "s.toml"
    f.write_text('interface = [true]\n[matrices]\nM = "M.mtx"\nK = "K.mtx"\n')
    line = one_line_exit_2(*_structure_info(f, capsys), "interface", "true")
    assert "np." not in line


def test_complex_matrix_refused_zero_imaginary_accepted(tmp_path, capsys):
    bad = tmp_path / "c.npz"
    np.savez(bad, M=MK["M"], K=MK["K"] + 1j * np.eye(2), interface=[0])
    one_line_exit_2(*_structure_info(bad, capsys), "K", "complex", "real")
    ok = tmp_path / "c0.npz"
    np.savez(ok, M=MK["M"] + 0j, K=MK["K"], interface=[0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning: the real part is the value
        s = load_structure(ok)
    assert s.M.dtype == float and s.M[0, 0] == 2.0


def test_damping_matrix_and_modal_damping_refused_together(tmp_path, capsys):
    f = tmp_path / "both.npz"
    np.savez(f, **MK, C=0.01 * MK["K"], modal_damping=[0.02], interface=[0])
    one_line_exit_2(*_structure_info(f, capsys), "C", "modal_damping", "one of")
    from scipy.io import mmwrite

    for k, a in (("M", MK["M"]), ("K", MK["K"]), ("C", 0.01 * MK["K"])):
        mmwrite(tmp_path / f"{k}.mtx", a)
    t = tmp_path / "both.toml"
    t.write_text('interface = [0]\nmodal_damping = [0.02]\n[matrices]\nM = "M.mtx"\n'
                 'K = "K.mtx"\nC = "C.mtx"\n')
    one_line_exit_2(*_structure_info(t, capsys), "C", "modal_damping")


def _mm_toml(tmp_path, m_text: str) -> Path:
    from scipy.io import mmwrite

    (tmp_path / "M.mtx").write_text(m_text)
    mmwrite(tmp_path / "K.mtx", MK["K"])
    f = tmp_path / "s.toml"
    f.write_text('interface = [0]\n[matrices]\nM = "M.mtx"\nK = "K.mtx"\n')
    return f


def test_matrix_market_pattern_refused(tmp_path, capsys):
    f = _mm_toml(tmp_path, "%%MatrixMarket matrix coordinate pattern general\n2 2 2\n1 1\n"
                           "2 2\n")
    one_line_exit_2(*_structure_info(f, capsys), "M", "pattern", "allowed")


def test_matrix_market_too_large_refused_before_reading(tmp_path, capsys):
    f = _mm_toml(tmp_path, "%%MatrixMarket matrix coordinate real general\n"
                           "100000000 100000000 1\n1 1 1.0\n")
    t0 = time.perf_counter()
    line = one_line_exit_2(*_structure_info(f, capsys), "M", "100000000", "GiB",
                           "available")
    assert time.perf_counter() - t0 < 10
    assert "MemoryError" not in line


def test_matrix_market_not_square_refused_from_its_header(tmp_path, capsys):
    f = _mm_toml(tmp_path, "%%MatrixMarket matrix coordinate real general\n2 3 1\n1 1 1.0\n")
    one_line_exit_2(*_structure_info(f, capsys), "M", "2 x 3", "square")


# --- attractor searches ---------------------------------------------------------------
def test_negative_seed_cli(capsys):
    one_line_exit_2(*run_cli(["attractors", "--freq", "150", "--seed", "-1", "--samples",
                              "4"], capsys), "--seed", "-1", ">= 0")


@pytest.mark.parametrize("seed", [-1, 1.5, True, "0"])
def test_bad_seed_api(seed):
    with pytest.raises(InputError) as e:
        api.find_attractors("baseline", 150.0, 4, seed=seed)
    one_line_error(e, "seed", ">= 0")


@pytest.mark.parametrize("call", [
    lambda: api.find_attractors("baseline", 150.0, 4, bogus=1),
    lambda: api.find_attractors("baseline", 150.0, 4, contact="table.json"),
    lambda: api.attractor_map("baseline", [150.0], 4, bogus=1),
    lambda: api.basin_map("baseline", 150.0, bogus=1),
], ids=["find_attractors", "find_attractors contact", "attractor_map", "basin_map"])
def test_unknown_search_options_named(call):
    with pytest.raises(InputError) as e:
        call()
    msg = one_line_error(e, "not known", "max_periods")
    assert "bogus" in msg or "contact" in msg


@pytest.mark.parametrize("contact", ["bad", 3.0, {"R_f": 0.6}, {"R_f": "x", "r_c": 0,
                                                               "k_p": 1e9}])
def test_bad_contact_named(contact):
    with pytest.raises(InputError) as e:
        api.steady_state("baseline", 150.0, "exact", contact=contact)
    one_line_error(e, "contact", "R_f", "k_p")


def test_unknown_joint_parameter_named():
    with pytest.raises(ParameterError) as e:
        JointParameters(bogus=1)
    one_line_error(e, "bogus", "known:", "t0")


def test_undamped_frictionless_joint_has_no_attractor(capsys):
    one_line_exit_2(*run_cli(["attractors", "--freq", "150", "--set", "xi=0", "--set",
                              "mu=0", "--samples", "4"], capsys), "xi", "mu", "allowed")
    with pytest.raises(InputError) as e:
        api.joint_model(JointParameters(xi=0.0, mu=0.0))
    one_line_error(e, "xi", "mu")
    api.joint_model(JointParameters(xi=0.0))  # friction dissipates: attractors can exist


class _NothingSettles(OrbitModel):
    """An orbit model where no state ever settles and no orbit converges."""

    state_names = ("x", "v")
    state_units = ("m", "m/s")

    def periods(self, frequency_hz, x0, n):
        return np.tile(np.asarray(x0, float) + 0.3, (n + 1, 1))

    def steady_state(self, frequency_hz, x0, kmax):
        return SteadyState(frequency_hz=frequency_hz, period_multiple=0, t=np.zeros(0),
                           x=np.zeros((0, 2)), x0=np.asarray(x0, float),
                           status=Status.NO_CONVERGENCE, message="no orbit")

    def box(self, frequency_hz, hint=None):
        return np.zeros(2), np.ones(2)

    def rest_state(self):
        return np.zeros(2)

    def continuation_problem(self, k):  # pragma: no cover (never continued)
        raise NotImplementedError


def _nothing_found(*args, **kwargs):
    return search.find_attractors(_NothingSettles(), 150.0, 4, max_periods=40)


def test_search_with_no_known_attractor_reports_the_samples():
    res = _nothing_found()
    assert res.attractors == [] and res.not_settled == 4
    assert res.not_settled_reasons == {"no attractor approached within 40 periods": 4}


def test_no_attractor_found_is_one_line_exit_1(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(api, "find_attractors", _nothing_found)
    out = tmp_path / "a.json"
    rc, stdout, err = run_cli(["attractors", "--freq", "150", "--samples", "4", "--quiet",
                               "--json", "--out", str(out)], capsys)
    assert rc == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert "no attractor found at 150 Hz" in lines[0] and "4 samples" in lines[0]
    assert "no attractor approached within 40 periods" in lines[0]
    assert stdout == "" and not out.exists()


def test_huge_sample_count_refused_before_allocating(capsys):
    t0 = time.perf_counter()
    one_line_exit_2(*run_cli(["attractors", "--freq", "150", "--samples", "1000000000"],
                             capsys), "--samples", "1000000000", "GiB", "available")
    assert time.perf_counter() - t0 < 10
    with pytest.raises(InputError) as e:
        api.find_attractors("baseline", 150.0, 10 ** 9)
    one_line_error(e, "samples", "GiB")


def test_huge_basin_grid_refused_before_allocating(capsys, monkeypatch):
    monkeypatch.setattr(R, "available_memory", lambda: 2.0 ** 30)  # a 1 GiB machine
    one_line_exit_2(*run_cli(["attractors", "--freq", "150", "--samples", "4",
                              "--basin-grid", "2000x2000"], capsys),
                    "--basin-grid", "2000x2000", "GiB", "1 GiB available")
    with pytest.raises(InputError) as e:
        api.basin_map("baseline", 150.0, grid="2000x2000")
    one_line_error(e, "basin grid", "GiB")


def test_memory_check_leaves_ordinary_sizes_alone(monkeypatch):
    monkeypatch.setattr(R, "available_memory", lambda: 2.0 ** 30)
    api.check_attractor_search(256, 6)
    assert api.parse_basin_grid("60x60") == (60, 60)


# --- lists and paths on the command line ----------------------------------------------
@pytest.mark.parametrize("freqs", ["100,,200", ",100", "100, ,200"])
def test_empty_item_in_frequency_list(capsys, freqs):
    one_line_exit_2(*run_cli(["frf", "--freqs", freqs, "--quiet"], capsys), "--freqs",
                    "empty")


def test_trailing_comma_is_still_one_point():
    assert api.parse_frequencies("120,").tolist() == [120.0]


def test_empty_item_in_study_values():
    with pytest.raises(InputError) as e:
        api.parse_study_values("S", "1e4,,2e4")
    one_line_error(e, "S", "empty")


@pytest.mark.parametrize("args, option", [
    (LONG_FRF + ["--config", ""], "--config"),
    (LONG_FRF + ["--out", ""], "--out"),
    (LONG_FRF + ["--plot", ""], "--plot"),
    (LONG_FRF + ["--contact", ""], "--contact"),
    (LONG_FRF + ["--payload", ""], "--payload"),
    (LONG_FRF + ["--adapter", ""], "--adapter"),
    (LONG_FRF + ["--out", "  "], "--out"),
    (["attractors", "--freqs", "20:600:1", "--out", ""], "--out"),
    (["sine", "--spec", "paper", "--limits", ""], "--limits"),
    (["study", "wedge", "--serial", "--no-cache", "--cache", ""], "--cache"),
    (["study", "uq", "--serial", "--no-cache", "--inputs", ""], "--inputs"),
    (["calibrate", "--out", ""], "--out"),
    (["fe", "identify", "--out", ""], "--out"),
    (["reproduce", "--out", ""], "--out"),
    (["structure", "reduce", "two-mass", "--modes", "1", "--out", ""], "--out"),
], ids=lambda v: v if isinstance(v, str) else " ".join(v[:2]))
def test_empty_path_refused(tmp_path, capsys, monkeypatch, args, option):
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    one_line_exit_2(*run_cli(args, capsys), option, "empty")
    assert time.perf_counter() - t0 < 20, "computed before the check"
    assert list(tmp_path.iterdir()) == []


# --- options that do not combine ------------------------------------------------------
@pytest.mark.parametrize("symbol", ["M=100", "I_cg=10", "h_cg=2"])
def test_payload_mass_set_with_payload_structure(capsys, symbol):
    one_line_exit_2(*run_cli(LONG_FRF + ["--set", symbol, "--payload", "two-mass"], capsys),
                    f"--set {symbol.split('=')[0]}", "--payload", "two-mass")


def test_payload_mass_with_adapter_only_is_used(capsys):
    """Without --payload the rigid payload of mass M sits on the adapter: M is used."""
    rc, out, err = run_cli(["frf", "--freqs", "100", "--set", "M=2000", "--adapter",
                            "adapter-beam", "--quiet", "--json"], capsys)
    assert rc == 0, err


@pytest.mark.parametrize("args", [LONG_FRF + ["--accel", "0.5"],
                                  ["attractors", "--freq", "150", "--accel", "0.5"],
                                  LONG_FRF + ["--accel", "0.5", "--payload", "two-mass"]])
def test_accel_needs_the_sector_model(capsys, args):
    one_line_exit_2(*run_cli(args, capsys), "--accel", "--sectors")


def test_jump_to_the_same_frequency(capsys):
    one_line_exit_2(*run_cli(["jump", "--f1", "302", "--f2", "302"], capsys), "--f1",
                    "--f2", "302")
    with pytest.raises(InputError) as e:
        api.jump("baseline", 302.0, 302.0)
    one_line_error(e, "f2", "302")


# --- output names the file system cannot hold -----------------------------------------
@pytest.mark.parametrize("stem_length", [300, 250])
def test_output_name_too_long_refused_before_computing(tmp_path, capsys, monkeypatch,
                                                       stem_length):
    """300 characters exceed the usual 255-byte limit; 250 fit, but the temporary file
    written first (``.<name>.tmp-<host>-<pid>-<token>.nc``) does not."""
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    one_line_exit_2(*run_cli(LONG_FRF + ["--out", "a" * stem_length + ".nc"], capsys),
                    "--out", "too long", "255")
    assert time.perf_counter() - t0 < 20
    assert list(tmp_path.iterdir()) == []


def test_output_folder_name_too_long(tmp_path, capsys):
    one_line_exit_2(*run_cli(["reproduce", "--out", str(tmp_path / ("d" * 300))], capsys),
                    "--out", "too long")


# --- pyNastran's chatter --------------------------------------------------------------
def test_nastran_json_is_the_only_stdout(capfd):
    pytest.importorskip("pyNastran")
    from clampband.cli import main

    rc = main(["structure", "info", str(EXAMPLES / "structure_spacecraft_nastran.toml"),
               "--json"])
    out, err = capfd.readouterr()
    assert rc == 0 and err == ""
    assert json.loads(out)["n_dofs"] == 55


@pytest.mark.parametrize("edit", [
    ("GRID,2,,0.,0.,0.25", "GRID,2,,0.,0.,0.25\nGRID,2,,0.,0.,0.35"),  # a repeated grid
    ("CBAR,1,1,1,2,1.,0.,0.", "CBAR,1,1,1,2,1.,999     CBAR,2,1"),  # a broken field
], ids=["repeated grid", "bad field"])
def test_broken_bdf_is_one_line_on_stderr_only(tmp_path, capfd, edit):
    pytest.importorskip("pyNastran")
    from clampband.cli import main

    text = (EXAMPLES / "spacecraft_stick.bdf").read_text()
    assert edit[0] in text
    (tmp_path / "b.bdf").write_text(text.replace(edit[0], edit[1], 1))
    f = tmp_path / "b.toml"
    f.write_text('interface = ["1:3"]\n[bdf]\nfile = "b.bdf"\n')
    rc = main(["structure", "info", str(f), "--json"])
    out, err = capfd.readouterr()
    one_line_exit_2(rc, out, err, "b.toml", "not a readable BDF")

