"""``clampband attractors``: every stable steady state, basins, the bifurcation diagram."""

from __future__ import annotations

import click

from ..errors import SolverError
from .options import (
    PathType,
    announce_kernels,
    base_amplitude,
    check_outputs,
    check_suffix,
    emit_json,
    info,
    parameter_options,
    save_figure,
    sector_options,
    show_progress,
)

#: how the messages of the search's checks name its inputs here
OPTION_NAMES = {"samples": "--samples", "kmax": "--kmax", "seed": "--seed"}


def _reasons(sets) -> str:
    """Why the samples of attractor sets did not settle, with their counts."""
    total: dict[str, int] = {}
    for s in sets:
        for why, n in s.not_settled_reasons.items():
            total[why] = total.get(why, 0) + n
    return ", ".join(f"{n}: {why}" for why, n in total.items()) or "no reason recorded"


def _fmt_attractor(i, a, zr=True) -> str:
    ci = f"[{a.basin_ci[0]:.2f}, {a.basin_ci[1]:.2f}]"
    extra = ""
    if zr and "zr_min" in a.describe:
        extra = (f", z_r {a.describe['zr_min'] * 1e6:.3g}..{a.describe['zr_max'] * 1e6:.3g}"
                 " um")
    joint = a.capacity_text()
    return (f"  #{i}: k = {a.period_multiple}, amplitude {a.amplitude * 1e3:.4g} mm, "
            f"mean {a.mean * 1e3:.4g} mm{extra}, max |multiplier| {a.floquet_max_abs:.3f}, "
            f"basin {100 * a.basin_fraction:.1f} % {ci} ({a.found_by})"
            + (f"; {joint}" if joint else ""))


@click.command("attractors")
@parameter_options
@click.option("--freq", type=float, default=None,
              help="One excitation frequency (Hz): list its attractors (and map basins).")
@click.option("--freqs", default=None, metavar="A:B:STEP",
              help="A frequency grid (Hz): attractors at each, the diagram over the range.")
@click.option("--samples", type=int, default=None,
              help="Initial states per frequency (scrambled Sobol design); default 256 for "
                   "--freq, 64 for --freqs.")
@click.option("--kmax", type=int, default=6, show_default=True,
              help="Largest period multiple looked for (1/k subharmonics).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the design (same seed, same result).")
@click.option("--box-factor", type=float, default=5.0, show_default=True,
              help="Half-widths of the box of initial states, in units of the response scale "
                   "(linear amplitude, the from-rest response and its joint opening).")
@click.option("--continue", "do_continue", is_flag=True,
              help="With --freqs: continue every branch found (stable and unstable parts, "
                   "folds, period doublings).")
@click.option("--basin-grid", default=None, metavar="NxM",
              help="With --freq: map the basins on an N x M grid of initial states "
                   "(default 60x60 when --plot is given).")
@click.option("--basin-axes", default=None, metavar="A,B",
              help="The two state components of the basin slice (z, z_r, dz, dz_r; the "
                   "sector model's: z, phi, z_r1.., dz, dphi, ..); the others are the box "
                   "centre with zero velocities. Default z,z_r (sector model: phi,z_r1).")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="--freq: the basin map; --freqs: the diagram with the from-rest stepped "
                   "sine on top (.png, .svg, .pdf).")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the result as data (.json; with --freqs also .nc or .csv).")
