"""Options shared by every command, and how commands print."""

from __future__ import annotations

import functools
import sys

import click

from .. import presets
from ..io import dumps
from ..parameters import JointParameters, load_toml, parse_assignment

SET_HELP = ("Override a parameter by its symbol, e.g. --set t0=0.02 --set S=25e3 "
            "--set alpha=15 (SI units; alpha in degrees). Repeatable. "
            "See 'clampband params' for symbols.")


def parameter_options(fn):
    """Add ``--preset``, ``--config``, ``--set``, ``--json``, ``--quiet``; pass ``params``."""

    @click.option("--preset", default="baseline", show_default=True,
                  help=f"Named parameter set ({', '.join(presets.names())}).")
    @click.option("--config", "config", type=click.Path(dir_okay=False),
                  help="TOML file of parameters (flat, or under [parameters]); applied "
                  "over the preset.")
    @click.option("--set", "sets", multiple=True, metavar="SYM=VALUE", help=SET_HELP)
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
    @click.option("--quiet", is_flag=True, help="No progress output.")
    @functools.wraps(fn)
    def wrapper(*args, preset, config, sets, as_json, quiet, **kwargs):
        params = resolve_parameters(preset, config, sets)
        return fn(*args, params=params, as_json=as_json, quiet=quiet, **kwargs)

    return wrapper


def resolve_parameters(preset: str, config: str | None, sets) -> JointParameters:
    """Preset, then TOML file, then ``--set`` overrides (validated once at the end)."""
    base = presets.get(preset)
    if config:
        base = load_toml(config, base)
    changes = dict(parse_assignment(s) for s in sets)
    return base.replace(**changes) if changes else base


def emit_json(obj) -> None:
    """The one JSON object a ``--json`` command prints on stdout."""
    sys.stdout.write(dumps(obj) + "\n")


def info(quiet: bool, message: str) -> None:
    """Progress or notes: stderr, unless ``--quiet``."""
    if not quiet:
        click.echo(message, err=True)


def show_progress(quiet: bool) -> bool:
    """Progress bars only on a terminal and without ``--quiet``."""
    return (not quiet) and sys.stderr.isatty()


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


def check_outputs(out_path: str | None = None, plot_path: str | None = None) -> None:
    """Check ``--out`` (data) and ``--plot`` (figure) file names together."""
    check_suffix(out_path, DATA_SUFFIXES, "--out")
    check_suffix(plot_path, PLOT_SUFFIXES, "--plot")


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically."""
    from ..io import atomic_write

    check_suffix(path, PLOT_SUFFIXES, "--plot")
    suffix = path.rsplit(".", 1)[-1].lower()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=130, bbox_inches="tight",
                                               format=suffix))
