"""``clampband static``: Eq. (23) through a load cycle (Sec. 4, Fig. 11)."""

from __future__ import annotations

import warnings

import click

from ..progress import Progress
from ..static import load_cycle
from .options import PathType, emit_json, info, parameter_options, save_figure, show_progress


@click.command("static")
@parameter_options
@click.option("--load-max", type=float, default=None,
              help="Maximum axial tension T (N); default 0.95 T_max of the parameter set.")
@click.option("--compression-max", type=float, default=None,
              help="Maximum axial compression (N); default equal to --load-max.")
@click.option("--points", type=int, default=100, show_default=True,
              help="Load points per phase.")
@click.option("--cycles", type=int, default=1, show_default=True, help="Load cycles.")
@click.option("--moment", "moment", type=float, default=None, metavar="M_NM",
              help="Beyond the paper: a bending moment (N m) after the axial load --axial; "
              "prints the line load, opening and state of every sector instead of the "
              "load cycle.")
@click.option("--axial", "axial", type=float, default=0.0, show_default=True,
              help="With --moment: the axial load (N, tension > 0), applied first.")
@click.option("--sectors", type=int, default=32, show_default=True,
              help="With --moment: circumferential sectors of the joint (3..4096).")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the Fig. 11 analogue, or with --moment the line load against the "
              "angle (PNG/SVG/PDF).")
def static_command(params, as_json, quiet, load_max, compression_max, points, cycles,
                   moment, axial, sectors, plot_path):
    """Relative axial displacement Z_R versus axial load T through load cycles, Eq. (23).

    With --moment: the joint in sectors under the axial load, then the moment.
    """
    from ..coefficients import slip_capacity_T_max
    from .options import check_outputs

    check_outputs(plot_path=plot_path)
    if moment is not None:
        _bending(params, as_json, quiet, axial, moment, sectors, plot_path)
        return
    if load_max is None:
        load_max = 0.95 * slip_capacity_T_max(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with Progress(4 * points * cycles, "load points", enabled=show_progress(quiet)
                      and points * cycles >= 10_000) as bar:
            result = load_cycle(params, load_max, compression_max, points, cycles, bar)
    for msg in result.warnings:
        info(False, f"warning: {msg}")
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(result.plot(), plot_path)
    if as_json:
        emit_json(result.to_json())
        return
    info(quiet, f"slip capacity T_max = {result.slip_capacity_N:.5g} N; "
         f"Z_R at zero load = {result.Z_R_at_zero_load:.4g} m "
         f"({'gap' if result.Z_R_at_zero_load > 0 else 'closed joint'})")
    click.echo(f"{'T [N]':>12} {'Z_R [m]':>14} {'extensometer [m]':>17}  phase / state")
    step = max(1, len(result.T) // 40)
    for i in range(0, len(result.T), step):
        click.echo(f"{result.T[i]:12.5g} {result.Z_R[i]:14.5g} {result.Z_R_extensometer[i]:17.5g}"
                   f"  {result.phase[i]} / {result.state[i]}")


def _bending(params, as_json, quiet, axial, moment, sectors, plot_path):
    """``static --moment``: the line load around the circumference."""
    from .. import api

    dist = api.line_load_distribution(params, axial, moment, sectors)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(dist.plot(), plot_path)
    if as_json:
        emit_json(dist.to_json())
        return
    d = dist.to_json()
    info(quiet, f"F = {axial:g} N, M = {moment:g} N m, {dist.sectors} sectors; margins of "
         f"the most loaded sector (N/m): gap {d['margin_gap_N_per_m']:.5g}, slip "
         f"{d['margin_slip_N_per_m']:.5g}, slip-out {d['margin_ultimate_N_per_m']:.5g}")
    for line in dist.limit_lines():
        click.echo(line)
    click.echo(f"{'theta [deg]':>12} {'p [N/m]':>12} {'linear [N/m]':>13} {'Z_R [m]':>12}"
               "  state")
    for th, p, lin, z, st in zip(d["theta_deg"], d["line_load_N_per_m"],
                                 d["line_load_linear_N_per_m"], d["Z_R_m"], d["state"]):
        click.echo(f"{th:12.4g} {p:12.5g} {lin:13.5g} {z:12.4g}  {st}")


COMMANDS = [static_command]
