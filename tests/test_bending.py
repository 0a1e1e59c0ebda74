"""The joint under bending: the sector model, its capacity and its sine response."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from scipy.linalg import eigh

from clampband.capacity import JointStatics, SectorRing, capacity_envelope, parse_loads
from clampband.cli import main
from clampband.errors import InputError
from clampband.model.bending import bending_system, linear_rocking_frequency_hz
from clampband.model.paper import paper_system
from clampband.parameters import JointParameters
from clampband.solvers.base import get_solver
from clampband.solvers.time_integration import harmonic_excitation, kernel_system, state_derivative
from clampband.static import equilibrium

P = JointParameters()


def _rhs(system, y, t=1.3e-3, f=120.0, Z=1e-3):
    """``dy/dt`` of the compiled time solver's model (closed state from the DOFs' signs)."""
    S = kernel_system(system)
    n = system.n_dofs
    closed = np.array([y[d] <= 0.0 for d in system.joint_dofs])
    out = np.empty(2 * n)
    state_derivative(t, y, S, closed, 0, harmonic_excitation(Z, f), np.empty(system.n_joints),
                     out)
    return out


# --- the sector model -------------------------------------------------------------------

def test_one_sector_is_the_axisymmetric_model():
    a, b = bending_system(P, 1).system, paper_system(P)
    for x, y in zip(a.all_closed(), b.all_closed()):
        np.testing.assert_array_equal(x, y)
    assert a.dof_names == b.dof_names == ("z", "z_r")


@pytest.mark.parametrize("N", [3, 8])
@pytest.mark.parametrize("zr", [-2e-7, 3e-6])  # closed and open sectors
def test_sectors_alike_under_axial_load_are_eq22(N, zr):
    """With every sector alike and no rocking, the sector model's equations are Eq. (22)'s."""
    ref = paper_system(P)
    bm = bending_system(P, N, "axial").system
    z, vz, vr = 4e-4, -0.02, 0.003
    d_ref = _rhs(ref, np.array([z, zr, vz, vr]))
    y = np.concatenate([[z, 0.0], np.full(N, zr), [vz, 0.0], np.full(N, vr)])
    d = _rhs(bm, y)
    n = bm.n_dofs
    np.testing.assert_allclose(d[[0, n]], d_ref[[0, 2]], rtol=1e-10, atol=0)
    np.testing.assert_allclose(d[n + 2:], d_ref[3], rtol=1e-10, atol=0)
    np.testing.assert_allclose(d[2:n], zr * 0 + vr, rtol=1e-12)
    assert abs(d[n + 1]) <= 1e-10 * abs(d_ref[2])  # no rocking acceleration


def test_sectors_under_axial_sine_respond_like_eq22():
    """The time solver's steady state of 4 sectors under axial input is Eq. (22)'s."""
    ref = get_solver("time")(paper_system(P), 1e-3).solve(150.0)
    bm = bending_system(P, 4, "axial")
    ss = get_solver("time")(bm.system, 1e-3).solve(150.0)
    assert ss.ok and ref.ok
    a = 0.5 * np.ptp(ss.x[:, 0])
    a_ref = 0.5 * np.ptp(ref.x[:, 0])
    assert a == pytest.approx(a_ref, rel=2e-4)
    assert np.max(np.abs(ss.x[:, 1])) < 1e-9  # no rocking


def test_rocking_frequency_closed_form():
    """Joint closed: the rocking mode is k_theta / (I_cg + M h^2), k_theta = k_line pi R^3."""
    for p in (P, P.replace(I_cg=400.0, h_cg=2.0)):
        M, C, K, _ = bending_system(p, 12, "lateral").system.all_closed()
        f = np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * math.pi)
        f_rock = linear_rocking_frequency_hz(p)
        assert np.min(np.abs(f - f_rock)) / f_rock < 1e-4
    assert linear_rocking_frequency_hz(P.replace(h_cg=2.0)) < linear_rocking_frequency_hz(P)


def test_lateral_input_against_the_linear_closed_form():
    """A small lateral input keeps the joint closed: the time solver's rocking amplitude
    equals the linear frequency response, through the base-acceleration input."""
    bm = bending_system(P, 6, "lateral")
    X, f = 2e-6, 30.0
    ss = get_solver("time")(bm.system, X).solve(f)
    assert ss.ok
    M, C, K, _ = bm.system.all_closed()
    s = bm.system.structure
    w = 2 * math.pi * f
    # z_H = X sin(w t) = Im(X e^{iwt}): force (b + i w b_v - w^2 b_a) X
    Q = np.linalg.solve(K - w * w * M + 1j * w * C,
                        (s.base + 1j * w * s.base_velocity - w * w * s.base_acceleration) * X)
    assert 0.5 * np.ptp(ss.x[:, 1]) == pytest.approx(abs(Q[1]), rel=2e-3)
    assert np.all(ss.x[:, 2:bm.system.n_dofs] <= 0.0)  # closed throughout


def test_bad_input_is_one_line():
    for bad in (0, 2, -3, 5000, 2.5, True):
        with pytest.raises(InputError, match="sectors"):
            bending_system(P, bad, "lateral")
    with pytest.raises(InputError, match="input"):
        bending_system(P, 4, "sideways")
    with pytest.raises(InputError, match="sectors >= 3"):
        bending_system(P, 1, "lateral")
    with pytest.raises(InputError, match="I_cg"):
        P.replace(I_cg=-1.0)
    with pytest.raises(InputError, match="h_cg"):
        P.replace(h_cg=0.0)  # the centre of gravity must be above the plane
    with pytest.raises(InputError, match="h_cg"):
        P.replace(h_cg=-0.5)


# --- static capacity --------------------------------------------------------------------

def test_sector_law_is_eq23():
    """The tabulated sector law reproduces Eq. (23)'s equilibrium at any load."""
    st = JointStatics(P)
    for start in (0.0, 30e3, 60e3):
        law = st.law(start)
        Zs = st.Z_R(start, st.Z0)
        for p in np.linspace(-3e5, 3e5, 41):
            Z = equilibrium(st.joint, p * st.circumference, Zs)[0]
            assert law.opening(p) == pytest.approx(Z, abs=1e-15)
            assert law.line_load(law.displacement(p)) == pytest.approx(p, rel=1e-9, abs=1e-6)
        assert np.all(np.diff(law.w) >= 0)


