"""
Every attractor at 412 Hz
=========================

Where the response is multi-valued, the steady state reached from rest is only one of
several. ``find_attractors`` follows a scrambled Sobol sample of initial states with the
exact solver and keeps every distinct stable steady state (an exact periodic orbit,
converged by shooting), with the share of the samples that end on it (its basin share)
and a 95 % confidence interval. At 412 Hz the paper-calibrated joint has a 1/3
subharmonic about twenty times larger than the response a sweep from rest finds.
"""

import clampband

every = clampband.find_attractors("paper-calibrated", 412.0, samples=64)
for a in every.attractors:
    lo, hi = a.basin_ci
    print(f"k = {a.period_multiple}: amplitude {a.amplitude * 1e3:.3f} mm, "
          f"basin share {a.basin_fraction:.2f} [{lo:.2f}, {hi:.2f}]")

every.plot()