@sector_options("3..31 the sector model (exact solver), needed for --input lateral|both.")
def attractors_command(params, as_json, quiet, freq, freqs, samples, kmax, seed, box_factor,
                       do_continue, basin_grid, basin_axes, plot_path, out_path, input_axes,
                       sectors, accel_g, excitation):
    """Every stable steady state at a frequency (basin shares), or over a frequency range.

    Measured here (benchmarks/attractors.py, 2 cores, warm kernels): one frequency with
    256 samples 0.6 s; --freqs 20:600:2 with 64 samples and --continue 55 s.

    Beyond the paper, --sectors N --input lateral|axial|both [--accel G] searches the joint
    under bending (the sector model with the exact solver); each attractor then carries
    the rocking amplitude, the largest line load and opening of the sectors.
    """
    from .. import api
    from .. import validation as V

    if (freq is None) == (freqs is None):
        raise click.UsageError("give exactly one of --freq F or --freqs A:B:STEP")
    if freq is not None:
        V.frequency("--freq", freq)
        if do_continue:
            raise click.BadParameter("--continue needs a range: use --freqs A:B:STEP")
        if out_path:
            check_suffix(out_path, ("json",), "--out")
    else:
        grid = api.parse_frequencies(freqs)
        if basin_grid:
            raise click.BadParameter("--basin-grid applies to --freq (one frequency)")
    samples = samples if samples is not None else (256 if freq is not None else 64)
    V.number("--box-factor", box_factor, 0.0)
    sector = input_axes != "axial" or sectors != 1 or accel_g is not None
    if sector:
        api.check_bending(params, sectors, input_axes, accel_g)
        model = api.sector_model(params, sectors, input_axes, accel_g=accel_g,
                                 box_factor=box_factor,
                                 amplitude_m=base_amplitude(excitation, accel_g))
        names = model.state_names
        default_axes = "phi,z_r1" if "phi" in names else "z,z_r1"
    else:
        model = None
        names, default_axes = api.STATE_NAMES, "z,z_r"
    # size (memory) and seed, before anything is allocated
    api.check_attractor_search(samples, kmax, seed, 1 if freq is not None else len(grid),
                               len(names), names=OPTION_NAMES)
    basin_axes = basin_axes or default_axes
    axes = tuple(a.strip() for a in basin_axes.split(","))
    if len(axes) != 2 or any(a not in names for a in axes) or axes[0] == axes[1]:
        raise click.BadParameter(f"--basin-axes {basin_axes}: give two different of "
                                 f"{', '.join(names)}, e.g. {default_axes}")
    if basin_grid:
        api.parse_basin_grid(basin_grid, "--basin-grid", len(names))
    check_outputs(out_path, plot_path)
    if model is None:
        model = api.joint_model(params, box_factor=box_factor, excitation=excitation)
    announce_kernels(quiet, "exact-assembled" if sector else "exact")
    if freq is not None:
        _one_frequency(model, freq, samples, kmax, seed, basin_grid, axes, plot_path,
                       out_path, as_json, quiet, sector)
    else:
        _range(model, grid, samples, kmax, seed, do_continue, plot_path, out_path, as_json,
               quiet, sector)


def _fmt_sector(i, a) -> str:
    """One attractor of the sector model: k, rocking, axial amplitude, line load, opening."""
    d = a.describe
    ci = f"[{a.basin_ci[0]:.2f}, {a.basin_ci[1]:.2f}]"
    joint = a.capacity_text(line_load=False)
    return (f"  #{i}: k = {a.period_multiple}, rocking {d['rocking_deg']:.4g} deg, axial "
            f"{d['z_amplitude_m'] * 1e3:.4g} mm, line load max "
            f"{d['line_load_max_N_per_m']:.5g} N/m (sector {d['line_load_max_sector']}), "
            f"Z_R max {d['opening_max_m'] * 1e6:.3g} um, max |multiplier| "
            f"{a.floquet_max_abs:.3f}, basin {100 * a.basin_fraction:.1f} % {ci} "
            f"({a.found_by})" + (f"; {joint}" if joint else ""))


def _sector_header(model) -> dict:
    """What the sector model's JSON says about the model searched."""
    return {"sectors": model.sectors, "input": model.input_axes,
            "accel_g": model.accel_g, "amplitude_m": model.amplitude_m,
            "response": model.state_names[model.response],
            "levels_N_per_m": model.levels()}


def _one_frequency(model, freq, samples, kmax, seed, basin_grid, axes, plot_path, out_path,
                   as_json, quiet, sector=False):
    from .. import api
    from ..io import atomic_write, dumps
    from ..progress import Progress

    info(quiet, f"searching attractors at {freq:g} Hz: {samples} samples, k <= {kmax} ...")
    with Progress(samples, "samples", enabled=show_progress(quiet)) as bar:
        res = api.find_attractors(model, freq, samples, kmax, seed, progress=bar)
    if not res.attractors:
        raise SolverError(f"no attractor found at {freq:g} Hz: none of the {res.samples} "
                          "samples (nor the state at rest) settled on a stable periodic "
                          f"response ({_reasons([res])}); try more --samples, a larger "
                          "--kmax or --box-factor")
    out = res.to_json(model)
    if sector:
        out = {**_sector_header(model), **out}
    basins = None
    if basin_grid or (plot_path and not sector):
        grid = basin_grid or "60x60"
        info(quiet, f"mapping basins on a {grid} grid of initial {axes[0]}, {axes[1]} ...")
        nx, ny = api.parse_basin_grid(grid, "--basin-grid", len(model.state_names))
        with Progress(nx * ny, "basin states", enabled=show_progress(quiet)) as bar:
            basins = api.basin_map(model, freq, axes, grid, kmax=kmax, samples=samples,
                                   seed=seed, progress=bar)
        out["basins"] = basins.to_json(model)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        if sector:
            from ..plotting.bending import plot_sector_attractors

            save_figure(plot_sector_attractors(res, model), plot_path)
        else:
            save_figure(basins.plot(), plot_path)
    if out_path:
        atomic_write(out_path, lambda tmp: tmp.write_text(dumps(out) + "\n"))
    if as_json:
        emit_json(out)
        return
    click.echo(f"{res.frequency_hz:g} Hz: {len(res.attractors)} stable steady state"
               f"{'s' if len(res.attractors) != 1 else ''} from {res.samples} samples "
               f"(k <= {kmax}), {res.not_settled} not settled, {res.wall_time_s:.2f} s"
               + (f"; {model.sectors} sectors, {model.input_axes} input" if sector else ""))
    fmt = _fmt_sector if sector else _fmt_attractor
    for i, a in enumerate(res.attractors):
        click.echo(fmt(i, a) + ("  <- from rest" if i == res.from_rest else ""))
    for line in res.capacity_lines():
        click.echo(f"  {line}")
    if res.not_settled_reasons:
        for why, n in res.not_settled_reasons.items():
            click.echo(f"  not settled ({n}): {why}")
    if basins is not None:
        shares = ", ".join(f"#{i} {100 * s:.0f} %" for i, s in enumerate(basins.shares()))
        click.echo(f"  basin slice {axes[0]} x {axes[1]}: {shares}")


