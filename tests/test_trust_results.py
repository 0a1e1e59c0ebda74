"""A number clampband prints is a number it computed and converged.

Points that did not converge are missing (NaN / null) and flagged with their
status; summaries use converged points only; the CLI exits 1 after writing
the flagged outputs; progress shows on stderr also when it is not a terminal;
jumps and bifurcations do not depend on the frequency grid.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from clampband import JointParameters
from clampband.analysis.frf import (
    JUMP_RESOLUTION_HZ,
    confirm_jump,
    detect_jumps,
    frequency_sweep,
)
from clampband.analysis.harmonics import summarise
from clampband.analysis.response import steady_response
from clampband.cli import main
from clampband.dynamics import DynamicSystem
from clampband.errors import InputError
from clampband.solvers import exact
from clampband.solvers.base import Status, SteadyState, get_solver

# xi = mu = 0: no damping at all, the exact solver finds no stable orbit (fast to fail)
UNDAMPED = ["--set", "xi=0", "--set", "mu=0"]


def _cli(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def no_chaos_verdict(monkeypatch):
    """The undamped, frictionless joint's points are chaotic (a conservative system: about
    1 per period); with the chaos verdict off they stay the failed points these tests need."""
    from clampband.solvers import nonperiodic

    monkeypatch.setattr(nonperiodic, "CHAOS_PER_PERIOD", math.inf)


def test_failed_sweep_points_carry_no_numbers(tmp_path, capsys, no_chaos_verdict):
    out_nc = tmp_path / "o.nc"
    code, out, err = _cli(["frf", "--freqs", "100,200", "--direction", "up", "--method",
                           "exact", *UNDAMPED, "--json", "--out", str(out_nc), "--quiet"],
                          capsys)
    assert code == 1
    assert "did not converge" in err and "Traceback" not in err
    j = json.loads(out)
    up = j["up"]
    assert up["status"] == ["no convergence", "no convergence"]
    assert up["converged"] == [False, False]
    for key in ("amplitude_m", "mean_m", "zr_min_m", "zr_max_m", "period_multiple"):
        assert up[key] == [None, None], key
    assert all(m for m in up["message"])
    assert j["failed_points"] == 2 and j["jumps_hz"] == []
    ds = xr.open_dataset(out_nc)
    assert np.all(np.isnan(ds["amplitude"].values))
    assert np.all(np.isnan(ds["period_multiple"].values))
    meanings = ds["status"].attrs["flag_meanings"].split()
    flags = list(ds["status"].attrs["flag_values"])
    code_nc = int(ds["status"].values[0, 0])
    assert meanings[flags.index(code_nc)] == "no_convergence"
    assert ds.attrs["failed_points"] == 2


def test_failed_point_summary_text_names_no_resonance(capsys, no_chaos_verdict):
    code, out, err = _cli(["frf", "--freqs", "100,200", "--direction", "up", "--method",
                           "exact", *UNDAMPED, "--quiet"], capsys)
    assert code == 1
    assert "2 of 2 points did not converge" in out
    assert "primary resonance: none" in out


def test_summarise_of_a_not_periodic_state_is_nan():
    t = np.linspace(0, 0.01, 64, endpoint=False)
    x = np.column_stack([np.sin(300 * t), 0.1 * np.sin(300 * t), t, t])
    ss = SteadyState(frequency_hz=120.0, period_multiple=0, t=t, x=x, x0=x[-1],
                     status=Status.NOT_PERIODIC, message="no k <= 4")
    sm = summarise(ss)
    assert not sm.converged
    assert all(np.isnan(v) for v in (sm.amplitude, sm.mean, sm.zr_min, sm.zr_max))
    assert sm.period_multiple == 0 and sm.harmonics_z == []
    j = sm.to_json()
    assert j["period_multiple"] is None and j["status"] == "not periodic within the bound"


def test_study_case_with_failed_points_is_partial(capsys):
    code, out, err = _cli(["study", "preload", "--S", "10e3,20e3", "--freqs", "200",
                           *UNDAMPED, "--serial", "--no-cache", "--json", "--method", "exact"],
                          capsys)
    assert code == 1
    assert "partial" in err and "Traceback" not in err
    j = json.loads(out)
    assert j is not None


def test_converged_sweep_exits_zero(capsys):
    code, out, err = _cli(["frf", "--freqs", "100,110", "--method", "exact", "--json",
                           "--quiet"], capsys)
    assert code == 0, err
    j = json.loads(out)
    assert j["failed_points"] == 0
    assert all(isinstance(a, float) for a in j["up"]["amplitude_m"])


def test_progress_lines_when_stderr_is_not_a_terminal(tmp_path):
    cmd = [sys.executable, "-m", "clampband", "frf", "--freqs", "100:140:1", "--method",
           "exact", "--serial"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("steady states:")]
    assert len(lines) >= 5 and lines[-1].startswith("steady states: 82/82 (100 %)")
    q = subprocess.run(cmd + ["--quiet"], capture_output=True, text=True, timeout=600)
    assert q.returncode == 0 and "steady states:" not in q.stderr


# --- the API checks its arguments like the CLI ------------------------------------------
@pytest.mark.parametrize("call, needle", [
    (lambda p: steady_response(p, "120"), "frequency_hz = '120' is not a number"),
    (lambda p: steady_response(p, -5.0), "frequency_hz = -5 Hz is outside"),
    (lambda p: steady_response("baseline", 120.0), "params = 'baseline' is not a Joint"),
    (lambda p: steady_response(p, 120.0, x0=[0, 0]), "x0 = [0, 0]"),
    (lambda p: frequency_sweep(p, None), "freqs = None"),
    (lambda p: frequency_sweep(p, [100.0, float("nan")]), "freqs[1] = nan Hz"),
    (lambda p: frequency_sweep(p, [100.0], direction="sideways"), "direction = 'sideways'"),
    (lambda p: frequency_sweep(p, [100.0], settings=[1, 2]), "settings = [1, 2]"),
])
def test_public_functions_refuse_bad_arguments_in_one_line(call, needle):
    with pytest.raises(InputError) as exc:
        call(JointParameters())
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_a_scalar_frequency_is_one_frequency():
    r = frequency_sweep(JointParameters(), np.float32(120.0), method="exact", direction="up")
    assert r.frequency_hz.tolist() == [120.0] and r.up.converged.all()


# --- the solvers' result contract (property) ------------------------------------------
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(f=st.floats(20.0, 600.0), xi=st.sampled_from([0.0, 0.01, 0.05]),
       mu=st.sampled_from([0.0, 0.125]))
@example(f=122.0, xi=0.05, mu=0.125)  # converges
@example(f=122.0, xi=0.0, mu=0.0)  # no damping at all: fails
def test_converged_points_are_orbits_failed_ones_say_why(f, xi, mu):
    p = JointParameters(xi=xi, mu=mu)
    system = DynamicSystem.from_params(p)
    ss = get_solver("exact")(system, max_retries=0, retry_periods=1).solve(f)
    sm = summarise(ss)
    if ss.ok:
        # an orbit: the exact trajectory from x0 (no Newton, no sampling of the solver)
        # comes back to x0 after its k periods, and its amplitude is the one reported
        k = ss.period_multiple
        # on the solver's own sample grid: 64 samples a period would miss the peak by up
        # to 1 - cos(pi / 64) = 1.2e-3 (f = 122 Hz, xi = 0.01, mu = 0.125: 1.07e-3)
        t, x, _ = exact.simulate(system, f, ss.x0, k / f,
                                 samples_per_period=len(ss.t) // k)
        scale = np.abs(ss.x).max(axis=0)
        assert np.abs((x[-1] - ss.x0) / scale).max() < 1e-6 * max(1.0, ss.floquet_max_abs)
        assert sm.amplitude == pytest.approx(0.5 * np.ptp(x[:, 0]), rel=1e-3)
        assert ss.stable == (ss.floquet_max_abs < 1.0)
    else:
        # no numbers, and a reason
        assert ss.status in (Status.NO_CONVERGENCE, Status.DIVERGED, Status.NOT_PERIODIC,
                             Status.TOO_MANY_SWITCHES, Status.QUASI_PERIODIC,
                             Status.CHAOTIC, Status.TRANSIENT), ss.status
        assert ss.message.strip()
        assert np.isnan(sm.amplitude) and sm.harmonics_z == []


# --- jumps and bifurcations on any grid ------------------------------------------------
@pytest.fixture(scope="module")
def grids():
    out = {}
    for step in (5.8, 1.0, 0.1):
        f = np.arange(90.0, 320.0 + 1e-9, step)
        out[step] = frequency_sweep(JointParameters(), f, method="exact")
    return out


def _matched(a, b, tol):
    return all(any(abs(x - y) <= tol for y in b) for x in a)


def test_folds_and_doublings_do_not_depend_on_the_grid(grids):
    pds = {h: r.bifurcations["period_doublings_hz"] for h, r in grids.items()}
    folds = {h: r.bifurcations["folds_hz"] for h, r in grids.items()}
    ref_pd, ref_folds = pds[0.1], folds[0.1]
    assert len(ref_pd) == 2  # the two edges of the 1/2 subharmonic
    for h in grids:
        # located by shooting to 0.01 Hz: the same on every grid
        assert _matched(pds[h], ref_pd, 0.05) and _matched(ref_pd, pds[h], 0.05), (h, pds)
        assert _matched(folds[h], ref_folds, 0.05) and _matched(ref_folds, folds[h], 0.05), \
            (h, folds)


def test_jumps_agree_within_the_grid_step(grids):
    """At baseline the 1/2 subharmonic starts and ends continuously (supercritical
    doublings): steep enough to look like jumps on a coarse grid, but no grid may
    report a jump that a finer one does not; hysteresis likewise."""
    ref = grids[0.1]
    coarse = grids[5.8]
    f = coarse.frequency_hz
    assert detect_jumps(f, coarse.ascending("up", "amplitude"),
                        coarse.ascending("up", "period_multiple")), "coarse candidates"
    for h, r in grids.items():
        tol = max(h, 0.1) + 1e-9
        assert _matched(r.jumps_hz, ref.jumps_hz, tol) \
            and _matched(ref.jumps_hz, r.jumps_hz, tol), (h, r.jumps_hz, ref.jumps_hz)
        assert r.hysteresis_hz == ref.hysteresis_hz == [], (h, r.hysteresis_hz)
        assert not r.failed_points(), (h, r.failed_points())


class _StepSolver:
    """A stand-in solver whose amplitude is a known function of frequency."""

    def __init__(self, amplitude):
        self.amplitude = amplitude

    def solve(self, f, x0=None):
        a = self.amplitude(f)
        t = np.linspace(0.0, 1.0 / f, 16, endpoint=False)
        x = np.zeros((16, 4))
        x[:, 0] = a * np.sin(2 * np.pi * f * t)
        x[:, 0] -= 0.5 * (x[:, 0].max() + x[:, 0].min())
        return SteadyState(f, 1, t, x, np.zeros(4))


def test_confirm_jump_keeps_a_discontinuity_and_drops_a_steep_flank():
    step = _StepSolver(lambda f: 1.0 if f < 3.337 else 2.0)
    fj = confirm_jump(step, 1.0, np.zeros(4), 1.0, 6.0, 2.0, 2.0)
    assert fj == pytest.approx(3.337, abs=JUMP_RESOLUTION_HZ)
    steep = _StepSolver(lambda f: 1.5 + 0.5 * np.tanh((f - 3.337) / 0.3))
    assert confirm_jump(steep, 1.0, np.zeros(4), steep.amplitude(1.0), 6.0,
                        steep.amplitude(6.0), 2.0) is None
