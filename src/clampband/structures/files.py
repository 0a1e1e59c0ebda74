"""Linear structures from files: NumPy ``.npz``, a TOML description, Matrix Market.

* ``.npz``: arrays ``M``, ``K`` (n x n, SI, the whole structure), ``interface``
  (indices of the DOFs attached to the joint), optional ``C`` or
  ``modal_damping`` (a ratio per mode), ``base`` (an adapter's bottom DOFs),
  ``dof_names``, and for a reduced model ``recovery`` with ``recovery_names`` (the
  physical DOFs as rows over the reduced ones). :func:`save_npz` writes this format
  (``structure reduce --out``).
* ``.toml``: one of ``[matrices]`` with ``M``, ``K`` (and ``C``) naming Matrix Market
  files (``scipy.io.mmread``; paths relative to the TOML file) and top-level
  ``interface``, ``base``, ``dof_names``, ``modal_damping``; ``[beam]``, a bar or
  Timoshenko beam (:func:`clampband.structures.beams.beam_structure`); ``[chain]``,
  masses and springs (:func:`clampband.structures.beams.chain_structure`);
  ``[op4]``, Nastran matrices, and ``[bdf]``, a small Nastran model
  (:mod:`clampband.structures.nastran`, through pyNastran);
* a built-in example by name (:data:`EXAMPLES`), shipped in ``clampband/examples/``.

Every problem is one line naming the file and what is wrong (an
:class:`~clampband.errors.InputError`: exit code 2 at the command line).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from .beams import BEAM_KEYS, CHAIN_KEYS, beam_structure, chain_structure
from .model import StructureModel, check_keys

#: built-in example name -> file in clampband/examples
EXAMPLES = {"spacecraft-beam": "structure_spacecraft_beam.toml",
            "adapter-beam": "structure_adapter_beam.toml",
            "two-mass": "structure_two_mass.toml",
            "spacecraft-planar": "structure_spacecraft_planar.toml",
            "spacecraft-nastran": "structure_spacecraft_nastran.toml"}

#: the tables a structure's TOML may hold (exactly one)
KINDS = ("matrices", "beam", "chain", "op4", "bdf")

#: the top-level keys of a structure's TOML beside its table, by kind (``name`` is a label
#: for the reader; a beam or a chain has its interface in its table)
TOP_LEVEL_KEYS = {
    "matrices": ("name", "interface", "base", "dof_names", "modal_damping"),
    "op4": ("name", "interface", "base", "dof_names", "axial", "held", "modal_damping"),
    "bdf": ("name", "interface", "base", "axis", "modal_damping"),
    "beam": ("name",),
    "chain": ("name",),
}

#: the arrays a structure's .npz may hold (those :func:`save_npz` writes)
NPZ_KEYS = ("M", "K", "C", "interface", "base", "dof_names", "modal_damping", "axial",
            "recovery", "recovery_names")

#: the keys of the [matrices] table: Matrix Market files
MATRIX_KEYS = ("M", "K", "C")


def load_structure(source) -> StructureModel:
    """A :class:`StructureModel` from a file path or a built-in example's name."""
    if isinstance(source, StructureModel):
        return source
    if not isinstance(source, str | Path):
        raise InputError(f"structure {source!r}: expected a file path or one of "
                         f"{', '.join(EXAMPLES)}")
    if str(source) in EXAMPLES:
        ref = resources.files("clampband") / "examples" / EXAMPLES[str(source)]
        with resources.as_file(ref) as path:
            return _toml(Path(path), label=str(source))
    path = Path(source)
    if not path.is_file():
        raise InputError(f"structure {path}: no such file; allowed: a .npz or .toml file, or "
                         f"a built-in example ({', '.join(EXAMPLES)})")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _npz(path)
    if suffix == ".toml":
        return _toml(path)
    if suffix in (".op4", ".bdf", ".dat", ".nas", ".pch"):
        kind = "op4" if suffix == ".op4" else "bdf"
        raise InputError(f"structure {path}: a Nastran file is read through a .toml that "
                         f"names it and the interface ([{kind}] file = \"{path.name}\" and "
                         "interface = [...]; see the documentation's structures page)")
    raise InputError(f"structure {path}: unknown format '{suffix}'; allowed: .npz, .toml")