def test_levels_and_axial_capacity():
    st = JointStatics(P)
    lv = st.levels
    assert 0 < lv.gap_onset < lv.slip_onset < lv.ultimate
    # Eq. (23): zero contact pressure at the gap onset, the wedge at its opening slip value
    assert st.Z_R(lv.gap_onset * (1 - 1e-9), st.Z0) <= 0.0
    assert st.state(0.5 * (lv.gap_onset + lv.slip_onset), st.Z0) == "contact-stick"
    assert st.state(lv.slip_onset * 1.01, st.Z0) == "slip-opening"
    T_max = st.coefficients.slip_capacity_N
    assert lv.ultimate * st.circumference == pytest.approx(T_max, rel=1e-12)


def test_equilibrium_of_the_distribution():
    ring = SectorRing(P, 24)
    for F, M in ((0.0, 60e3), (-2e5, 1.5e5), (1e5, 2e4)):
        d = ring.distribution(F, M)
        dL = 2 * math.pi * P.R0 / 24
        assert dL * d.line_load.sum() == pytest.approx(F, abs=1e-6 * (abs(F) + abs(M)))
        assert dL * P.R0 * (d.line_load * ring.cos).sum() == pytest.approx(M, rel=1e-9)


def test_linear_before_gapping_and_gap_onset_is_the_formula():
    """Below gap onset the sectors are linear alike: the line load is the formula's, and the
    gap-onset moment equals it for every N >= 3."""
    for N in (3, 8, 16):
        ring = SectorRing(P, N)
        d = ring.distribution(-5e4, 20e3)
        assert d.line_load.max() < ring.statics.levels.gap_onset
        np.testing.assert_allclose(d.line_load, d.line_load_linear, rtol=1e-9, atol=1e-6)
        for F in (-1e5, 0.0, 3e4):
            lv = ring.statics.levels.gap_onset
            assert ring.threshold_moment(F, lv) == pytest.approx(
                ring.linear_threshold_moment(F, lv), rel=1e-9)


def test_slip_onset_moment_converges_with_sectors():
    """Slip onset: the line load redistributes a little (rings touching without pressing
    are stiffer than pressed ones), so the moment converges with N to a value within
    0.5 % of the line-load formula's."""
    vals = []
    for N in (8, 16, 32, 64):
        ring = SectorRing(P, N)
        vals.append(ring.threshold_moment(0.0, ring.statics.levels.slip_onset))
    lin = SectorRing(P, 8).linear_threshold_moment(0.0, JointStatics(P).levels.slip_onset)
    d = np.abs(np.diff(vals))
    assert d[2] < d[1] < d[0]
    assert abs(vals[-1] - lin) / lin < 5e-3
    assert vals[-1] != pytest.approx(lin, rel=1e-6)  # the redistribution is there


def test_ultimate_above_the_formula():
    """Open sectors soften, the load spreads: the first slip-out needs more moment than
    the formula says."""
    env = capacity_envelope(P, 32, [-1e5, 0.0, 2e5])
    assert np.all(env.moment["ultimate"] > env.moment_linear["ultimate"])


