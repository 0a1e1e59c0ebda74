"""The excitation apart from the model: the log sweep of the swept sine
and the frequency schedule of the jump simulation are objects of their own, checked once."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clampband.errors import InputError
from clampband.model.excitation import FrequencySchedule, LogSweep
from clampband.sine.swept import base_motion


def test_log_sweep_clock_against_its_closed_form():
    s = LogSweep(20.0, 80.0, 2.0, "up")  # two octaves at 2 oct/min: 60 s
    r = math.log(2.0) * 2.0 / 60.0
    assert s.rate_per_s == pytest.approx(r) and s.start_hz == 20.0 and s.end_hz == 80.0
    assert s.cycles == math.floor((80.0 - 20.0) / r)
    assert s.duration_s == pytest.approx(60.0, abs=1.0 / 80.0)  # within the last cycle
    # cycle k starts where the phase reaches 2 pi k (the kernel's phase, numpy twin)
    from clampband.sine import paper_spec

    spec = paper_spec()
    for k in (1, 100, s.cycles):
        _, ph, _ = base_motion(spec, np.array([s.cycle_time_s(k)]), s.start_hz, s.rate_per_s)
        assert ph[0] == pytest.approx(2.0 * math.pi * k, rel=1e-12)
    d = LogSweep(20.0, 80.0, 2.0, "down")
    assert d.rate_per_s == -r and d.start_hz == 80.0 and d.cycles > 0


@pytest.mark.parametrize("args, says", [
    ((20.0, 80.0, 0.0), "the sweep rate must be > 0"),
    ((20.0, 80.0, math.inf), "the sweep rate must be > 0"),
    ((80.0, 20.0, 2.0), "need 0 < f_lo < f_hi"),
    ((20.0, 80.0, 2.0, "sideways"), "direction = 'sideways'"),
    ((20.0, 20.01, 100.0), "less than one cycle"),
])
def test_log_sweep_refuses_bad_input_in_one_line(args, says):
    with pytest.raises(InputError, match=says):
        LogSweep(*args)


def test_frequency_schedule_of_the_jump():
    s = FrequencySchedule.jump(461.0, 461.3, 0.5)
    assert s.segments == ((461.0, 0.5), (461.3, 0.5), (461.0, 0.5))
    assert s.duration_s == pytest.approx(1.5)
    for bad, says in (((), "no segments"), (((461.0, 0.0),), "duration = 0.0"),
                      (((-1.0, 1.0),), "frequency = -1.0"), ((461.0,), "segment 0")):
        with pytest.raises(InputError, match=says):
            FrequencySchedule(bad)
