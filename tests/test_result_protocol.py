"""Every result object has the same two methods: ``to_xarray()`` and ``plot(ax=None, path=None)``.

One small instance of each result class the library returns (coarse grids, few
samples); each gives a Dataset whose numeric data variables carry units, and a
figure that ``plot(path=...)`` writes and that ``plot(ax=...)`` draws into.
"""

from __future__ import annotations

import inspect
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import xarray as xr  # noqa: E402

import clampband  # noqa: E402
from clampband import JointParameters, load_cycle  # noqa: E402
from clampband.analysis.bending import BendingResponse, RockingLevels  # noqa: E402
from clampband.analysis.branches import BranchSet  # noqa: E402
from clampband.analysis.coupled import CoupledResponse, CoupledSteadyState  # noqa: E402
from clampband.analysis.frf import FrequencyResponse  # noqa: E402
from clampband.analysis.response import JumpSimulation, SteadyResponse, jump_in_time  # noqa: E402
from clampband.api import TimeHistory  # noqa: E402
from clampband.attractors.basins import BasinMap, basin_map  # noqa: E402
from clampband.attractors.diagram import AttractorDiagram  # noqa: E402
from clampband.attractors.model import JointModel  # noqa: E402
from clampband.attractors.search import AttractorSet  # noqa: E402
from clampband.attractors.worst_case import WorstCase, worst_case_response  # noqa: E402
from clampband.capacity import CapacityEnvelope, LineLoadDistribution  # noqa: E402
from clampband.fe.deck import LoadProgram  # noqa: E402
from clampband.fe.geometry import FEGeometry  # noqa: E402
from clampband.fe.identified import IdentifiedContact  # noqa: E402
from clampband.fe.identify import FEResult  # noqa: E402
from clampband.sine.notching import Limits, NotchResult, notch  # noqa: E402
from clampband.sine.spec import SineSpec  # noqa: E402
from clampband.sine.stepped import SineResponse, stepped_sine  # noqa: E402
from clampband.static import StaticResult  # noqa: E402
from clampband.studies.calibration import CalibrationResult, Target  # noqa: E402
from clampband.studies.damping import DampingComparison, damping_comparison  # noqa: E402
from clampband.studies.runner import Study, StudyResult, run_study  # noqa: E402
from clampband.studies.uq import Distribution, uq_study  # noqa: E402

#: every result class a user gets back from the library
RESULT_CLASSES = [StaticResult, SteadyResponse, JumpSimulation, TimeHistory, FrequencyResponse,
                  BranchSet, AttractorSet, AttractorDiagram, BasinMap, WorstCase, SineResponse,
                  NotchResult, CalibrationResult, StudyResult, FEResult, IdentifiedContact,
                  DampingComparison, CapacityEnvelope, LineLoadDistribution, BendingResponse,
                  RockingLevels, CoupledResponse, CoupledSteadyState]

P = JointParameters()


def _spec():
    return SineSpec.from_bands([(40, 80, 0.5, "mm"), (80, 300, 2.0, "g")])


def _fe_result() -> FEResult:
    """A synthetic FE run (no CalculiX): preload, then one load cycle of 4 steps."""
    phases = ["preload"] * 2
    steps, cycles, T = [1, 1], [0, 0], [0.0, 0.0]
    for k, (ph, a, b) in enumerate([("tension-loading", 0, 20e3),
                                    ("tension-unloading", 20e3, 0),
                                    ("compression-loading", 0, -20e3),
                                    ("compression-unloading", -20e3, 0)]):
        for s in np.linspace(0, 1, 5)[1:]:
            phases.append(ph)
            steps.append(k + 2)
            cycles.append(1)
            T.append(a + (b - a) * s)
    T = np.array(T)
    n = T.size
    z_r = np.where(T > 0, T * 2e-9, T * 5e-10) + 1e-6 * np.arange(n) / n
    ones = np.ones(n)
    return FEResult(
        params=P, geometry=FEGeometry(), program=LoadProgram(T_max=20e3, C_max=20e3, cycles=1),
        mesh_size=1e-3, n_elements=100, n_nodes=300, ccx_version="synthetic", delta_T=-100.0,
        step=np.array(steps), increment=np.arange(n), phase=phases, cycle=np.array(cycles),
        T=T, z_r=z_r, F_v=T + 1e3, F_h=0.5 * T, F_c=1e3 * ones, F_block=0 * ones,
        f_n=T / 3.0, f_f=T / 30.0, R_f=P.Rf0 * ones, r_c=1e-3 * ones, S_belt=P.S * ones,
        S_belt_contact=P.S * ones)


