"""Benchmark: our continuation of the 20-600 Hz branch against the peer pyHarm (``pyharm-os``).

Run: ``python benchmarks/peer_pyharm.py [--harmonics H]``. Prints our HBM and
shooting wall times and, if the peer can represent Eq. (22), its wall time and
the largest amplitude difference; otherwise exactly what the peer lacks.

``pyharm-os`` is an optional benchmark dependency (``pip install pyharm-os``),
never imported by the package.
"""

from __future__ import annotations

import argparse
import importlib
import time

from clampband import JointParameters
from clampband.analysis.branches import frequency_response_branches

# What Eq. (22) needs of a peer element library, and why pyHarm's elements do not give it
MISSING = [
    "a wedge force f_v(z_r, dz_r/dt) of Eq. (18): a nonlinear function of the friction "
    "direction, (cos a + s mu sin a)/(sin a - s mu cos a), that jumps with the contact state "
    "at z_r = 0 (pyHarm's friction elements, Jenkins and the DLFT elements, are Coulomb "
    "sliders with a given normal load, not this coupled wedge law)",
    "damping that switches with the contact state (c_r of Eq. (21) closed vs open; pyHarm's "
    "LinearDamper is one constant)",
    "the arc-tangent velocity regularisation of Sec. 3.3 with its eps (pyHarm regularises "
    "friction by a tangential penalty stiffness or DLFT, a different law)",
]


def peer_status() -> tuple[bool, str]:
    try:
        mod = importlib.import_module("pyHarm")
    except ImportError:
        return False, "pyharm-os is not installed (pip install pyharm-os)"
    ver = getattr(mod, "__version__", "?")
    return False, (f"pyHarm {ver} is installed, but cannot represent Eq. (22) with its "
                   "built-in elements: it lacks\n  - " + "\n  - ".join(MISSING) +
                   "\n  (PenaltyUnilateralGap could give the k_p contact of Eq. (15) alone; "
                   "a custom element would have to be written, i.e. our kernel ported)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--harmonics", type=int, default=10)
    ap.add_argument("--from", dest="f1", type=float, default=20.0)
    ap.add_argument("--to", dest="f2", type=float, default=600.0)
    a = ap.parse_args()
    p = JointParameters()
    for method, H in (("hbm", a.harmonics), ("shooting", None)):
        t0 = time.perf_counter()
        try:
            bs = frequency_response_branches(p, a.f1, a.f2, method, H)
        except Exception as exc:  # report, do not hide: e.g. the exact map failing
            print(f"ours {method}: failed ({type(exc).__name__}: {str(exc).splitlines()[0]})")
            continue
        wall = time.perf_counter() - t0
        npts = sum(len(b.value) for b in bs.branches)
        print(f"ours {method}{'' if H is None else f' H={H}'}: {wall:.2f} s, "
              f"{len(bs.branches)} branches, {npts} points; period doublings "
              f"{[round(v, 2) for v in bs.period_doublings_hz]} Hz")
    ok, why = peer_status()
    if not ok:
        print("peer pyHarm: not run:", why)


if __name__ == "__main__":
    main()
