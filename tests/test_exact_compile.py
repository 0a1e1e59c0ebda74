"""Cold-start cost of the exact solver's kernels: static checks.

A cold compile takes tens of seconds, too long for the suite; what it costs is
measured by ``python benchmarks/compile_time.py --only frf-exact`` (its
``sigs`` column counts the compiled signatures). These tests guard the two
patterns that made it slow and are easy to bring back by accident:

* a slice assignment (``a[:] = b``, ``a[i, :] = b``) in a kernel compiles
  numba's broadcasting with its error-message formatting (strings, repr,
  join: ~10 s of the cold start for a few 4-vectors);
* an int literal handed to another kernel (``_mat(4, 4)``, ``advance(..., 0,
  ...)``) is typed as ``Literal[int]``, and numba compiles a separate
  specialisation of the callee for each literal value.
"""

from __future__ import annotations

import ast
import inspect

from clampband.solvers import _exact_kernels as K

TREE = ast.parse(inspect.getsource(K))


def _is_kernel(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        f = d.func if isinstance(d, ast.Call) else d
        if isinstance(f, ast.Attribute) and f.attr == "njit":
            return True
    return False


KERNELS = {n.name: n for n in TREE.body if isinstance(n, ast.FunctionDef) and _is_kernel(n)}


def test_kernels_found():
    assert {"advance", "steady_point", "map_k", "sample", "newton"} <= set(KERNELS)


def _has_slice(node) -> bool:
    return any(isinstance(n, ast.Slice) for n in ast.walk(node))


def test_no_slice_assignment_in_kernels():
    bad = []
    for name, fn in KERNELS.items():
        for node in ast.walk(fn):
            targets = (node.targets if isinstance(node, ast.Assign)
                       else [node.target] if isinstance(node, ast.AugAssign) else [])
            for t in targets:
                if isinstance(t, ast.Subscript) and _has_slice(t.slice):
                    bad.append(f"{name}, line {node.lineno}: {ast.unparse(node)[:60]}")
    assert not bad, "slice assignment in a kernel (write the loop):\n" + "\n".join(bad)


def test_no_int_literal_passed_to_a_kernel():
    bad = []
    for name, fn in KERNELS.items():
        for node in ast.walk(fn):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in KERNELS):
                continue
            for a in list(node.args) + [k.value for k in node.keywords]:
                if (isinstance(a, ast.Constant) and isinstance(a.value, int)
                        and not isinstance(a.value, bool)):
                    bad.append(f"{name}, line {node.lineno}: {node.func.id}(... {a.value} ...)")
    assert not bad, ("int literal passed to a kernel (one specialisation per value; use a "
                     "typed constant such as _N4):\n" + "\n".join(bad))