def _calibration() -> CalibrationResult:
    """A calibration result as :func:`~clampband.studies.calibration.calibrate` returns it."""
    targets = [Target("linear", "linear_resonance_hz", 242.0),
               Target("primary", "resonance_hz", 130.0), Target("jump", "jump", 412.0)]
    unknowns = ["R2", "t0"]
    return CalibrationResult(
        unknowns=unknowns, bounds={"R2": (0.1, 0.2), "t0": (0.01, 0.04)},
        start={"R2": 0.15, "t0": 0.02}, fitted={"R2": 0.16, "t0": 0.021}, params=P,
        targets=targets, achieved={"linear": 243.0, "primary": 135.0, "jump": math.nan},
        residuals={"linear": 0.2, "primary": 1.9, "jump": 10.0},
        met={"linear": True, "primary": False, "jump": False},
        correlations=np.array([[1.0, 0.3], [0.3, 1.0]]), singular_values=np.array([2.0, 0.5]),
        evaluations=12, method="exact", settings={"step": 5.0})


def _builders():
    spec = _spec()
    grid = np.array([60.0, 120.0, 240.0])
    model = JointModel(P)
    return {
        "StaticResult": lambda: load_cycle(P, 9e3, points_per_phase=10),
        "SteadyResponse": lambda: clampband.steady_state(P, 120.0),
        "JumpSimulation": lambda: jump_in_time(P, 120.0, 130.0, hold_s=0.02, settle=False),
        "TimeHistory": lambda: clampband.simulate(P, 120.0, 0.02),
        "FrequencyResponse": lambda: clampband.sweep(P, [100.0, 110.0, 120.0], direction="up"),
        "BranchSet": lambda: clampband.branches(P, 150.0, 170.0, method="hbm", harmonics=3,
                                                follow_subharmonics=False),
        "AttractorSet": lambda: clampband.find_attractors(P, 120.0, samples=4, kmax=2),
        "AttractorDiagram": lambda: clampband.attractor_map(P, [110.0, 120.0], samples=4,
                                                            kmax=2, continue_branches=False),
        "BasinMap": lambda: basin_map(model, 120.0, grid=(3, 3), samples=4, kmax=2),
        "WorstCase": lambda: worst_case_response(P, [110.0, 120.0], samples=4, kmax=2),
        "SineResponse": lambda: stepped_sine(P, spec, grid, "up"),
        "NotchResult": lambda: notch(P, spec, Limits(payload_g=3.0), grid, "up"),
        "CalibrationResult": _calibration,
        "StudyResult": lambda: run_study(Study.grid_study(
            {"S": [20e3, 30e3]}, "static", {"load_max": 9e3, "points_per_phase": 10}),
            backend="serial", cache=False),
        "StudyResult (uq)": lambda: run_study(uq_study(
            [Distribution("S", "uniform", 20e3, 30e3)], 2, sobol=False,
            settings={"f_min": 110.0, "f_max": 150.0, "step": 20.0, "refine_step": 5.0}),
            backend="serial", cache=False),
        "FEResult": _fe_result,
        "IdentifiedContact": lambda: _fe_result().identified(),
        "DampingComparison": lambda: damping_comparison(P, [110.0, 120.0, 130.0]),
        "CapacityEnvelope": lambda: clampband.capacity_envelope(P, 8, [-1e5, 0.0, 1e5]),
        "LineLoadDistribution": lambda: clampband.line_load_distribution(P, 0.0, 5e4, 8),
        "BendingResponse": lambda: clampband.bending_sweep(P, [40.0, 44.0], 3, "both",
                                                           accel_g=0.2),
        "RockingLevels": lambda: clampband.rocking_vs_level(P, [0.1, 0.3], [44.0, 48.0], 3),
        "CoupledResponse": lambda: clampband.coupled_sweep(P, [60.0, 80.0], payload="two-mass",
                                                           amplitude_m=1e-5),
        "CoupledSteadyState": lambda: clampband.api.coupled_steady_state(P, 60.0, "two-mass"),
    }


BUILDERS = _builders()


def test_every_result_class_is_covered():
    built = {name.split(" ")[0] for name in BUILDERS}
    assert built == {cls.__name__ for cls in RESULT_CLASSES}


@pytest.mark.parametrize("cls", RESULT_CLASSES, ids=lambda c: c.__name__)
def test_plot_signature_starts_with_ax_and_path(cls):
    params = list(inspect.signature(cls.plot).parameters.values())
    assert [p.name for p in params[:3]] == ["self", "ax", "path"]
    assert params[1].default is None and params[2].default is None
    # extra options only after ax and path, and only by keyword default
    assert all(p.default is not inspect.Parameter.empty for p in params[3:])
    assert list(inspect.signature(cls.to_xarray).parameters) == ["self"]


@pytest.mark.parametrize("name", list(BUILDERS))
def test_to_xarray_and_plot(name, tmp_path):
    res = BUILDERS[name]()
    assert type(res).__name__ == name.split(" ")[0]
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset) and ds.data_vars
    for var, da in ds.data_vars.items():
        if da.dtype.kind in "iuf" and "flag_values" not in da.attrs:
            assert "units" in da.attrs, f"{name}: variable {var} has no units"
    path = tmp_path / "r.png"
    fig = res.plot(path=path)
    assert isinstance(fig, matplotlib.figure.Figure)
    assert path.stat().st_size > 1000
    plt.close(fig)
    # into a given axes: the figure of that axes comes back
    own, ax = plt.subplots()
    assert res.plot(ax=ax) is own
    assert ax.has_data()
    plt.close("all")
