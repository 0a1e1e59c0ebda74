"""The lowest-versions leg (.ci/lowest) installs exactly pyproject.toml's lower bounds."""

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bounds() -> dict:
    """``name -> lowest version`` of every ``>=`` requirement (runtime and the extras the
    lowest leg installs: fe, dask, uq, test)."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(meta["dependencies"])
    for extra in ("fe", "dask", "uq", "test"):
        reqs += meta["optional-dependencies"][extra]
    out = {}
    for r in reqs:
        m = re.fullmatch(r"\s*([A-Za-z0-9_.-]+)\s*>=\s*([0-9][0-9.]*)\s*", r)
        assert m, f"requirement {r!r}: expected NAME>=VERSION"
        out[m.group(1).lower()] = m.group(2)
    return out


def _pins() -> dict:
    out = {}
    for line in (ROOT / ".ci" / "lowest-versions.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            out[name.strip().lower()] = version.strip()
    return out


def _norm(v: str) -> tuple:
    parts = [int(p) for p in v.split(".")]
    while len(parts) < 3:
        parts.append(0)
    return tuple(parts)


def test_lowest_versions_file_pins_every_lower_bound():
    bounds, pins = _bounds(), _pins()
    assert set(pins) == set(bounds)
    for name, low in bounds.items():
        assert _norm(pins[name]) == _norm(low), name


def test_lowest_leg_pins_openblas_kernels_and_the_lowest_versions():
    run = (ROOT / ".ci" / "lowest").read_text()
    assert "lowest-versions.txt" in run
    assert "OPENBLAS_CORETYPE=Haswell" in run and "OPENBLAS_L2_SIZE=512" in run
