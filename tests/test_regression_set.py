"""The regression set of the one-model refactoring: what was recorded, recomputed.

``tests/regression/record.py`` wrote it before the assemblies became one function (see
its docstring for what it holds). The assembled arrays must be the same to 1e-12 of
each array's largest entry, the amplitudes to 1e-9 relative and the bifurcation points
to 1e-8 Hz. The damping matrices (and the base-velocity columns, ``C`` applied to the
base's rigid motion) are held to 1e-6 of the damping's largest entry: modal damping
comes from eigenvectors (``scipy.linalg.eigh``, of the structures and of the modal
model), which another LAPACK build or BLAS kernel gives otherwise (measured: up to 2e-8
of the largest entry, a planar payload on an adapter, with OpenBLAS's Haswell kernels
and the lowest allowed NumPy and SciPy, ``.ci/lowest``; every other array to 1e-16).
On the machine that recorded them all agree to rounding.

A guard, not evidence: these numbers are the project's own. The suite's independent
checks (closed forms, scipy's integrators, the other solvers) say whether they are right.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from regression import record

RECORDED = np.load(record.ASSEMBLIES)
#: the damping's tolerance (of its largest entry): modal damping is built from eigenvectors
EIGEN_BASED_TOL = 1e-6
CASES = sorted({k.rsplit("/", 1)[0] for k in RECORDED.files})


@pytest.fixture(scope="module")
def now():
    return record.assembly_arrays()


def test_the_set_covers_every_assembly(now):
    assert len(CASES) >= 58
    kinds = {c.split("/")[0] for c in CASES}
    assert kinds == {"paper", "bending", "coupled", "coupled_bending"}
    assert set(now) == set(RECORDED.files)


@pytest.mark.parametrize("case", CASES)
def test_assembly_unchanged(case, now):
    keys = ("M", "C", "K", "b", "bv", "ba", "f0", "jd", "jp", "dof_names") + tuple(
        k for k in record.ROWS if f"{case}/{k}" in RECORDED.files)
    if case.startswith(("bending", "coupled_bending")):
        assert len(keys) == 13, case  # the models' rows are in the set
    for key in keys:
        old, new = RECORDED[f"{case}/{key}"], now[f"{case}/{key}"]
        assert old.shape == new.shape, (case, key)
        if key == "dof_names":
            assert old.tolist() == new.tolist(), case
            continue
        scale = max(float(np.abs(old).max(initial=0.0)), 1e-300)
        if key == "bv":  # C applied to the base's rigid motion: C's error, C's scale
            scale = max(scale, float(np.abs(RECORDED[f"{case}/C"]).max()))
        tol = EIGEN_BASED_TOL if key in ("C", "bv") else 1e-12
        np.testing.assert_allclose(new, old, rtol=0, atol=tol * scale,
                                   err_msg=f"{case}/{key}")


@pytest.fixture(scope="module")
def results():
    return json.loads(record.RESULTS.read_text()), record.results()


def _close(a, b, rel=1e-9):
    if a is None or b is None:
        return a is b
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, int):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


@pytest.mark.parametrize("key", ["exact_sweep_baseline", "exact_sectors_lateral",
                                 "time_baseline", "exact_beam_payload",
                                 "shooting_branch_amplitudes_m"])
def test_results_unchanged(results, key):
    old, new = results
    assert _close(old[key], new[key]), (key, old[key], new[key])


def test_bifurcation_points_unchanged(results):
    old, new = results
    for key in ("shooting_folds_hz", "shooting_period_doublings_hz"):
        assert len(new[key]) == len(old[key]) > 0 or key == "shooting_folds_hz", key
        np.testing.assert_allclose(new[key], old[key], rtol=0, atol=1e-8, err_msg=key)
