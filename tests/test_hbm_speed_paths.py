"""The compiled harmonic balance residual gives the numbers of the numpy one.

:meth:`HarmonicBalance._full_residual` is one compiled call
(:func:`clampband.solvers._hbm_kernels.hbm_residual_kernel`): the linear operator
harmonic by harmonic, the AFT samples, the elements' kernel, the analysis and the
Jacobian blocks from the Fourier sums of the slopes (``F diag(c) E`` without the
``nh x N x nh`` product). The reference here is the numpy balance it replaced,
written out from the class's own pieces (``linear_operator``, the FFT ``analyse``,
the synthesis matrices), on one and several elements, base velocity and
acceleration inputs, k = 1 and 2; and the continuation of Eq. (22) keeps its
period doublings and folds. No timing here (benchmarks/peer_pyharm.py).
"""

import math

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.model import LinearStructure, MechanicalSystem, paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.solvers._hbm_kernels import _fourier_pairs, _product_matrix
from clampband.solvers.hbm import HarmonicBalance

P0 = JointParameters()


def _numpy_residual(hb, Q, f):
    """``(R, J, dRdf)`` of the uncondensed balance as computed before the compiled kernel."""
    w = hb.omega(f)
    n, nh, jd = hb.n_dofs, hb.nh, hb.joint_dofs
    L = hb.linear_operator(w).copy()
    vr, ar, _ = hb._kernel(Q.reshape(n, nh)[jd], w)
    rw = hb._row_weight_full
    R = L @ Q
    R.reshape(n, nh)[jd] += hb._analyse_rows(hb._Gw)
    R -= hb.forcing(w)
    J = L
    for e, d in enumerate(jd):
        blk = (hb._DZ[e][:, None] * hb.E + (w * hb._DV[e])[:, None] * hb.Ed
               + (w * w * hb._DA[e])[:, None] * hb.Edd)
        J[d * nh:(d + 1) * nh, d * nh:(d + 1) * nh] += hb.analyse(blk)
    dRdf = hb.linear_operator_dw(w) @ Q
    dRdf.reshape(n, nh)[jd] += hb._analyse_rows((hb._DV * vr + hb._DA * 2.0 * ar) / w)
    dRdf -= hb.Fv + (2.0 * w) * hb.Fa
    return R * rw, J * rw[:, None], dRdf * rw * (2.0 * math.pi / hb.k)


def _contact_crossing_guess(hb, rng, amp=1e-3):
    """Coefficients whose joint DOFs cross ``u = 0`` (the kernel's every branch is used)."""
    Q = np.zeros((hb.n_dofs, hb.nh))
    Q[:, 1:7] = amp * rng.standard_normal((hb.n_dofs, 6))
    for i, d in enumerate(hb.joint_dofs):
        Q[d, 0] = -2e-6 * (i + 1)
        Q[d, 1:9] = 3e-5 * rng.standard_normal(8)
    return Q.ravel()


def _with_base_inputs():
    """Eq. (22)'s assembly with a base velocity and acceleration input on both DOFs."""
    s = paper_system(P0).structure
    st = LinearStructure(M=s.M, C=s.C, K=s.K, base=s.base, dof_names=s.dof_names,
                         base_velocity=np.array([30.0, 5.0]),
                         base_acceleration=np.array([0.4, 0.01]), name="base inputs")
    return MechanicalSystem(st, paper_system(P0).joints, name="base inputs")


