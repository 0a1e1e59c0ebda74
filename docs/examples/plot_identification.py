"""
Parameters from a sine test
===========================

A synthetic sine test of the joint at two base-acceleration levels (1 and 4 g), made
by the model with the preload S = 22 kN and the damping ratio xi = 0.06 and 3 %
relative noise, is identified back from the baseline values (S = 25 kN, xi = 0.05):
least squares first, then a short run of the ensemble sampler (a real run takes more
steps: the summary says whether the chain is converged). The resonance moves down
with the level: that change is what identifies the joint's nonlinearity.
"""

import numpy as np

import clampband
from clampband.identification import ForwardModel
from clampband.testdata import MeasuredFRF

truth = clampband.presets.get("baseline").replace(S=22e3, xi=0.06)
f = np.arange(80.0, 200.1, 4.0)
blank = [MeasuredFRF(frequency_hz=f, response=np.ones(f.size, complex), level_g=lv,
                     direction="up", channel="payload") for lv in (1.0, 4.0)]
model = ForwardModel(truth, ["S"], blank)([truth.S]).response
rng = np.random.default_rng(1)
test = [MeasuredFRF(frequency_hz=f, response=h * (1 + 0.03 * (rng.standard_normal(f.size)
                                                               + 1j * rng.standard_normal(f.size))),
                    level_g=d.level_g, direction="up", channel="payload")
        for d, h in zip(blank, model)]

res = clampband.identify(test, ["S", "xi"], "baseline", walkers=8, steps=40)
print("\n".join(res.summary_lines()))
fig = res.plot()
