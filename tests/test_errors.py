"""One error hierarchy: ClampbandError > InputError (exit 2) / SolverError (exit 1, a status).

The CLI maps the classes, not ``ValueError``: a numerical ``ValueError`` of a library
(numpy's ``LinAlgError``) is an internal failure, exit 1, not "bad input".
"""

import ast
import importlib
import inspect
import pickle
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import clampband
from clampband.cli import main, params_cmd
from clampband.errors import ClampbandError, InputError, SolverError
from clampband.parameters import ParameterError
from clampband.solvers.base import Status, SteadyState

SRC = Path(clampband.__file__).parent


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _raising(exc):
    def fail(*args, **kwargs):
        raise exc
    return fail


@pytest.mark.parametrize("exc,code,needle", [
    (np.linalg.LinAlgError("Singular matrix"), 1, "error: internal: LinAlgError: Singular matrix"),
    (ValueError("math domain error\nsecond line"), 1, "error: internal: ValueError: math domain"),
    (SolverError("at 120 Hz: no convergence", Status.NO_CONVERGENCE), 1, "error: at 120 Hz"),
    (InputError("alpha = 5: must be in (7.2, 45)"), 2, "error: alpha = 5"),
    (ParameterError("nu = 0.7: must be in [0, 0.5)"), 2, "error: nu = 0.7"),
])
def test_cli_maps_classes_not_value_error(capsys, monkeypatch, exc, code, needle):
    # the params command calls derive(); make it fail the way a library would
    monkeypatch.setattr(params_cmd, "derive", _raising(exc))
    got, out, err = run(capsys, "params", "--json")
    assert got == code
    assert err.startswith(needle) and err.count("\n") == 1 and "Traceback" not in err
    assert out == ""


def test_cli_real_bad_input_and_usage_error_exit_2(capsys):
    code, _, err = run(capsys, "params", "--set", "nu=0.7")
    assert code == 2 and "nu" in err and err.count("\n") == 1
    code, _, err = run(capsys, "params", "--bogus")
    assert code == 2 and "bogus" in err and err.count("\n") == 1


def test_solver_error_carries_status_and_keeps_it_pickled():
    from clampband.solvers.exact import KernelError

    e = SolverError("at 1 Hz: diverged", Status.DIVERGED)
    assert e.status is Status.DIVERGED and str(e) == "at 1 Hz: diverged"
    assert SolverError("no status").status is None
    k = KernelError("switches", Status.TOO_MANY_SWITCHES)
    assert isinstance(k, SolverError) and k.status is Status.TOO_MANY_SWITCHES
    back = pickle.loads(pickle.dumps(k))  # errors cross processes in Dask studies
    assert type(back) is KernelError and back.status is Status.TOO_MANY_SWITCHES
    assert str(back) == "switches"


def test_raise_for_status_passes_the_status():
    ss = SteadyState(frequency_hz=100.0, period_multiple=0, t=np.empty(0),
                     x=np.empty((0, 4)), x0=np.empty(0), status=Status.DIVERGED)
    with pytest.raises(SolverError, match="at 100 Hz") as info:
        ss.raise_for_status()
    assert info.value.status is Status.DIVERGED


def _former_value_errors():
    from clampband.analysis.continuation import ContinuationSettings
    from clampband.dynamics import regularisation_mode
    from clampband.fe.identified import IdentifiedContact
    from clampband.io import save_dataset
    from clampband.studies.backends import make_backend

    return {
        "io-format": lambda: save_dataset(None, "out.xyz"),
        "regularisation": lambda: regularisation_mode("tanh"),
        "continuation": lambda: ContinuationSettings(max_steps=0).check(),
        "identified": lambda: IdentifiedContact(z_r=np.array([2e-6, 1e-6]), R_f=np.ones(2),
                                                r_c=np.ones(2), k_p=1.0),
        "backend": lambda: make_backend(serial=True, scheduler="tcp://h:1"),
    }


@pytest.mark.parametrize("case", ["io-format", "regularisation", "continuation", "identified",
                                  "backend"])
def test_former_value_errors_are_input_errors(case):
    with pytest.raises(InputError):
        _former_value_errors()[case]()


def _modules():
    names = ["clampband"] + [m.name for m in pkgutil.walk_packages([str(SRC)], "clampband.")]
    return [n for n in names if not n.endswith("__main__")]


def test_every_exception_class_derives_from_clampband_error():
    classes = {}
    for name in _modules():
        module = importlib.import_module(name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if (issubclass(cls, BaseException) and cls.__module__ == name
                    and not issubclass(cls, Warning)):  # warnings are not errors
                classes[f"{name}.{cls.__qualname__}"] = cls
    assert len(classes) >= 10  # the walk found the package's classes
    orphans = sorted(k for k, c in classes.items() if not issubclass(c, ClampbandError))
    assert orphans == []
    # each is an input error or a solver error, but the base and a signal that is no error
    signals = {ClampbandError, importlib.import_module("clampband.report.context").SectionSkipped}
    for k, c in classes.items():
        assert c in signals or issubclass(c, InputError | SolverError), k


def _jitted(node: ast.FunctionDef) -> bool:
    """True for a function compiled by numba (it cannot raise our classes)."""
    for d in node.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit", "vectorize", "guvectorize", "cfunc"):
            return True
    return False


def _value_error_raises(tree: ast.AST) -> list[int]:
    found = []

    def visit(node, in_jit):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            in_jit = in_jit or _jitted(node)
        if isinstance(node, ast.Raise) and node.exc is not None and not in_jit:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id == "ValueError":
                found.append(node.lineno)
        for child in ast.iter_child_nodes(node):
            visit(child, in_jit)

    visit(tree, False)
    return found


def test_no_bare_value_error_raised_outside_numba_kernels():
    sample = ast.parse("def f():\n    raise ValueError('x')\n")
    assert _value_error_raises(sample) == [2]  # the scan sees one
    jitted = ast.parse("@numba.njit(cache=True)\ndef f():\n    raise ValueError('x')\n")
    assert _value_error_raises(jitted) == []
    bad = []
    for path in sorted(SRC.rglob("*.py")):
        for line in _value_error_raises(ast.parse(path.read_text(), str(path))):
            bad.append(f"{path.relative_to(SRC.parent)}:{line}")
    assert bad == [], "raise InputError (bad input) or SolverError (numerical) instead"
