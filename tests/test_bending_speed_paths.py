"""The time solver's fast paths on the sector model: block-sparse kernels, extrapolation.

Correctness only (no timing): the arrowhead factorisation is the dense one, the
block-sparse kernels integrate the same trajectory as the dense ones, and the
return-map extrapolation reaches the same steady state as plain integration
(within the return map's ``tol``), undoes a jump that does not help, and leaves
the axisymmetric model (Eq. (22), two DOFs: dense kernels) as it was.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband.analysis.bending import G0, bending_sweep
from clampband.model.bending import bending_system
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.model.paper import paper_system
from clampband.parameters import JointParameters
from clampband.solvers import time_integration as TI
from clampband.solvers.base import get_solver

P = JointParameters()


def _plants(N, f=45.0, accel_g=0.5, axes="lateral", direction_deg=0.0):
    # the smoothing of the axial case: the paths must agree to 1e-9 of the state, and the
    # rocking model's 100 times smaller one (eps_rocking) scales the rounding's effect up
    bm = bending_system(P.replace(eps_rocking=P.eps), N, axes, direction_deg)
    Z = accel_g * G0 / (2 * math.pi * f) ** 2
    return bm, TI.Plant(bm.system, Z), TI.Plant(bm.system, Z, block_sparse=False)


def test_layout_hubs_are_the_payload():
    """16 sectors: the hubs are z and phi, the 16 flanges leaves; small systems stay dense."""
    bm, sp, dense = _plants(16)
    L = TI.sparse_index(sp.S)
    nh, nl = L[1], L[2]
    assert (nh, nl) == (2, 16)
    assert list(L[4:6]) == [bm.system.dof_names.index("z"), bm.system.dof_names.index("phi")]
    assert sp.block_sparse and not dense.block_sparse
    assert TI.sparse_index(dense.S)[0] == 0
    # Eq. (22) (2 DOFs) and 3 sectors (5 DOFs) keep the dense kernels
    assert TI._sparse_offset(TI.kernel_system(paper_system(P))) < 0
    assert TI._sparse_offset(TI.kernel_system(bending_system(P, 3, "lateral").system)) < 0


@pytest.mark.parametrize("opened", [0, 5, 16])
def test_arrowhead_factorisation_is_the_dense_solve(opened):
    """``(I - hd J) x = r`` by the sparse factors equals numpy's solve of the full matrix,
    with some elements open (the friction slopes in their columns)."""
    _, sp, _ = _plants(16)
    S = sp.S
    n = sp.n
    N = 2 * n
    rng = np.random.default_rng(opened)
    y = np.concatenate([sp.rest[:n], rng.normal(0.0, 1e-4, n)])
    closed = np.ones(16, bool)
    closed[:opened] = False
    J0 = np.empty((N, N))
    TI._base_jacobian(S, J0)
    J = J0.copy()
    TI.state_jacobian(y, S, closed, 0, J, J0)
    L = TI.sparse_index(S)
    for hd in (1e-7, 1e-5, 1e-3):
        W = np.empty((n, n))
        piv = np.empty(n, np.int64)
        assert TI._factor(J, hd, W, piv, n, L)
        for _ in range(3):
            r = rng.normal(size=N)
            x = r.copy()
            TI._solve(J, hd, W, piv, x, np.empty(n), n, L, True)
            ref = np.linalg.solve(np.eye(N) - hd * J, r)
            np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("N, axes, direction_deg", [(16, "lateral", 0.0), (8, "both", 7.0)])
def test_sparse_kernels_integrate_the_dense_trajectory(N, axes, direction_deg):
    """Gapping sectors (45 Hz, 0.5 g; lateral, and both axes in a plane off the sectors):
    the same steps, switches and states as the dense kernels."""
    f = 45.0
    _, sp, dense = _plants(N, f, 0.5, axes, direction_deg)
    assert sp.block_sparse
    T = 1.0 / f
    out = []
    for pl in (sp, dense):
        E = TI.harmonic_excitation(pl.Z_H, f)
        y = pl.rest.copy()
        out.append(TI.integrate(pl.S, 0, E, 0.0, y, pl.closed(y), 3 * T, T, 3e-5,
                                3e-5 * pl.Z_H, T / 200, 0.0, 0.0, np.empty((0, y.size)),
                                np.empty((4, y.size)), 10**7, 10**6))
    a, b = out
    assert a[0] == b[0] == TI.OK
    assert a[6] > 20  # the sectors did gap and close
    assert a[5] == b[5] and a[6] == b[6]
    scale = np.abs(b[2]).max()
    np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-9 * scale)
    f_sp, f_d = np.empty(a[2].size), np.empty(a[2].size)
    for pl, F in ((sp, f_sp), (dense, f_d)):
        TI.state_derivative(0.3 * T, a[2], pl.S, a[3], 0, TI.harmonic_excitation(pl.Z_H, f),
                            np.empty(N), F)
    np.testing.assert_allclose(f_sp, f_d, rtol=1e-12, atol=1e-12 * np.abs(f_d).max())


def test_rre_finds_the_fixed_point_of_an_affine_map():
    """A contracting affine map with a slow rotating pair: its fixed point from 8 iterates."""
    rng = np.random.default_rng(1)
    n = 6
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    lam = np.diag([0.3, -0.2, 0.1, 0.05, 0.0, 0.0])
    r, th = 0.95, 0.4
    lam[4:, 4:] = r * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    A = Q @ lam @ Q.T
    xs = rng.normal(size=n)
    x = rng.normal(size=n)
    H = [x]
    for _ in range(8):
        x = A @ (x - xs) + xs
        H.append(x)
    x_ex, res = TI._rre(np.array(H), np.ones(n))
    assert np.max(np.abs(x_ex - xs)) < 1e-8 * np.max(np.abs(H[0] - xs))
    assert res < 1e-6


class _Integ:
    def __init__(self, y):
        self.y = y
        self.closed = np.zeros(1, bool)
        self.periods = 0


class _PlantStub:
    @staticmethod
    def closed(y):
        return np.array([y[0] <= 0.0])


def test_a_jump_that_does_not_help_is_undone():
    """After a jump the differences grow: the state and history before it come back and
    the extrapolation is off for the point."""
    scale = np.ones(2)
    ex = TI._Extrapolation()
    # contracting iterates toward (1, 1), their differences (3e-5 at the end) between
    # EXTRAPOLATION_NOISE tol and EXTRAPOLATION_NEAR tol: a jump
    tol = 1e-6
    H = [np.array([1.0, 1.0]) + 1e-3 * 0.5 ** j * np.array([1.0, -1.0]) for j in range(6)]
    integ = _Integ(H[-1].copy())
    history = list(H)
    ex.after_period(integ, _PlantStub, history, scale, tol, 1)
    assert len(history) == 1 and ex.saved is not None
    np.testing.assert_allclose(history[0], [1.0, 1.0], atol=1e-12)
    # the next iterates move away: undone
    history += [np.array([1.0, 1.0]) + 1e-3 * j * np.array([1.0, 1.0]) for j in range(1, 6)]
    ex.after_period(integ, _PlantStub, history, scale, tol, 1)
    assert not ex.on
    assert len(history) == len(H)
    np.testing.assert_array_equal(integ.y, H[-1])
    np.testing.assert_array_equal(history[-1], H[-1])


@pytest.mark.parametrize("N, f, accel", [(16, 75.0, 0.5), (4, 45.0, 0.5)])
def test_extrapolation_reaches_the_integrated_steady_state(N, f, accel):
    """Joint closed (16 sectors, 75 Hz: the rocking decays over ~180 periods) and gapping
    (4 sectors, 45 Hz): the same steady state as plain integration, in fewer periods."""
    bm = bending_system(P, N, "lateral")
    Z = accel * G0 / (2 * math.pi * f) ** 2
    plain = get_solver("time")(bm.system, Z).solve(f)
    fast = get_solver("time")(bm.system, Z, extrapolate=True).solve(f)
    assert plain.ok and fast.ok and fast.period_multiple == plain.period_multiple == 1
    assert fast.periods_used < plain.periods_used
    assert fast.extra["extrapolation_jumps"] >= 1 and "extrapolation_jumps" not in plain.extra
    tol = TI.DEFAULTS["tol"]
    # both within ~tol of the fixed point: the period-end states (what the return map
    # tests) and the displacements over the orbit agree to a few tol (of Z_H, Z_H w)
    n = bm.system.n_dofs
    scale = np.concatenate([np.full(n, Z), np.full(n, Z * 2 * math.pi * f)])
    assert np.max(np.abs(fast.x0 - plain.x0) / scale) < 5 * tol
    assert np.max(np.abs(fast.x[:, :n] - plain.x[:, :n])) < 5 * tol * Z
    rock = [0.5 * np.ptp(s.x[:, 1]) for s in (plain, fast)]
    assert rock[1] == pytest.approx(rock[0], rel=1e-3)


def test_one_sector_sweep_is_eq22_with_and_without_extrapolation():
    """N = 1 through bending_sweep (extrapolation on by default there) is Eq. (22)'s time
    solver within the return map's tolerance; with it off, exactly."""
    freqs = np.array([140.0, 150.0])
    ref = []
    x = None
    solver = get_solver("time")(paper_system(P), PAPER_AMPLITUDE_M)
    for fq in freqs:
        ss = solver.solve(fq, x)
        x = ss.x0
        ref.append(0.5 * np.ptp(ss.x[:, 0]))
    fast = bending_sweep(P, freqs, 1, "axial")
    plain = bending_sweep(P, freqs, 1, "axial", options={"extrapolate": False})
    assert fast.sweeps[0].converged.all() and plain.sweeps[0].converged.all()
    np.testing.assert_array_equal(plain.sweeps[0].z_amplitude_m, ref)
    np.testing.assert_allclose(fast.sweeps[0].z_amplitude_m, ref, rtol=1e-3)
