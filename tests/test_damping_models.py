"""The damping models: paper, constant and relative, with every solver.

Each model reduces, with the joint closed, to a linear 2-DOF system whose
transmissibility has a closed form; every solver must reproduce it, agree with
the others where the joint opens, and the relative model must take the
damping force out of the interface load at low frequency.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model import paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.parameters import DAMPING_MODELS, damping_code
from clampband.sine.spec import G0_M_S2
from clampband.sine.stepped import point_response
from clampband.solvers.base import get_solver

MODELS = {name: damping_code(name) for name in DAMPING_MODELS}


def _closed_amplitude(system: DynamicSystem, f: float) -> float:
    """|z| of the joint-closed linear 2-DOF system: (K - w^2 M + i w C) X = (b + i w b_v) Z_H."""
    M, C, K = system.matrices(closed=True)
    w = 2.0 * math.pi * f
    X = np.linalg.solve(K - w * w * M + 1j * w * C,
                        (system.base_forcing() + 1j * w * system.base_velocity_forcing())
                        * system.P[16])
    return float(abs(X[0]))


@pytest.mark.parametrize("model", DAMPING_MODELS)
@pytest.mark.parametrize("method, rtol", [("exact", 1e-7), ("hbm", 1e-7), ("time", 2e-4)])
def test_joint_closed_transmissibility_in_closed_form(model, method, rtol):
    # a 1 um base motion leaves the preloaded joint closed: the system is linear
    p = JointParameters(damping_model=MODELS[model])
    system = DynamicSystem.from_params(p, excitation=1e-6)
    solver = get_solver(method)(system)
    for f in (40.0, 171.0, 450.0):
        ss = solver.solve(f)
        assert ss.ok and ss.period_multiple == 1
        assert ss.x[:, 1].max() < 0.0  # closed throughout
        # the fundamental's amplitude from the uniform samples (exact for a sinusoid;
        # half the peak-to-peak of 256 samples would be off by up to 1e-4)
        amp = 2.0 * abs(np.fft.rfft(ss.x[:, 0])[1]) / len(ss.x)
        assert amp == pytest.approx(_closed_amplitude(system, f), rel=rtol)


def test_the_models_differ_where_they_should():
    # constant and relative fix c_r at its closed value; relative adds the base velocity
    p = {m: DynamicSystem.from_params(JointParameters(damping_model=c))
         for m, c in MODELS.items()}
    assert p["paper"].P[7] < p["paper"].P[8]  # c_r open < c_r closed (Eq. (21), ERRATA)
    assert p["constant"].P[7] == p["constant"].P[8] == p["paper"].P[8]
    assert p["relative"].P[7] == p["paper"].P[8]
    assert p["paper"].P[17] == p["constant"].P[17] == 0.0
    assert p["relative"].P[17] == p["paper"].P[1]  # c on z_H'
    ms = paper_system(JointParameters(damping_model=2))
    assert ms.structure.base_velocity[0] > 0.0 and ms.joints[0].damping_closed == 0.0


def test_modal_model_damps_each_joint_closed_mode_with_xi():
    from scipy.linalg import eigh

    p = JointParameters(damping_model=MODELS["modal"])
    system = DynamicSystem.from_params(p)
    M, C, K = system.matrices(closed=True, symmetric=True)
    lam, phi = eigh(K, M)
    D = phi.T @ C @ phi
    np.testing.assert_allclose(np.diag(D), 2.0 * p.xi * np.sqrt(lam), rtol=1e-9)
    assert abs(D[0, 1]) <= 1e-9 * abs(D).max()
    np.testing.assert_allclose(C, C.T, rtol=1e-12)  # symmetric, as a damping matrix is
    # no switching: the open state has the same damping
    assert np.array_equal(system.matrices(closed=False)[1], system.matrices(closed=True)[1])
    assert np.array_equal(paper_system(p).structure.C, C)


@pytest.mark.parametrize("model", DAMPING_MODELS)
def test_the_solvers_agree_for_each_model_where_the_joint_opens(model):
    system = DynamicSystem.from_params(JointParameters(damping_model=MODELS[model]))
    amps = {}
    for method in ("exact", "time", "hbm"):
        ss = get_solver(method)(system).solve(122.0)
        assert ss.ok and ss.x[:, 1].max() > 0.0  # the joint opens at resonance
        amps[method] = 0.5 * float(np.ptp(ss.x[:, 0]))
    # the smoothed law (eps = 1e-4 m/s) against the exact one; HBM with H = 10
    assert amps["time"] == pytest.approx(amps["exact"], rel=1e-4)
    assert amps["hbm"] == pytest.approx(amps["exact"], rel=5e-3)


def test_relative_and_modal_damping_take_the_damping_force_out_of_the_interface_load():
    """At 5 Hz (joint closed) the interface load is the payload's inertia force alone.

    ``interface_force`` is the total force ``T = 2 pi Rbar p`` of the payload equation
    (per unit length of the mean flange circle, ``m = M / (2 pi Rbar)``): without
    damping force ``T = M z''``.
    """
    ratios = {}
    for model in ("paper", "relative", "modal"):
        p = JointParameters(damping_model=MODELS[model])
        r = point_response(DynamicSystem.from_params(p), 5.0, PAPER_AMPLITUDE_M)
        assert r.status == "periodic" and r.zr_max_m < 0.0
        inertia = p.M * r.payload_g * G0_M_S2
        ratios[model] = r.interface_force_N / inertia
    assert ratios["relative"] == pytest.approx(1.0, abs=2e-3)
    assert ratios["modal"] == pytest.approx(1.0, abs=2e-3)  # relative to the base too
    assert ratios["paper"] > 2.0  # the paper's model: mostly damping force (docs/sine.md)


def test_damping_model_is_a_checked_parameter():
    with pytest.raises(InputError, match=r"damping_model = 1\.5 is not a model code; allowed: "
                                         r"0 \(paper\), 1 \(constant\), 2 \(relative\)"):
        JointParameters(damping_model=1.5)
    with pytest.raises(InputError, match="damping = 'viscous' is not known; allowed: paper"):
        damping_code("viscous")


def test_cli_damping_option(tmp_path):
    import json
    import subprocess
    import sys

    def run(*args):
        return subprocess.run([sys.executable, "-m", "clampband", "frf", "--freqs",
                               "120", "--method", "exact", "--direction", "up", "--json",
                               "--quiet", *args], capture_output=True, text=True)

    paper, rel = run(), run("--damping", "relative")
    assert paper.returncode == 0 and rel.returncode == 0, rel.stderr
    a = json.loads(paper.stdout)["up"]["amplitude_m"][0]
    b = json.loads(rel.stdout)["up"]["amplitude_m"][0]
    assert b != pytest.approx(a, rel=1e-3)
    bad = run("--damping", "viscous")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def _closed_mode_ratios(structure, joints):
    """Damping ratios of the closed linear system's modes, from its complex eigenvalues."""
    M, C, K = (np.asarray(a, float) for a in (structure.M, structure.C, structure.K))
    K = K.copy()
    C = C.copy()
    for j in joints:
        i = structure.dof_names.index(j.dof)
        K[i, i] += j.k_p
        C[i, i] += j.damping_closed
    n = len(M)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    return np.sort(-lam.real / np.abs(lam)), np.sort(np.abs(lam))


