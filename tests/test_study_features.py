"""Features agree with direct analyses at higher resolution."""

from __future__ import annotations

import numpy as np

from clampband import JointParameters
from clampband.analysis.frf import frequency_sweep
from clampband.static import zero_load_state
from clampband.studies.features import evaluate
from clampband.studies.runner import resolve_method


def test_refined_resonance_matches_a_fine_sweep():
    p = JointParameters()
    method = resolve_method("auto")
    feats = evaluate(p, "sweep", method, {"f_min": 60.0, "f_max": 200.0, "step": 5.0,
                                          "refine_step": 0.5})
    fine = frequency_sweep(p, np.arange(100.0, 140.0, 0.1), "up", method, parallel=False,
                           keep_states=False)
    f_res, a_res = fine.primary_resonance("up")
    assert abs(feats["resonance_hz"] - f_res) < 0.2
    assert abs(feats["resonance_amplitude_m"] - a_res) < 0.005 * a_res
    assert feats["resonance_amplitude_m"] >= a_res * 0.999  # vertex is at or above the samples


def test_static_features_follow_eq23():
    p = JointParameters(S=20e3)
    feats = evaluate(p, "static", "time", {"load_max": 50e3})
    assert feats["gap_zero_load_m"] == zero_load_state(p)
    assert feats["slip_margin_N"] == feats["slip_capacity_N"] - 50e3
    assert feats["compliance_open_m_per_N"] > feats["compliance_closed_m_per_N"] > 0


def test_joint_load_is_the_shell_force_of_eq22():
    # T(t) = 2 pi Rbar p with p = -(m z'' + c z') by the payload row of Eq. (22): the
    # payload's inertia and damping force (M / m = 2 pi Rbar)
    from clampband.coefficients import derive
    from clampband.dynamics import DynamicSystem
    from clampband.solvers.base import get_solver

    p = JointParameters()
    c = derive(p)
    method = resolve_method("auto")
    for f in (10.0, 90.0):
        feats = evaluate(p, "steady", method, {"freqs": [f]})
        ss = get_solver(method)(DynamicSystem.from_params(p)).solve(f)
        v = ss.x[:, 2]
        dt = ss.t[1] - ss.t[0]
        acc = (np.roll(v, -1) - np.roll(v, 1)) / (2 * dt)
        T = -p.M / c.m * (c.m * acc + c.c * v)
        assert abs(feats["tension_max_N"][0] - T.max()) < 0.01 * T.max()
        assert feats["slip_margin_N"][0] == feats["slip_capacity_N"] - feats["tension_max_N"][0]


def test_branch_analysis_agrees_with_the_sweep():
    p = JointParameters(alpha=12.0)
    method = resolve_method("auto")
    br = evaluate(p, "branch", method, {"f_min": 80.0, "f_max": 180.0})
    sw = evaluate(p, "sweep", method, {"f_min": 80.0, "f_max": 180.0, "step": 5.0})
    assert abs(br["resonance_hz"] - sw["resonance_hz"]) < 0.01 * sw["resonance_hz"]
    assert abs(br["resonance_amplitude_m"] - sw["resonance_amplitude_m"]) < \
        0.02 * sw["resonance_amplitude_m"]


def test_preload_trends_needs_two_steady_states():
    """The Fig. 16 spread is NaN (no warning) where fewer than two preloads settle."""
    import warnings

    import numpy as np
    import xarray as xr

    from clampband.studies.paper_studies import preload_trends

    amp = np.array([[1e-3, np.nan, np.nan], [1e-3, 2e-3, np.nan]])  # (frequency, S)
    ds = xr.Dataset({"amplitude_m": (("frequency", "S"), amp)},
                    coords={"frequency": [60.0, 120.0], "S": [1e4, 2e4, 3e4]})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        t = preload_trends(ds)
    assert np.isnan(t["relative_spread"][0])
    assert t["relative_spread"][1] == 1e-3 / 1.5e-3
    assert t["max_relative_spread"] == t["relative_spread"][1]
