"""Failed points of the exact solver over the sweeps, studies and models users run.

Run by hand: ``python benchmarks/no_failed_points.py [--cases presets,studies,...]``.

Per case it prints the points computed, how many failed (each names its reason: not
periodic within the bound, too many contact/friction switches, no convergence), how many
were named not periodic by their evidence (quasi-periodic, chaotic, still transient at
the bound: not failures, each counted by name), and the wall time. The goal is 0 failed
everywhere.

Cases (``--cases``, comma-separated; default ``presets,studies``):

* ``presets``: baseline, paper-calibrated and specimen, 20-600 Hz at 1, 0.5 and 0.25 Hz,
  stepped up and down (each from rest at its first frequency);
* ``studies``: the wedge study (alpha 10-20 deg every 1 deg) and the preload study
  (S 10-40 kN every 5 kN), with the exact method, as ``clampband study`` runs them;
* ``sectors``: the 8- and 16-sector lateral stepped sines, 20-80 Hz at 0.2, 0.5 and 1 g
  (slow: minutes per case);
* ``structures``: the shipped axial structure examples as payloads, one on the adapter
  example (20-600 Hz every 5 Hz, up).

"""

from __future__ import annotations

import argparse
import collections
import math
import time

import numpy as np

from clampband import preload_study, wedge_study
from clampband.analysis.stepping import stepped_sine
from clampband.api import _params
from clampband.dynamics import DynamicSystem
from clampband.model.excitation import HarmonicBase
from clampband.solvers.base import CLASSIFIED, get_solver

EXACT = get_solver("exact")
G = 9.80665


NAMED = {st.value for st in CLASSIFIED}


def _row(name, statuses, seconds):
    bad = collections.Counter(s for s in statuses if s != "periodic" and s not in NAMED)
    named = collections.Counter(s for s in statuses if s in NAMED)
    detail = ", ".join(f"{n} {s}" for s, n in sorted((bad + named).items())) or "-"
    print(f"{name:<46s} {len(statuses):6d} points  {sum(bad.values()):4d} failed  "
          f"{sum(named.values()):4d} named  {seconds:7.1f} s   {detail}", flush=True)
    return sum(bad.values())


def presets():
    failed = 0
    for preset in ("baseline", "paper-calibrated", "specimen"):
        solver = EXACT(DynamicSystem.from_params(_params(preset)))
        for step in (1.0, 0.5, 0.25):
            freqs = np.arange(20.0, 600.0 + step / 2, step)
            for direction, fs in (("up", freqs), ("down", freqs[::-1])):
                t0 = time.perf_counter()
                st = [ss.status.value for ss in stepped_sine(solver, fs)]
                failed += _row(f"{preset} {step:g} Hz {direction}", st,
                               time.perf_counter() - t0)
    return failed


def _study_row(name, result, seconds):
    ds = result.dataset
    n, nf = int(ds["n_points"].sum()), int(ds["n_failed_points"].sum())
    return _row(name, ["periodic"] * (n - nf) + ["failed"] * nf, seconds)


def studies():
    t0 = time.perf_counter()
    r = wedge_study("baseline", np.arange(10.0, 20.5, 1.0), method="exact")
    failed = _study_row("wedge study, alpha 10-20 deg", r, time.perf_counter() - t0)
    t0 = time.perf_counter()
    r = preload_study("baseline", np.arange(10e3, 40.5e3, 5e3), method="exact")
    return failed + _study_row("preload study, S 10-40 kN", r, time.perf_counter() - t0)


def sectors():
    from clampband.model.bending import bending_system

    failed = 0
    freqs = np.arange(20.0, 80.5, 1.0)
    for n in (8, 16):
        model = bending_system(_params("baseline"), n, "lateral", 0.0)
        for g in (0.2, 0.5, 1.0):
            def solver(f, g=g, model=model):
                return EXACT(model.system, HarmonicBase(g * G / (2 * math.pi * f) ** 2))
            t0 = time.perf_counter()
            st = [ss.status.value for ss in stepped_sine(solver, freqs)]
            failed += _row(f"{n} sectors, lateral {g:g} g, up", st, time.perf_counter() - t0)
    return failed


def structures():
    from clampband.structures.coupling import coupled_system
    from clampband.structures.files import load_structure

    failed = 0
    freqs = np.arange(20.0, 601.0, 5.0)
    # the axial examples (spacecraft-planar is the sector model's rocking payload)
    for payload, adapter in (("spacecraft-beam", None), ("two-mass", None),
                             ("spacecraft-nastran", None), ("spacecraft-beam", "adapter-beam")):
        cm = coupled_system(_params("baseline"), load_structure(payload),
                            load_structure(adapter) if adapter else None)
        solver = EXACT(cm.system, HarmonicBase(1e-3))
        t0 = time.perf_counter()
        st = [ss.status.value for ss in stepped_sine(solver, freqs)]
        name = payload + (f" on {adapter}" if adapter else "")
        failed += _row(f"payload {name}, up", st, time.perf_counter() - t0)
    return failed


CASES = dict(presets=presets, studies=studies, sectors=sectors, structures=structures)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="presets,studies",
                    help=f"comma-separated, of {', '.join(CASES)}")
    args = ap.parse_args()
    total = 0
    for name in args.cases.split(","):
        if name not in CASES:
            raise SystemExit(f"--cases: unknown case {name!r}; allowed: {', '.join(CASES)}")
        total += CASES[name]()
    print(f"failed points in all: {total}")


if __name__ == "__main__":
    main()
