"""
Frequency response up and down
==============================

A coarse stepped-sine sweep of the baseline joint, up and down in frequency, with
the exact piecewise-linear solver (Fig. 13). Each steady state starts from the
previous one, so where the response is multi-valued the two directions can differ
(jumps); the Floquet multipliers locate folds and period doublings.
"""

import numpy as np

import clampband

frf = clampband.sweep("baseline", np.arange(20.0, 601.0, 5.0))
print("jumps (Hz):", frf.jumps_hz)
print("folds and period doublings (Hz):", frf.bifurcations)
fig = frf.plot()
