"""Speed of the exact solver's general path (any MechanicalSystem), against its goal.

Run by hand: ``python benchmarks/exact_assembled.py [--quick] [--blas-threads N]``.

Two measurements, after a warm-up (numba compile, and the combined states built):

* **Eq. (22)**: the 1162-point stepped sine (20-600 Hz, 1 Hz, up then down) of the
  baseline, through the Eq. (22) kernels (a DynamicSystem) and through the
  general path (``paper_system(p)``, a MechanicalSystem), one core, state carried;
  the amplitudes of the two are compared.
* **50 DOFs**: Eq. (22) with the payload mass split into a chain of 49 masses
  (:func:`chain_system`: springs for a first payload mode near 70 Hz on a rigid base,
  stiffness proportional damping, 2 % at 150 Hz), the same 1162-point stepped sine up and
  down, the two directions in two threads (the exact solver releases the GIL, as
  ``frequency_sweep`` runs them). Goal: under 10 s.

Each is repeated ``--repeat`` times (default 3); the best and the median wall time
are printed (the machine is shared: the best is the method's figure), and the
process CPU time (both threads): under load the wall time measures the other jobs
as much as this one. The time of one 50-DOF point is split into its parts (a
sampling pass, a return map with its monodromy matrix, the sampling pass with it,
the Floquet multipliers).

``--blas-threads N`` sets ``OPENBLAS_NUM_THREADS`` before NumPy is imported (default:
not set). The general path runs scipy's OpenBLAS on one thread while it solves
(``clampband.solvers.blas.OneBlasThread``): its 100 x 100 products are too small for BLAS
threads to pay, and BLAS threads spinning beside two sweep threads oversubscribe the
cores (41 s instead of 11 s before that, with two BLAS threads).
"""

from __future__ import annotations

import argparse
import os
import sys


def _args():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every 10th frequency, one repeat")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--blas-threads", type=int, default=0, help="0: leave unset")
    ap.add_argument("--dofs", type=int, default=50)
    return ap.parse_args()


ARGS = _args() if __name__ == "__main__" else None
if ARGS is not None and ARGS.blas_threads > 0:
    os.environ["OPENBLAS_NUM_THREADS"] = str(ARGS.blas_threads)

import math  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from clampband import JointParameters  # noqa: E402
from clampband.analysis.stepping import stepped_sine  # noqa: E402
from clampband.dynamics import DynamicSystem  # noqa: E402
from clampband.model import LinearStructure, MechanicalSystem, paper_system  # noqa: E402
from clampband.model.excitation import PAPER_AMPLITUDE_M  # noqa: E402
from clampband.solvers.base import get_solver  # noqa: E402

FREQS = np.arange(20.0, 601.0, 1.0)


def chain_system(p: JointParameters, n_dofs: int = 50, f1_hz: float = 70.0,
                 zeta: float = 0.02, f_zeta_hz: float = 150.0) -> MechanicalSystem:
    """Eq. (22) with the payload mass split into a chain of ``n_dofs - 1`` equal masses.

    DOF ``z`` (the paper's payload DOF) is the chain's first mass, on the shell; the
    others hang above it on springs of equal stiffness, set so that the chain's first
    mode on a rigid base is near ``f1_hz``; the chain's springs are damped in
    proportion (``zeta`` at ``f_zeta_hz``). In the symmetric form of
    :func:`paper_system` (the payload rows weighted by ``r0/2``).
    """
    ps = paper_system(p)
    s = ps.structure
    n, nm = n_dofs, n_dofs - 1
    mi = s.M[0, 0] / nm
    # fixed-free chain of nm masses: w1 ~ pi / (2 nm) sqrt(kc / mi) for large nm
    kc = mi * (2.0 * nm * 2.0 * math.pi * f1_hz / math.pi) ** 2
    idx = [0] + list(range(2, n))
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    C[:2, :2] = s.C
    K[:2, :2] = s.K
    M[1, 1] = s.M[1, 1]
    for i in idx:
        M[i, i] = mi
    Kc = np.zeros((n, n))
    for a, b in zip(idx[:-1], idx[1:]):
        Kc[a, a] += kc
        Kc[b, b] += kc
        Kc[a, b] -= kc
        Kc[b, a] -= kc
    K += Kc
    C += 2.0 * zeta / (2.0 * math.pi * f_zeta_hz) * Kc
    base = np.zeros(n)
    base[:2] = s.base
    bv = np.zeros(n)
    bv[:2] = s.base_velocity
    names = ("z", "z_r") + tuple(f"p{i}" for i in range(2, n))
    st = LinearStructure(M=M, C=C, K=K, base=base, dof_names=names, base_velocity=bv,
                         name=f"{nm}-mass payload chain")
    return MechanicalSystem(st, ps.joints, name=f"Eq. (22), {n}-DOF chain payload")


def sweep(solver, freqs):
    return list(stepped_sine(solver, freqs))


def amp(ss):
    return 0.5 * float(np.ptp(ss.x[:, 0])) if ss.ok else math.nan


