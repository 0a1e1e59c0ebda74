"""``clampband capacity``: the joint's axial-force / bending-moment capacity envelope."""

from __future__ import annotations

import math

import click

from .options import PathType, check_outputs, emit_json, info, parameter_options, save_figure


@click.command("capacity")
@parameter_options
@click.option("--sectors", type=int, default=32, show_default=True,
              help="Circumferential sectors of the joint (3..4096).")
@click.option("--axial", "axial", default=None, metavar="A:B:STEP|V1,V2,...",
              help="Axial loads (N, tension > 0); default 50 levels from -T_max/2 to T_max "
              "(T_max: the wedge's slip-out load under axial tension alone).")
@click.option("--direction", "direction_deg", type=float, default=0.0, show_default=True,
              help="Plane of bending, from sector 1 (deg).")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the envelope in the F-M plane (PNG/SVG/PDF).")
def capacity_command(params, as_json, quiet, sectors, axial, direction_deg, plot_path):
    """Bending moment at gap onset, slip onset and slip-out against axial load.

    The joint in SECTORS equal circumferential sectors under a rigid payload,
    each with the static joint model of Eq. (23) and its shell; axial load
    first, then the moment. Beside each level: the line-load formula
    N(theta) = F/(2 pi R0) + M cos(theta)/(pi R0^2) of a ring that stays linear.
    """
    from .. import api

    check_outputs(plot_path=plot_path)
    loads = None if axial is None else api.parse_loads(axial, "--axial", "N")
    env = api.capacity_envelope(params, sectors, loads, direction_deg)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(env.plot(), plot_path)
    if as_json:
        emit_json(env.to_json())
        return
    lv = env.levels
    circ = 2.0 * math.pi * params.R0
    info(quiet, f"{env.sectors} sectors; line loads (N/m): gap onset {lv.gap_onset:.5g}, "
         f"slip onset {lv.slip_onset:.5g}, slip-out {lv.ultimate:.5g} (axial alone: "
         f"{lv.gap_onset * circ:.5g}, {lv.slip_onset * circ:.5g}, {lv.ultimate * circ:.5g} N)")
    for note in env.notes:
        info(quiet, f"note: {note}")

    def cell(v):
        return f"{v:12.5g}" if math.isfinite(v) else f"{'-':>12}"

    click.echo(f"{'F [N]':>12} {'M_gap [Nm]':>12} {'M_slip [Nm]':>12} {'M_ult [Nm]':>12}"
               f" {'(linear)':>12}")
    for i, F in enumerate(env.axial_N):
        click.echo(f"{F:12.5g} {cell(env.moment['gap_onset'][i])} "
                   f"{cell(env.moment['slip_onset'][i])} {cell(env.moment['ultimate'][i])} "
                   f"{cell(env.moment_linear['ultimate'][i])}")


COMMANDS = [capacity_command]
