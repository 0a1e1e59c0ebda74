"""Using the attractor analysis: sweeps and jumps started on a
chosen response, the worst-case feature of studies, sine margins from the worst case.

All on the paper-calibrated preset, whose 1/3 subharmonic (k = 3) coexists with the
period-1 response on an isolated branch between folds at about 368.55 and 461.17 Hz.
"""

import json

import numpy as np
import pytest

from clampband import JointParameters, presets
from clampband.cli import main
from clampband.errors import InputError

P = ["--preset", "paper-calibrated"]
FOLD_HZ = 461.17  # upper fold of the k = 3 isola (continuation, the lead's measurement)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def params():
    return presets.get("paper-calibrated")


# --- frf started on an attractor -------------------------------------------------------
def test_frf_started_on_k3_leaves_the_branch_at_the_fold(capsys, tmp_path):
    png = tmp_path / "started.png"
    code, out, err = run(capsys, "frf", *P, "--freqs", "455:465:0.5", "--method", "exact",
                         "--start-k", "3", "--start-freq", "456", "--samples", "16",
                         "--json", "--quiet", "--plot", str(png))
    assert code == 0, err
    assert png.stat().st_size > 10_000  # the two halves, the start, the linear reference
    j = json.loads(out)
    assert j["start"]["period_multiple"] == 3 and j["start"]["frequency_hz"] == 456
    up, down = j["up"], j["down"]
    # the two halves: up over the points >= 456, down over those <= 456, nothing else
    assert up["frequency_hz"][0] == 456 and up["frequency_hz"][-1] == 465
    assert down["frequency_hz"] == [455.0, 455.5, 456.0]
    assert j["failed_points"] == 0 and j["points"] == len(up["frequency_hz"]) + 3
    k_up = np.array(up["up"]["period_multiple"])
    f_up = np.array(up["frequency_hz"])
    # on the k = 3 branch up to the fold, off it just above (within the 0.5 Hz step)
    assert np.all(k_up[f_up < FOLD_HZ] == 3) and np.all(k_up[f_up > FOLD_HZ] == 1)
    lo, hi = j["leaves_branch_hz"]["up"]
    assert lo < FOLD_HZ < hi and hi - lo == pytest.approx(0.5)
    assert len(up["jumps_hz"]) == 1 and abs(up["jumps_hz"][0] - FOLD_HZ) < 0.05
    assert j["leaves_branch_hz"]["down"] is None
    assert down["down"]["period_multiple"] == [3, 3, 3]


def test_frequency_sweep_start_state(params):
    from clampband.analysis.frf import frequency_sweep
    from clampband.attractors import JointModel, find_attractors

    res = find_attractors(JointModel(params), 456.0, 16, 6, 0)
    g = [456.0, 456.5]
    st = {"kmax": 6, "settle_periods": 10}
    rest = frequency_sweep(params, g, "up", "exact", st, parallel=False)
    k_rest = int(rest.up.array("period_multiple")[0])
    # the coexisting response that the sweep from rest does not reach
    a = next(a for a in res.attractors if a.period_multiple != k_rest)
    on = frequency_sweep(params, g, "up", "exact", st, parallel=False,
                         start_state=a.points[0])
    assert list(on.up.array("period_multiple")) == [a.period_multiple] * 2
    assert on.up.points[0].amplitude == pytest.approx(a.amplitude, rel=1e-6)
    with pytest.raises(Exception, match="start_state"):
        frequency_sweep(params, g, "up", "exact", start_state=[0.0, 1.0])


# --- jump started on an attractor (Fig. 14) --------------------------------------------
def test_jump_started_on_k3_drops_and_stays_on_the_lower_branch(capsys):
    sched = ["--f1", "461", "--f2", "461.3", "--hold", "0.5", "--samples", "16"]
    code, out, err = run(capsys, "jump", *P, *sched, "--start-k", "3", "--start-freq", "461",
                         "--json", "--quiet")
    assert code == 0, err
    j = json.loads(out)
    a0 = j["start"]["amplitude_m"]
    seg = j["segment_end_amplitude_m"]
    assert j["start"]["period_multiple"] == 3
    assert seg[0] == pytest.approx(a0, rel=0.02)  # still on the k = 3 branch at 461 Hz
    assert seg[1] < 0.2 * a0 and seg[2] < 0.2 * a0  # dropped at 461.3 Hz, no return
    assert j["hysteresis"] is True
    # started on the lower (period-1) attractor instead, nothing drops
    code, out, err = run(capsys, "jump", *P, *sched, "--start-attractor", "1",
                         "--start-freq", "461", "--json", "--quiet")
    assert code == 0, err
    j1 = json.loads(out)
    assert j1["start"]["period_multiple"] == 1
    assert j1["segment_end_amplitude_m"][0] < 0.2 * a0


FRF = ["frf", "--freqs", "455:465:0.5", "--method", "exact"]
JUMP = ["jump", "--f1", "461", "--f2", "461.3"]


