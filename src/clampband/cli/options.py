"""Options shared by every command, and how commands print."""

from __future__ import annotations

import functools
import inspect
import sys
from pathlib import Path

import click

from .. import presets
from ..errors import InputError
from ..io import dumps
from ..model.excitation import (
    EXCITATION_FIELDS,
    PAPER_EXCITATION,
    HarmonicBase,
    excitation_from,
    split_symbols,
)
from ..parameters import DAMPING_MODELS, JointParameters, damping_code, load_toml, parse_assignment


class PathType(click.Path):
    """A file or folder path option that refuses an empty value.

    The commands take ``""`` for "not given" (``if path:``), so ``--out ""`` or
    ``--config ""`` would be ignored silently; it is bad input (exit code 2).
    """

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            self.fail(f"{value!r}: empty path; give a file or folder name", param, ctx)
        return super().convert(value, param, ctx)


#: symbols of the paper's rigid payload: a payload structure (``--payload``) replaces them
PAYLOAD_SYMBOLS = ("M", "I_cg", "h_cg")

SET_HELP = ("Override a parameter by its symbol, e.g. --set t0=0.02 --set S=25e3 "
            "--set alpha=15 (SI units; alpha in degrees); --set Z_H=2e-3 sets the base "
            "excitation's amplitude (m, default 1 mm, Sec. 5.1), not a joint parameter. "
            "Repeatable. See 'clampband params' for symbols.")


