"""Real CalculiX runs of the joint section on a coarse mesh (Sec. 3.1 load cycle).

Each run takes well under a minute on an idle 2-core machine with one thread;
the module runs five (friction with preload calibration, frictionless, the
flange flush with the shell, one beyond the rigid-wedge capacity, and one that
must fail).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from clampband import JointParameters
from clampband.coefficients import slip_capacity_T_max

pytestmark = pytest.mark.needs_ccx
pytest.importorskip("gmsh", reason="gmsh (extra 'fe') not installed")

from clampband.fe.deck import LoadProgram  # noqa: E402
from clampband.fe.geometry import FEGeometry  # noqa: E402
from clampband.fe.identify import default_program, identify  # noqa: E402
from clampband.fe.run import CalculixError, CalculixNotFound  # noqa: E402

H = 2.5e-3  # coarse test mesh
GEOM = FEGeometry(shell_far_size_factor=1.5)  # coarse far shell: a uniform membrane there


def _program(p, **kw):
    return default_program(p, 1.0, cycles=1, increments=4, preload_increments=4, **kw)


@pytest.fixture(scope="module")
def friction_run(tmp_path_factory):
    p = JointParameters()
    return identify(p, H, geometry=GEOM, program=_program(p),
                    workdir=tmp_path_factory.mktemp("fric"))


@pytest.fixture(scope="module")
def frictionless_run(tmp_path_factory):
    p = JointParameters(mu=0.0)
    return identify(p, H, geometry=GEOM, program=_program(p), calibrate=False,
                    workdir=tmp_path_factory.mktemp("nofric"))


@pytest.mark.parametrize("which", ["friction_run", "frictionless_run"])
def test_global_axial_equilibrium_each_increment(which, request):
    r = request.getfixturevalue(which)
    # Eq. (5): f_c = f_v - p_t, i.e. T = F_v - F_c, within 1 % of the load at every increment
    res = np.abs(r.equilibrium_residual())
    assert np.all(res <= 0.01 * np.maximum(np.abs(r.T), 0.1 * r.program.T_max))
    # the fixed block's reaction is the ring-to-ring force (independent output)
    np.testing.assert_allclose(r.F_block, r.F_c, rtol=0.01, atol=0.001 * r.program.T_max)


def test_achieved_preload_matches_requested(friction_run):
    r = friction_run
    S = r.params.S
    assert abs(r.achieved_preload - S) <= 0.02 * S
    # independent measure: the belt's radial contact force / (2 pi)
    assert abs(r.S_belt_contact[r._preload_end()] - S) <= 0.02 * S
    # one preload-only run calibrates delta_T; its linear correction is used as is (no
    # second calibration run), and the first estimate really was corrected
    assert len(r.calibration) == 1
    assert sorted(d.name for d in Path(r.workdir).iterdir()) == ["calib0", "run"]
    assert r.delta_T != pytest.approx(r.calibration[0]["delta_T_K"], rel=1e-6) or \
        abs(r.calibration[0]["S_N"] - S) <= 0.005 * S


def test_preload_wedge_force_matches_closing_slip(friction_run):
    # during preload the V-segment slides inwards: friction fully mobilised against it,
    # so f_h/f_v is the closing-slip ratio of the wedge with Coulomb friction
    r = friction_run
    i = r._preload_end()
    a = np.radians(r.params.alpha)
    mu = r.params.mu
    ratio = (np.sin(a) + mu * np.cos(a)) / (np.cos(a) - mu * np.sin(a))
    assert r.F_h[i] / r.F_v[i] == pytest.approx(ratio, rel=0.02)
    assert r.f_f[i] < 0 and abs(r.f_f[i]) == pytest.approx(mu * r.f_n[i], rel=0.03)


def test_zero_friction_no_hysteresis_friction_has(friction_run, frictionless_run):
    h0 = frictionless_run.hysteresis("tension")
    h1 = friction_run.hysteresis("tension")
    assert np.max(np.abs(frictionless_run.f_f)) < 1e-3 * frictionless_run.f_n.max()
    # CalculiX's residual tolerance (0.5 % of the force) leaves ~1 % path noise
    assert h0 < 0.025
    assert h1 > 0.04 and h1 > 3 * h0, (h0, h1)


def test_z_r_grows_in_tension_and_is_blocked_in_compression(friction_run):
    r = friction_run
    up = r.branch("tension-loading")
    comp = r.branch("compression-loading")
    dz_t = np.diff(r.z_r[up])
    assert np.all(dz_t > 0)
    span_t = r.z_r[up][-1] - r.z_r[up][0]
    span_c = abs(r.z_r[comp][-1] - r.z_r[comp][0])
    assert span_t > 5e-5  # tens of micrometres at T_max
    assert span_c < 0.2 * span_t
    st = r.stiffness()
    assert st["K_compression_fe_N_per_m"] > 10 * st["K_tension_fe_N_per_m"]
    # open wedge: R_f goes to the wedge head R_f0 at large z_r (Fig. 7a)
    assert r.R_f[up][-1] == pytest.approx(r.params.Rf0, abs=0.5e-3)
    assert np.all((r.R_f[up] >= r.params.Rf0 - 1e-4) & (r.R_f[up] <= r.params.R1))


def test_identified_law(friction_run):
    law = friction_run.identified()
    assert law.z_r.size >= 3 and np.all(np.diff(law.z_r) > 0)
    eff = law.effective()
    assert friction_run.params.Rf0 - 1e-4 <= eff["R_f"] <= friction_run.params.R1
    assert eff["k_p"] > 0


FAKE_CCX = """#!/bin/sh
# stands in for a CalculiX run that stops quietly (exit status 0) at step 2, increment 3
[ "$1" = "-v" ] && { echo "This is Version 2.20"; exit 0; }
cat > "$2.sta" <<EOT
SUMMARY OF JOB INFORMATION
  STEP      INC     ATT  ITRS     TOT TIME     STEP TIME      INC TIME
     1          1     1     4  0.100000E+01  0.100000E+01  0.100000E+01
     2          1     1     4  0.125000E+01  0.250000E+00  0.250000E+00
     2          2     1     4  0.150000E+01  0.500000E+00  0.250000E+00