def test_rotating_the_load_by_one_sector_changes_nothing():
    N = 12
    a = capacity_envelope(P, N, [-1e5, 0.0, 1e5], direction_deg=0.0)
    b = capacity_envelope(P, N, [-1e5, 0.0, 1e5], direction_deg=360.0 / N)
    for lv in a.moment:
        np.testing.assert_allclose(a.moment[lv], b.moment[lv], rtol=1e-10)
    da = SectorRing(P, N, 0.0).distribution(0.0, 80e3)
    db = SectorRing(P, N, 360.0 / N).distribution(0.0, 80e3)
    np.testing.assert_allclose(np.roll(da.line_load, 1), db.line_load, rtol=1e-9, atol=1e-6)


def test_capacity_bad_input():
    with pytest.raises(InputError, match="sectors"):
        capacity_envelope(P, 2)
    with pytest.raises(InputError, match="axial"):
        capacity_envelope(P, 8, [np.nan])
    for text in ("5:1:1", "1:2", "a,b", "0:1e9:1", ""):
        with pytest.raises(InputError, match="--axial"):
            parse_loads(text)
    np.testing.assert_allclose(parse_loads("-1e5:1e5:1e5"), [-1e5, 0.0, 1e5])


# --- CLI --------------------------------------------------------------------------------

def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_capacity_json_and_plot(tmp_path, capsys):
    png = tmp_path / "env.png"
    code, out, err = _run(capsys, "capacity", "--sectors", "16", "--axial", "-1e5:1e5:1e5",
                          "--json", "--plot", str(png))
    assert code == 0, err
    d = json.loads(out)
    assert d["sectors"] == 16 and d["axial_N"] == [-1e5, 0.0, 1e5]
    for k in ("moment_gap_onset_Nm", "moment_slip_onset_Nm", "moment_ultimate_Nm"):
        assert len(d[k]) == 3
    assert d["moment_gap_onset_Nm"][2] is None  # 100 kN alone exceeds gap onset (54 kN)
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("args", [["capacity", "--sectors", "2"],
                                  ["capacity", "--axial", "1:0:1"],
                                  ["capacity", "--set", "h_cg=-1"],
                                  ["static", "--moment", "1e4", "--sectors", "1"],
                                  ["frf", "--freqs", "30:40:5", "--input", "lateral"],
                                  ["frf", "--freqs", "30:40:5", "--input", "lateral",
                                   "--sectors", "4", "--accel", "-1"],
                                  ["sine", "--spec", "acceptance", "--axis", "lateral",
                                   "--sectors", "2"]])
def test_cli_bad_input_exit_2(args, tmp_path, capsys, monkeypatch):
    # a cold numba cache announces its compiling first: bad input must be refused before
    from clampband.solvers import kernels

    monkeypatch.setattr(kernels, "announce_compilation",
                        lambda *a, **k: print("compiling solver kernels", file=sys.stderr))
    code, out, err = _run(capsys, *args)
    assert code == 2
    assert out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_cli_static_moment(capsys):
    code, out, err = _run(capsys, "static", "--moment", "5e4", "--sectors", "8", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert len(d["line_load_N_per_m"]) == 8
    assert d["margin_gap_N_per_m"] < 0 < d["margin_ultimate_N_per_m"]


def test_cli_frf_lateral_json(capsys):
    code, out, err = _run(capsys, "frf", "--freqs", "40,44", "--input", "lateral",
                          "--sectors", "4", "--accel", "0.3", "--direction", "up", "--json",
                          "--quiet")
    assert code == 0, err
    sw = json.loads(out)["sweeps"][0]
    assert len(sw["rocking_deg"]) == len(sw["line_load_max_N_per_m"]) == 2
    assert all(v > 0 for v in sw["rocking_deg"])


def test_exact_solver_on_the_sector_model_against_the_linear_closed_form():
    """The exact solver takes the sector model; joint closed, it is the linear response."""
    bm = bending_system(P, 3, "lateral")
    X, f = 2e-6, 30.0
    ss = get_solver("exact")(bm.system, X).solve(f)
    assert ss.ok, ss.message
    M, C, K, _ = bm.system.all_closed()
    s = bm.system.structure
    w = 2 * math.pi * f
    Q = np.linalg.solve(K - w * w * M + 1j * w * C,
                        (s.base + 1j * w * s.base_velocity - w * w * s.base_acceleration) * X)
    assert 0.5 * np.ptp(ss.x[:, 1]) == pytest.approx(abs(Q[1]), rel=1e-4)