def _npz(path: Path) -> StructureModel:
    try:
        with np.load(path, allow_pickle=False) as d:
            data = {k: d[k] for k in d.files}
    except Exception as exc:  # noqa: BLE001  (any unreadable file: one line)
        raise InputError(f"structure {path}: not a readable .npz ({exc})") from None
    # an array of another name (a misspelt modal_damping) would be ignored silently
    check_keys(f"structure {path}", "the .npz", data, NPZ_KEYS)
    for key in ("M", "K", "interface"):
        if key not in data:
            raise InputError(f"structure {path}: missing array '{key}' (has: "
                             f"{', '.join(sorted(data)) or 'none'})")
    names = tuple(str(s) for s in data["dof_names"]) if "dof_names" in data else ()
    if ("recovery" in data) != ("recovery_names" in data):
        raise InputError(f"structure {path}: 'recovery' and 'recovery_names' come together")
    return StructureModel(M=data["M"], K=data["K"], C=data.get("C"),
                          recovery=data.get("recovery"),
                          recovery_names=tuple(str(x) for x in data.get("recovery_names", ())),
                          modal_damping=tuple(np.atleast_1d(data["modal_damping"]))
                          if "modal_damping" in data else (),
                          interface=tuple(np.atleast_1d(data["interface"])),
                          base=tuple(np.atleast_1d(data["base"])) if "base" in data else (),
                          dof_names=names, name=path.name,
                          axial=tuple(np.atleast_1d(data["axial"])) if "axial" in data
                          else ())


def _toml(path: Path, label: str | None = None) -> StructureModel:
    name = label or path.name
    try:
        spec = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"structure {name}: not readable TOML ({exc})") from None
    kinds = [k for k in KINDS if k in spec]
    if len(kinds) != 1:
        raise InputError(f"structure {name}: expected exactly one of "
                         f"{', '.join(f'[{k}]' for k in KINDS)}; found "
                         f"{', '.join(kinds) or 'none'}")
    kind = kinds[0]
    if not isinstance(spec[kind], dict):
        raise InputError(f"structure {name}: [{kind}] must be a table")
    check_keys(f"structure {name}", f"the top level of a [{kind}] structure", spec,
               TOP_LEVEL_KEYS[kind] + (kind,),
               elsewhere={k: f"[{kind}]" for k in _table_keys(kind)})
    if kind == "op4":
        from .nastran import op4_structure

        return op4_structure(spec, path, name)
    if kind == "bdf":
        from .nastran import bdf_structure

        return bdf_structure(spec, path, name)
    if kind == "beam":
        return beam_structure(spec["beam"], name)
    if kind == "chain":
        return chain_structure(spec["chain"], name)
    return _matrix_market(path, spec, name)


def _table_keys(kind: str) -> tuple[str, ...]:
    """The keys of a kind's own table (checked by its reader)."""
    if kind in ("op4", "bdf"):
        from . import nastran

        return nastran.OP4_KEYS if kind == "op4" else nastran.BDF_KEYS
    return {"matrices": MATRIX_KEYS, "beam": BEAM_KEYS, "chain": CHAIN_KEYS}[kind]


