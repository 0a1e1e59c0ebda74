"""The import graph of clampband: layers point down, plotting is a leaf, no cycles.

Every ``import`` statement of every module under ``src/clampband`` is read with
:mod:`ast`, those inside functions included (the lazy ones), and resolved to
the clampband module it names. There are no import cycles at all, with no allow-list:
neither between the top-level subpackages and modules (``analysis``, ``solvers``,
``contact``, ...) nor between the modules themselves (inside one subpackage
included), lazy imports counted like the others.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import clampband

SRC = Path(clampband.__file__).parent

# The CLI and the report sit on top: only they (and ``python -m clampband``) may
# import them.
TOP_LAYERS = {"report", "cli", "__main__"}


def module_names(src: Path) -> dict[str, bool]:
    """Dotted name -> is a package, for every ``.py`` file under ``src``."""
    out = {}
    for p in src.rglob("*.py"):
        parts = list(p.relative_to(src.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = is_pkg
    return out


def imports(src: Path) -> list[tuple[str, str, int]]:
    """``(importer, imported, line)`` for every import of a package module under ``src``.

    ``from X import name`` names the module ``X.name`` when that is a module of
    the tree, else ``X``; relative imports are resolved against the importer.
    """
    pkg = src.name
    names = module_names(src)
    out = []
    for mod, is_pkg in names.items():
        path = src.parent.joinpath(*mod.split("."))
        path = path / "__init__.py" if is_pkg else path.with_suffix(".py")
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    base_name = ".".join(base + ([node.module] if node.module else []))
                else:
                    base_name = node.module or ""
                targets = [f"{base_name}.{a.name}" if f"{base_name}.{a.name}" in names
                           else base_name for a in node.names]
            else:
                continue
            out += [(mod, t, node.lineno) for t in targets
                    if t == pkg or t.startswith(pkg + ".")]
    return out


def top(name: str) -> str:
    """The top-level subpackage or module of a dotted name (the package itself for it)."""
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def upward_imports(src: Path) -> list[str]:
    """Imports of the report or the CLI from anywhere else."""
    return [f"{a}:{n} imports {b}" for a, b, n in imports(src)
            if top(b) in TOP_LAYERS and top(a) not in TOP_LAYERS]


def plotting_imports(src: Path) -> list[str]:
    """Imports of the package, other than of plotting itself, made by plotting."""
    return [f"{a}:{n} imports {b}" for a, b, n in imports(src)
            if top(a) == "plotting" and top(b) != "plotting"]


def arrows(src: Path, node=top) -> dict[tuple[str, str], str]:
    """Arrows ``(importer, imported)`` between the ``node`` of each module -> one import
    that makes it (``node``: :func:`top` for the top-level parts, the identity for the
    modules)."""
    out = {}
    for a, b, n in imports(src):
        if node(a) != node(b):
            out.setdefault((node(a), node(b)), f"{a}:{n} imports {b}")
    return out


def module(name: str) -> str:
    """A module's own dotted name (the nodes of the module-level cycle check)."""
    return name


def find_cycle(edges) -> list[str] | None:
    """One cycle ``[a, b, ..., a]`` of the directed graph ``edges``, or None."""
    graph: dict[str, list[str]] = {}
    for a, b in sorted(edges):
        graph.setdefault(a, []).append(b)
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(v):
        state[v] = 1
        path.append(v)
        for w in graph.get(v, ()):
            if state.get(w) == 1:
                return path[path.index(w):] + [w]
            if w not in state and (c := visit(w)):
                return c
        path.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (c := visit(v)):
            return c
    return None


def cycle_text(src: Path, node=top) -> str | None:
    """The first cycle between the ``node`` of each module, with an import per arrow."""
    a = arrows(src, node)
    c = find_cycle(a)
    if c is None:
        return None
    return " -> ".join(c) + "\n" + "\n".join(a[(x, y)] for x, y in zip(c, c[1:]))


# --- the package -------------------------------------------------------------------------

def test_the_parser_sees_top_level_and_lazy_imports():
    found = set(imports(SRC))
    # a module-level relative import and one inside a method
    assert any(a == "clampband.analysis.frf" and b == "clampband.dynamics" for a, b, _ in found)
    assert ("clampband.static", "clampband.plotting.static") in {(a, b) for a, b, _ in found}
    assert ("clampband.__main__", "clampband.cli") in {(a, b) for a, b, _ in found}


def test_nothing_below_imports_the_report_or_the_cli():
    bad = upward_imports(SRC)
    assert not bad, "imports up to the report or the CLI:\n" + "\n".join(bad)


def test_plotting_is_a_leaf():
    assert (SRC / "plotting" / "__init__.py").is_file()
    bad = plotting_imports(SRC)
    assert not bad, "plotting imports the rest of clampband:\n" + "\n".join(bad)


def test_no_import_cycle_between_top_level_parts():
    text = cycle_text(SRC)
    assert text is None, f"import cycle between top-level parts: {text}"


def test_no_import_cycle_between_modules():
    text = cycle_text(SRC, node=module)
    assert text is None, f"import cycle between modules: {text}"


# --- the checks themselves, on a made-up tree --------------------------------------------

def _tree(tmp_path, files: dict[str, str]) -> Path:
    src = tmp_path / "clampband"
    for name, text in {"__init__.py": "", **files}.items():
        p = src / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return src


@pytest.fixture
def bad_tree(tmp_path):
    return _tree(tmp_path, {
        "report/__init__.py": "",
        "report/sections.py": "from ..analysis import frf\n",
        "plotting/__init__.py": "",
        "plotting/frf.py": "import numpy as np\n\ndef f():\n    from ..analysis.frf import x\n",
        "analysis/__init__.py": "",
        "analysis/frf.py": "def plot():\n    from ..report.sections import y\n"
                           "from clampband.solvers import exact\n",
        "solvers/__init__.py": "",
        "solvers/exact.py": "from .. import analysis\n",
    })


def test_the_checks_fail_on_a_tree_that_breaks_them(bad_tree):
    assert upward_imports(bad_tree) == ["clampband.analysis.frf:2 imports "
                                        "clampband.report.sections"]
    assert plotting_imports(bad_tree) == ["clampband.plotting.frf:4 imports "
                                          "clampband.analysis.frf"]
    text = cycle_text(bad_tree)
    assert text.splitlines()[0] == "analysis -> report -> analysis"
    assert "clampband.analysis.frf:2 imports clampband.report.sections" in text


def test_the_module_check_sees_a_cycle_inside_one_part(tmp_path):
    # a lazy import back from one module to another of the same subpackage
    src = _tree(tmp_path, {
        "solvers/__init__.py": "",
        "solvers/exact.py": "def f():\n    from .assembled import g\n",
        "solvers/assembled.py": "from .exact import f\n",
        "solvers/shared.py": "",
    })
    assert cycle_text(src) is None  # one top-level part: no arrow between parts
    text = cycle_text(src, node=module)
    assert text.splitlines()[0] == ("clampband.solvers.assembled -> clampband.solvers.exact"
                                    " -> clampband.solvers.assembled")
    (src / "solvers" / "exact.py").write_text("def f():\n    from .shared import g\n")
    assert cycle_text(src, node=module) is None
