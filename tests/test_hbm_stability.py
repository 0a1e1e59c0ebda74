"""Harmonic balance stability by the exact one-period map (``stability="monodromy"``).

Against Hill's method on the same orbits, against the exact solver's own orbits, and the
choice ``auto`` makes; the structured bordered solve of the compiled corrector against
LAPACK on the whole system; the compiled orbit summary against the FFT waveform.
"""

from __future__ import annotations

import numpy as np
import pytest

from clampband import JointParameters
from clampband.contact import SIGN
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model.excitation import PAPER_AMPLITUDE_M
from clampband.solvers.hbm import HarmonicBalance

P0 = JointParameters().replace(mu=0.0)


def _orbit(hb, f):
    sol = hb.solve(hb.linear_guess(f), f)
    assert sol.converged
    return sol.coefficients.ravel()


def test_auto_chooses_the_exact_map_only_where_it_is_the_balances_law():
    sys0 = DynamicSystem.from_params(P0)
    assert HarmonicBalance(sys0, 10).stability_method == "monodromy"
    friction = DynamicSystem.from_params(JointParameters().replace(mu=0.2))
    assert HarmonicBalance(friction, 10).stability_method == "hill"
    assert HarmonicBalance(friction, 10, mode=SIGN).stability_method == "monodromy"
    assert HarmonicBalance(sys0, 10, stability="hill").stability_method == "hill"


@pytest.mark.parametrize("kwargs, words", [
    (dict(stability="eigen"), "stability = 'eigen': allowed auto, hill, monodromy"),
    (dict(stability="monodromy", params=JointParameters().replace(mu=0.2)), "mu = 0"),
])
def test_bad_stability_is_one_line(kwargs, words):
    p = kwargs.pop("params", P0)
    with pytest.raises(InputError) as e:
        HarmonicBalance(DynamicSystem.from_params(p), 10, **kwargs)
    assert words in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("damping", [0.0, 1.0])  # paper, constant
def test_verdicts_equal_hills_along_the_branch(damping):
    """20-600 Hz, mu = 0, H = 10: the same stable/unstable at every point of the period-1
    branch, the largest multipliers close away from |mu| = 1."""
    from clampband.analysis.branches import frequency_response_branches

    p = P0.replace(damping_model=damping)
    kw = dict(follow_subharmonics=False)
    bm = frequency_response_branches(p, 20.0, 600.0, "hbm", 10, stability_method="monodromy",
                                     **kw).branches[0]
    bh = frequency_response_branches(p, 20.0, 600.0, "hbm", 10, stability_method="hill",
                                     **kw).branches[0]
    assert bm.extra["stability_method"] == "monodromy" and bh.extra["stability_method"] == "hill"
    assert np.array_equal(bm.value, bh.value)  # the stability does not steer the steps
    assert len(bm.value) > 200
    assert np.array_equal(bm.stable, bh.stable)
    away = np.abs(bh.floquet_max_abs - 1.0) > 0.05
    # at some 40 points of 30-64 Hz Hill's filter keeps only spurious, strongly damped
    # exponents (|mu| ~ 1e-20; see the next test): compare where it sees the payload's
    both = away & (bh.floquet_max_abs > 1e-3)
    assert both.sum() > 200
    rel = np.abs(bm.floquet_max_abs[both] / bh.floquet_max_abs[both] - 1.0)
    assert np.median(rel) < 1e-2 and np.quantile(rel, 0.9) < 3e-2, np.quantile(rel, [.5, .9])


def test_the_exact_map_keeps_the_exponent_that_hills_filter_loses():
    """35.3 Hz, mu = 0: the exact solver's stable orbit has |mu| = 0.214; the exact map
    from the balance's orbit gives it, Hill's filtered exponents do not."""
    from clampband.solvers.exact import ExactSolver

    sys0 = DynamicSystem.from_params(P0)
    f = 35.3
    ss = ExactSolver(sys0).solve(f)
    assert ss.period_multiple == 1
    mu_exact = np.abs(ss.extra["multipliers"]).max()
    hb = HarmonicBalance(sys0, 10)
    Q = _orbit(hb, f)
    assert np.abs(hb.multipliers(Q, f)).max() == pytest.approx(mu_exact, rel=1e-4)
    assert np.abs(hb.hill_multipliers(Q, f)).max() < 1e-3 * mu_exact


def test_multipliers_of_the_exact_orbit_agree_with_the_exact_solver():
    """300 Hz, mu = 0 (paper damping, unstable period-1 orbit): the exact map from the
    H = 20 balance's orbit against the multipliers of the exact solver's own orbit."""
    from clampband.solvers.exact import ExactSolver

    sys0 = DynamicSystem.from_params(P0)
    hb = HarmonicBalance(sys0, 20)
    f = 300.0
    Q = _orbit(hb, f)
    mu_hbm = np.abs(hb.multipliers(Q, f)).max()
    x0 = np.concatenate([hb.waveform(Q, 64)[0], [0.0, 0.0]])
    Qm = Q.reshape(2, hb.nh)
    x0[2:] = hb.omega(f) * (Qm[:, 2::2] @ np.arange(1, hb.H + 1))
    ok, _x, mult, _a = ExactSolver(sys0).shoot(f, x0, 1)
    assert ok
    mu_exact = np.abs(mult).max()
    assert mu_exact > 1.0 and mu_hbm > 1.0
    assert mu_hbm == pytest.approx(mu_exact, rel=2e-2)


