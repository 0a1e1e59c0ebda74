"""``clampband branch``: continuation of the frequency response, stable and unstable."""

from __future__ import annotations

import math

import click

from .options import (
    PathType,
    announce_kernels,
    check_outputs,
    emit_json,
    info,
    parameter_options,
    save_figure,
    structure_options,
)


@click.command("branch")
@parameter_options
@click.option("--method", type=click.Choice(["hbm", "shooting"]), default="hbm",
              show_default=True,
              help="hbm: harmonic balance (AFT; stability: see --stability); shooting: exact "
                   "return map "
                   "(no truncation, Floquet multipliers of the monodromy).")
@click.option("--from", "f_from", type=float, default=20.0, show_default=True,
              help="Start frequency (Hz).")
@click.option("--to", "f_to", type=float, default=600.0, show_default=True,
              help="End frequency (Hz).")
@click.option("--harmonics", "-H", type=int, default=None,
              help="Harmonics of the excitation frequency kept by HBM (default 10; the "
                   "period-k branch uses k H harmonics of f/k).")
@click.option("--stability", type=click.Choice(["auto", "hill", "monodromy"]), default="auto",
              show_default=True,
              help="hbm: how the Floquet multipliers of each orbit are computed. monodromy: "
                   "the exact one-period map from the orbit's state (needs mu = 0 or the "
                   "sign law); hill: Hill's method; auto: monodromy where it applies.")
@click.option("--no-subharmonics", is_flag=True,
              help="Do not switch to the period-2 branches at period doublings.")
@click.option("--sweep-step", type=float, default=None,
              help="Also run a stepped-sine sweep (time solver) with this step (Hz) and draw "
                   "its points on the plot (default with --plot: 5 Hz).")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the figure (stable solid, unstable dashed, sweep points on top).")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the branches as data (.nc, .csv or .json).")
@structure_options(outputs=False)
def branch_command(params, as_json, quiet, method, f_from, f_to, harmonics, stability,
                   no_subharmonics, sweep_step, plot_path, out_path, payload, adapter,
                   excitation):
    """Branches of periodic solutions over a frequency range, with folds and doublings."""
    from .. import api

    for name, v in (("--from", f_from), ("--to", f_to)):
        if not (v > 0 and math.isfinite(v)):
            raise click.BadParameter(f"{name} {v}: must be > 0 Hz and finite")
    if f_to <= f_from:
        raise click.BadParameter(f"--from {f_from:g} --to {f_to:g}: need FROM < TO")
    if harmonics is not None:
        if method != "hbm":
            raise click.BadParameter("--harmonics applies to --method hbm only")
        try:
            api.check_harmonics(harmonics)
        except ValueError as exc:
            raise click.BadParameter(str(exc), param_hint="--harmonics") from None
    if stability != "auto" and method != "hbm":
        raise click.BadParameter("--stability applies to --method hbm only")
    if sweep_step is not None and not (0 < sweep_step <= f_to - f_from):
        raise click.BadParameter(f"--sweep-step {sweep_step}: must be in (0, TO - FROM]")
    check_outputs(out_path, plot_path)
    coupled = payload is not None or adapter is not None
    if coupled:
        if sweep_step is not None:
            raise click.BadParameter("--sweep-step applies to the paper's system only")
        api.check_coupled(params, payload, adapter)
    info(quiet, f"continuing {f_from:g}..{f_to:g} Hz by {method} ...")
    announce_kernels(quiet, "exact" if method == "shooting" else "hbm")
    bs = api.branches(params, f_from, f_to, method, harmonics,
                      follow_subharmonics=not no_subharmonics, payload=payload,
                      adapter=adapter, stability=stability, excitation=excitation)
    sweep = None
    if (plot_path or sweep_step) and not coupled:
        import numpy as np

        step = sweep_step or 5.0
        grid = f_from + step * np.arange(int(math.floor((f_to - f_from) / step + 1e-9)) + 1)
        info(quiet, f"stepped-sine sweep, {len(grid)} points each way ...")
        sweep = api.sweep(params, grid, "both", "time", parallel=False, excitation=excitation)
    if out_path:
        from ..io import save_dataset

        save_dataset(bs.to_xarray(), out_path)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(bs.plot(sweep=sweep), plot_path)
    out = bs.to_json()
    if sweep is not None:
        out["sweep"] = {"frequency_hz": sweep.frequency_hz.tolist(), "jumps_hz": sweep.jumps_hz,
                        "period_changes_hz": sweep.period_changes_hz}
    early = [b for b in bs.branches if b.ended_early]
    if as_json:
        emit_json(out)
        _fail_on_early_ends(early)
        return
    how = "" if bs.harmonics is None else f" (H = {bs.harmonics}, stability by " + ", ".join(
        sorted({str(b.extra.get("stability_method", "?")) for b in bs.branches})) + ")"
    click.echo(f"{method}{how}, "
               f"{f_from:g}..{f_to:g} Hz: {len(bs.branches)} branches, "
               f"{sum(len(b.value) for b in bs.branches)} points, {bs.wall_time_s:.2f} s")
    for b in bs.branches:
        click.echo(f"  period-{b.period_multiple}: {len(b.value)} points, "
                   f"{b.value.min():.6g}..{b.value.max():.6g} Hz, "
                   f"{int(b.stable.sum())} stable; end: {b.end_reason}")
    click.echo(f"  folds (Hz): {', '.join(f'{v:.4f}' for v in bs.folds_hz) or 'none'}")
    click.echo(f"  period doublings (Hz): "
               f"{', '.join(f'{v:.4f}' for v in bs.period_doublings_hz) or 'none'}")
    if bs.neimark_sacker_hz:
        click.echo(f"  Neimark-Sacker (Hz): {', '.join(f'{v:.4f}' for v in bs.neimark_sacker_hz)}")
    if sweep is not None:
        click.echo(f"  sweep jumps (Hz): {', '.join(f'{j:g}' for j in sweep.jumps_hz) or 'none'}"
                   f"; period changes (Hz): "
                   f"{', '.join(f'{j:g}' for j in sweep.period_changes_hz) or 'none'}")
    for n in bs.notes:
        click.echo(f"  note: {n}")
    _fail_on_early_ends(early)


def _fail_on_early_ends(early) -> None:
    """Exit 1 after the outputs when a branch was not followed to its end: a numerical
    failure, not a result (its special points beyond the failure are unknown). The
    outputs keep the branch with its ``end_reason``."""
    if early:
        click.echo(f"error: {len(early)} branch(es) ended before a bound (flagged in the "
                   "outputs: end_reason, ended_early): "
                   + "; ".join(f"period-{b.period_multiple}: {b.end_reason}" for b in early),
                   err=True)
        raise click.exceptions.Exit(1)


COMMANDS = [branch_command]
