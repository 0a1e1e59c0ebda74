"""Long work is not silent: the attractor search and its basin grid count their states,
a long load cycle its points, and one long solve says it is still working."""

import io
import time

from clampband.cli import main
from clampband.progress import Heartbeat


def test_attractor_search_and_basin_grid_count_their_states(capsys):
    rc = main(["attractors", "--freq", "120", "--samples", "40", "--basin-grid", "8x8"])
    err = capsys.readouterr().err
    assert rc == 0, err
    samples = [ln for ln in err.splitlines() if ln.startswith("samples:")]
    basin = [ln for ln in err.splitlines() if ln.startswith("basin states:")]
    assert samples and samples[-1].startswith("samples: 40/40 (100 %)")
    assert basin and basin[-1].startswith("basin states: 64/64 (100 %)")
    rc = main(["attractors", "--freq", "120", "--samples", "40", "--quiet"])
    assert rc == 0 and "samples:" not in capsys.readouterr().err


def test_a_long_load_cycle_counts_its_points(capsys):
    assert main(["static", "--points", "20000"]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("load points:")]
    assert lines and lines[-1].startswith("load points: 80000/80000 (100 %)")
    assert main(["static"]) == 0  # the default 400 points: quick, no count
    assert "load points:" not in capsys.readouterr().err


def test_heartbeat_writes_while_the_work_runs_and_not_after():
    out = io.StringIO()
    with Heartbeat("solving", stream=out, first=0.05, every=0.05):
        time.sleep(0.3)
    lines = out.getvalue().splitlines()
    assert len(lines) >= 3 and all(ln.startswith("solving: still working, ") for ln in lines)
    n = len(lines)
    time.sleep(0.15)
    assert len(out.getvalue().splitlines()) == n  # nothing once it has ended
    quiet = io.StringIO()
    with Heartbeat("solving", enabled=False, stream=quiet, first=0.01):
        time.sleep(0.05)
    assert quiet.getvalue() == ""


def test_plain_lines_say_how_long_is_left():
    """The rate so far for the rest: on a fake clock, 2 s per item."""
    import io

    from clampband import progress as pg

    t = [0.0]
    real = pg.time.perf_counter
    pg.time.perf_counter = lambda: t[0]
    try:
        out = io.StringIO()
        bar = pg.Progress(100, "points", stream=out, every=10, initial=20)
        for _ in range(40):
            t[0] += 2.0
            bar.update()
        bar.close()
    finally:
        pg.time.perf_counter = real
    lines = out.getvalue().splitlines()
    # at 30/100: 10 items in 20 s, 70 left: 140 s = 2.3 min; the last line has none
    assert lines[0] == "points: 30/100 (30 %), 20.0 s, about 2.3 min left", lines
    assert lines[-1] == "points: 60/100 (60 %), 80.0 s, about 80 s left", lines