CASES = {
    "eq22": lambda: (DynamicSystem.from_params(P0), None, 10, 1),
    "eq22 frictionless": lambda: (DynamicSystem.from_params(P0.replace(mu=0.0)), None, 10, 1),
    "period 2": lambda: (DynamicSystem.from_params(P0), None, 20, 2),
    "three sectors": lambda: (paper_system(P0, sectors=3), PAPER_AMPLITUDE_M, 6, 1),
    "base inputs": lambda: (_with_base_inputs(), PAPER_AMPLITUDE_M, 8, 1),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("f", [60.0, 140.0, 420.0])
def test_compiled_residual_equals_the_numpy_balance(case, f):
    system, excitation, H, k = CASES[case]()
    hb = HarmonicBalance(system, H, k, excitation=excitation)
    Q = _contact_crossing_guess(hb, np.random.default_rng(int(f)))
    R, J, dRdf = (np.array(a, copy=True) for a in hb.residual(Q, f))
    g = hb._Gw.copy()
    Rn, Jn, dn = _numpy_residual(hb, Q, f)
    assert np.count_nonzero(np.diff(np.sign(hb._DZ), axis=1)) > 0  # the contact is crossed
    assert np.allclose(R, Rn, rtol=1e-12, atol=1e-12 * np.abs(Rn).max())
    assert np.allclose(J, Jn, rtol=1e-11, atol=1e-12 * np.abs(Jn).max())
    assert np.allclose(dRdf, dn, rtol=1e-11, atol=1e-12 * np.abs(dn).max())
    # the kernel's samples are those the reference used (to rounding of the synthesis)
    assert np.allclose(g, hb._Gw, rtol=1e-12, atol=1e-12 * np.abs(g).max())
    assert np.array_equal(hb.residual(Q, f, jacobian=False), R)


def test_product_matrix_is_the_analysis_of_a_sampled_product():
    """``F diag(c) E`` from the Fourier sums of ``c`` up to 2H, for any samples ``c``."""
    hb = HarmonicBalance(DynamicSystem.from_params(P0), 7, n_time=64)
    c = np.random.default_rng(3).standard_normal(hb.N)
    P = 2 * hb.H + 1
    al, be = np.empty(P), np.empty(P)
    _fourier_pairs(c, hb._cosp, hb._sinp, al, be)
    T = np.empty((hb.nh, hb.nh))
    _product_matrix(al, be, hb.H, T)
    assert np.allclose(T, hb.analyse(c[:, None] * hb.E), rtol=1e-12, atol=1e-13)


def test_continuation_of_eq22_keeps_its_doublings_folds_and_stability():
    """190-320 Hz, mu = 0, H = 10: the values computed before the compiled residual."""
    from clampband.analysis.branches import frequency_response_branches

    bs = frequency_response_branches(P0.replace(mu=0.0), 190.0, 320.0, "hbm", 10,
                                     stability_method="hill", refine=False)
    assert np.allclose(bs.period_doublings_hz, [213.0345404555448, 301.35072574922236],
                       rtol=1e-7)
    main, k2 = bs.branches
    # the period-2 branch's turns where it meets the period-1 branch: branch points
    turns = [p for p in k2.special if p.kind == "fold"]
    assert np.allclose([p.value for p in turns], [301.98237626354467, 213.04519862655286],
                       rtol=1e-7)
    assert [p.refined for p in turns] == ["branch point"] * 2 and bs.folds_hz == []
    assert len(main.value) == 14 and len(k2.value) == 148
    changes = main.value[np.nonzero(np.diff(main.stable.astype(int)))[0]]
    assert np.allclose(changes, [212.65316273254714, 285.2318368221533], rtol=1e-7)
    assert main.floquet_max_abs.max() == pytest.approx(1.4359023465418028, rel=1e-7)
    assert k2.stable.all() and "reconnected" in k2.end_reason


@pytest.mark.parametrize("f, ds", [(122.0, 0.02), (250.0, 0.1), (300.0, 1e-4)])
def test_compiled_corrector_is_the_python_loop(f, ds):
    """The compiled bordered Newton gives the Python corrector's point, iterations, message."""
    from clampband.analysis import continuation as C
    from clampband.analysis.branches import HBMProblem, default_settings, hbm_start
    from clampband.solvers.time_integration import steady_state

    prob = HBMProblem(P0, 10)
    s = default_settings("hbm")
    y = hbm_start(prob, steady_state(prob.base_system, f))
    ok, y, _ = C._correct_fixed(prob, y, f / prob.p_scale, s)
    assert ok
    _, Jy, Rl = prob.evaluate(y, f / prob.p_scale)
    t0 = np.zeros(prob.n + 1)
    t0[-1] = 1.0
    t = C.branch_tangent(Jy, Rl, t0)
    u_pred = np.concatenate([y, [f / prob.p_scale]]) + ds * t
    fast = prob.corrector(u_pred, t, s)
    slow = C._corrector_raw(prob, u_pred, t, s)
    assert fast[0] and slow[0] and fast[4] == slow[4] and fast[5] == slow[5] == ""
    assert np.allclose(fast[1], slow[1], rtol=1e-9, atol=1e-12)
    assert np.allclose(fast[2], slow[2], rtol=1e-9, atol=1e-9 * np.abs(slow[2]).max())
    # a singular border (a zero tangent): both report it the same way
    bad = prob.corrector(u_pred, 0.0 * t, s)
    assert bad[0] is False and bad[5] == C._corrector_raw(prob, u_pred, 0.0 * t, s)[5] \
        == "singular bordered Jacobian"
    # and with too few iterations allowed, the same message
    s1 = default_settings("hbm")
    s1.max_iter = 1
    assert prob.corrector(u_pred, t, s1)[5] == C._corrector_raw(prob, u_pred, t, s1)[5]
