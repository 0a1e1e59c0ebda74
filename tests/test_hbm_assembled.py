"""Harmonic balance of any MechanicalSystem: Eq. (22) unchanged, assemblies, condensation.

The reference values of Eq. (22) were computed with the harmonic balance of
Eq. (22) as it was before it took assemblies (the packed-coefficient kernel of
``DynamicSystem.P``), at the baseline ``JointParameters()``, H = 10 (H = 20, k = 2
for the period-2 point at 250 Hz), with ``get_solver("hbm")(system, harmonics=10)
.solve(f)`` from rest: the payload amplitude (half peak-to-peak of ``z``, m) and the
moduli of the four Hill multipliers, ascending. They guard the refactoring (the
assembled form must reproduce the packed one); that these numbers are right is shown
elsewhere, by independent methods: the convergence in H towards the time integration
(``tests/test_hbm_convergence.py``), and here by :func:`test_reference_is_near_the_exact_solution`.
"""

import numpy as np
import pytest

from clampband import JointParameters
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.model import LinearStructure, MechanicalSystem, paper_system
from clampband.model.excitation import PAPER_AMPLITUDE_M, HarmonicBase
from clampband.solvers.base import get_solver
from clampband.solvers.hbm import HarmonicBalance, single_thread_blas

P0 = JointParameters()

REFERENCE = {  # f (Hz) or "250k2": (amplitude (m), sorted |multipliers|)
    100.0: (0.0026206950650437756, (3.8476646128511034e-10, 3.8476646128511034e-10,
                                    0.5687685388382971, 0.5687685388382971)),
    122.0: (0.006790617116484798, (1.0560528626368194e-07, 1.0560528626368194e-07,
                                   0.6277982805939564, 0.6421732451564083)),
    300.0: (0.00020625935363617772, (0.0006291487983731438, 0.0006291487983731438,
                                     0.658197283978842, 1.0445772164971052)),
    400.0: (0.00010672932203165957, (0.00029218885292259423, 0.00029218885292259423,
                                     0.871592171311662, 0.871592171311662)),
    "250k2": (0.0031471012450633544, (3.2036905500822256e-08, 3.2036905500822256e-08,
                                      0.6450178458755437, 0.6450178458755437)),
}


def test_reference_is_near_the_exact_solution():
    # H = 10 truncates: the amplitudes are those of the exact piecewise solution to
    # within 2e-3 away from the doubling (measured: 5.4e-4 at 100 Hz, 1.8e-3 at 122 Hz,
    # 5.3e-4 at 400 Hz, 7.8e-4 for the period-2 orbit at 250 Hz)
    system = DynamicSystem.from_params(P0)
    exact = get_solver("exact")(system)
    for key, (amp, _mu) in REFERENCE.items():
        f = 250.0 if key == "250k2" else key
        if f == 300.0:  # the harmonic balance's period-1 orbit there is unstable (the
            # stable response is the 1/2 subharmonic)
            continue
        ss = exact.solve(f)
        assert ss.period_multiple == (2 if key == "250k2" else 1)
        assert amp == pytest.approx(0.5 * np.ptp(ss.x[:, 0]), rel=2e-3), key


def _close_multipliers(mu, ref, rtol=1e-8):
    """``|mu|`` against the reference; the tiny multipliers (strongly damped flange modes,
    ~1e-10) are ill-conditioned, so they are compared to ``rtol`` times the largest."""
    a = np.sort(np.abs(np.asarray(mu)))
    ref = np.asarray(ref)
    return a.shape == ref.shape and np.allclose(a, ref, rtol=rtol, atol=rtol * ref.max())


def _chain(p, n_chain, stiffness_factor, velocity=None, acceleration=None):
    """Eq. (22) with the payload split in ``n_chain + 1`` equal masses joined by springs.

    The DOF ``z`` keeps the shells; the springs are ``stiffness_factor`` times the
    payload's shell stiffness (rigid payload as the factor grows). ``velocity`` and
    ``acceleration``: base-input vectors (n,), default those of Eq. (22) (zero).
    """
    base = paper_system(p)
    s = base.structure
    n = 2 + n_chain
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    M[:2, :2], C[:2, :2], K[:2, :2] = s.M, s.C, s.K
    share = s.M[0, 0] / (n_chain + 1)
    M[0, 0] = share
    k = stiffness_factor * s.K[0, 0]
    chain = [0] + list(range(2, n))
    for a, b in zip(chain[:-1], chain[1:]):
        M[b, b] = share
        K[a, a] += k
        K[b, b] += k
        K[a, b] -= k
        K[b, a] -= k
    pad = np.zeros(n_chain)
    st = LinearStructure(
        M=M, C=C, K=K, base=np.concatenate([s.base, pad]),
        dof_names=s.dof_names + tuple(f"m{i}" for i in range(1, n_chain + 1)),
        base_velocity=np.concatenate([s.base_velocity, pad]) if velocity is None else velocity,
        base_acceleration=acceleration, name="chain")
    return MechanicalSystem(st, base.joints, name="chain")