def test_the_assembly_gives_eq22s_multipliers():
    """Eq. (22) as an assembly (the exact solver's general path) against its own kernels."""
    from clampband.model.paper import paper_system

    sys0 = DynamicSystem.from_params(P0)
    hb = HarmonicBalance(sys0, 10)
    hba = HarmonicBalance(paper_system(P0), 10, excitation=PAPER_AMPLITUDE_M)
    assert hba.stability_method == "monodromy"
    for f in (100.0, 300.0):
        Q = _orbit(hb, f)
        a, b = hb.multipliers(Q, f), hba.multipliers(Q, f)
        # each multiplier of one is one of the other's (conjugates come in either order)
        assert np.abs(a[:, None] - b[None, :]).min(axis=1).max() < 1e-8 * np.abs(a).max()


def test_period_doublings_by_the_exact_map():
    """190-320 Hz, mu = 0: the balance's doublings (stability by the exact map from its
    truncated orbit, see hbm_stability) are located again by shooting, and agree with the
    shooting continuation's; the period-2 branch is followed as with Hill."""
    from clampband.analysis.branches import frequency_response_branches

    bs = frequency_response_branches(P0, 190.0, 320.0, "hbm", 10)
    assert [b.extra["stability_method"] for b in bs.branches] == ["monodromy"] * 2
    pd = bs.period_doublings_hz
    exact = frequency_response_branches(P0, 190.0, 320.0, "shooting").period_doublings_hz
    assert len(pd) == len(exact) == 2
    # both located to the continuation's tolerance (1e-4 relative) on the same map
    assert np.all(np.abs(np.array(pd) - np.array(exact)) < 0.05), (pd, exact)
    main, k2 = bs.branches
    # the balance's own values, 0.2-0.4 Hz off at H = 10 (a regression pin: 212.85 /
    # 301.95 Hz), are kept beside them
    own = [p.hbm_value for p in main.special if p.kind == "period_doubling"]
    assert all(p.refined == "shooting" for p in main.special)
    assert abs(own[0] - 212.85) < 0.05 and abs(own[1] - 301.95) < 0.05, own
    assert np.all(np.abs(np.array(own) - np.array(exact)) > 0.1)
    assert k2.period_multiple == 2 and k2.stable.mean() > 0.9
    assert "reconnected" in k2.end_reason
    # the period-2 branch's ends at the doublings are branch points, not folds
    assert [p.refined for p in k2.special if p.kind == "fold"] == ["branch point"] * 2
    assert bs.folds_hz == []


def test_a_branch_point_is_not_a_fold():
    """A fold of a period-2 branch at its parent's doubling is marked, and left out of
    the summaries; one elsewhere stays a fold."""
    from clampband.analysis.continuation import Branch, SpecialPoint, mark_branch_points

    def branch(k, points):
        z = np.zeros(3)
        return Branch("frequency_hz", k, z, z, np.zeros((3, 1)), z, np.ones(3, bool), z, [],
                      special=[SpecialPoint(kind, v / 100, v, 1, np.zeros(1))
                               for kind, v in points])

    b1 = branch(1, [("period_doubling", 213.08)])
    b2 = branch(2, [("fold", 213.10), ("fold", 297.52)])
    mark_branch_points([b1, b2])
    assert [p.refined for p in b2.special] == ["branch point", ""]
    assert [p.confirmed for p in b2.special] == [False, True]
    assert b1.special[0].confirmed


def _pattern_system(n, jd, H, rng):
    """A bordered matrix with the HBM pattern: linear rows harmonic-diagonal."""
    nh = 2 * H + 1
    nu = n * nh
    B = np.zeros((nu + 1, nu + 1))
    joint = set(jd)
    group = np.zeros(nh, int)
    group[1::2] = np.arange(1, H + 1)
    group[2::2] = np.arange(1, H + 1)
    for r in range(nu):
        a, sr = divmod(r, nh)
        for c in range(nu):
            b, sc = divmod(c, nh)
            if a in joint and b in joint:
                B[r, c] = rng.standard_normal()
            elif group[sr] == group[sc]:
                B[r, c] = rng.standard_normal() + (5.0 if r == c else 0.0)
    B[:, nu] = rng.standard_normal(nu + 1)
    B[nu] = rng.standard_normal(nu + 1)
    return B


