"""Sphinx extension: draw ``docs/layers.svg``, the layers of clampband and its imports.

The arrows are read from the source at every build (every ``import`` of every module,
the lazy ones inside functions included, as ``tests/test_import_graph.py`` reads them),
so the diagram cannot fall behind the code. The rows are the intended layers; an arrow
that points up a row is drawn red (an import against the layering). Arrows from the
CLI, the report and the front door are left out (they may import anything below), and
so is every downward arrow implied by a chain of downward others. A top-level part that is not
in ``LAYERS`` goes to the lowest row above everything it imports.
"""

from __future__ import annotations

import ast
import io
from pathlib import Path

# rows from the top; each part of the package sits in one
LAYERS = [
    ("interfaces", ["cli", "report"]),
    ("front door", ["api"]),
    ("applications", ["studies", "sine", "fe"]),
    ("analyses", ["attractors", "analysis"]),
    ("solvers", ["solvers"]),
    ("Eq. (22)", ["dynamics"]),
    ("joint model", ["static", "contact", "coefficients", "section"]),
    ("parameters", ["presets", "examples", "parameters"]),
    ("shared", ["plotting", "validation", "io", "progress", "errors"]),
]
HIDDEN = {"__main__", "clampband"}  # python -m clampband, the package's own __init__
NO_ARROWS_FROM = {"cli", "report", "api"}


def import_arrows(src: Path) -> set[tuple[str, str]]:
    """``(importer, imported)`` between the top-level parts of the package at ``src``."""
    pkg = src.name
    names = {}
    for p in src.rglob("*.py"):
        parts = list(p.relative_to(src.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        names[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)

    def top(name):
        parts = name.split(".")
        return parts[1] if len(parts) > 1 else parts[0]

    out = set()
    for mod, (path, is_pkg) in names.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    targets = [".".join(base + ([node.module] if node.module else []))]
                    targets = [f"{targets[0]}.{a.name}" for a in node.names]
                else:
                    targets = [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                if t == pkg or t.startswith(pkg + "."):
                    a, b = top(mod), top(t)
                    if b not in {top(n) for n in names}:  # ``from . import name``
                        continue
                    if a != b:
                        out.add((a, b))
    return out


def rows_of(parts: set[str], arrows: set[tuple[str, str]]) -> dict[str, int]:
    """Row (0 = top) of every part: its row in ``LAYERS``, else above what it imports."""
    row = {p: i for i, (_, ps) in enumerate(LAYERS) for p in ps if p in parts}
    bottom = len(LAYERS) - 1
    for _ in range(3):  # parts not in LAYERS may import each other
        for p in sorted(parts - set(row) - HIDDEN):
            below = [row[b] for a, b in arrows if a == p and b in row]
            row[p] = max(1, min(below) - 1) if below else bottom
    return row


def reduced(arrows: set[tuple[str, str]], row: dict[str, int]):
    """``arrows`` without the downward ones implied by a chain of downward others."""
    down = {(a, b) for a, b in arrows if row[b] > row[a]}
    out = set(down)
    for a, b in sorted(down):
        rest = out - {(a, b)}
        seen, stack = set(), [a]
        while stack:
            v = stack.pop()
            for x, y in rest:
                if x == v and y not in seen:
                    seen.add(y)
                    stack.append(y)
        if b in seen:
            out.discard((a, b))
    return out | (arrows - down)


def draw(src: Path, fmt: str = "svg") -> bytes:
    """The diagram as SVG (``fmt``) bytes, the same bytes for the same import graph."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    arrows = {(a, b) for a, b in import_arrows(src) if not {a, b} & HIDDEN}
    parts = {p for ab in arrows for p in ab}
    row = rows_of(parts, arrows)
    up = {(a, b) for a, b in arrows if row[b] < row[a]}
    shown = {(a, b) for a, b in reduced(arrows, row) if a not in NO_ARROWS_FROM or (a, b) in up}

    n_rows = max(row.values()) + 1
    width, dy = 10.0, 1.0
    pos = {}
    for r in range(n_rows):
        members = [p for _, ps in LAYERS for p in ps if row.get(p) == r]
        members += sorted(p for p in parts if row[p] == r and p not in members)
        for i, p in enumerate(members):
            pos[p] = (2.2 + (i + 0.5) * (width - 2.2) / len(members), -r * dy)

    plt.rcParams["svg.hashsalt"] = "clampband"
    fig, ax = plt.subplots(figsize=(8.0, 0.62 * n_rows + 0.4))
    for r in range(n_rows):
        name = LAYERS[r][0] if r < len(LAYERS) else ""
        ax.add_patch(plt.Rectangle((0.0, -r * dy - 0.42), width, 0.84,
                                   color="#f2f4f7" if r % 2 else "#e8ecf2", zorder=0))
        ax.text(0.12, -r * dy, name, va="center", ha="left", fontsize=8.5, style="italic",
                color="#445")
    bw, bh = 1.4, 0.46
    for (a, b) in sorted(shown):
        (xa, ya), (xb, yb) = pos[a], pos[b]
        bad = (a, b) in up
        if ya == yb:  # same row: from the side of one box to the facing side of the other
            s = 1.0 if xb > xa else -1.0
            start, end, rad = (xa + s * bw / 2, ya), (xb - s * bw / 2, yb), 0.45
        else:  # between rows: from the bottom (top) edge; a pair both ways side by side
            s = 1.0 if ya > yb else -1.0
            dx = (0.12 if a < b else -0.12) if (b, a) in shown else 0.0
            start, end, rad = (xa + dx, ya - s * bh / 2), (xb + dx, yb + s * bh / 2), 0.0
        ax.add_patch(FancyArrowPatch(
            start, end, connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>",
            mutation_scale=9, lw=1.6 if bad else 0.7, color="#c0392b" if bad else "#7a8594",
            zorder=2, shrinkA=0, shrinkB=0))
    for p, (x, y) in pos.items():
        ax.add_patch(FancyBboxPatch((x - bw / 2, y - bh / 2), bw, bh,
                                    boxstyle="round,pad=0.02,rounding_size=0.08",
                                    fc="white", ec="#2c3e50", lw=0.9, zorder=3))
        ax.text(x, y, p, ha="center", va="center", fontsize=8, family="monospace",
                zorder=4)
    ax.set_xlim(0.0, width)
    ax.set_ylim(-(n_rows - 1) * dy - 0.75, 0.5)
    ax.set_axis_off()
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, bbox_inches="tight", dpi=110,
                metadata={"Date": None} if fmt == "svg" else None)
    plt.close(fig)
    return buf.getvalue()


def write(app) -> None:
    """Redraw ``docs/layers.svg``; leave the file alone when nothing changed."""
    import clampband

    out = Path(app.srcdir) / "layers.svg"
    svg = draw(Path(clampband.__file__).parent)
    if not out.is_file() or out.read_bytes() != svg:
        out.write_bytes(svg)


def setup(app):
    app.connect("builder-inited", write)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