def parameter_options(fn):
    """Add ``--preset``, ``--config``, ``--set``, ``--damping``, ``--json``, ``--quiet``; pass
    ``params``, and ``excitation`` to a command that takes one (``--set Z_H=...`` to one that
    does not is refused in one line)."""
    takes_excitation = "excitation" in inspect.signature(fn).parameters

    @click.option("--preset", default="baseline", show_default=True,
                  help=f"Named parameter set ({', '.join(presets.names())}), or the path of "
                  "a .toml parameter file (e.g. one written by 'clampband calibrate --out').")
    @click.option("--config", "config", type=PathType(dir_okay=False),
                  help="TOML file of parameters applied over the preset: numbers, flat or "
                  "all under [parameters] (a [provenance] table may sit beside it).")
    @click.option("--set", "sets", multiple=True, metavar="SYM=VALUE", help=SET_HELP)
    @click.option("--damping", type=click.Choice(DAMPING_MODELS), default=None,
                  help="Damping model (parameter damping_model; default the preset's, "
                  "'paper'): 'paper' = Eq. (21), payload damped on its absolute velocity and "
                  "the flange damping c_r switching with the contact state; 'constant' = c_r "
                  "fixed at its closed value; 'relative' = the payload damped on its velocity "
                  "relative to the base, c_r constant; 'modal' = the ratio xi on every mode of "
                  "the joint-closed system (the sector model's rocking mode too), on the "
                  "velocities relative to the base.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
    @click.option("--quiet", is_flag=True, help="No progress output.")
    @functools.wraps(fn)
    def wrapper(*args, preset, config, sets, damping, as_json, quiet, **kwargs):
        params, excitation = resolve_setup(preset, config, sets)
        _check_payload_sets(sets, kwargs.get("payload"))
        if damping is not None:
            params = params.replace(damping_model=damping_code(damping))
        if takes_excitation:
            kwargs["excitation"] = excitation or PAPER_EXCITATION
        elif excitation is not None:  # given, even at the paper's value: nothing takes it
            name = click.get_current_context().command_path
            raise InputError(f"--set Z_H={excitation.amplitude_m:g}: '{name}' has no base "
                             "excitation to set (Z_H is the base sine's amplitude: simulate, "
                             "frf, jump, branch, attractors and the dynamic studies take it)")
        return fn(*args, params=params, as_json=as_json, quiet=quiet, **kwargs)

    return wrapper


def _check_payload_sets(sets, payload) -> None:
    """Refuse ``--set M=...`` (or ``I_cg``, ``h_cg``) with ``--payload``: the structure gives
    the payload's mass and inertia, and the rigid payload's symbols would be ignored."""
    if not payload:
        return
    for text in sets:
        symbol = text.partition("=")[0].strip()
        if symbol in PAYLOAD_SYMBOLS:
            raise InputError(f"--set {text.strip()} with --payload {payload}: the payload "
                             f"structure gives the payload's mass and inertia, so {symbol} (of "
                             f"the rigid payload) is not used; allowed: one of --set {symbol} "
                             "and --payload")


def resolve_setup(preset: str, config: str | None, sets) -> tuple[JointParameters,
                                                                   HarmonicBase | None]:
    """Preset, then TOML file, then ``--set`` overrides (validated once at the end): the
    joint's parameters and the base excitation (``--set Z_H=...``; None when not given)."""
    base = presets.get(preset)
    if config:
        base = load_toml(config, base)
    joint, moved = split_symbols(dict(parse_assignment(s, EXCITATION_FIELDS) for s in sets))
    return (base.replace(**joint) if joint else base), (excitation_from(moved) if moved
                                                        else None)


def base_amplitude(excitation: HarmonicBase, accel_g) -> float | None:
    """The base displacement amplitude (m) of the sector and coupled models: None when
    ``--accel`` gives a constant acceleration instead."""
    return None if accel_g is not None else excitation.amplitude_m


def emit_json(obj) -> None:
    """The one JSON object a ``--json`` command prints on stdout."""
    sys.stdout.write(dumps(obj) + "\n")


def info(quiet: bool, message: str) -> None:
    """Progress or notes: stderr, unless ``--quiet``."""
    if not quiet:
        click.echo(message, err=True)


def show_progress(quiet: bool) -> bool:
    """Progress on stderr unless ``--quiet``: a bar on a terminal, else a line every 5 %.

    See :class:`clampband.progress.Progress`.
    """
    return not quiet


DATA_SUFFIXES = ("nc", "csv", "json")
PLOT_SUFFIXES = ("png", "svg", "pdf")


def check_suffix(path: str | None, allowed=DATA_SUFFIXES, option: str = "--out") -> None:
    """Refuse an output file name with an unknown format before any computation."""
    if not path:
        return
    suffix = path.rsplit(".", 1)[-1].lower() if "." in path else ""
    if suffix not in allowed:
        names = ", ".join(f".{a}" for a in allowed)
        raise click.BadParameter(f"{option} {path}: use a file name ending in {names}")


def check_writable(path, option: str, folder: bool = False) -> None:
    """Refuse an output file (or ``folder``) that cannot be written, before any computation.

    One line naming the option, the path and why (a name too long for the file system,
    see :func:`name_problem`, or :func:`clampband.io.output_problem`); nothing is created.
    """
    from ..io import output_problem

    if not path:
        return
    problem = name_problem(path, folder)
    if problem:
        raise click.BadParameter(f"{option} {_shorten(str(path))}: {problem}")
    problem = output_problem(path, folder)
    if problem:
        raise click.BadParameter(f"{option} {path}: {problem}")


def _shorten(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else f"{text[:40]}...{text[-30:]}"


def _exists(p: Path) -> bool:
    try:
        return p.exists()
    except OSError:  # a name too long for the file system: it does not exist
        return False


def name_problem(path, folder: bool = False) -> str | None:
    """Why the file system cannot hold the output ``path`` by its name; None if it can.

    Each name in the path must fit the folder's limit (``PC_NAME_MAX``, usually 255
    bytes), a file's with the characters its temporary file adds (it is written as
    ``.<name>.tmp-<host>-<pid>-<token><suffix>`` beside it and renamed), and the whole
    path ``PC_PATH_MAX`` (usually 4096).
    """
    import os
    import socket

    from ..io import TEMP_MARK

    p = Path(path).expanduser()
    where = p if folder else p.parent
    while not _exists(where) and where != where.parent:
        where = where.parent
    try:
        name_max = os.pathconf(where, "PC_NAME_MAX")
        path_max = os.pathconf(where, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    extra = 0 if folder else (1 + len(TEMP_MARK) + len(socket.gethostname() or "host") + 1
                              + len(str(os.getpid())) + 1 + 8 + len(p.suffix))
    parts = p.parts
    for i, part in enumerate(parts):
        size = len(os.fsencode(part))
        if i == len(parts) - 1 and not folder:
            if size > name_max - extra:
                return (f"file name of {size} bytes is too long; allowed: at most "
                        f"{name_max - extra} bytes here (the file system takes {name_max}, "
                        f"and the file is written first under a temporary name {extra} "
                        "bytes longer)")
        elif size > name_max:
            return (f"folder name {_shorten(part, 40)!r} of {size} bytes is too long; "
                    f"allowed: at most {name_max} bytes (the file system's limit)")
    size = len(os.fsencode(str(p.absolute()))) + extra
    if size > path_max:
        return (f"the path is too long ({size} bytes); allowed: at most {path_max} bytes "
                "(the file system's limit)")
    return None


def check_outputs(out_path: str | None = None, plot_path: str | None = None) -> None:
    """Check ``--out`` (data) and ``--plot`` (figure): format, and that they can be written."""
    check_suffix(out_path, DATA_SUFFIXES, "--out")
    check_suffix(plot_path, PLOT_SUFFIXES, "--plot")
    check_writable(out_path, "--out")
    check_writable(plot_path, "--plot")


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically."""
    from ..io import atomic_write

    check_suffix(path, PLOT_SUFFIXES, "--plot")
    suffix = path.rsplit(".", 1)[-1].lower()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=130, bbox_inches="tight",
                                               format=suffix))


def exit_if_failed(n_failed: int, n_total: int, what: str = "points") -> None:
    """After the outputs are written: one line on stderr and exit code 1 if any point failed.

    The outputs carry the failed points flagged (NaN with their status), so the
    user has the data; the exit code tells a script that not every requested
    steady state was computed.
    """
    if n_failed:
        click.echo(f"error: {n_failed} of {n_total} {what} did not converge (flagged in the "
                   f"outputs: status and message; their values are missing)", err=True)
        raise click.exceptions.Exit(1)


def announce_kernels(quiet: bool, *solvers: str) -> None:
    """Say once, before computing, that the first run compiles ``solvers``' kernels."""
    from ..solvers.kernels import announce_compilation

    announce_compilation(*solvers, quiet=quiet)


def structure_options(outputs: bool = True):
    """``--payload``, ``--adapter`` (and ``--output``): real structures on the joint, passed
    as ``payload``, ``adapter`` (and ``outputs``)."""

    def deco(fn):
        if outputs:
            fn = click.option("--output", "outputs", multiple=True, metavar="DOF",
                              help="With --payload/--adapter: a DOF to report "
                                   "(payload.<name>, adapter.<name>); repeatable.")(fn)
        fn = click.option("--adapter", default=None, metavar="FILE|EXAMPLE",
                          type=PathType(),
                          help="The launch-vehicle side as a structure (its base DOFs move "
                               "with the base), e.g. adapter-beam.")(fn)
        return click.option("--payload", default=None, metavar="FILE|EXAMPLE",
                            type=PathType(),
                            help="Beyond the paper: the payload as a structure (.npz, .toml, "
                                 "or spacecraft-beam, two-mass) in place of the rigid mass; "
                                 "see 'clampband structure info'. With --sectors N >= 3 "
                                 "and a lateral input its interface needs a rotation DOF "
                                 "(a beam with motion = \"planar\").")(fn)

    return deco


def sector_options(sectors_help: str):
    """``--input``, ``--sectors``, ``--accel``: the joint under bending (the sector model),
    passed as ``input_axes``, ``sectors`` and ``accel_g``."""

    def deco(command):
        @functools.wraps(command)
        def checked(*args, **kwargs):
            _check_accel(kwargs.get("accel_g"), kwargs.get("sectors"),
                         kwargs.get("input_axes"))
            return command(*args, **kwargs)

        fn = click.option("--accel", "accel_g", type=float, default=None,
                          help="With the sector model: a constant base acceleration "
                               "amplitude (g) instead of the displacement Z_H.")(checked)
        fn = click.option("--sectors", type=int, default=1, show_default=True,
                          help="Circumferential sectors of the joint: 1 is the paper's "
                               f"axisymmetric model; {sectors_help}")(fn)
        return click.option("--input", "input_axes",
                            type=click.Choice(["axial", "lateral", "both"]), default="axial",
                            show_default=True,
                            help="Beyond the paper: the base input's axis; lateral and both "
                                 "use the sector model with the payload rocking (parameters "
                                 "I_cg, h_cg).")(fn)

    return deco


def _check_accel(accel_g, sectors, input_axes) -> None:
    """``--accel`` belongs to the sector model: refused with ``--sectors 1 --input axial``
    (the axisymmetric model, whose base input is the displacement ``Z_H``), where it
    would switch to the sector model's code path unasked."""
    if accel_g is not None and sectors == 1 and input_axes == "axial":
        raise click.BadParameter(f"--accel {accel_g:g}: applies to the sector model; allowed "
                                 "with --sectors N (3 or more, --input axial|lateral|both); "
                                 "the axisymmetric model (--sectors 1) takes the base "
                                 "displacement, --set Z_H=...")