@pytest.mark.parametrize("n, jd, H", [(2, [1], 10), (4, [0, 3], 5), (3, [2], 20)])
def test_structured_bordered_solve_is_the_whole_solve(n, jd, H):
    from clampband.solvers._hbm_kernels import structured_bordered_solve, structured_work

    rng = np.random.default_rng(n + H)
    B = _pattern_system(n, jd, H, rng)
    rhs = rng.standard_normal(B.shape[0])
    jd = np.array(jd, np.int64)
    lin = np.array([i for i in range(n) if i not in set(jd)], np.int64)
    du = np.empty(B.shape[0])
    assert structured_bordered_solve(B, rhs, n, H, jd, lin, du,
                                     structured_work(n, H, jd.size))
    ref = np.linalg.solve(B, rhs)
    assert np.allclose(du, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_structured_bordered_solve_refuses_a_singular_linear_block():
    """An undamped linear DOF at a fixed-interface resonance: False, the caller solves all."""
    from clampband.solvers._hbm_kernels import structured_bordered_solve, structured_work

    n, H = 2, 4
    rng = np.random.default_rng(0)
    B = _pattern_system(n, [1], H, rng)
    nh = 2 * H + 1
    B[3, :] = 0.0  # the linear DOF's cos-3 row: zero in its own harmonic block
    B[3, nh + 3] = 1.0
    B[3, -1] = 1.0
    du = np.full(B.shape[0], 7.0)
    ok = structured_bordered_solve(B, rng.standard_normal(B.shape[0]), n, H,
                                   np.array([1], np.int64), np.array([0], np.int64), du,
                                   structured_work(n, H, 1))
    assert not ok and np.all(du == 7.0)


@pytest.mark.parametrize("k", [1, 2])
def test_orbit_summary_is_the_waveforms(k):
    hb = HarmonicBalance(DynamicSystem.from_params(P0), 10 * k, k)
    Q = _orbit(hb, 250.0)
    w = hb.waveform(Q)
    u = w[:, hb.joint_dofs]
    ref = (0.5 * (w[:, 0].max() - w[:, 0].min()), w[:, 0].mean(), u.min(), u.max())
    assert np.allclose(hb.orbit_summary(Q), ref, rtol=1e-12, atol=1e-18)


def test_the_hbm_solver_reports_its_stability_method():
    from clampband.solvers.base import get_solver

    cls = get_solver("hbm")
    ss = cls(DynamicSystem.from_params(P0)).solve(122.0)
    assert ss.stable is not None
    with pytest.raises(InputError) as e:
        cls(DynamicSystem.from_params(P0), stability_method="qz")
    assert "stability_method" in str(e.value)


def test_cli_branch_stability(capsys):
    """``branch --stability``: reported in JSON; refused with shooting or with friction."""
    import json

    from clampband.cli import main

    code = main(["branch", "--set", "mu=0", "--from", "100", "--to", "110",
                 "--no-subharmonics", "--json", "--quiet"])
    out, _ = capsys.readouterr()
    assert code == 0
    assert json.loads(out)["branches"][0]["stability_method"] == "monodromy"
    for argv, words in ((["--method", "shooting", "--stability", "hill"], "hbm only"),
                        (["--stability", "monodromy"], "mu = 0")):
        code = main(["branch", "--from", "100", "--to", "110", "--quiet", *argv])
        _, err = capsys.readouterr()
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


def test_exact_start_gives_the_time_starts_branch():
    """mu = 0: the branch from the exact solver's start is the time solver's, to 1e-10."""
    from clampband.analysis import branches as BR

    ss = BR.start_state(P0, 20.0, "hbm")
    assert "newton_iterations" in ss.extra  # the exact solver's
    assert "newton_iterations" not in BR.start_state(JointParameters(), 20.0, "hbm").extra
    new = BR.frequency_response_branches(P0, 20.0, 80.0, "hbm", 10, follow_subharmonics=False)
    old_start = BR.start_state
    try:
        BR.start_state = lambda p, f, m, e=None: BR.start_from_time(p, f, excitation=e)
        ref = BR.frequency_response_branches(P0, 20.0, 80.0, "hbm", 10,
                                             follow_subharmonics=False)
    finally:
        BR.start_state = old_start
    a, b = new.branches[0], ref.branches[0]
    assert len(a.value) == len(b.value) > 20
    assert np.allclose(a.value, b.value, rtol=1e-10)
    assert np.allclose(a.amplitude, b.amplitude, rtol=1e-10)


def test_a_singular_tangent_ends_the_branch_with_a_reason():
    """A tangent that cannot be solved is a failed step, never a NaN tangent or a traceback."""
    from clampband.analysis.continuation import ContinuationSettings, Problem, continue_branch

    class Line(Problem):  # R(y, lam) = y - lam; its tangent fails from the 3rd call on
        n = 1
        calls = 0

        def evaluate(self, y, lam, jacobian=True):
            R = y - lam
            return R if not jacobian else (R, np.eye(1), -np.ones(1))

        def tangent(self, Jy, Rl, t_prev):
            self.calls += 1
            if self.calls >= 3:
                raise np.linalg.LinAlgError("singular")
            return super().tangent(Jy, Rl, t_prev)

    b = continue_branch(Line(), np.zeros(1), 0.0, (-1.0, 1.0), ContinuationSettings())
    assert len(b.value) >= 2 and np.all(np.isfinite(b.value))
    assert "tangent" in b.end_reason
