"""Mesh convergence of the FE identification (Sec. 3), not run in CI.

Runs ``clampband.fe.identify`` for the baseline joint at several mesh sizes
and prints the identified quantities; results should change by a few percent
or less between the two finest meshes. Usage::

    python benchmarks/fe_mesh_convergence.py [H1 H2 ...] [--out results.json]

Each run takes from about 1 min (H = 2.5 mm) to about 8 min (H = 1 mm) with
one CalculiX thread on a 2-core machine; finer meshes grow faster than linearly.
"""

from __future__ import annotations

import argparse
import time

from clampband import JointParameters
from clampband.fe.identify import default_program, identify
from clampband.io import atomic_write, dumps

KEYS = ("achieved_preload_N", "k_p_fe", "K_tension_fe_N_per_m", "K_compression_fe_N_per_m",
        "hysteresis_tension", "z_r_after_preload_m")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sizes", nargs="*", type=float, default=[2.5e-3, 1.5e-3, 1e-3, 0.75e-3])
    ap.add_argument("--out", default=None, help="JSON file for the table")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    p = JointParameters()
    rows = []
    for H in args.sizes:
        t0 = time.monotonic()
        r = identify(p, H, program=default_program(p, 0.9, cycles=2, increments=8),
                     threads=args.threads)
        s = r.summary()
        eff = s["identified_effective"]
        row = {"H_m": H, "n_elements": s["n_elements"], "wall_s": time.monotonic() - t0,
               **{k: s[k] for k in KEYS}, "R_f_eff_m": eff["R_f"], "r_c_eff_m": eff["r_c"],
               "z_r_at_T_max_m": float(r.z_r[r.branch("tension-loading")][-1])}
        rows.append(row)
        print(" ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in row.items()), flush=True)
    if args.out:
        atomic_write(args.out, lambda tmp: tmp.write_text(dumps(rows)))


if __name__ == "__main__":
    main()
