"""Wall time of the swept-sine simulation: 5-100 Hz at 2 oct/min (129.7 s simulated).

Run by hand: ``python benchmarks/sine_sweep.py [--quick]`` (one core, after a
warm-up that loads the compiled kernels). Target: under 30 s.

Reported per case: wall time, integrator steps (total and per excitation
cycle), contact switches, and the peak payload acceleration, for

* 0.8 g, 5-100 Hz (the joint stays closed) at the default tolerances
  (rtol = atol = 1e-5, atol relative to the local displacement amplitude);
* the same at rtol = atol = 1e-4 (what tolerance costs, and what it changes);
* the illustrative acceptance spec (5 mm to 6.3 Hz, then 0.8 g);
* a level at which the joint gaps at low frequency (3 g, 5-10 Hz, eps = 1e-4 and 1e-5),
  to show what the friction smoothing costs when the joint is open.

Step cost: the error control of the Rosenbrock integrator scales atol with the
displacement amplitude Z(f), but the payload acceleration depends on the much
smaller relative displacement z_H - z ~ Z (f / f_n)^2; and the closed flange mode
(~53 kHz) is resolved by the error estimate. Both make the steps per cycle largest
at low frequency (~13000 at 5 Hz, ~2500 at 100 Hz).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from clampband import JointParameters, examples
from clampband.sine import SineSpec, load_spec, stepped_sine, swept_sine

EX = Path(examples.__file__).parent


def case(label, params, spec, rate=2.0, settings=None, lo=None, hi=None):
    t = time.perf_counter()
    r = swept_sine(params, spec, rate, "up", lo, hi, settings=settings)
    wall = time.perf_counter() - t
    a = r.attrs
    pg, fg = r.peak("payload_g")
    st = stepped_sine(params, spec, np.geomspace(lo or spec.f_min_hz, hi or spec.f_max_hz, 60))
    sg = st.peak("payload_g")[0]
    print(f"{label:42s} {a['duration_s']:7.1f} s sim  {wall:6.1f} s wall  "
          f"{a['steps']:10d} steps ({a['steps'] / a['cycles']:6.0f}/cycle)  "
          f"{a['switches']:6d} switches  peak {pg:.4g} g at {fg:.4g} Hz "
          f"(stepped exact {sg:.4g} g)")
    return wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="only the main 5-100 Hz case")
    args = ap.parse_args()
    p = JointParameters()
    spec = SineSpec.from_bands([(5, 100, 0.8, "g")], name="0.8 g")
    swept_sine(p, spec, 8.0, f_lo_hz=5.0, f_hi_hz=5.5)  # warm-up (load compiled kernels)
    wall = case("0.8 g 5-100 Hz, 2 oct/min, rtol=atol=1e-5", p, spec)
    print(f"TARGET < 30 s: {'met' if wall < 30 else 'MISSED'} ({wall:.1f} s)")
    if args.quick:
        return
    case("0.8 g 5-100 Hz, 2 oct/min, rtol=atol=1e-4", p, spec,
         settings=dict(rtol=1e-4, atol=1e-4))
    case("acceptance example, 2 oct/min", p, load_spec(EX / "sine_spec_acceptance.toml"))
    gap = SineSpec.from_bands([(5, 10, 3.0, "g")], name="3 g")
    for eps in (1e-4, 1e-5):
        case(f"3 g 5-10 Hz (gapping), eps={eps:g}", p.replace(eps=eps), gap)


if __name__ == "__main__":
    main()
