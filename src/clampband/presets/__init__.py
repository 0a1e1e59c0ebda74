"""Named parameter sets, each one cited module or file.

- ``baseline``: Table 1 of the paper (E read as GPa) plus the stated
  assumptions for R2, R3, t0 and S (see :mod:`clampband.parameters`).
- ``specimen``: the 1:2.5 scale test specimen of Sec. 4 (preload 0.4 kN).
- ``specimen-0.7``: the same specimen at 0.7 kN preload (Fig. 11b).
- any ``*.toml`` file in this folder (for example ``paper-calibrated`` once
  :mod:`clampband.studies.calibration` has written it).
"""

from __future__ import annotations

from pathlib import Path

from ..parameters import JointParameters, ParameterError, load_toml
from .specimen import specimen

_FOLDER = Path(__file__).parent


def _builtin() -> dict[str, callable]:
    return {
        "baseline": JointParameters,
        "specimen": lambda: specimen(S=400.0),
        "specimen-0.7": lambda: specimen(S=700.0),
    }


def names() -> list[str]:
    """All preset names."""
    return sorted(set(_builtin()) | {f.stem for f in _FOLDER.glob("*.toml")})


def get(name: str) -> JointParameters:
    """The parameter set of preset ``name``."""
    builtin = _builtin()
    if name in builtin:
        return builtin[name]()
    path = _FOLDER / f"{name}.toml"
    if path.exists():
        return load_toml(path)
    raise ParameterError(f"unknown preset '{name}' (known: {', '.join(names())})")
