"""``clampband static``: Eq. (23) through a load cycle (Sec. 4, Fig. 11)."""

from __future__ import annotations

import warnings

import click

from ..static import load_cycle
from .options import emit_json, info, parameter_options, save_figure


@click.command("static")
@parameter_options
@click.option("--load-max", type=float, default=None,
              help="Maximum axial tension T (N); default 0.95 T_max of the parameter set.")
@click.option("--compression-max", type=float, default=None,
              help="Maximum axial compression (N); default equal to --load-max.")
@click.option("--points", type=int, default=100, show_default=True,
              help="Load points per phase.")
@click.option("--cycles", type=int, default=1, show_default=True, help="Load cycles.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Write the Fig. 11 analogue (PNG/SVG/PDF).")
def static_command(params, as_json, quiet, load_max, compression_max, points, cycles,
                   plot_path):
    """Relative axial displacement Z_R versus axial load T through load cycles, Eq. (23)."""
    from ..coefficients import slip_capacity_T_max
    from .options import check_outputs

    check_outputs(plot_path=plot_path)
    if load_max is None:
        load_max = 0.95 * slip_capacity_T_max(params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = load_cycle(params, load_max, compression_max, points, cycles)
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


COMMANDS = [static_command]
