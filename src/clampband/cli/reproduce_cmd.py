"""``clampband reproduce``: the reproduction report (the README's main job)."""

from __future__ import annotations

import click

from .options import PathType, announce_kernels, emit_json, info, parameter_options


@click.command("reproduce")
@parameter_options
@click.option("--out", "out_dir", default="report", show_default=True,
              type=PathType(file_okay=False), help="Report folder (index.html inside).")
@click.option("--quick", is_flag=True,
              help="Coarse grids: the same sections in a shorter run.")
@click.option("--method", default="exact", show_default=True,
              help="Steady-state solver for the sweeps and time responses: exact "
                   "(piecewise-exact) or time (the paper's smoothed law, time-integrated).")
@click.option("--force", is_flag=True,
              help="Write the report's files into an --out folder that is not a previous "
                   "report (its other files are kept); without it such a folder is refused.")
@click.option("--data", "data", multiple=True, metavar="FILE[@LEVEL[,DIR]]",
              help="Measured sweeps of a sine test (UFF 58, CSV or NetCDF; repeatable, as "
                   "for 'clampband identify'): the report gains the section 'Identified "
                   "from the test'.")
@click.option("--unknowns", default="S,xi", show_default=True, metavar="SYM,SYM,...",
              help="With --data: the parameters to identify.")
@click.option("--channel", default=None, help="With --data: the response channel.")
def reproduce_command(params, as_json, quiet, out_dir, quick, method, force, data, unknowns,
                      channel):
    """Run every paper item and write DIR/index.html with figures, data and a summary.

    A section that needs a tool this machine lacks (CalculiX for the FE section) is
    marked "not run" with the install command, and the run still succeeds; a section
    that fails makes the command exit 1 after writing the rest of the report.
    """
    import matplotlib

    from .. import api
    from ..report.reproduce import check_report_folder, reproduce

    matplotlib.use("Agg")
    try:
        api.solver(method)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--method") from None
    import os

    from .options import check_writable

    check_writable(out_dir, "--out", folder=True)
    # the report is built beside DIR, then renamed to it
    check_writable(os.path.dirname(os.path.abspath(out_dir)), "--out", folder=True)
    check_report_folder(out_dir, force)  # before any computing
    test_data = ()
    if data:  # read and checked before any computing too
        from ..identification.forward import check_unknowns
        from ..testdata import read_data, select

        check_unknowns(unknowns)
        frfs = []
        for text in data:
            frfs += read_data(text)
        test_data = tuple(select(frfs, channel))
    ctx = click.get_current_context()
    preset = ctx.params.get("preset", "baseline")

    def progress(i, n, title):
        info(quiet, f"[{i + 1}/{n}] {title} ...")

    announce_kernels(quiet, "time", "exact", "hbm")
    result = reproduce(params, out_dir, preset=preset, quick=quick, method=method,
                       progress=progress, force=force, test_data=test_data,
                       identify_options={"unknowns": unknowns})
    failed = result.failed
    if as_json:
        emit_json({"index": str(result.index), "seconds": result.seconds,
                   "sections": [{"key": s.key, "title": s.title, "failed": bool(s.error),
                                 "error": s.error,
                                 "not_run": f"not run: {s.skipped}" if s.skipped else None,
                                 "seconds": s.seconds}
                                for s in result.sections]})
    else:
        click.echo(f"report written to {result.index} in {result.seconds:.0f} s")
    for s in result.skipped:
        info(quiet, f"section not run: {s.title}: {s.skipped}")
    for s in failed:
        info(False, f"section failed: {s.title}: {s.error.splitlines()[-1]}")
    if failed:
        raise click.exceptions.Exit(1)


COMMANDS = [reproduce_command]
