"""Identification from a sine test: interval coverage over seeds, and speed.

Run by hand: ``python benchmarks/identification.py [--part coverage,speed] [--seeds 20]``.

* ``coverage``: test data made by the model (baseline with S = 22 kN, xi = 0.06) at two
  levels (1 and 4 g, 80-200 Hz every 4 Hz, up) with 3 % relative noise, written to UFF 58
  and read back; identified (S, xi) with a short chain (``--walkers``, ``--steps``) for
  each of ``--seeds`` noise seeds. Prints, per unknown, how many 90 % credible intervals
  hold the truth, against the binomial spread of 90 % (two standard deviations).
* ``speed``: two levels x 200 frequencies (80-220 Hz), one model evaluation timed
  (median of 5), then a sampler run of ``--speed-walkers`` x ``--speed-steps`` on 2
  threads; prints the model evaluations per second, the effective samples per minute,
  and the time 20000 evaluations would take (the goal: under 10 minutes on 2 cores), on
  2 threads and on a local Dask cluster of 2 processes. The reference in the same run
  is one evaluation of the same sweeps on a single thread (the ratio says what the
  parallel evaluation gives).
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from clampband import presets
from clampband.identification import ForwardModel, identify
from clampband.testdata import MeasuredFRF, read_uff, write_uff

BASE = presets.get("baseline")
TRUTH = BASE.replace(S=22e3, xi=0.06)


def synthetic(freqs, levels, noise, seed):
    proto = [MeasuredFRF(frequency_hz=freqs, response=np.ones(freqs.size, complex),
                         level_g=lv, direction="up", channel="payload") for lv in levels]
    pred = ForwardModel(TRUTH, ["S"], proto)([TRUTH.S])
    rng = np.random.default_rng(seed)
    return [MeasuredFRF(frequency_hz=freqs, response=h * (1 + noise * (
        rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size))), level_g=d.level_g,
        direction="up", channel="payload", source=f"seed {seed}")
        for d, h in zip(proto, pred.response)]


def coverage(seeds: int, walkers: int, steps: int) -> None:
    freqs = np.arange(80.0, 200.1, 4.0)
    hits = {"S": 0, "xi": 0}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(seeds):
            path = Path(tmp) / f"seed{seed}.uff"
            write_uff(path, synthetic(freqs, (1.0, 4.0), 0.03, seed))
            res = identify(read_uff(path), ["S", "xi"], BASE, walkers=walkers,
                           steps=steps, seed=seed)
            cells = []
            for r in res.table():
                truth = getattr(TRUTH, r["name"])
                inside = r["low_5"] <= truth <= r["high_95"]
                hits[r["name"]] += inside
                z = (truth - r["median"]) / r["sd"]
                cells.append(f"{r['name']} {'in ' if inside else 'OUT'} (z {z:+.2f})")
            print(f"seed {seed:2d}: " + ", ".join(cells), flush=True)
    sd = math.sqrt(seeds * 0.9 * 0.1)
    lo, hi = seeds * 0.9 - 2 * sd, min(seeds, seeds * 0.9 + 2 * sd)
    for name, n in hits.items():
        verdict = "within" if lo <= n <= hi else "OUTSIDE"
        print(f"{name}: {n}/{seeds} intervals hold the truth ({100 * n / seeds:.0f} %); binomial "
              f"90 % +/- 2 sd: {lo:.1f}-{hi:.1f}: {verdict}")
    print(f"coverage: {time.perf_counter() - t0:.0f} s")


def speed(walkers: int, steps: int) -> None:
    freqs = np.linspace(80.0, 220.0, 200)
    data = synthetic(freqs, (1.0, 4.0), 0.03, 0)
    model = ForwardModel(BASE, ["S", "xi"], data)
    theta = [BASE.S, BASE.xi]
    model(theta)  # compiled kernels loaded
    times = []
    for _ in range(5):
        t = time.perf_counter()
        model(theta)
        times.append(time.perf_counter() - t)
    one = statistics.median(times)
    print(f"one evaluation (2 levels x 200 frequencies, one thread): {one:.3f} s "
          f"({1 / one:.1f} per s)")
    from clampband.studies.backends import DaskBackend

    for label in ("2 threads", "Dask, 2 processes"):
        if label.startswith("Dask"):
            with DaskBackend(n_workers=2) as be:
                res = identify(data, ["S", "xi"], BASE, walkers=walkers, steps=steps,
                               backend=be, draws=1, max_nfev=20)
        else:
            res = identify(data, ["S", "xi"], BASE, walkers=walkers, steps=steps,
                           workers=2, draws=1, max_nfev=20)
        n_eval = res.chain.n_calls or walkers * steps
        sample_s = res.extra["sample_s"]
        rate = n_eval / sample_s
        ess = min(res.diagnostics()["ess"])
        print(f"{label}: {n_eval} sampler evaluations in {sample_s:.0f} s: {rate:.1f} per s "
              f"({rate * one:.2f}x one thread); effective samples per minute "
              f"{ess / (sample_s / 60):.1f} (smallest ESS {ess:.0f}); 20000 evaluations: "
              f"about {20000 / rate / 60:.1f} min (goal: under 10 min)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="coverage,speed")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--walkers", type=int, default=8)
    ap.add_argument("--steps", type=int, default=120)
    ap.add_argument("--speed-walkers", type=int, default=8)
    ap.add_argument("--speed-steps", type=int, default=30)
    a = ap.parse_args()
    parts = a.part.split(",")
    if "coverage" in parts:
        coverage(a.seeds, a.walkers, a.steps)
    if "speed" in parts:
        speed(a.speed_walkers, a.speed_steps)


if __name__ == "__main__":
    main()
