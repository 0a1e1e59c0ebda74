"""The CLI and the report compute through the front door.

Every import of ``clampband/cli/*.py`` and ``clampband/report/sections.py`` is read
with :mod:`ast` (the lazy ones inside functions too, by the parser of
``tests/test_import_graph.py``); none may reach the computing layers directly.
They import :mod:`clampband.api` (the front door) and, for parsing and writing,
``io``, ``validation``, ``errors``, ``parameters``, ``presets``; plotting goes through
the result objects' ``plot()``.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from test_import_graph import SRC, _tree, imports, top

import clampband
from clampband import api
from clampband.errors import InputError

#: the computing layers that the CLI and the report reach only through clampband.api
COMPUTING = {"analysis", "solvers", "attractors", "sine", "studies", "dynamics",
             "separation"}

#: (importing module, imported top-level part) -> why it is still allowed; each must still
#: exist (test below), so that one that is gone leaves the list
EXCEPTIONS = {
    ("clampband.cli.options", "solvers"):
        "announce_kernels asks solvers.kernels (which imports nothing heavy) which kernels "
        "a command will compile, before the command imports them",
}


def layer_violations(src) -> dict[tuple[str, str], list[str]]:
    """``(module, part) -> ["module:line imports name", ...]`` for every import of a computing
    layer by a CLI module or by ``report.sections``."""
    pkg = src.name
    out: dict[tuple[str, str], list[str]] = {}
    for a, b, n in imports(src):
        checked = a.startswith(f"{pkg}.cli.") or a == f"{pkg}.cli" \
            or a == f"{pkg}.report.sections"
        if checked and top(b) in COMPUTING:
            out.setdefault((a, top(b)), []).append(f"{a}:{n} imports {b}")
    return out


def test_cli_and_report_sections_import_no_computing_layer():
    found = layer_violations(SRC)
    bad = [line for key, lines in sorted(found.items()) if key not in EXCEPTIONS
           for line in lines]
    assert not bad, "import a computing layer instead of clampband.api:\n" + "\n".join(bad)


def test_each_exception_is_still_needed():
    gone = sorted(set(EXCEPTIONS) - set(layer_violations(SRC)))
    assert not gone, f"no longer imported, remove from EXCEPTIONS: {gone}"


def test_the_check_fails_on_a_tree_that_breaks_it(tmp_path):
    src = _tree(tmp_path, {
        "api.py": "",
        "cli/__init__.py": "",
        "cli/frf_cmd.py": "from .. import api\n\ndef run():\n"
                          "    from ..analysis.frf import frequency_sweep\n",
        "report/__init__.py": "",
        "report/sections.py": "from .. import api\nimport clampband.solvers.base\n",
        "report/paper.py": "from ..analysis import frf\n",  # not checked: not a section
        "analysis/__init__.py": "",
        "analysis/frf.py": "",
        "solvers/__init__.py": "",
        "solvers/base.py": "",
    })
    found = layer_violations(src)
    assert found == {("clampband.cli.frf_cmd", "analysis"):
                     ["clampband.cli.frf_cmd:4 imports clampband.analysis.frf"],
                     ("clampband.report.sections", "solvers"):
                     ["clampband.report.sections:2 imports clampband.solvers.base"]}


# --- the front-door functions added for the CLI and the report ------------------------

ADDED = ("solver", "parse_frequencies", "linear_reference", "jump", "check_harmonics",
         "check_attractor_search", "parse_basin_grid", "joint_model", "basin_map",
         "local_peak", "subharmonic_ranges", "stable_ends", "harmonic_balance",
         "wedge_study", "preload_study", "wedge_trends", "preload_trends", "sine_spec",
         "sine_limits", "sine_grid", "sine_sweep_duration", "stepped_sine", "worst_case_sine",
         "notch", "swept_sine")


#: what the command line parses and checks: in clampband.api, not the package namespace
PARSING = {"solver", "parse_frequencies", "check_harmonics", "check_attractor_search",
           "parse_basin_grid", "joint_model", "sine_grid", "sine_sweep_duration",
           "sine_limits", "sine_spec", "local_peak", "subharmonic_ranges", "stable_ends",
           "wedge_trends", "preload_trends", "linear_reference"}


@pytest.mark.parametrize("name", ADDED + ("damping_comparison",))
def test_added_functions_are_exported_and_documented(name):
    fn = getattr(api, name)
    if name in PARSING:
        assert name not in clampband.__all__
    else:
        assert getattr(clampband, name) is fn and name in clampband.__all__
    doc = inspect.getdoc(fn) or ""
    assert len(doc.splitlines()) >= 3, f"{name}: no docstring"


@pytest.mark.parametrize("call, needle", [
    (lambda: api.solver("rk4"), "rk4"),
    (lambda: api.parse_frequencies("600:20:1"), "reversed"),
    (lambda: api.linear_reference("baseline", [-1.0]), "freqs"),
    (lambda: api.linear_reference("baseline", [100.0], shell_factor=0.0), "shell_factor"),
    (lambda: api.jump("baseline", 100.0, 0.0), "f2"),
    (lambda: api.jump(42, 100.0, 200.0), "params"),
    (lambda: api.check_harmonics(0), "harmonics"),
    (lambda: api.check_harmonics(2.5), "harmonics"),
    (lambda: api.check_attractor_search(0, 6), "samples"),
    (lambda: api.check_attractor_search(8, 65), "kmax"),
    (lambda: api.parse_basin_grid("60by60"), "NxM"),
    (lambda: api.parse_basin_grid("1x60"), "columns"),
    (lambda: api.basin_map("baseline", 300.0, grid="1x5"), "columns"),
    (lambda: api.harmonic_balance("baseline", 300.0, np.zeros((2, 4)), 10), "samples"),
    (lambda: api.harmonic_balance("baseline", 300.0, np.zeros((64, 4)), 0), "harmonics"),
    (lambda: api.wedge_study("baseline", [12.0], analysis="steady"), "analysis"),
    (lambda: api.preload_study("baseline", [20e3], freqs=[-5.0]), "freqs"),
    (lambda: api.sine_grid(api.sine_spec("paper"), 2), "points_per_octave"),
    (lambda: api.sine_sweep_duration(api.sine_spec("paper"), 0.0), "rate_oct_per_min"),
    (lambda: api.stepped_sine(42, api.sine_spec("paper")), "params"),
])
def test_added_functions_refuse_bad_input(call, needle):
    with pytest.raises(InputError, match=needle):
        call()


def test_linear_reference_is_eq24():
    from clampband.dynamics import linear_reference_amplitude

    p = clampband.presets.get("baseline")
    f = np.array([50.0, 171.7, 400.0])
    np.testing.assert_array_equal(api.linear_reference(p, f),
                                  linear_reference_amplitude(p, f, 0.5))
    np.testing.assert_array_equal(api.linear_reference("baseline", f, 1.0),
                                  linear_reference_amplitude(p, f, 1.0))


def test_sweep_in_this_process_is_the_same_sweep():
    grid = np.arange(100.0, 131.0, 10.0)
    a = api.sweep("baseline", grid, "both", "exact", parallel=False)
    b = api.sweep("baseline", grid, "both", "exact")
    np.testing.assert_array_equal(a.ascending("up", "amplitude"),
                                  b.ascending("up", "amplitude"))
    np.testing.assert_array_equal(a.ascending("down", "amplitude"),
                                  b.ascending("down", "amplitude"))
    with pytest.raises(InputError, match="parallel"):
        api.sweep("baseline", grid, parallel="no")


# --- the studies' front door (the `study` and `calibrate` commands go through it) -------
def test_studies_front_door_defines_and_runs():
    st = api.define_study("grid", "baseline", "exact", grid={"S": [20e3, 30e3]},
                          analysis="static", settings={"load_max": 9e3, "points_per_phase": 10})
    assert len(st) == 2 and st.analysis == "static"
    res, problems = api.run_defined_study(st, backend=api.study_backend(serial=True),
                                          cache=False)
    assert problems == "" and res.complete and res.n_cases == 2
    w = api.define_study("wedge", "baseline", "exact", alphas=[14.0, 16.0],
                         settings={"f_min": 100.0, "f_max": 140.0, "step": 10.0})
    assert len(w) == 2 and w.name == "wedge"
    assert api.calibration_unknowns() == ("R2", "R3", "t0", "l_s")
    assert [t.name for t in api.calibration_targets(["jump=412"])] == ["jump_412"]
    assert len(api.calibration_targets()) == 6  # the paper's numbers


@pytest.mark.parametrize("call, needle", [
    (lambda: api.define_study("bogus", "baseline"), "kind = 'bogus'"),
    (lambda: api.study_json("grid", None), "kind = 'grid'"),
    (lambda: api.parse_study_values("alpha", "20:10:1"), "alpha"),
    (lambda: api.parse_study_grid("alpha"), "alpha"),
    (lambda: api.study_backend(serial="yes"), "serial"),
])
def test_studies_front_door_refuses_bad_input(call, needle):
    with pytest.raises(InputError, match=needle) as exc:
        call()
    assert "\n" not in str(exc.value)
