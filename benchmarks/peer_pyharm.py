"""Benchmark: clampband's harmonic balance against the peer pyHarm (``pyharm-os``), side by side.

Run: ``python benchmarks/peer_pyharm.py [--harmonics 5 10 20] [--repeat 2]``.

The system both tools can express: Eq. (22) with ``mu = 0`` (the wedge force is
then the constant preload moment ``(R1 - R_f) f_vc``), the flange damping ``c_r``
held at its closed-state value (``constant`` damping), the contact stiffness
``k_p`` of Eq. (15) as pyHarm's ``PenaltyUnilateralGap`` on ``q = -z_r`` (closed
where ``z_r <= 0``), and clampband's own coefficients
(:class:`clampband.dynamics.DynamicSystem`). pyHarm runs in its own virtual
environment, made here on first use (``python3 -m venv`` and ``pip install
pyharm-os==1.2.2``: it pins an older pandas, so it never goes into the project's
environment), in a subprocess fed the matrices as JSON.

Printed, from one run, alternating the two tools at each ``H``: the period-1
amplitudes of both at the points pyHarm reaches nearest 100, 122 and 400 Hz
(clampband solved at pyHarm's exact frequency; agreement required within
0.5 %), the time per continuation point of each (clampband with the Floquet
multipliers of every point, pyHarm without stability, which it does not compute)
and the ratio, and how much of clampband's time per point is its stability (at
``mu = 0`` the default ``auto`` takes the exact one-period map from each orbit,
:mod:`clampband.solvers.hbm_stability`; ``--stability hill`` times Hill's method,
LAPACK ``dgeev`` on the ``4 (2H+1)``-square companion matrix of Eq. (22)); then the
whole ``clampband branch --method hbm --set mu=0`` (paper damping, period-2 branch
included) against pyHarm's whole period-1 branch.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
import venv
from pathlib import Path

import numpy as np

PYHARM = "pyharm-os==1.2.2"
VENV = Path(os.environ.get("CLAMPBAND_PYHARM_VENV",
                           Path.home() / ".cache" / "clampband-bench" / "pyharm-venv"))
CHECK_HZ = (100.0, 122.0, 400.0)
TOLERANCE = 0.005

CHILD = r'''"""Runs inside the pyHarm virtual environment; never imports clampband.