@pytest.mark.parametrize("argv, says", [
    (FRF + ["--start-k", "3"], "--start-k needs --start-freq"),
    (FRF + ["--start-attractor", "0"], "--start-attractor needs --start-freq"),
    (FRF + ["--start-freq", "456"], "--start-freq needs --start-k"),
    (FRF + ["--start-k", "3", "--start-freq", "470"], "470: outside the grid"),
    (FRF + ["--start-k", "3", "--start-freq", "456.2"], "456.2: not a point of the grid"),
    (FRF + ["--start-k", "5", "--start-freq", "456", "--samples", "8"],
     "no stable period-5 attractor at 456 Hz"),
    (FRF + ["--start-attractor", "9", "--start-freq", "456", "--samples", "8"],
     "--start-attractor 9: 2 attractor(s) at 456 Hz"),
    (FRF + ["--start-k", "3", "--start-attractor", "0", "--start-freq", "456"], "not both"),
    (FRF + ["--start-k", "3", "--start-freq", "456", "--samples", "0"], "--samples 0"),
    (JUMP + ["--start-k", "3"], "--start-k needs --start-freq"),
    (JUMP + ["--start-k", "3", "--start-freq", "450"], "the schedule starts at --f1 461"),
    (JUMP + ["--start-attractor", "4", "--start-freq", "461", "--samples", "8"],
     "--start-attractor 4: 2 attractor(s) at 461 Hz"),
])
def test_start_errors_one_line_exit_2(capsys, argv, says):
    code, out, err = run(capsys, argv[0], *P, *argv[1:], "--quiet")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert says in err and out == ""


# --- the worst case ----------------------------------------------------------------------
def test_worst_case_response_exceeds_from_rest_at_412(params):
    from clampband.attractors.worst_case import worst_case_response

    w = worst_case_response(params, [405.0, 412.0, 420.0, 480.0], samples=16)
    assert np.all(w.largest_amplitude_m >= w.from_rest_amplitude_m)
    i = int(np.nonzero(w.frequency_hz == 412.0)[0][0])
    assert w.largest_period_multiple[i] == 3 and w.n_attractors[i] >= 2
    assert w.largest_amplitude_m[i] > 10 * w.from_rest_amplitude_m[i]  # 2.03 vs 0.11 mm
    assert w.largest_amplitude_m[i] == pytest.approx(2.03e-3, rel=0.01)
    j = w.to_json()
    assert j["units"]["largest_amplitude_m"] == "m" and j["worst"]["period_multiple"] == 3
    assert j["worst"]["frequency_hz"] == 405.0


def test_study_worst_case_feature(params):
    from clampband.studies.features import (
        feature_schema,
        normalise_settings,
        sweep_features,
    )

    # off by default: the normalised settings (the cache key) and the schema are unchanged
    off = normalise_settings("sweep", {})
    assert off == normalise_settings("sweep", {"worst_case": False})
    assert not any(k.startswith("worst_case") for k in off)
    assert "worst_case_amplitude_m" not in feature_schema("sweep", off)
    with pytest.raises(Exception, match="worst_case_samples"):
        normalise_settings("sweep", {"worst_case_samples": 8})
    s = {"f_min": 405.0, "f_max": 420.0, "step": 5.0, "worst_case": True,
         "worst_case_samples": 16}
    on = normalise_settings("sweep", s)
    assert feature_schema("sweep", on)["worst_case_amplitude_m"]["units"] == "m"
    out = sweep_features(params, "exact", s)
    assert out["worst_case_k"] == 3.0 and out["worst_case_hz"] == 405.0
    # the worst case is far above the largest response the stepped sweep reaches
    assert out["worst_case_amplitude_m"] > 10 * out["resonance_amplitude_m"]


def test_sine_worst_case_margins(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('name = "band"\n[[band]]\nf_lo_hz = 400\nf_hi_hz = 470\nlevel = 1.0\n'
                    'unit = "mm"\n')
    base = ["sine", *P, "--spec", str(spec), "--stepped", "--points-per-octave", "16",
            "--json", "--quiet"]
    code, out, err = run(capsys, *base)
    assert code == 0, err
    plain = json.loads(out)
    assert plain["margins_from"].startswith("stepped")
    code, out, err = run(capsys, *base, "--worst-case", "--worst-case-samples", "16")
    assert code == 0, err
    j = json.loads(out)
    assert j["margins_from"].startswith("worst case")
    w = j["worst_case"]
    for key in ("slip_margin_N", "gap_margin_N"):
        wc = np.array(w[key])
        step = np.minimum(j[key], j["stepped_down"][key])
        assert np.all(wc <= step + 1e-9 * np.abs(step))  # same orbit: round-off only
        assert np.any(wc < step - 0.1 * np.abs(step))  # the k = 3 response below 461 Hz
        assert j[f"min_{key}"] == pytest.approx(float(wc.min()))
        assert j[f"min_{key}"] < plain[f"min_{key}"]
    assert 3 in w["period_multiple"]


def test_a_frequency_after_one_without_attractors_is_searched_from_no_seeds():
    """The diagram seeds each frequency with the previous one's attractors: where there
    were none, the seeds are an empty array (it gave the solver an empty start state)."""
    from clampband.attractors import JointModel
    from clampband.attractors.search import find_attractors

    model = JointModel(JointParameters())
    none = find_attractors(model, 150.0, samples=4, kmax=2)
    empty = find_attractors(model, 150.0, samples=4, kmax=2, seed_states=np.array([]))
    assert len(empty.attractors) == len(none.attractors) >= 1
    with pytest.raises(InputError, match=r"seed_states: expected finite states of shape"):
        find_attractors(model, 150.0, samples=4, kmax=2, seed_states=np.zeros((1, 3)))
