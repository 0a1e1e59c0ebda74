"""Benchmark: harmonic balance of assembled systems, and HBM continuation of Eq. (22).

Run: ``python benchmarks/hbm_assembled.py [--part branch|points|all] [--repeat 3]``.

* ``branch``: the whole ``clampband branch`` frequency response of Eq. (22) at the
  baseline (20-600 Hz, H = 10, period-2 branches included), best wall time of
  ``--repeat`` runs after a warm-up. This part runs on the code at any commit, so
  that an old checkout and the new one can be timed alternately
  (``PYTHONPATH=<checkout>/src python benchmarks/hbm_assembled.py --part branch``).
* ``points``: the time of one HBM solution (Newton from the previous frequency's
  solution, at 0.5 Hz steps near 150 Hz) and of one Hill stability evaluation,
  uncondensed and with the linear DOFs condensed, on Eq. (22) and on a 50-DOF
  structure (a chain of 48 masses of 1/48 of the payload, springs 1000 times the
  shell's stiffness, on Eq. (22)'s payload: its axial modes lie above 600 Hz).
  The first point is reached by the condensed ``hbm`` solver from rest (not timed).
* ``chain-branch``: the period-1 HBM continuation of that 50-DOF chain over
  20-600 Hz (H = 10, no stability: Hill on 50 DOFs takes ~12 s a point), condensed
  and not.
* ``chain-response``: the whole frequency response of the chain (period-2 branches
  included) by :func:`~clampband.analysis.branches.frequency_response_branches`,
  condensed, Hill's method on the Craig-Bampton model with ``--hill-modes`` modes.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def chain_system(p, n_chain: int = 48, stiffness_factor: float = 1e3):
    """Eq. (22) with a chain of ``n_chain`` masses (1/n_chain of the payload each) above it.

    The payload DOF ``z`` keeps the shell's springs and the chain's first spring; the
    chain's total mass is the payload's again (``m`` split in ``n_chain + 1`` equal
    parts), with springs ``stiffness_factor * k_s / 2`` each.
    """
    from clampband.model import LinearStructure, MechanicalSystem, paper_system

    base = paper_system(p)
    s = base.structure
    n = s.n_dofs + n_chain
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    M[:2, :2], C[:2, :2], K[:2, :2] = s.M, s.C, s.K
    share = s.M[0, 0] / (n_chain + 1)
    M[0, 0] = share
    k = stiffness_factor * s.K[0, 0]
    c = stiffness_factor * s.C[0, 0] * 1e-3
    chain = [0] + list(range(2, n))
    for a, b in zip(chain[:-1], chain[1:]):
        M[b, b] = share
        for (i, j, v) in ((a, a, 1), (b, b, 1), (a, b, -1), (b, a, -1)):
            K[i, j] += v * k
            C[i, j] += v * c
    names = s.dof_names + tuple(f"m{i}" for i in range(1, n_chain + 1))
    pad = np.zeros(n_chain)
    st = LinearStructure(M=M, C=C, K=K, base=np.concatenate([s.base, pad]), dof_names=names,
                         base_velocity=np.concatenate([s.base_velocity, pad]),
                         name="chain on Eq. (22)")
    return MechanicalSystem(st, base.joints, name="chain")


def bench_branch(repeat: int) -> None:
    from clampband import JointParameters
    from clampband.analysis.branches import frequency_response_branches

    p = JointParameters()
    frequency_response_branches(p, 100.0, 140.0, "hbm", 10)  # compile, warm caches
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        bs = frequency_response_branches(p, 20.0, 600.0, "hbm", 10)
        times.append(time.perf_counter() - t0)
    npts = sum(len(b.value) for b in bs.branches)
    print(f"branch 20-600 Hz H=10: best {min(times):.2f} s of {[round(t, 2) for t in times]}, "
          f"{len(bs.branches)} branches, {npts} points, period doublings "
          f"{[round(v, 2) for v in bs.period_doublings_hz]}")


def bench_points(repeat: int) -> None:
    from clampband import JointParameters
    from clampband.dynamics import DynamicSystem
    from clampband.model.excitation import PAPER_EXCITATION
    from clampband.solvers.base import get_solver
    from clampband.solvers.hbm import HarmonicBalance, single_thread_blas

    p = JointParameters()
    cases = [("Eq. (22), DynamicSystem", DynamicSystem.from_params(p), None),
             ("50-DOF chain", chain_system(p), PAPER_EXCITATION)]
    with single_thread_blas():
        for label, system, exc in cases:
            freqs = 150.0 + 0.5 * np.arange(21)
            start = get_solver("hbm")(system, exc, harmonics=10, condense=True,
                                      stability=False).solve(float(freqs[0]) - 0.5)
            Q0 = np.asarray(start.extra["coefficients"])
            for condense in (False, True):
                hb = HarmonicBalance(system, 10, excitation=exc, condense=condense)
                best = math.inf
                for _ in range(repeat):
                    Q = Q0
                    t0 = time.perf_counter()
                    its = 0
                    for f in freqs:
                        sol = hb.solve(Q, float(f))
                        assert sol.converged, (label, f, sol.message)
                        Q = sol.coefficients.ravel()
                        its += sol.iterations
                    best = min(best, (time.perf_counter() - t0) / len(freqs))
                t0 = time.perf_counter()
                mu = hb.hill_multipliers(Q, float(freqs[-1]))
                t_hill = time.perf_counter() - t0
                print(f"{label:26s} condense={condense!s:5s} unknowns {hb.n_unknowns:5d}: "
                      f"{1e3 * best:8.2f} ms per point ({its / len(freqs):.1f} Newton "
                      f"iterations), Hill {1e3 * t_hill:9.1f} ms, max |mu| "
                      f"{np.max(np.abs(mu)):.6f}, amplitude {hb.amplitude(Q):.6e} m")


def bench_chain_branch(condense_only: bool) -> None:
    """Period-1 HBM continuation of the 50-DOF chain over 20-600 Hz, without stability."""
    from clampband import JointParameters
    from clampband.analysis.branches import HBMProblem, default_settings, hbm_start
    from clampband.analysis.continuation import continue_branch
    from clampband.model.excitation import PAPER_EXCITATION
    from clampband.solvers.base import get_solver
    from clampband.solvers.hbm import single_thread_blas

    p = JointParameters()
    system, exc = chain_system(p), PAPER_EXCITATION
    with single_thread_blas():
        ss = get_solver("time")(system, exc).solve(20.0)
        for condense in (True,) if condense_only else (True, False):
            prob = HBMProblem(None, 10, system=system, excitation=exc, condense=condense,
                              stability=False)
            t0 = time.perf_counter()
            br = continue_branch(prob, hbm_start(prob, ss), 0.2, (0.2, 6.0),
                                 default_settings("hbm"), +1, method="hbm", harmonics=10)
            wall = time.perf_counter() - t0
            print(f"50-DOF chain branch 20-600 Hz, H=10, condense={condense!s:5s}, no stability: "
                  f"{wall:.2f} s, {len(br.value)} points, peak amplitude "
                  f"{br.amplitude.max():.4e} m at {br.value[br.amplitude.argmax()]:.2f} Hz, "
                  f"end: {br.end_reason}")


def bench_chain_response(hill_modes: int) -> None:
    """The whole HBM frequency response of the 50-DOF chain (condensed, reduced Hill)."""
    from clampband import JointParameters
    from clampband.analysis.branches import frequency_response_branches
    from clampband.model.excitation import PAPER_EXCITATION

    p = JointParameters()
    t0 = time.perf_counter()
    bs = frequency_response_branches(None, 20.0, 600.0, "hbm", 10, system=chain_system(p),
                                     excitation=PAPER_EXCITATION, condense=True,
                                     hill_modes=hill_modes)
    wall = time.perf_counter() - t0
    print(f"50-DOF chain response 20-600 Hz, H=10, condensed, Hill on {hill_modes} modes: "
          f"{wall:.2f} s, {len(bs.branches)} branches, "
          f"{sum(len(b.value) for b in bs.branches)} points, period doublings "
          f"{[round(v, 2) for v in bs.period_doublings_hz]}, folds "
          f"{[round(v, 2) for v in bs.folds_hz]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("branch", "points", "chain-branch", "chain-response",
                                       "all"), default="all")
    ap.add_argument("--hill-modes", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if a.part in ("branch", "all"):
        bench_branch(a.repeat)
    if a.part in ("points", "all"):
        bench_points(a.repeat)
    if a.part in ("chain-branch", "all"):
        bench_chain_branch(condense_only=False)
    if a.part in ("chain-response", "all"):
        bench_chain_response(a.hill_modes)


if __name__ == "__main__":
    main()