EOT
printf ' STEP            2\n increment 3 attempt 5\n%s\n' "$FAKE_MESSAGE"
[ -n "$FAKE_SPOOLES" ] && echo "$FAKE_SPOOLES" > spooles.out
exit 0
"""


@pytest.mark.parametrize("message, spooles, expect", [
    ("*ERROR: too many cutbacks", "", "too many cutbacks"),
    (" Job finished", "fatal error: matrix is singular", "singular"),
    (" no convergence", "", "without 'Job finished'"),
])
def test_quiet_failure_reported_with_step_and_files_kept(tmp_path, monkeypatch, message,
                                                         spooles, expect):
    exe = tmp_path / "ccx"
    exe.write_text(FAKE_CCX)
    exe.chmod(0o755)
    monkeypatch.setenv("CLAMPBAND_CCX", str(exe))
    monkeypatch.setenv("FAKE_MESSAGE", message)
    monkeypatch.setenv("FAKE_SPOOLES", spooles)
    p = JointParameters()
    with pytest.raises(CalculixError) as info:
        identify(p, 4e-3, geometry=GEOM, program=_program(p), calibrate=False,
                 workdir=tmp_path / "w")
    err = info.value
    assert expect in str(err) and "step 2, increment 3" in str(err)
    assert "\n" not in str(err) and str(tmp_path / "w" / "run") in str(err)
    assert (tmp_path / "w" / "run" / "joint.inp").exists()


def test_real_ccx_input_error_reported(tmp_path):
    from clampband.fe.run import run_ccx

    (tmp_path / "bad.inp").write_text("*NODE\n1, 0., 0.\n*STEP\n*STATIC\n*BOUNDARY\n"
                                      "NOSUCHSET, 1, 2\n*END STEP\n")
    with pytest.raises(CalculixError, match="CalculiX failed"):
        run_ccx(tmp_path, "bad")
    assert (tmp_path / "bad.log").exists()


def test_beyond_rigid_wedge_capacity_the_belt_stretches(tmp_path):
    # the FE belt is elastic (not the constant tension of assumption 2): far beyond the
    # rigid-wedge capacity the joint slips open and the belt tension rises
    p = JointParameters()
    prog = LoadProgram(T_max=2 * slip_capacity_T_max(p), C_max=0.0, cycles=1, increments=1,
                       preload_increments=2)
    r = identify(p, 4e-3, geometry=GEOM, program=prog, calibrate=False, workdir=tmp_path)
    i = int(np.argmax(r.T))
    assert r.S_belt[i] > 1.5 * r.S_belt[r._preload_end()]
    assert abs(r.f_f[i]) == pytest.approx(p.mu * r.f_n[i], rel=0.02)  # macro slip
    assert abs(r.equilibrium_residual()[i]) < 0.01 * r.T[i]


def test_flush_flange_runs(tmp_path):
    # an edge case of the geometry: the flange's inner radius flush with the shell's inner
    # surface
    # (R3 = R0 - t_s/2) failed in the mesher ("boundary segment not found")
    p = JointParameters().replace(R2=0.600, R3=0.590, t0=0.020)
    # the joint face (the edge that failed) is in contact from the preload on
    prog = LoadProgram(T_max=0.9 * slip_capacity_T_max(p), C_max=0.0, cycles=1, increments=1,
                       preload_increments=2)
    r = identify(p, 4e-3, geometry=GEOM, program=prog, calibrate=False, workdir=tmp_path)
    assert r.z_r[r.branch("tension-loading")][-1] > r.z_r[r._preload_end()] + 2e-5
    assert np.all(np.abs(r.equilibrium_residual()) <= 0.01 * r.program.T_max)
    assert r.R_f[int(np.argmax(r.T))] == pytest.approx(p.Rf0, abs=1e-3)


def test_missing_ccx_one_line_with_install_hint(monkeypatch, tmp_path):
    monkeypatch.setenv("CLAMPBAND_CCX", str(tmp_path / "no-such-ccx"))
    with pytest.raises(CalculixNotFound, match="apt-get install calculix-ccx") as info:
        identify(JointParameters(), H)
    assert "\n" not in str(info.value)
    from clampband.cli import main

    assert main(["fe", "identify", "--quiet"]) == 1
