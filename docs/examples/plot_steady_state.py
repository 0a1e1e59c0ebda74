"""
Steady state at 300 Hz and its spectrum
=======================================

At 300 Hz the baseline joint settles on a 1/2 subharmonic: the response repeats
every two excitation periods, and its spectrum has a line at f/2 (Fig. 12 of the
paper). ``plot()`` draws the time responses and spectra of payload and flange.
"""

import clampband

r = clampband.steady_state("baseline", 300.0)
print("period multiple:", r.summary.period_multiple)
print(f"amplitude: {r.summary.amplitude * 1e3:.3f} mm")
fig = r.plot()