def _range(model, grid, samples, kmax, seed, do_continue, plot_path, out_path, as_json, quiet,
           sector=False):
    from .. import api
    from ..progress import Progress

    info(quiet, f"searching attractors at {len(grid)} frequencies "
                f"{grid[0]:g}..{grid[-1]:g} Hz: {samples} samples each, k <= {kmax}"
                + (", then continuing every branch" if do_continue else "") + " ...")
    with Progress(len(grid), "frequencies", enabled=show_progress(quiet), unit="f") as bar:
        d = api.attractor_map(model, grid, samples, kmax, seed, continue_branches=do_continue,
                              progress=bar)
    if not any(s.attractors for s in d.sets):
        raise SolverError(f"no attractor found at any of the {len(grid)} frequencies "
                          f"{grid[0]:g}..{grid[-1]:g} Hz ({samples} samples each: "
                          f"{_reasons(d.sets)}); try more --samples, a larger --kmax or "
                          "--box-factor")
    sweep = None
    if plot_path and not sector:
        info(quiet, "from-rest stepped sine (exact) for the plot ...")
        sweep = api.sweep(model.params, grid, "both", "exact", parallel=False,
                          excitation=model.system.excitation)
    result = d.to_json(model)
    if sector:
        result = {**_sector_header(model), **result}
    if out_path:
        suffix = out_path.rsplit(".", 1)[-1].lower()
        if suffix == "json":
            from ..io import atomic_write, dumps

            atomic_write(out_path, lambda tmp: tmp.write_text(dumps(result) + "\n"))
        else:
            from ..io import save_dataset

            ds = d.to_xarray()
            if sector:
                ds.attrs.update({k: v for k, v in _sector_header(model).items()
                                 if isinstance(v, int | float | str)})
            save_dataset(ds, out_path)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        if sector:
            from ..plotting.bending import plot_sector_diagram
            from ..plotting.common import finish

            save_figure(finish(plot_sector_diagram(d, model)), plot_path)
        else:
            save_figure(d.plot(sweep=sweep), plot_path)
    if as_json:
        emit_json(result)
        return
    co = d.coexisting()
    click.echo(f"{grid[0]:g}..{grid[-1]:g} Hz, {len(grid)} frequencies: search "
               f"{d.search_time_s:.1f} s" + (f", continuation {d.continuation_time_s:.1f} s"
                                             if do_continue else ""))
    if co:
        click.echo(f"  coexisting stable responses at {len(co)} frequencies: "
                   f"{co[0][0]:g}..{co[-1][0]:g} Hz (up to {max(n for _, n in co)})")
    else:
        click.echo("  one stable response at every grid frequency")
    ks = sorted({a.period_multiple for s in d.sets for a in s.attractors})
    for k in ks:
        fs = [f for f, s in zip(d.frequencies_hz, d.sets)
              if any(a.period_multiple == k for a in s.attractors)]
        margin, at = d.slip_out_margin(k)
        click.echo(f"  k = {k}: attractors at {len(fs)} grid frequencies, "
                   f"{min(fs):g}..{max(fs):g} Hz"
                   + (f", smallest slip-out margin {margin:.4g} N/m (at {at:g} Hz)"
                      if margin == margin else ""))
    for line in d.capacity_lines():
        click.echo(f"  {line}")
    for row in d.branch_summary():
        span = row["frequency_span_hz"]
        click.echo(f"  branch {row['branch']}: k = {row['period_multiple']}, "
                   f"{span[0]:.6g}..{span[1]:.6g} Hz, {row['points']} points"
                   + (", closed" if row["closed"] else "")
                   + (f", folds {', '.join(f'{v:.4f}' for v in row['folds_hz'])} Hz"
                      if row["folds_hz"] else ""))
    for n in d.notes:
        click.echo(f"  note: {n}")


COMMANDS = [attractors_command]