def up_down_threads(make, freqs):
    """Up and down sweeps in two threads (each its own solver); wall time and results."""
    out = {}

    def run(name, fr):
        out[name] = sweep(make(), fr)

    t0 = time.perf_counter()
    c0 = time.process_time()
    th = [threading.Thread(target=run, args=("up", freqs)),
          threading.Thread(target=run, args=("down", freqs[::-1]))]
    for t in th:
        t.start()
    for t in th:
        t.join()
    return time.perf_counter() - t0, time.process_time() - c0, out


def _stats(times, cpu=None):
    out = f"wall best {min(times):.2f} s, median {float(np.median(times)):.2f} s"
    if cpu:
        out += f"; CPU (all threads) best {min(cpu):.2f} s"
    return out


def point_parts(ms, Z_H, f=300.0):
    """Milliseconds of the parts of one 50-DOF point (from its own orbit)."""
    from clampband.solvers import _exact_assembled_kernels as G
    from clampband.solvers.blas import OneBlasThread

    solver = get_solver("exact")(ms, excitation=Z_H)
    g = solver._general
    ss = solver.solve(f)
    x0 = ss.x0

    def tm(fn, n=20):
        fn()
        t = time.perf_counter()
        for _ in range(n):
            fn()
        return (time.perf_counter() - t) / n * 1e3

    mono = g.map(x0, 1, f)[1]
    with OneBlasThread():  # as in a solve
        parts = _parts(tm, solver, g, G, f, x0, mono)
    return parts, ss


def _parts(tm, solver, g, G, f, x0, mono):
    return {
        "solve from its own orbit": tm(lambda: solver.solve(f, x0), 5),
        "sampling pass, no monodromy": tm(lambda: g.sample(x0, 1, f, G.new_stats(), False)),
        "return map with monodromy (a Newton step)": tm(lambda: g.map(x0, 1, f)),
        "sampling pass with monodromy": tm(lambda: g.sample(x0, 1, f, G.new_stats(), True)),
        "Floquet multipliers (dgeev)": tm(lambda: G.multipliers(mono)),
    }


def main():
    args = ARGS
    freqs = FREQS[::10] if args.quick else FREQS
    reps = 1 if args.quick else args.repeat
    p = JointParameters()
    E = get_solver("exact")
    print(f"stepped sine {freqs[0]:g}-{freqs[-1]:g} Hz, {len(freqs)} points each way, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")

    # --- Eq. (22): the two paths, one core ------------------------------------------
    ds = DynamicSystem.from_params(p)
    ps = paper_system(p)
    for make in (lambda: E(ds), lambda: E(ps, excitation=PAPER_AMPLITUDE_M)):
        sweep(make(), freqs[:3])  # compile, build the states
    res = {}
    for label, make in (("Eq. (22) kernels (DynamicSystem)", lambda: E(ds)),
                        ("general path (paper_system)",
                         lambda: E(ps, excitation=PAPER_AMPLITUDE_M))):
        times, cpu = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            c0 = time.process_time()
            solver = make()
            up = sweep(solver, freqs)
            down = sweep(solver, freqs[::-1])
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        res[label] = (cpu, up + down)
        print(f"{label}: {2 * len(freqs)} points, {_stats(times, cpu)}")
    (ta, a), (tb, b) = res.values()
    amps_a = np.array([amp(s) for s in a])
    amps_b = np.array([amp(s) for s in b])
    both = np.isfinite(amps_a) & np.isfinite(amps_b)
    rel = np.abs(amps_b[both] / amps_a[both] - 1.0)
    same_k = sum(sa.period_multiple == sb.period_multiple for sa, sb in zip(a, b))
    print(f"  general / Eq. (22) kernels: CPU time x{min(tb) / min(ta):.2f}; amplitudes max rel. "
          f"difference {rel.max():.2e} ({both.sum()} points both converged), same period "
          f"multiple at {same_k}/{len(a)}")

    # --- 50 DOFs: up and down in two threads ---------------------------------------
    ms = chain_system(p, args.dofs)
    fn = ms.structure.natural_frequencies_hz(ms.all_closed()[2])
    print(f"\n{ms.name}: {ms.n_dofs} DOFs, joint closed modes {fn[0]:.1f}, {fn[1]:.1f}, "
          f"{fn[2]:.1f} ... {fn[-1]:.0f} Hz")

    def make_chain():
        return E(ms, excitation=PAPER_AMPLITUDE_M)

    up_down_threads(make_chain, freqs[:3])  # compile, build the states
    times, cpu = [], []
    for _ in range(reps):
        wall, c, out = up_down_threads(make_chain, freqs)
        times.append(wall)
        cpu.append(c)
    pts = out["up"] + out["down"]
    n_ok = sum(s.ok for s in pts)
    ks = sorted({s.period_multiple for s in pts if s.ok})
    goal = "reached" if min(times) < 10.0 else "NOT reached"
    print(f"{2 * len(freqs)} points (up and down in two threads): {_stats(times, cpu)}; "
          f"{n_ok} periodic (k in {ks}); goal < 10 s wall: {goal} (load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    parts, ss = point_parts(ms, PAPER_AMPLITUDE_M)
    print(f"one point at 300 Hz ({ss.extra['switches_per_period']:.0f} switches per period, "
          f"{len(ss.extra['multipliers'])} multipliers), ms:")
    for k, v in parts.items():
        print(f"  {k:45s} {v:7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
