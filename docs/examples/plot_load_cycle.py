"""
The load cycle of Eq. (23)
==========================

The static joint model of the scaled specimen through one load cycle: tension up to
8 kN and back, then compression and back (the loading sequence of the paper's
Sec. 4.1). The slope changes where the flanges separate or the band slips.
"""

from clampband import load_cycle, presets

r = load_cycle(presets.get("specimen"), 8e3)
print("compliance of the open and closed branches (m/N):",
      {k: f"{v:.3g}" for k, v in r.slopes().items()})
fig = r.plot()
