"""Nastran input through pyNastran: OP4 matrices and small BDF models.

A Nastran file is named in a TOML description (:mod:`clampband.structures.files`),
which says what the file alone does not: which DOFs attach to the joint.

``[op4]``: ``file``, the matrices' names ``stiffness`` (default ``KAA``), ``mass``
(``MAA``) and optional ``damping`` (e.g. ``BAA``), optional ``recovery`` (a matrix
giving physical DOFs from the file's, e.g. an output transformation matrix) with
``recovery_names``; top-level ``interface``, ``base`` (indices), ``dof_names``,
``axial`` (indices of the DOFs that move with a rigid axial translation; default
from the names), ``held`` (indices of DOFs to fix, see :func:`hold`),
``modal_damping``. A Craig-Bampton set exported from Nastran is such a pair:
boundary DOFs then modal coordinates.

``[bdf]``: ``file``, optional ``spc`` (the SPC set; default that of the case
control, else the only one in the bulk data); top-level ``interface`` and
``base`` as Nastran DOFs ``"grid:component"`` (``"101:3"``), ``axis`` (1, 2 or 3:
the launch axis; default the interface's component), ``modal_damping``. The model
is assembled by :mod:`clampband.structures.bdf_assembly` (the cards it knows are
listed there); its DOFs are named ``101.T3``. Units: SI (kg, m, N, s), as every
clampband structure.

pyNastran (1.4.1) declares ``numpy < 2``, which clampband's environment does not
have; its OP4 and BDF readers work with NumPy 2 (the test suite runs them), so it
is installed without its declared dependencies:
``pip install --no-deps "pyNastran>=1.4.1" "cpylog>=1.4" "docopt-ng>=0.9"``.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from ..errors import InputError
from .bdf_assembly import COMPONENTS, Deck, assemble, dof_name
from .model import StructureModel, check_keys, toml_text

INSTALL = 'pip install --no-deps "pyNastran>=1.4.1" "cpylog>=1.4" "docopt-ng>=0.9"'

#: bulk data cards read (others are refused, naming them)
SUPPORTED = {"GRID", "CBAR", "PBAR", "CROD", "PROD", "CONROD", "CELAS1", "CELAS2", "PELAS",
             "CONM2", "RBE2", "SPC", "SPC1", "SPCADD", "MAT1", "PARAM", "ENDDATA",
             "CORD1R", "CORD2R", "CORD1C", "CORD2C", "CORD1S", "CORD2S"}
#: cards that do not change K and M (solution directives): accepted and not used
IGNORED = {"EIGRL", "EIGR", "ASET", "ASET1", "QSET", "QSET1", "BSET", "BSET1", "CSET",
           "CSET1", "DOPTPRM"}

#: the keys of an [op4] and of a [bdf] table
OP4_KEYS = ("file", "stiffness", "mass", "damping", "recovery", "recovery_names")
BDF_KEYS = ("file", "spc")


@contextlib.contextmanager
def _quiet():
    """Keep pyNastran's log lines, prints and warnings off stdout and stderr.

    stdout holds one JSON object under ``--json`` and stderr one line for an error; a
    problem pyNastran finds reaches the caller as its exception, in that one line.
    Yields the logger to pass as ``log=`` (it drops every message).
    """
    import io
    import warnings

    try:
        from cpylog import SimpleLogger

        log = SimpleLogger(level="critical", log_func=lambda typ, filename, lineno, msg: None)
    except ImportError:  # pragma: no cover (installed with pyNastran)
        log = None
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        yield log


def _pynastran(module: str, what: str):
    """Import a pyNastran module, with one line saying how to install it if it is missing."""
    import importlib

    import numpy

    try:
        if module == "pyNastran.bdf.bdf" and not hasattr(numpy, "in1d"):
            # pyNastran 1.4.1 binds numpy.in1d (removed in NumPy 2.4) at import; lend it
            # numpy.isin, its documented replacement, for the import only
            numpy.in1d = numpy.isin
            try:
                return importlib.import_module(module)
            finally:
                del numpy.in1d
        return importlib.import_module(module)
    except ImportError as exc:
        raise InputError(f"{what}: reading Nastran files needs pyNastran ({exc}); install "
                         f"it with: {INSTALL}") from None


def read_op4(path) -> dict[str, np.ndarray]:
    """The real matrices of an OP4 file (ASCII or binary), dense, by name."""
    path = Path(path)
    op4 = _pynastran("pyNastran.op4.op4", f"structure {path.name}")
    try:
        with _quiet() as log:
            found = op4.read_op4(str(path), debug=False, log=log)
    except Exception as exc:  # noqa: BLE001  (any unreadable file: one line)
        raise InputError(f"structure {path.name}: not a readable OP4 file ({exc})") from None
    out = {}
    for key, mat in found.items():
        data = mat.data
        a = data.toarray() if hasattr(data, "toarray") else np.asarray(data)
        if np.iscomplexobj(a):
            raise InputError(f"structure {path.name}: OP4 matrix {key} is complex; allowed: "
                             "real matrices")
        out[key.strip()] = np.array(a, dtype=float)
    return out


def op4_structure(spec: dict, path: Path, name: str) -> StructureModel:
    """A :class:`StructureModel` from a TOML ``[op4]`` description (see the module)."""
    t = spec["op4"]
    check_keys(f"structure {name}", "[op4]", t, OP4_KEYS)
    f = _file(t, path, name, "op4")
    mats = read_op4(f)

    def get(role: str, default: str | None):
        key = t.get(role, default)
        if key is None:
            return None
        if key not in mats:
            raise InputError(f"structure {name}: {role} = {key!r}: no such matrix in "
                             f"{f.name} (has: {', '.join(sorted(mats)) or 'none'})")
        return mats[key]

    if "interface" not in spec:
        raise InputError(f"structure {name}: missing 'interface' (the DOF indices attached "
                         "to the joint)")
    K, M, C = get("stiffness", "KAA"), get("mass", "MAA"), get("damping", None)
    R = get("recovery", None)
    full = StructureModel(M=M, K=K, C=C, recovery=R,
                          recovery_names=tuple(str(s) for s in t.get("recovery_names", ())),
                          modal_damping=tuple(np.atleast_1d(spec.get("modal_damping", ()))),
                          interface=tuple(np.atleast_1d(spec["interface"])),
                          base=tuple(np.atleast_1d(spec.get("base", ()))),
                          dof_names=tuple(spec.get("dof_names", ())),
                          axial=tuple(np.atleast_1d(spec.get("axial", ()))), name=name)
    held = spec.get("held", [])
    return hold(full, held) if len(held) else full


def hold(s: StructureModel, held) -> StructureModel:
    """``s`` with the DOFs ``held`` (indices) fixed: removed, as a Nastran SPC would.

    For a Craig-Bampton set whose boundary has all six components of the interface:
    the axisymmetric joint couples only the axial ones, and is rigid in shear and bending,
    so the others are held (otherwise the payload keeps rigid-body modes).
    """
    from .model import _indices

    h = set(_indices(s.name, "held", held, s.n_dofs))
    clash = sorted(h & set(s.interface + s.base))
    if clash:
        raise InputError(f"structure {s.name}: held DOFs {clash} are interface or base DOFs")
    keep = [i for i in range(s.n_dofs) if i not in h]
    new = {i: k for k, i in enumerate(keep)}
    ix = np.ix_(keep, keep)
    return StructureModel(M=s.M[ix], K=s.K[ix], C=None if s.C is None else s.C[ix],
                          recovery=None if s.recovery is None else s.recovery[:, keep],
                          recovery_names=s.recovery_names, modal_damping=s.modal_damping,
                          interface=tuple(new[i] for i in s.interface),
                          base=tuple(new[i] for i in s.base),
                          dof_names=tuple(s.dof_names[i] for i in keep),
                          axial=tuple(new[i] for i in s.axial if i in new), name=s.name)


def _file(t: dict, path: Path, name: str, kind: str) -> Path:
    if "file" not in t:
        raise InputError(f"structure {name}: [{kind}] has no 'file'")
    f = path.parent / str(t["file"])
    if not f.is_file():
        raise InputError(f"structure {name}: [{kind}] file = {f.name}: no such file")
    return f


def _items(value) -> list:
    """A TOML value as a list of its items (one value: a list of it), values as read."""
    return list(value) if isinstance(value, list | tuple) else [value]


def nastran_dof(text, name: str, what: str) -> str:
    """``"101:3"`` (grid:component, component 1-6) as the DOF name ``101.T3``."""
    shown = toml_text(text)  # as written in the TOML file
    form = (f"structure {name}: {what} {shown}; allowed: \"grid:component\" with component "
            "1-6, e.g. \"101:3\"")
    if not isinstance(text, str):
        raise InputError(form)
    try:
        g, c = text.split(":")
        g, c = int(g), int(c)
    except ValueError:
        raise InputError(form) from None
    if not 1 <= c <= 6 or g < 1:
        raise InputError(f"structure {name}: {what} {shown}; allowed: grid >= 1, "
                         "component 1-6")
    return dof_name(g, c)


def bdf_structure(spec: dict, path: Path, name: str) -> StructureModel:
    """A :class:`StructureModel` from a TOML ``[bdf]`` description (see the module)."""
    t = spec["bdf"]
    check_keys(f"structure {name}", "[bdf]", t, BDF_KEYS)
    f = _file(t, path, name, "bdf")
    if "interface" not in spec:
        raise InputError(f"structure {name}: missing 'interface' (Nastran DOFs "
                         "\"grid:component\" attached to the joint)")
    iface = [nastran_dof(s, name, "interface") for s in _items(spec["interface"])]
    if not iface:
        raise InputError(f"structure {name}: interface = {toml_text(spec['interface'])}: "
                         "empty; allowed: one or more Nastran DOFs \"grid:component\", e.g. "
                         "[\"1:3\"]")
    base = [nastran_dof(s, name, "base") for s in _items(spec.get("base", []))]
    axis = spec.get("axis", None)
    if axis is None:
        axis = COMPONENTS.index(iface[0].split(".")[1]) + 1
    if isinstance(axis, bool) or axis not in (1, 2, 3):
        raise InputError(f"structure {name}: axis = {axis!r}; allowed: 1, 2 or 3 (the "
                         "launch axis's translation component)")
    deck = read_bdf(f, t.get("spc", None), name)
    a = assemble(deck, keep=iface + base)
    idx = {s: i for i, s in enumerate(a.names)}
    axial = tuple(i for i, s in enumerate(a.names) if s.endswith(f".T{axis}"))
    return StructureModel(M=a.M, K=a.K, interface=tuple(idx[s] for s in iface),
                          base=tuple(idx[s] for s in base), dof_names=a.names,
                          modal_damping=tuple(np.atleast_1d(spec.get("modal_damping", ()))),
                          recovery=a.recovery, recovery_names=a.recovery_names,
                          axial=axial, name=name)


def read_bdf(path, spc=None, name: str | None = None) -> Deck:
    """The cards of a small Nastran model as a :class:`Deck` (one line for every problem)."""
    path = Path(path)
    name = name or path.name
    bdf = _pynastran("pyNastran.bdf.bdf", f"structure {name}")
    try:
        text = path.read_text(errors="replace")
        with _quiet() as log:
            if "CEND" in text.upper():
                model = bdf.read_bdf(str(path), debug=None, log=log, xref=True)
            else:  # bulk data only (a punch file), with or without its BEGIN BULK line
                import io

                bulk = "".join(ln for ln in text.splitlines(keepends=True)
                               if not ln.strip().upper().startswith("BEGIN BULK"))
                model = bdf.read_bdf(io.StringIO(bulk), debug=None, log=log, xref=True,
                                     punch=True)
    except Exception as exc:  # noqa: BLE001  (pyNastran's many errors: one line)
        msg = " ".join(str(exc).split())[:300]
        raise InputError(f"structure {name}: not a readable BDF ({type(exc).__name__}: "
                         f"{msg})") from None
    cards = set(model.card_count)
    bad = sorted(cards - SUPPORTED - IGNORED)
    if bad:
        raise InputError(f"structure {name}: cards not supported: {', '.join(bad)}; allowed: "
                         f"{', '.join(sorted(SUPPORTED - {'ENDDATA'}))} (for other models "
                         "export KAA/MAA to OP4)")
    deck = Deck(name=f"structure {name}")
    for g, node in model.nodes.items():
        if node.cd not in (0, None):
            raise InputError(f"structure {name}: GRID {g} has CD = {node.cd}; allowed: 0 "
                             "(displacements in the basic system)")
        deck.grids[int(g)] = np.asarray(node.get_position(), float)
        if node.ps:
            deck.spc.append((int(g), _components(node.ps)))
    deck.wtmass = _param(model, "WTMASS", 1.0)
    deck.coupled_mass = _param(model, "COUPMASS", -1) > 0
    for eid, e in sorted(model.elements.items()):
        _element(deck, model, eid, e, name)
    for eid, m in sorted(model.masses.items()):
        if m.type != "CONM2":
            raise InputError(f"structure {name}: mass {eid} is a {m.type}; allowed: CONM2")
        if m.cid not in (0, -1):
            raise InputError(f"structure {name}: CONM2 {eid} has CID = {m.cid}; allowed: 0 "
                             "or -1 (basic)")
        xg = deck.grids[int(m.nid)]
        r = np.asarray(m.X, float) - xg if m.cid == -1 else np.asarray(m.X, float)
        deck.masses.append((eid, int(m.nid), float(m.mass), r, np.asarray(m.Inertia(), float)))
    for eid, r in sorted(model.rigid_elements.items()):
        if r.type != "RBE2":
            raise InputError(f"structure {name}: rigid element {eid} is a {r.type}; allowed: "
                             "RBE2")
        deck.rbe2.append((eid, int(r.gn), _components(r.cm), [int(g) for g in r.Gmi]))
    deck.spc += _constraints(model, spc, name)
    return deck


def _components(text) -> tuple[int, ...]:
    return tuple(sorted({int(ch) for ch in str(text) if ch in "123456"}))


def _param(model, key: str, default: float) -> float:
    p = model.params.get(key)
    return float(p.values[0]) if p is not None else default


def _material(model, mid, eid, name):
    mat = model.materials.get(mid)
    if mat is None or mat.type != "MAT1":
        raise InputError(f"structure {name}: element {eid}: material {mid} is not a MAT1")
    return float(mat.e or 0.0), float(mat.g or 0.0), float(mat.rho or 0.0)


def _element(deck: Deck, model, eid: int, e, name: str) -> None:
    if e.type == "CBAR":
        p = e.pid_ref
        if p.type != "PBAR":
            raise InputError(f"structure {name}: CBAR {eid}: property {p.pid} is a {p.type}; "
                             "allowed: PBAR")
        if (e.offt or "GGG") != "GGG" or e.pa or e.pb or np.any(e.wa) or np.any(e.wb):
            raise InputError(f"structure {name}: CBAR {eid}: offsets, pin flags or OFFT "
                             "other than GGG are not supported")
        if p.i12:
            raise InputError(f"structure {name}: PBAR {p.pid}: I12 = {p.i12}; allowed: 0")
        E, G, rho = _material(model, p.mid, eid, name)
        ga, gb = int(e.ga), int(e.gb)
        if e.g0 not in (None, 0):
            v = deck.grids[int(e.g0)] - deck.grids[ga]
        else:
            v = np.asarray(e.x, float)
        deck.bars.append((eid, ga, gb, v, E, G, float(p.A), float(p.i1), float(p.i2),
                          float(p.j), _shear(p.k1), _shear(p.k2),
                          rho * float(p.A) + float(p.nsm or 0.0)))
    elif e.type in ("CROD", "CONROD"):
        if e.type == "CROD":
            p = e.pid_ref
            mid, A, J, nsm = p.mid, float(p.A), float(p.j or 0.0), float(p.nsm or 0.0)
        else:
            mid, A, J, nsm = e.mid, float(e.A), float(e.j or 0.0), float(e.nsm or 0.0)
        E, G, rho = _material(model, mid, eid, name)
        ga, gb = (int(g) for g in e.node_ids)
        deck.rods.append((eid, ga, gb, E, G, A, J, rho * A + nsm))
    elif e.type in ("CELAS1", "CELAS2"):
        k = float(e.pid_ref.k) if e.type == "CELAS1" else float(e.k)
        g1, g2 = e.node_ids
        c1, c2 = int(e.c1 or 0), int(e.c2 or 0)
        if not g1 or not 1 <= c1 <= 6 or (g2 and not 1 <= c2 <= 6):
            raise InputError(f"structure {name}: {e.type} {eid}: needs a grid and a "
                             "component 1-6 at each connected end (scalar points are not "
                             "supported)")
        deck.springs.append((eid, int(g1), c1, int(g2 or 0), c2, k))
    else:
        raise InputError(f"structure {name}: element {eid} is a {e.type}; allowed: CBAR, "
                         "CROD, CONROD, CELAS1, CELAS2")


def _shear(k) -> float | None:
    """PBAR K1/K2: blank (pyNastran's 1e8 default) means no shear flexibility."""
    return None if k is None or float(k) >= 1e8 or float(k) <= 0.0 else float(k)


def _constraints(model, spc, name: str) -> list:
    sets = sorted(set(model.spcs) | set(model.spcadds))
    if spc is None:
        cc = getattr(model, "case_control_deck", None)
        for sub in (cc.subcases.values() if cc is not None else ()):
            if "SPC" in sub.params:  # [value, options, kind]
                spc = int(sub.params["SPC"][0])
                break
    if spc is None:
        if not sets:
            return []
        if len(sets) > 1:
            raise InputError(f"structure {name}: several SPC sets ({sets}) and none chosen; "
                             "give [bdf] spc = <set id>")
        spc = sets[0]
    if isinstance(spc, bool) or not isinstance(spc, int) or spc not in sets:
        raise InputError(f"structure {name}: spc = {spc!r}; allowed: one of {sets}")
    out = []
    for card in model.get_reduced_spcs(spc, consider_spcadd=True):
        if card.type == "SPC1":
            for g in card.node_ids:
                out.append((int(g), _components(card.components)))
        elif card.type == "SPC":
            for g, c, d in zip(card.node_ids, card.components, card.enforced):
                if d:
                    raise InputError(f"structure {name}: SPC on grid {g} enforces {d}; "
                                     "allowed: 0")
                out.append((int(g), _components(c)))
        else:
            raise InputError(f"structure {name}: constraint {card.type}; allowed: SPC, SPC1")
    return out
