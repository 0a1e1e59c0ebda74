"""Record the regression set that guards the one-model refactoring (issue: one model, one path).

Run before a change that must keep the results (``python tests/regression/record.py``);
``tests/test_regression_set.py`` recomputes every entry and compares. The set holds:

- ``assemblies``: the arrays the solvers compile (``MechanicalSystem.kernel_data()``) of
  the paper's model (1, 2 and 5 sectors), the sector model under a rocking payload (each
  input, each damping model), and the structures on the joint (rigid, two-mass and beam
  payloads, with and without an adapter, axisymmetric and in sectors);
- ``results``: steady-state amplitudes of the exact solver on a stepped sweep of the
  baseline, on the sector model under a lateral input and on a beam payload, of the
  time solver on the baseline, and the bifurcation points and branches of a shooting
  continuation.

These are the project's own earlier numbers: a guard against change, not evidence of
correctness (the independent checks are elsewhere in the suite).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
ASSEMBLIES = HERE / "assemblies.npz"
RESULTS = HERE / "results.json"


def assembly_cases():
    """``name -> MechanicalSystem`` (or a model that has one, with its line-load and
    opening rows) of every case of the set (built now)."""
    from clampband import JointParameters
    from clampband.model import paper_system
    from clampband.model.bending import bending_system
    from clampband.parameters import damping_code
    from clampband.structures.coupling import coupled_bending_system, coupled_system

    out = {}
    for dm in ("paper", "constant", "relative", "modal"):
        p = JointParameters(damping_model=damping_code(dm))
        for n in (1, 2, 5):
            out[f"paper/{dm}/N{n}"] = paper_system(p, sectors=n)
        for inp in ("axial", "lateral", "both"):
            for n in ((1, 6) if inp == "axial" else (6,)):
                out[f"bending/{dm}/{inp}/N{n}"] = bending_system(p, n, inp, 20.0)
    for dm in ("paper", "constant", "relative"):
        p = JointParameters(damping_model=damping_code(dm))
        out[f"coupled/{dm}/rigid"] = coupled_system(p).system
        out[f"coupled/{dm}/two_mass"] = coupled_system(p, "two-mass").system
        out[f"coupled/{dm}/beam+adapter"] = coupled_system(
            p, "spacecraft-beam", "adapter-beam").system
        for inp in ("axial", "lateral", "both"):
            out[f"coupled_bending/{dm}/{inp}/rigid"] = coupled_bending_system(
                p, None, None, 6, inp, 20.0)
            out[f"coupled_bending/{dm}/{inp}/planar+adapter"] = coupled_bending_system(
                p, "spacecraft-planar", "adapter-beam", 6, inp, 20.0)
        out[f"coupled_bending/{dm}/axial/N1"] = coupled_bending_system(
            p, "two-mass", None, 1, "axial")
        out[f"coupled_bending/{dm}/axial/N1+adapter"] = coupled_bending_system(
            p, "spacecraft-beam", "adapter-beam", 1, "axial")
    return out


def assembly_arrays() -> dict[str, np.ndarray]:
    """``case/key -> array`` of every case's kernel data."""
    out = {}
    for name, model in assembly_cases().items():
        ms = getattr(model, "system", model)
        for key, value in ms.kernel_data().items():
            out[f"{name}/{key}"] = np.asarray(value, float)
        out[f"{name}/dof_names"] = np.array(ms.dof_names)
        for key in ROWS:
            if hasattr(model, key):
                out[f"{name}/{key}"] = np.asarray(getattr(model, key), float)
    return out


#: the line-load and opening rows of the models that have them
ROWS = ("line_load_rows", "line_load_base", "opening_rows")


def results() -> dict:
    """The results of the set, JSON-ready."""
    from clampband import JointParameters
    from clampband.analysis.branches import frequency_response_branches
    from clampband.dynamics import DynamicSystem
    from clampband.model.bending import bending_system
    from clampband.solvers.base import get_solver
    from clampband.structures.coupling import coupled_system

    p = JointParameters()
    out = {}
    exact = get_solver("exact")(DynamicSystem.from_params(p))
    x0, rows = None, []
    for f in np.arange(60.0, 400.0 + 1e-9, 20.0):
        ss = exact.solve(float(f), x0)
        x0 = ss.x0 if ss.ok else x0
        rows.append([float(f), int(ss.period_multiple), 0.5 * float(np.ptp(ss.x[:, 0]))
                     if ss.ok else None])
    out["exact_sweep_baseline"] = rows
    bm = bending_system(p, 6, "lateral", 20.0)
    ex = get_solver("exact")(bm.system, excitation=2e-4)
    out["exact_sectors_lateral"] = [
        [f, int(ss.period_multiple), 0.5 * float(np.ptp(ss.x[:, 1]))] for f in (60.0, 100.0)
        for ss in [ex.solve(f)]]
    time = get_solver("time")(DynamicSystem.from_params(p))
    out["time_baseline"] = [[f, int(ss.period_multiple), 0.5 * float(np.ptp(ss.x[:, 0]))]
                            for f in (60.0, 122.0, 300.0) for ss in [time.solve(f)]]
    cm = coupled_system(p, "spacecraft-beam")
    ex = get_solver("exact")(cm.system, excitation=1e-3)
    out["exact_beam_payload"] = [
        [f, int(ss.period_multiple), 0.5 * float(np.ptp(ss.x[:, cm.interface]))]
        for f in (80.0, 150.0) for ss in [ex.solve(f)]]
    br = frequency_response_branches(p, 180.0, 320.0, method="shooting")
    out["shooting_folds_hz"] = [float(v) for v in br.folds_hz]
    out["shooting_period_doublings_hz"] = [float(v) for v in br.period_doublings_hz]
    out["shooting_branch_amplitudes_m"] = [b.amplitude[::10].tolist() for b in br.branches]
    return out


def main() -> None:
    np.savez_compressed(ASSEMBLIES, **assembly_arrays())
    RESULTS.write_text(json.dumps(results(), indent=1) + "\n")
    print(f"wrote {ASSEMBLIES.name} and {RESULTS.name}", file=sys.stderr)


if __name__ == "__main__":
    main()
