"""``clampband reproduce``: the reproduction report (the README's main job)."""

from __future__ import annotations

import click

from .options import emit_json, info, parameter_options


@click.command("reproduce")
@parameter_options
@click.option("--out", "out_dir", default="report", show_default=True,
              type=click.Path(file_okay=False), help="Report folder (index.html inside).")
@click.option("--quick", is_flag=True, help="Coarse grids (about 2 minutes).")
@click.option("--method", default="time", show_default=True,
              help="Steady-state solver for the sweeps (time or exact).")
def reproduce_command(params, as_json, quiet, out_dir, quick, method):
    """Run every paper item and write DIR/index.html with figures, data and a summary."""
    import matplotlib

    from ..report.reproduce import reproduce
    from ..solvers.base import get_solver

    matplotlib.use("Agg")
    try:
        get_solver(method)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--method") from None
    ctx = click.get_current_context()
    preset = ctx.params.get("preset", "baseline")

    def progress(i, n, title):
        info(quiet, f"[{i + 1}/{n}] {title} ...")

    result = reproduce(params, out_dir, preset=preset, quick=quick, method=method,
                       progress=progress)
    failed = result.failed
    if as_json:
        emit_json({"index": str(result.index), "seconds": result.seconds,
                   "sections": [{"key": s.key, "title": s.title, "failed": bool(s.error),
                                 "error": s.error, "seconds": s.seconds}
                                for s in result.sections]})
    else:
        click.echo(f"report written to {result.index} in {result.seconds:.0f} s")
    for s in failed:
        info(False, f"section failed: {s.title}: {s.error.splitlines()[-1]}")
    if failed:
        raise click.exceptions.Exit(1)


COMMANDS = [reproduce_command]