@pytest.fixture(scope="module")
def eq22():
    return DynamicSystem.from_params(P0)


@pytest.fixture(scope="module")
def period2_guess(eq22):
    from clampband.solvers.time_integration import steady_state

    ss = steady_state(eq22, 250.0)
    assert ss.period_multiple == 2
    return ss.x


# --- Eq. (22) unchanged ------------------------------------------------------------

@pytest.mark.parametrize("f", [100.0, 122.0, 300.0, 400.0])
def test_eq22_regression_against_the_previous_hbm(eq22, f):
    with single_thread_blas():
        ss = get_solver("hbm")(eq22, harmonics=10).solve(f)
    assert ss.ok, ss.message
    amp, mu = REFERENCE[f]
    assert 0.5 * np.ptp(ss.x[:, 0]) == pytest.approx(amp, rel=1e-3)  # the samples
    hb = HarmonicBalance(eq22, 10)
    assert hb.amplitude(np.asarray(ss.extra["coefficients"])) == pytest.approx(amp, rel=1e-8)
    assert _close_multipliers(ss.extra["multipliers"], mu)


def test_eq22_regression_period_2(eq22, period2_guess):
    hb = HarmonicBalance(eq22, 20, 2)
    with single_thread_blas():
        sol = hb.solve(hb.guess_from_samples(period2_guess), 250.0)
        assert sol.converged, sol.message
        mu = hb.hill_multipliers(sol.coefficients, 250.0)
    amp, ref = REFERENCE["250k2"]
    assert hb.amplitude(sol.coefficients) == pytest.approx(amp, rel=1e-8)
    assert _close_multipliers(mu, ref)


def test_paper_assembly_and_sectors_equal_eq22(eq22):
    """``paper_system(p)`` and its 3 sectors (which move alike) give Eq. (22)'s solution."""
    f = 150.0
    with single_thread_blas():
        ref = get_solver("hbm")(eq22, harmonics=10, tol=1e-11).solve(f)
        Qr = np.asarray(ref.extra["coefficients"])
        for sectors in (1, 3):
            ms = paper_system(P0, sectors=sectors)
            ss = get_solver("hbm")(ms, PAPER_AMPLITUDE_M, harmonics=10, tol=1e-11).solve(f)
            assert ss.ok, ss.message
            Q = np.asarray(ss.extra["coefficients"])
            assert Q.shape == (1 + sectors, 21)
            scale = np.abs(Qr).max(axis=1)
            assert np.allclose(Q[0], Qr[0], rtol=0, atol=1e-8 * scale[0])
            for i in range(1, 1 + sectors):  # every sector is the flange of Eq. (22)
                assert np.allclose(Q[i], Qr[1], rtol=0, atol=1e-8 * scale[1])
            mu = np.abs(ss.extra["multipliers"])
            assert len(mu) == 2 * (1 + sectors)
            assert ss.floquet_max_abs == pytest.approx(ref.floquet_max_abs, rel=1e-8)
            for m in np.abs(ref.extra["multipliers"]):  # Eq. (22)'s are among them
                assert np.min(np.abs(mu - m)) <= 1e-8 * max(m, 1e-3)


# --- assemblies ----------------------------------------------------------------------

def test_two_mass_payload_converges_to_the_rigid_payload(eq22):
    f = 100.0
    with single_thread_blas():
        ref = get_solver("hbm")(eq22, harmonics=10).solve(f)
        a_ref = 0.5 * np.ptp(ref.x[:, 0])
        err = []
        for factor in (1e2, 1e3, 1e4):
            ss = get_solver("hbm")(_chain(P0, 1, factor), HarmonicBase(PAPER_AMPLITUDE_M),
                                   harmonics=10).solve(f)
            assert ss.ok, ss.message
            assert ss.x.shape[1] == 6  # z, z_r, m1 and their velocities
            err.append(abs(0.5 * np.ptp(ss.x[:, 0]) / a_ref - 1.0))
    # the chain's axial mode ~ sqrt(factor) above the payload's: error ~ 1 / factor
    assert err[0] > 5 * err[1] > 25 * err[2]
    assert err[2] < 1e-4