@pytest.mark.parametrize("sectors, input_axes", [(4, "axial"), (8, "lateral"), (8, "both")])
def test_modal_model_damps_every_closed_mode_of_the_sector_model(sectors, input_axes):
    """Every closed mode of the assembled sector model, the rocking mode too, gets xi
    under the modal model; the paper's sector dampers give the rocking mode far less."""
    from clampband.model.bending import bending_system

    p = JointParameters(damping_model=MODELS["modal"], xi=0.03)
    bm = bending_system(p, sectors, input_axes)
    ratios, _ = _closed_mode_ratios(bm.system.structure, bm.system.joints)
    assert len(ratios) == sectors + 2
    np.testing.assert_allclose(ratios, 0.03, rtol=1e-6)
    # the base's rigid motion (z = z_H) is undamped: the base-velocity forcing is C r
    bv = np.asarray(bm.system.structure.base_velocity)
    C = np.asarray(bm.system.structure.C)
    axial = 0.0 if input_axes == "lateral" else 1.0
    np.testing.assert_allclose(bv, axial * C[:, 0], rtol=1e-12, atol=0.0)
    paper = bending_system(JointParameters(xi=0.03), sectors, input_axes)
    ratios_paper, _ = _closed_mode_ratios(paper.system.structure, paper.system.joints)
    assert ratios_paper.min() < 0.5 * 0.03  # the rocking mode: the sector dampers only


def test_modal_model_damps_the_sector_to_sector_modes_of_the_axial_sector_model():
    p = JointParameters(damping_model=MODELS["modal"])
    ms = paper_system(p, sectors=6)
    ratios, _ = _closed_mode_ratios(ms.structure, ms.joints)
    assert len(ratios) == 7
    np.testing.assert_allclose(ratios, p.xi, rtol=1e-6)
    # the axisymmetric model's two modes are among them (the sectors moving alike)
    _, w6 = _closed_mode_ratios(ms.structure, ms.joints)
    one = paper_system(p)
    _, w1 = _closed_mode_ratios(one.structure, one.joints)
    for w in w1:
        assert np.min(np.abs(w6 - w)) <= 1e-9 * w