Reads a JSON job on stdin, writes one JSON line on stdout: the period-1 branch of
the 2-DOF system (payload z, flange q = -z_r) computed by pyHarm's continuation.
"""

import json
import logging
import sys
import time

import numpy as np


def build(job):
    M, C, K = (np.array(job[k], float) for k in ("M", "C", "K"))
    sub = {"matrix": {"M": M, "C": C, "K": K, "G": 0 * M}, "ndofs": 2}
    con = {
        "base_z": {"type": "SinusForcing", "connect": {"sys": [0]}, "dirs": [0],
                   "amp": job["sin_amp"][0]},
        "base_q": {"type": "SinusForcing", "connect": {"sys": [0]}, "dirs": [1],
                   "amp": job["sin_amp"][1]},
        "preload": {"type": "GOForcing", "connect": {"sys": [0]}, "dirs": [1], "dto": 0,
                    "ho": 0, "amp": job["const_q"]},
        # contact where q = -z_r >= 0, i.e. z_r <= 0: the k_p of Eq. (15)
        "contact": {"type": "PenaltyUnilateralGap", "connect": {"sys": [0]}, "dirs": [1],
                    "g": 0.0, "k": job["kp"]},
    }
    w0, w1 = 2 * np.pi * job["f_from"], 2 * np.pi * job["f_to"]
    ana = {"frf": {"study": "frf", "puls_inf": w0, "puls_sup": w1, "ds0": job["ds0"],
                   "ds_min": 1e-8, "ds_max": job["ds_max"], "sign_ds": 1, "verbose": False,
                   "stepsizer": "acceptance", "predictor": "tangent",
                   "corrector": "arc_length", "stopper": "bounds"}}
    sysd = {"type": "Base", "nh": job["H"], "nti": job["nti"],
            "adim": {"status": True, "lc": job["lc"], "wc": job["wc"]}}
    return {"analysis": ana, "system": sysd, "substructures": {"sys": sub}, "connectors": con}


def main():
    from pyHarm.DynamicOperator import compute_DFT
    from pyHarm.Maestro import Maestro

    logging.disable(logging.CRITICAL)
    job = json.loads(sys.stdin.read())
    out = {}
    for rep in range(job.get("repeat", 2)):  # the first run compiles pyHarm's numba kernels
        m = Maestro(build(job))
        t0 = time.perf_counter()
        m.operate()
        out["time_s"] = time.perf_counter() - t0
    sols = [s for s in m.nls["frf"].SolList if s.flag_accepted]
    lc, wc = job["lc"], job["wc"]
    ix = m.getIndex("sys", 0, 0)
    dft = compute_DFT(4096, job["H"])["ft"]
    freq = [float(s.x[-1] * wc / (2 * np.pi)) for s in sols]
    amp = [float(0.5 * np.ptp(s.x[ix] * lc @ dft)) for s in sols]
    out.update(points=len(sols), frequency_hz=freq, amplitude_m=amp,
               pyharm=__import__("pyHarm").__version__ if hasattr(__import__("pyHarm"),
                                                                  "__version__") else "?")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
'''


def venv_python() -> Path:
    return VENV / "bin" / "python"


def ensure_venv() -> tuple[bool, str]:
    """Make (once) the pyHarm virtual environment; ``(ok, why not)``."""
    py = venv_python()
    probe = [str(py), "-c", "import pyHarm.Maestro"]
    if py.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return True, ""
    try:
        venv.EnvBuilder(with_pip=True, clear=True).create(VENV)
        r = subprocess.run([str(py), "-m", "pip", "install", "-q", PYHARM],
                           capture_output=True, text=True, timeout=1800)
    except (OSError, subprocess.SubprocessError) as exc:
        return False, f"cannot build {VENV}: {exc}"
    if r.returncode != 0:
        tail = (r.stderr or r.stdout).strip().splitlines()[-1:] or ["?"]
        return False, f"pip install {PYHARM} failed: {tail[0]}"
    if subprocess.run(probe, capture_output=True).returncode != 0:
        return False, "pyHarm does not import in its venv"
    return True, ""


def constant_damping_system(params):
    """Eq. (22) of ``params`` with ``c_r`` fixed at the closed-state value (open = closed):
    the damping model ``constant`` (parameter ``damping_model = 1``)."""
    from clampband.dynamics import DynamicSystem

    return DynamicSystem.from_params(params.replace(damping_model=1.0))


def pyharm_job(system, H, f_from, f_to, nti, repeat=2) -> dict:
    """The JSON job of the child: matrices in ``(z, q = -z_r)``, forcings, penalty gap."""
    from clampband.dynamics import I_A, I_CA, I_FW, I_HPS, I_KP, I_MU, I_SA, I_ZH

    P = system.P
    if P[I_MU] != 0.0:
        raise ValueError(f"mu = {P[I_MU]}: the pyHarm comparison needs mu = 0")
    M, C, K = system.matrices(closed=False)
    S = np.diag([1.0, -1.0])
    bf = system.base_forcing() * P[I_ZH]
    const = P[I_FW] - P[I_A] * P[I_HPS] * P[I_CA] / P[I_SA]  # z_r row, right-hand side
    return dict(M=(S @ M @ S).tolist(), C=(S @ C @ S).tolist(), K=(S @ K @ S).tolist(),
                sin_amp=[float(bf[0]), float(-bf[1])], const_q=float(-const),
                kp=float(P[I_KP]), H=int(H), nti=int(nti), f_from=f_from, f_to=f_to,
                ds0=1e-2, ds_max=5e-2, lc=float(P[I_ZH]), wc=2 * math.pi * 100.0,
                repeat=repeat)


def run_pyharm(job) -> dict:
    """pyHarm's period-1 branch, in its venv (the last of ``repeat`` runs timed)."""
    r = subprocess.run([str(venv_python()), "-c", CHILD], input=json.dumps(job),
                       capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        raise RuntimeError("pyHarm run failed: " + (r.stderr.strip().splitlines() or ["?"])[-1])
    return json.loads(r.stdout.strip().splitlines()[-1])


def clampband_branch(params, system, H, f_from, f_to, stability="auto"):
    """clampband's period-1 HBM branch of ``system`` with its stability; (branch, problem)."""
    from clampband.analysis.branches import (
        HBMProblem,
        default_settings,
        hbm_start,
        start_from_time,
    )
    from clampband.analysis.continuation import continue_branch
    from clampband.solvers.hbm import HarmonicBalance, single_thread_blas

    prob = HBMProblem(params, H)
    prob.base_system = system
    prob.hb = HarmonicBalance(system, H, stability=stability)
    hill, spent = prob.hb.multipliers, [0.0]

    def timed_hill(*args, **kw):  # where the time goes: the stability of each point
        t0 = time.perf_counter()
        try:
            return hill(*args, **kw)
        finally:
            spent[0] += time.perf_counter() - t0

    prob.hb.multipliers = timed_hill
    with single_thread_blas():
        ss = start_from_time(params, f_from)
        y0 = hbm_start(prob, ss)
        b = continue_branch(prob, y0, f_from / prob.p_scale,
                            (f_from / prob.p_scale, f_to / prob.p_scale),
                            default_settings("hbm"), +1, method="hbm", harmonics=H)
    b.extra["hill_s"] = spent[0]
    return b, prob


def agreement(prob, branch, peer) -> list[tuple[float, float, float, float]]:
    """(frequency, clampband amplitude, pyHarm amplitude, relative difference) per check."""
    fp, ap = np.asarray(peer["frequency_hz"]), np.asarray(peer["amplitude_m"])
    out = []
    for fc in CHECK_HZ:
        i = int(np.argmin(np.abs(fp - fc)))
        j = int(np.argmin(np.abs(branch.value - fp[i])))
        sol = prob.hb.solve(branch.y[j] * prob.y_scale, float(fp[i]))
        if not sol.converged:
            raise RuntimeError(f"clampband HBM did not converge at {fp[i]:.4g} Hz: "
                               f"{sol.message}")
        a = prob.hb.amplitude(sol.coefficients.ravel())
        out.append((float(fp[i]), a, float(ap[i]), abs(a - ap[i]) / ap[i]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--harmonics", type=int, nargs="+", default=[5, 10, 20])
    ap.add_argument("--from", dest="f1", type=float, default=20.0)
    ap.add_argument("--to", dest="f2", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=2, help="alternating runs per H (min kept)")
    ap.add_argument("--stability", default="auto", choices=["auto", "hill", "monodromy"],
                    help="clampband's stability method (default auto: at mu = 0 the exact "
                         "one-period map)")
    a = ap.parse_args(argv)
    from clampband import JointParameters
    from clampband.analysis.branches import frequency_response_branches

    ok, why = ensure_venv()
    if not ok:
        print("peer pyHarm: not run:", why)
        return 1
    params = JointParameters().replace(mu=0.0)
    system = constant_damping_system(params)
    worst, ratios, peer_wall = 0.0, {}, {}
    for H in a.harmonics:
        from clampband.solvers.hbm import HarmonicBalance

        nti = HarmonicBalance(system, H).N  # the same AFT samples on both sides
        job = pyharm_job(system, H, a.f1, a.f2, nti)
        t_ours, t_peer, t_hill = [], [], []
        for _ in range(a.repeat):  # alternating, so both see the same machine load
            peer = run_pyharm(job)
            t_peer.append(peer["time_s"] / peer["points"])
            b, prob = clampband_branch(params, system, H, a.f1, a.f2, a.stability)
            # continuation only, as pyHarm's operate() (our time-solver start guess left out)
            t_ours.append(b.wall_time_s / len(b.value))
            t_hill.append(b.extra["hill_s"] / len(b.value))
        peer_wall[H] = peer["time_s"]
        for f, ao, apy, rel in agreement(prob, b, peer):
            worst = max(worst, rel)
            print(f"H={H:3d} {f:8.3f} Hz: clampband {ao * 1e3:.5f} mm, pyHarm {apy * 1e3:.5f} mm,"
                  f" diff {100 * rel:.3f} %")
        ratios[H] = min(t_peer) / min(t_ours)
        how = prob.hb.stability_method
        print(f"H={H:3d} per point: clampband {1e3 * min(t_ours):.2f} ms ({len(b.value)} points,"
              f" stability by {how}), pyHarm {1e3 * min(t_peer):.2f} ms ({peer['points']} "
              f"points, no stability): pyHarm / clampband = {ratios[H]:.2f}")
        i = int(np.argmin(t_ours))
        print(f"H={H:3d} clampband per point: stability ({how}) {1e3 * t_hill[i]:.2f} ms "
              f"({100 * t_hill[i] / t_ours[i]:.0f} %), the rest {1e3 * (t_ours[i] - t_hill[i]):.2f}"
              " ms")
    H0 = 10 if 10 in peer_wall else a.harmonics[0]
    kw = dict(stability_method=a.stability)
    frequency_response_branches(params, a.f1, a.f2, "hbm", H0, **kw)  # warm
    walls = []
    for _ in range(a.repeat):  # the minimum, as for the points
        t0 = time.perf_counter()
        bs = frequency_response_branches(params, a.f1, a.f2, "hbm", H0, **kw)
        walls.append(time.perf_counter() - t0)
    wall = min(walls)
    npts = sum(len(b.value) for b in bs.branches)
    print(f"whole branch H={H0}: clampband branch --method hbm --set mu=0 {wall:.2f} s "
          f"({len(bs.branches)} branches, {npts} points, period doublings "
          f"{[round(v, 2) for v in bs.period_doublings_hz]} Hz); pyHarm period-1 only "
          f"{peer_wall[H0]:.2f} s: pyHarm / clampband = {peer_wall[H0] / wall:.2f}")
    print(f"largest amplitude difference {100 * worst:.3f} % (required < {100 * TOLERANCE:g} %)")
    return 0 if worst < TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