@pytest.mark.parametrize("f", [122.0, 160.0])
def test_base_velocity_and_acceleration_inputs_against_the_time_integrator(f):
    """A damper (``b_v``) and an inertial input (``b_a``) from the base on the payload."""
    s = paper_system(P0).structure
    bv = np.zeros(3)
    bv[0] = s.C[0, 0]  # the payload damped on its velocity relative to the base
    ba = np.zeros(3)
    ba[2] = -0.3 * s.M[0, 0] / 2  # the chain's mass driven by the base acceleration
    system = _chain(P0, 1, 10.0, velocity=bv, acceleration=ba)
    exc = HarmonicBase(PAPER_AMPLITUDE_M)
    ts = get_solver("time")(system, exc).solve(f)
    assert ts.ok and ts.period_multiple == 1, ts.message
    hb = HarmonicBalance(system, 20, excitation=exc)
    with single_thread_blas():
        sol = hb.solve(hb.guess_from_samples(ts.x), f)
    assert sol.converged, sol.message
    for dof in ("z", "m1"):  # the payload's two masses
        a_t = 0.5 * np.ptp(ts.x[:, system.structure.dof(dof)])
        a_h = hb.amplitude(sol.coefficients, dof)
        assert abs(a_h - a_t) / a_t < 3e-3, (dof, a_h, a_t)
    # the inputs matter: without them the response is another
    plain = HarmonicBalance(_chain(P0, 1, 10.0), 20, excitation=exc)
    with single_thread_blas():
        sp = plain.solve(plain.guess_from_samples(ts.x), f)
    assert sp.converged
    assert abs(plain.amplitude(sp.coefficients, "m1") / hb.amplitude(sol.coefficients, "m1")
               - 1.0) > 1e-2


# --- condensation -----------------------------------------------------------------------

@pytest.mark.parametrize("case, f", [("eq22", 150.0), ("chain", 100.0), ("chain", 300.0)])
def test_condensed_equals_uncondensed(eq22, case, f):
    system = eq22 if case == "eq22" else _chain(P0, 6, 1e2)
    with single_thread_blas():
        full = get_solver("hbm")(system, PAPER_AMPLITUDE_M, harmonics=10, tol=1e-11)
        cond = get_solver("hbm")(system, PAPER_AMPLITUDE_M, harmonics=10, tol=1e-11, condense=True)
        a, b = full.solve(f), cond.solve(f)
    assert a.ok and b.ok, (a.message, b.message)
    assert cond.hb.n_unknowns == 21 and full.hb.n_unknowns == 21 * system_dofs(system)
    Qa, Qb = np.asarray(a.extra["coefficients"]), np.asarray(b.extra["coefficients"])
    assert np.allclose(Qb, Qa, rtol=0, atol=1e-8 * np.abs(Qa).max(axis=1, keepdims=True))
    assert b.floquet_max_abs == pytest.approx(a.floquet_max_abs, rel=1e-8)


def system_dofs(system):
    return 2 if isinstance(system, DynamicSystem) else system.n_dofs


def test_condensed_jacobian_and_frequency_derivative_match_differences():
    system = _chain(P0, 3, 1e2)
    hb = HarmonicBalance(system, 6, excitation=PAPER_AMPLITUDE_M, condense=True)
    f = 100.0
    with single_thread_blas():
        sol = hb.solve(hb.linear_guess(f), f)
    assert sol.converged
    y = hb.unknowns(sol.coefficients) + 1e-7 * np.random.default_rng(2).standard_normal(
        hb.n_unknowns)
    R, J, dRdf = hb.residual(y, f)
    h = 1e-10
    for i in (0, 2, 5):
        d = np.zeros_like(y)
        d[i] = h
        fd = (hb.residual(y + d, f, False) - hb.residual(y - d, f, False)) / (2 * h)
        assert np.allclose(fd, J[:, i], rtol=1e-3, atol=1e-3 * np.max(np.abs(J[:, i])))
    fd = (hb.residual(y, f + 1e-5, False) - hb.residual(y, f - 1e-5, False)) / 2e-5
    assert np.allclose(fd, dRdf, rtol=1e-2, atol=1e-2 * np.max(np.abs(dRdf)))


# --- bad input --------------------------------------------------------------------------

