"""Mesh convergence of the FE identification (Sec. 3): the default against a fine mesh.

Runs ``clampband.fe.identify`` for the baseline joint with the default settings
of ``clampband fe identify`` (graded mesh: ``DEFAULT_MESH_SIZE`` at the contact
faces, ``DEFAULT_GRADING`` times that in the bulk; one load cycle) and with a
fine uniform mesh (0.75 mm, 3022 elements), and prints every identified
quantity side by side with the relative difference, the wall time, the CPU
time of CalculiX and the machine load. Not run in CI. Usage::

    python benchmarks/fe_mesh_convergence.py [--fine 0.75e-3] [--out results.json]
        [--load results.json]   # reprint a table from an earlier --out file
        [--runs default,fine]   # which runs to make (others come from --load)
        [--extra H:GRADING:CYCLES ...]  # further runs, e.g. 1.5e-3:2.5:1 or 2e-3:2:2

The CPU time is what one thread of CalculiX used: on an idle machine the wall
time is close to it; on a shared machine the wall time is longer.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import time

from clampband import JointParameters
from clampband.fe.identify import (
    DEFAULT_CYCLES,
    DEFAULT_GRADING,
    DEFAULT_INCREMENTS,
    DEFAULT_MESH_SIZE,
    default_program,
    identify,
)
from clampband.io import atomic_write, dumps

#: the quantities `clampband fe identify --json` reports, by name and unit
QUANTITIES = (
    ("achieved_preload_N", "N", "belt tension after preload"),
    ("k_p_fe", "N/m", "k_p (compression branch, Eq. (23) inverted)"),
    ("K_tension_fe_N_per_m", "N/m", "tension stiffness dT/dZ_R"),
    ("K_compression_fe_N_per_m", "N/m", "compression stiffness dT/dZ_R"),
    ("R_f_eff_m", "m", "R_f effective (upper half of z_r)"),
    ("r_c_eff_m", "m", "r_c effective (upper half of z_r)"),
    ("z_r_at_T_max_m", "m", "z_r at T_max"),
    ("f_n_at_T_max_N_per_m", "N/m", "f_n at T_max"),
    ("f_f_at_T_max_N_per_m", "N/m", "f_f at T_max"),
    ("R_f_at_T_max_m", "m", "R_f at T_max"),
    ("z_r_after_preload_m", "m", "z_r after preload"),
    ("hysteresis_tension", "-", "tension hysteresis (z_r gap / z_r range)"),
)


def run(p: JointParameters, H: float, grading: float, cycles: int, increments: int,
        threads: int) -> dict:
    """One identification; its quantities, element count and times."""
    load0 = os.getloadavg()[0]
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    r = identify(p, H, grading=grading, threads=threads,
                 program=default_program(p, 0.9, cycles=cycles, increments=increments))
    wall = time.monotonic() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    s = r.summary()
    eff = s["identified_effective"]
    i = int(r.branch("tension-loading")[-1])
    row = {"H_m": H, "grading": grading, "cycles": cycles, "increments": increments,
           "n_elements": s["n_elements"], "wall_s": wall,
           "ccx_cpu_s": (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime),
           "load_avg_1min_start": load0, "load_avg_1min_end": os.getloadavg()[0],
           "R_f_eff_m": eff["R_f"], "r_c_eff_m": eff["r_c"],
           "z_r_at_T_max_m": float(r.z_r[i]), "f_n_at_T_max_N_per_m": float(r.f_n[i]),
           "f_f_at_T_max_N_per_m": float(r.f_f[i]), "R_f_at_T_max_m": float(r.R_f[i])}
    row.update({k: s[k] for k, _u, _d in QUANTITIES if k in s})
    return row


def table(default: dict, fine: dict) -> str:
    """Markdown table: quantity, default value, fine value, relative difference."""
    lines = ["| quantity | unit | default | fine | difference |", "|---|---|---|---|---|"]
    for key, unit, text in QUANTITIES:
        a, b = default.get(key, math.nan), fine.get(key, math.nan)
        diff = (a - b) / abs(b) if b else math.nan
        lines.append(f"| {text} | {unit} | {a:.5g} | {b:.5g} | {diff:+.2%} |")
    for key, text in (("n_elements", "elements"), ("wall_s", "wall time (s)"),
                      ("ccx_cpu_s", "CalculiX CPU time (s)"),
                      ("load_avg_1min_start", "load average at start (2 cores)")):
        lines.append(f"| {text} | | {default[key]:.4g} | {fine[key]:.4g} | |")
    lines.append(f"| mesh | | H = {default['H_m'] * 1e3:g} mm, grading {default['grading']:g}, "
                 f"{default['cycles']} cycle(s) | H = {fine['H_m'] * 1e3:g} mm, grading "
                 f"{fine['grading']:g}, {fine['cycles']} cycle(s) | |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fine", type=float, default=0.75e-3, help="uniform fine mesh size (m)")
    ap.add_argument("--fine-cycles", type=int, default=2)
    ap.add_argument("--runs", default="default,fine")
    ap.add_argument("--extra", nargs="*", default=[], help="H:GRADING:CYCLES")
    ap.add_argument("--load", default=None, help="JSON of earlier runs (--out of this script)")
    ap.add_argument("--out", default=None, help="JSON file for the runs")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    p = JointParameters()
    runs: dict[str, dict] = {}
    if args.load:
        with open(args.load) as fh:
            runs.update(json.load(fh))
    plan = {"default": (DEFAULT_MESH_SIZE, DEFAULT_GRADING, DEFAULT_CYCLES),
            "fine": (args.fine, 1.0, args.fine_cycles)}
    todo = [r for r in args.runs.split(",") if r]
    for spec in args.extra:
        H, G, c = spec.split(":")
        plan[spec] = (float(H), float(G), int(c))
        todo.append(spec)
    for name in todo:
        H, G, c = plan[name]
        runs[name] = run(p, H, G, c, DEFAULT_INCREMENTS, args.threads)
        print(f"{name}: " + " ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}"
                                     for k, v in runs[name].items()), flush=True)
        if args.out:
            atomic_write(args.out, lambda tmp: tmp.write_text(dumps(runs)))
    if "default" in runs and "fine" in runs:
        print(table(runs["default"], runs["fine"]))
        for name, row in runs.items():
            if name not in ("default", "fine"):
                print(f"\n{name} against fine:")
                print(table(row, runs["fine"]))


if __name__ == "__main__":
    main()