def _matrix_market(path: Path, spec: dict, name: str) -> StructureModel:
    from scipy.io import mmread

    mats = spec["matrices"]
    check_keys(f"structure {name}", "[matrices]", mats, MATRIX_KEYS)
    if "interface" not in spec:
        raise InputError(f"structure {name}: missing 'interface' (the DOF indices attached "
                         "to the joint)")
    files = {}
    for key in MATRIX_KEYS:
        if key not in mats:
            if key == "C":
                continue
            raise InputError(f"structure {name}: [matrices] has no '{key}' file")
        files[key] = path.parent / str(mats[key])
    _check_matrix_headers(files, name)
    out = {}
    for key, f in files.items():
        try:
            a = mmread(f)
        except Exception as exc:  # noqa: BLE001
            raise InputError(f"structure {name}: {key} = {f.name}: not a readable Matrix "
                             f"Market file ({exc})") from None
        out[key] = a.toarray() if hasattr(a, "toarray") else np.asarray(a)
    return StructureModel(M=out["M"], K=out["K"], C=out.get("C"),
                          modal_damping=tuple(np.atleast_1d(spec.get("modal_damping", ())))
                          if "modal_damping" in spec else (),
                          interface=tuple(np.atleast_1d(spec["interface"])),
                          base=tuple(np.atleast_1d(spec.get("base", ()))),
                          dof_names=tuple(spec.get("dof_names", ())), name=name)


#: dense n x n float64 arrays held at once while reading and checking the matrices: each
#: matrix read and then copied as floats, and the symmetry and eigenvalue checks' working
#: copies (|A - A^T|, (A + A^T) / 2 and LAPACK's own)
_DENSE_COPIES_PER_MATRIX = 2
_DENSE_WORK_COPIES = 4


def _check_matrix_headers(files: dict, name: str) -> None:
    """Refuse from the Matrix Market headers alone (``scipy.io.mminfo``), before reading
    the values: a pattern matrix (no values), a matrix that is not square, matrices of
    different sizes, and a size whose dense copies would not fit in memory."""
    from scipy.io import mminfo

    from .. import resources as R

    copies = _DENSE_COPIES_PER_MATRIX * len(files) + _DENSE_WORK_COPIES
    per_n2 = 8.0 * copies  # bytes per n^2

    sizes = {}
    for key, f in files.items():
        try:
            rows, cols, _entries, _fmt, field, _sym = mminfo(f)
        except Exception as exc:  # noqa: BLE001  (any unreadable header: one line)
            raise InputError(f"structure {name}: {key} = {f.name}: not a readable Matrix "
                             f"Market file ({exc})") from None
        if field == "pattern":
            raise InputError(f"structure {name}: {key} = {f.name}: a pattern matrix (where "
                             "the entries are, not their values); allowed: real or integer "
                             "entries")
        if rows != cols:
            raise InputError(f"structure {name}: {key} = {f.name}: {rows} x {cols}; "
                             "allowed: a square matrix")
        need = per_n2 * float(rows) ** 2
        if need > R.USABLE_FRACTION * R.available_memory():
            fit = int((R.USABLE_FRACTION * R.available_memory() / per_n2) ** 0.5)
            R.check_memory(f"structure {name}: {key} = {f.name} is {rows} x {cols}", need,
                           f"allowed: at most about {fit} DOFs here (the matrices are "
                           "dense)")
        sizes[key] = int(rows)
    if len(set(sizes.values())) > 1:
        raise InputError(f"structure {name}: matrix sizes differ ("
                         + ", ".join(f"{k} {n} x {n}" for k, n in sizes.items())
                         + "); allowed: one size n x n for all")


def save_npz(structure: StructureModel, path) -> None:
    """Write ``structure`` in the ``.npz`` format :func:`load_structure` reads (atomically)."""
    from ..io import atomic_write

    arrays = dict(M=structure.M, K=structure.K, interface=np.array(structure.interface, int),
                  base=np.array(structure.base, int),
                  dof_names=np.array(structure.dof_names, dtype=str))
    if structure.C is not None:
        arrays["C"] = structure.C
    if structure.axial:
        arrays["axial"] = np.array(structure.axial, int)
    if structure.modal_damping:
        arrays["modal_damping"] = np.array(structure.modal_damping)
    if structure.recovery is not None:
        arrays["recovery"] = structure.recovery
        arrays["recovery_names"] = np.array(structure.recovery_names, dtype=str)

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    atomic_write(str(path), write)