def test_bad_input_names_the_thing(eq22):
    ms = paper_system(P0)
    with pytest.raises(InputError, match="excitation"):
        HarmonicBalance(ms, 10)
    with pytest.raises(InputError, match="excitation"):
        get_solver("hbm")(ms)
    with pytest.raises(InputError, match="excitation"):
        HarmonicBalance(ms, 10, excitation="loud")
    with pytest.raises(InputError, match="condense"):
        get_solver("hbm")(eq22, condense="yes")
    with pytest.raises(InputError, match="condense"):
        HarmonicBalance(eq22, 10, condense=1)
    with pytest.raises(InputError, match="mode"):
        HarmonicBalance(eq22, 10, mode=7)
    with pytest.raises(InputError, match="harmonicss"):
        get_solver("hbm")(eq22, harmonicss=10)
    hb = HarmonicBalance(ms, 4, excitation=1e-3)
    with pytest.raises(InputError, match="no DOF 'payload'"):
        hb.amplitude(np.zeros(hb.n_unknowns), dof="payload")
    with pytest.raises(InputError, match="x0"):
        get_solver("hbm")(_chain(P0, 1, 10.0), 1e-3).solve(100.0, [0.0] * 4)
    with pytest.raises(InputError, match="system"):
        HarmonicBalance(P0, 10)


# --- continuation ---------------------------------------------------------------------------

def test_continuation_of_an_assembly_finds_eq22s_period_doublings():
    """``paper_system`` continued (condensed) doubles where Eq. (22) does: the balance's own
    doublings (~214.7, ~302.0 Hz at H = 10) as the packed Eq. (22)'s, and, located again by
    shooting on the assembly's exact map, where the packed Eq. (22)'s shooting has them."""
    from clampband.analysis.branches import frequency_response_branches

    bs = frequency_response_branches(None, 200.0, 312.0, "hbm", 10, system=paper_system(P0),
                                     excitation=PAPER_AMPLITUDE_M, condense=True)
    pds = bs.period_doublings_hz
    own = [p.hbm_value for b in bs.branches for p in b.special if p.kind == "period_doubling"]
    assert len(own) == 2 and abs(own[0] - 214.658) < 0.05 and abs(own[1] - 301.99) < 0.05, own
    exact = frequency_response_branches(P0, 200.0, 312.0, "shooting").period_doublings_hz
    assert len(pds) == len(exact) == 2
    assert np.all(np.abs(np.array(pds) - np.array(exact)) < 0.05), (pds, exact)
    k2 = [b for b in bs.branches if b.period_multiple == 2]
    assert k2 and "reconnected" in k2[0].end_reason
    assert bs.to_xarray().attrs["method"] == "hbm"


def test_continuation_of_an_assembly_in_a_parameter_is_refused():
    from clampband.analysis.branches import HBMProblem

    with pytest.raises(InputError, match="frequency_hz"):
        HBMProblem(None, 10, parameter="mu", frequency_hz=100.0, system=paper_system(P0),
                   excitation=PAPER_AMPLITUDE_M)
    from clampband.analysis.branches import make_problem

    # shooting takes an assembly in the frequency only, too
    with pytest.raises(InputError, match="parameter = 'mu' with a given system"):
        make_problem("shooting", None, 1, parameter="mu",
                     model=(paper_system(P0), PAPER_AMPLITUDE_M, False, None))


def test_hill_on_a_craig_bampton_reduction():
    """All fixed-interface modes: the full system's multipliers; fewer: those of the modes
    kept, converging as modes are added (the modes left out give none)."""
    system = _chain(P0, 6, 1e2)
    f = 150.0
    with single_thread_blas():
        ss = get_solver("hbm")(system, PAPER_AMPLITUDE_M, harmonics=10, condense=True,
                               stability=False).solve(f)
        assert ss.ok, ss.message
        Q = np.asarray(ss.extra["coefficients"])
        full = np.abs(HarmonicBalance(system, 10, excitation=PAPER_AMPLITUDE_M)
                      .hill_multipliers(Q, f))
        red = {r: np.abs(HarmonicBalance(system, 10, excitation=PAPER_AMPLITUDE_M, condense=True,
                                         hill_modes=r).hill_multipliers(Q, f))
               for r in (1, 3, 7)}
    assert len(full) == 16 and len(red[1]) == 4 and len(red[3]) == 8
    assert _close_multipliers(red[7], np.sort(full), rtol=1e-7)

    def nearest(mu):  # relative distance of each multiplier to the full system's
        big = mu[mu > 1e-3]
        return np.array([np.min(np.abs(full - m)) / m for m in big])

    assert np.all(nearest(red[3]) < 3e-3) and np.all(nearest(red[1]) < 3e-4)
    # the payload's mode (the largest multiplier of the one-mode model) converges
    top = np.max(red[1])
    d1 = np.min(np.abs(full - top))
    d3 = np.min(np.abs(full - red[3][np.argmin(np.abs(red[3] - top))]))
    assert d3 < 0.5 * d1
    with pytest.raises(InputError, match="hill_modes"):
        HarmonicBalance(system, 10, excitation=PAPER_AMPLITUDE_M, hill_modes=8)
    with pytest.raises(InputError, match="hill_modes"):
        get_solver("hbm")(system, PAPER_AMPLITUDE_M, hill_modes=-1)
