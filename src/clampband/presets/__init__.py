"""Named parameter sets, each one cited module or file, or a TOML file given by path.

- ``baseline``: Table 1 of the paper (E read as GPa) plus the stated
  assumptions for R2, R3, t0 and S (see :mod:`clampband.parameters`).
- ``specimen``: the 1:2.5 scale test specimen of Sec. 4 (preload 0.4 kN).
- ``specimen-0.7``: the same specimen at 0.7 kN preload (Fig. 11b).
- ``paper-calibrated``: the set :mod:`clampband.studies.calibration` fitted to
  the paper's reported frequencies, shipped as ``paper-calibrated.toml`` in
  this folder (``clampband calibrate`` never rewrites it; it writes only where
  ``--out`` says).
- a path to a ``.toml`` parameter file, e.g. one written by
  ``clampband calibrate --out my-set.toml`` (``--preset my-set.toml``).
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
    """All preset names (the shipped ones; any ``.toml`` file path works too)."""
    return sorted(set(_builtin()) | {f.stem for f in _FOLDER.glob("*.toml")})


def path(name: str) -> Path:
    """The file of a shipped TOML preset (``path("paper-calibrated")``)."""
    p = _FOLDER / f"{name}.toml"
    if not p.is_file():
        shipped = sorted(f.stem for f in _FOLDER.glob("*.toml"))
        raise ParameterError(f"no shipped preset file '{name}' (shipped: {', '.join(shipped)})")
    return p


def get(name: str | Path) -> JointParameters:
    """The parameter set of preset ``name``, or of the TOML file at path ``name``.

    A preset name wins over a file of the same name in the working folder; a
    path must end in ``.toml`` and exist.

    Examples
    --------
    >>> get("specimen").S
    400.0
    """
    if not isinstance(name, str | Path):
        raise ParameterError(f"preset {name!r}: expected a preset name or a .toml file path "
                             f"(presets: {', '.join(names())})")
    text = str(name)
    builtin = _builtin()
    if text in builtin:
        return builtin[text]()
    shipped = _FOLDER / f"{text}.toml"
    if "/" not in text and shipped.is_file():
        return load_toml(shipped)
    file = Path(name)
    if file.suffix.lower() == ".toml" and file.is_file():
        return load_toml(file)
    if file.suffix.lower() == ".toml":
        raise ParameterError(f"preset '{text}': no such .toml file, and not a preset name "
                             f"(presets: {', '.join(names())})")
    raise ParameterError(f"unknown preset '{text}': neither a preset name nor an existing "
                         f".toml file (presets: {', '.join(names())})")
