"""The ``clampband`` command: a thin layer over the library.

Every command takes the same parameter options (``--preset``, ``--config``,
``--set SYM=VALUE``), ``--json`` (one JSON object on stdout, nothing else
there) and ``--quiet``. Bad input ends with one line on stderr and exit
code 2; numerical failure with one line and exit code 1.

Commands live in small modules of this package, each exporting ``COMMANDS``;
:data:`COMMAND_MODULES` lists them.
"""

from __future__ import annotations

import importlib
import sys

import click

from ..parameters import ParameterError
from ..solvers.base import SolverError

COMMAND_MODULES = (
    "params_cmd",
    "static_cmd",
    "dynamics_cmd",
    "exact_cmd",
    "branch_cmd",
    "study_cmd",
    "fe_cmd",
    "sine_cmd",
    "reproduce_cmd",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="clampband")
def cli():
    """clampband: nonlinear dynamics of clamp band (Marman / V-band) joints.

    Implements Qin, Yan & Chu (J. Sound Vib., 2010): the joint model, its
    static load cycle, and the axial vibration of the jointed payload.
    """


def _register() -> None:
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue  # that part is not built (yet)
            raise
        for command in module.COMMANDS:
            cli.add_command(command)


_register()


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning errors into one line and an exit code."""
    try:
        rv = cli.main(args=argv, prog_name="clampband", standalone_mode=False)
        if isinstance(rv, int) and not isinstance(rv, bool):
            return rv  # click returns the code of an Exit raised by a command
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("error: aborted", err=True)
        return 130
    except click.UsageError as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        return 2
    except (ParameterError, ValueError) as exc:
        click.echo(f"error: {exc}", err=True)
        return 2
    except SolverError as exc:
        click.echo(f"error: {exc}", err=True)
        return 1
    except click.ClickException as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        return exc.exit_code
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
