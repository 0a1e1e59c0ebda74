"""``clampband sine``: response to a launch-vehicle sine spec, margins and notching."""

from __future__ import annotations

import math

import click
import numpy as np

from .options import (
    PathType,
    announce_kernels,
    check_outputs,
    emit_json,
    exit_if_failed,
    info,
    parameter_options,
    save_figure,
    show_progress,
    structure_options,
)


def _load_spec(text: str):
    from .. import api
    from ..examples import resolve

    if text == "paper":
        return api.sine_spec("paper")
    return api.sine_spec(resolve(text, "spec", "--spec", extra=("paper",)))


def _load_limits(text: str | None):
    """Limits from a file or a shipped name (``default``); None without ``--limits``."""
    if not text:
        return None
    from .. import api
    from ..examples import resolve

    return api.sine_limits(resolve(text, "limits", "--limits"))


@click.command("sine")
@parameter_options
@click.option("--spec", "spec_path", required=True, metavar="FILE.toml|NAME",
              help="Sine spec: TOML with [[band]] tables (f_lo_hz, f_hi_hz, level, unit = "
                   "g | m/s^2 | mm | m); or 'paper' for the paper's 1 mm, 20-600 Hz; or a "
                   "shipped example: 'acceptance', 'qualification'.")
@click.option("--sweep-rate", type=float, default=2.0, show_default=True,
              metavar="OCT_PER_MIN", help="Sweep rate of the swept-sine simulation.")
@click.option("--stepped", "stepped_only", is_flag=True,
              help="Stepped sine only: skip the swept time simulation.")
@click.option("--direction", type=click.Choice(["up", "down", "both"]), default="both",
              show_default=True, help="Sweep direction(s) of the swept simulation.")
@click.option("--limits", "limits_path", type=PathType(dir_okay=False),
              metavar="FILE.toml|NAME",
              help="Response limits (payload_g, interface_force_kN, zr_max_mm), or 'default' "
                   "for the shipped example: compute the notched input; the swept simulation "
                   "then uses it.")
@click.option("--points-per-octave", type=int, default=48, show_default=True,
              help="Stepped-sine grid density.")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the response plot (.png, .svg, .pdf).")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the results as data (.nc).")
@click.option("--worst-case", is_flag=True,
              help="Margins from the largest stable response at each frequency (every "
                   "coexisting steady state is searched, e.g. subharmonics a stepped sine "
                   "does not reach) instead of the stepped sine's; costs an attractor "
                   "search per frequency. Notching stays on the stepped sine.")
@click.option("--worst-case-samples", type=int, default=32, show_default=True,
              help="With --worst-case: initial states of the search at each frequency.")
@click.option("--axis", type=click.Choice(["axial", "lateral", "both"]), default="axial",
              show_default=True,
              help="Beyond the paper: the axis of the base input; lateral and both run the "
                   "sector model with the payload rocking (stepped and swept sine; "
                   "--sectors).")
@click.option("--sectors", type=int, default=16, show_default=True,
              help="With --axis lateral|both: circumferential sectors (3..4096).")
@structure_options()
def sine_command(params, as_json, quiet, spec_path, sweep_rate, stepped_only, direction,
                 limits_path, points_per_octave, plot_path, out_path, worst_case,
                 worst_case_samples, axis, sectors, payload, adapter, outputs):
    """Payload and joint response to a sine spec (stepped and swept), margins, notching."""
    from .. import api

    if payload or adapter or outputs:
        if axis != "axial":
            raise click.BadParameter("--payload/--adapter: the axisymmetric joint, --axis "
                                     "axial only")
        _coupled_sine(params, as_json, quiet, spec_path, direction, limits_path, worst_case,
                      points_per_octave, plot_path, out_path, payload, adapter, outputs)
        return
    if axis != "axial":
        _bending_sine(params, as_json, quiet, spec_path, direction, limits_path, worst_case,
                      points_per_octave, plot_path, out_path, axis, sectors, sweep_rate,
                      stepped_only)
        return

    _check_sweep_rate(sweep_rate)
    if not 4 <= points_per_octave <= 1000:
        raise click.BadParameter(f"--points-per-octave {points_per_octave}: allowed 4..1000")
    if not 1 <= worst_case_samples <= 100_000:
        raise click.BadParameter(f"--worst-case-samples {worst_case_samples}: allowed "
                                 "1..100000")
    if out_path and not out_path.lower().endswith(".nc"):
        raise click.BadParameter(f"--out {out_path}: use a .nc file name")
    check_outputs(plot_path=plot_path)
    from .options import check_writable

    check_writable(out_path, "--out")
    spec = _load_spec(spec_path)
    limits = _load_limits(limits_path)
    progress = show_progress(quiet)
    grid = api.sine_grid(spec, points_per_octave)
    info(quiet, f"spec '{spec.name}': {spec.f_min_hz:g}-{spec.f_max_hz:g} Hz, "
                f"{len(spec.bands)} band(s); stepped sine on {grid.size} frequencies ...")
    announce_kernels(quiet, "exact", *(() if stepped_only else ("time",)))
    stepped = [api.stepped_sine(params, spec, grid, d) for d in ("up", "down")]
    wc = None
    if worst_case:
        info(quiet, f"worst case: attractor search at {grid.size} frequencies, "
                    f"{worst_case_samples} samples each ...")
        wc = api.worst_case_sine(params, spec, grid, worst_case_samples,
                                 seed_responses=stepped, progress=progress)
    nres = None
    if limits is not None:
        nres = api.notch(params, spec, limits, grid, "up", progress=progress)
        info(quiet, f"notching: {len(nres.notches)} notch(es), {nres.iterations} steady states")
    swept = []
    if not stepped_only:
        for f_edge, jump in spec.discontinuities():
            info(quiet, f"note: the spec level steps by {100 * jump:+.2g} % at {f_edge:g} Hz; in "
                        "the swept simulation that is a base displacement step, which rings "
                        "the payload mode (put band edges at the crossover frequency)")
        drive = nres.notched_spec() if nres is not None else spec
        dirs = ("up", "down") if direction == "both" else (direction,)
        dur = api.sine_sweep_duration(spec, sweep_rate)
        for d in dirs:
            info(quiet, f"swept sine {d} at {sweep_rate:g} oct/min: {dur:.1f} s simulated "
                        f"({'notched input' if nres is not None else 'spec input'}) ...")
            swept.append(api.swept_sine(params, drive, sweep_rate, d, progress=progress))
    if out_path:
        from ..io import save_dataset

        ds = _dataset(stepped, swept, nres, spec)
        if wc is not None:
            w = wc.to_xarray()
            ds = ds.merge(w[[v for v in w.data_vars if v not in ("status", "message")]]
                          .rename({v: f"worst_case_{v}" for v in w.data_vars
                                   if v not in ("status", "message")}),
                          combine_attrs="override")
        ds.attrs["margins_from"] = _margins_from(wc)
        save_dataset(ds, out_path)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        from ..plotting.sine import plot_sine

        fig = plot_sine(stepped, swept, nres, limits,
                        title=f"{spec.name}: {spec.description}"[:110])
        save_figure(fig, plot_path)
    result = _json(stepped, swept, nres, spec)
    result["margins_from"] = _margins_from(wc)
    if wc is not None:
        result["stepped_up_margins"] = stepped[0].min_margins()
        result.update(wc.min_margins())  # the reported margins are the worst case's
        result["worst_case"] = {k: v for k, v in wc.to_json().items() if k != "kind"}
        result["worst_case"]["period_multiple"] = wc.data["period_multiple"].astype(
            int).tolist()
        result["worst_case"]["n_attractors"] = wc.data["n_attractors"].astype(int).tolist()
    if as_json:
        emit_json(result)
    else:
        _print(result, stepped, swept, nres)
        if wc is not None:
            click.echo(f"worst case: largest stable response at each frequency "
                       f"({wc.attrs['samples']} samples, k <= {wc.attrs['kmax']}, "
                       f"{wc.wall_time_s:.1f} s); coexisting responses at "
                       f"{int(np.sum(wc.data['n_attractors'] > 1))} of {wc.frequency_hz.size} "
                       "frequencies")
            _summary(wc, "  worst")
        click.echo(f"margins from: {result['margins_from']}")
    n_failed = (sum(r.n_failed() for r in stepped) + (nres.n_failed() if nres else 0)
                + (wc.n_failed() if wc is not None else 0))
    n_total = (sum(r.frequency_hz.size for r in stepped) + (nres.factor.size if nres else 0)
               + (wc.frequency_hz.size if wc is not None else 0))
    exit_if_failed(n_failed, n_total, "stepped-sine points")


def _check_stepped_only(limits_path, worst_case, points_per_octave, out_path, plot_path,
                        where: str) -> None:
    """The options of a stepped-sine-only path (sector model, structures), checked."""
    from .options import check_writable

    if limits_path or worst_case:
        raise click.BadParameter(f"--limits and --worst-case apply to {where}")
    if not 4 <= points_per_octave <= 1000:
        raise click.BadParameter(f"--points-per-octave {points_per_octave}: allowed 4..1000")
    if out_path and not out_path.lower().endswith(".nc"):
        raise click.BadParameter(f"--out {out_path}: use a .nc file name")
    check_outputs(plot_path=plot_path)
    check_writable(out_path, "--out")


def _write_stepped(resp, spec, out_path, plot_path, as_json) -> list:
    """Data, figure and JSON (with the spec) of a stepped-sine result; its failed points."""
    if out_path:
        from ..io import save_dataset

        save_dataset(resp.to_xarray(), out_path)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(resp.plot(), plot_path)
    if as_json:
        out = resp.to_json()
        out["spec"] = spec.to_json()
        emit_json(out)
    return resp.failed_points()


def _coupled_sine(params, as_json, quiet, spec_path, direction, limits_path, worst_case,
                  points_per_octave, plot_path, out_path, payload, adapter, outputs):
    """``sine --payload/--adapter``: the stepped sine of the joint between structures."""
    from .. import api

    _check_stepped_only(limits_path, worst_case, points_per_octave, out_path, plot_path,
                        "the paper's rigid payload only")
    api.check_coupled(params, payload, adapter, outputs)
    spec = _load_spec(spec_path)
    grid = api.sine_grid(spec, points_per_octave)
    info(quiet, f"spec '{spec.name}': stepped sine of the coupled structures on {grid.size} "
                "frequencies (no swept simulation for them yet)")
    announce_kernels(quiet, "time")
    resp = api.coupled_sine(params, spec, grid, payload, adapter, outputs, direction,
                            progress=show_progress(quiet))
    failed = _write_stepped(resp, spec, out_path, plot_path, as_json)
    if not as_json:
        for sw in resp.sweeps:
            ok = sw.converged
            for i, o in enumerate(resp.outputs):
                a = np.where(ok, sw.output_acceleration_m_s2[:, i], np.nan)
                j = int(np.nanargmax(a)) if ok.any() else 0
                click.echo(f"{sw.direction}: {o} peak {a[j] / 9.80665:.4g} g at "
                           f"{sw.freqs[j]:.4g} Hz")
            if ok.any():
                click.echo(f"{sw.direction}: largest opening Z_R {np.nanmax(sw.opening_max_m):.4g}"
                           f" m, ring force {np.nanmax(sw.interface_force_N):.5g} N")
    exit_if_failed(len(failed), sum(sw.freqs.size for sw in resp.sweeps), "steady states")


def _check_sweep_rate(sweep_rate) -> None:
    if not (sweep_rate > 0 and math.isfinite(sweep_rate)):
        raise click.BadParameter(f"--sweep-rate {sweep_rate}: must be > 0 oct/min and finite")
    if sweep_rate < 0.05:
        raise click.BadParameter(f"--sweep-rate {sweep_rate}: below 0.05 oct/min the "
                                 "simulation runs for hours; use --stepped for the limit")


def _bending_sine(params, as_json, quiet, spec_path, direction, limits_path, worst_case,
                  points_per_octave, plot_path, out_path, axis, sectors, sweep_rate,
                  stepped_only):
    """``sine --axis lateral|both``: the stepped sine of the sector model under the spec,
    then (unless ``--stepped``) its swept sine in ``--direction``."""
    from .. import api

    _check_stepped_only(limits_path, worst_case, points_per_octave, out_path, plot_path,
                        "--axis axial only")
    if not stepped_only:
        _check_sweep_rate(sweep_rate)
    api.check_bending(params, sectors, axis)
    spec = _load_spec(spec_path)
    grid = api.sine_grid(spec, points_per_octave)
    progress = show_progress(quiet)
    info(quiet, f"spec '{spec.name}' on the {axis} axis, {sectors} sectors: stepped sine "
                f"on {grid.size} frequencies ...")
    announce_kernels(quiet, "time")
    resp = api.bending_sine(params, spec, grid, sectors, axis, direction, progress=progress)
    swept = None
    if not stepped_only:
        for f_edge, jump in spec.discontinuities():
            info(quiet, f"note: the spec level steps by {100 * jump:+.2g} % at {f_edge:g} Hz; "
                        "in the swept simulation that is a base displacement step")
        dur = api.sine_sweep_duration(spec, sweep_rate)
        info(quiet, f"swept sine {direction} at {sweep_rate:g} oct/min: {dur:.1f} s simulated "
                    "per direction ...")
        swept = api.bending_swept_sine(params, spec, sectors, axis, sweep_rate, direction,
                                       progress=progress)
    if out_path:
        from ..io import save_dataset

        save_dataset(_bending_dataset(resp, swept, spec), out_path)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        fig = (swept.plot(stepped=resp, title=f"{spec.name}: {axis} axis, {resp.sectors} "
                                              "sectors")
               if swept is not None else resp.plot())
        save_figure(fig, plot_path)
    if as_json:
        out = resp.to_json()
        out["spec"] = spec.to_json()
        if swept is not None:
            sj = swept.to_json()
            out["swept"] = {sw.pop("direction"): sw for sw in sj["sweeps"]}
        emit_json(out)
    else:
        lv = resp.levels
        for sw in resp.sweeps:
            f0, r0 = resp.rocking_peak(sw.direction) if sw.converged.any() else (math.nan,
                                                                                 math.nan)
            pmax = np.nanmax(sw.line_load_max) if sw.converged.any() else math.nan
            click.echo(f"stepped {sw.direction}: rocking peak {r0:.4g} deg at {f0:g} Hz; "
                       f"largest line load {pmax:.5g} N/m (gap onset {lv['gap_onset']:.5g}, "
                       f"slip onset {lv['slip_onset']:.5g}, slip-out {lv['ultimate']:.5g} "
                       "N/m)")
        for line in resp.capacity_lines():
            click.echo(f"  {line}")
        for sw in swept.sweeps if swept is not None else ():
            i = int(np.argmax(sw.rocking_deg))
            a = sw.attrs
            click.echo(f"swept {sw.direction} {a['rate_oct_per_min']:g} oct/min "
                       f"({a['duration_s']:.1f} s simulated, {a['cycles']} cycles, wall "
                       f"{sw.wall_time_s:.1f} s): rocking peak {sw.rocking_deg[i]:.4g} deg at "
                       f"{sw.freqs[i]:.4g} Hz; largest line load "
                       f"{np.max(sw.line_load_max):.5g} N/m")
        for line in swept.capacity_lines() if swept is not None else ():
            click.echo(f"  {line}")
    failed = resp.failed_points()
    exit_if_failed(len(failed), sum(sw.freqs.size for sw in resp.sweeps), "steady states")


def _bending_dataset(resp, swept, spec):
    """The stepped sine's Dataset and, beside it, the swept sine's (variables and their
    cycle-frequency dimensions prefixed ``swept_``)."""
    ds = resp.to_xarray()
    if swept is not None:
        sw = swept.to_xarray()
        names = {v: f"swept_{v}" for v in list(sw.data_vars) + [d for d in sw.dims
                                                                 if d != "sector"]}
        sw = sw.rename(names)
        ds = ds.merge(sw.drop_vars("theta"), combine_attrs="override")
        # (the levels, sectors and input are the stepped sine's: not repeated)
        ds.attrs.update({f"swept_{k}": v for k, v in sw.attrs.items() if k not in ds.attrs
                         and k not in ("spec",)})
    ds.attrs.update({"spec_name": spec.name, "spec_bands": spec.describe()})
    return ds


def _margins_from(wc) -> str:
    """Which response the reported margins come from (said in every output)."""
    if wc is None:
        return "stepped sine up (the response a stepped sweep reaches)"
    return ("worst case: largest stable response at each frequency (attractor search, "
            f"{wc.attrs['samples']} samples, k <= {wc.attrs['kmax']})")


def _json(stepped, swept, nres, spec) -> dict:
    up = stepped[0]
    out = {"spec": spec.to_json(), **up.capacities.to_json()}
    out.update({k: v for k, v in up.to_json().items()
                if k not in ("kind", "direction", "spec")})
    out["stepped_down"] = {k: v for k, v in stepped[1].to_json().items()
                           if k not in ("kind", "direction")}
    if nres is not None:
        out["notched_input_g"] = nres.notched_input_g.tolist()
        out["notching"] = nres.to_json()
        out["notched_response"] = {k: v for k, v in nres.notched.to_json().items()
                                   if k not in ("kind", "direction", "frequency_hz")}
    if swept:
        out["swept"] = {r.direction: r.to_json() for r in swept}
    return out


def _print(result, stepped, swept, nres) -> None:
    up = stepped[0]
    click.echo(f"stepped sine, {up.frequency_hz.size} frequencies ({up.wall_time_s:.2f} s)")
    click.echo(f"  {up.capacities.describe()}")
    _summary(up, "  up  ")
    _summary(stepped[1], "  down")
    if nres is not None:
        click.echo(f"notching ({nres.iterations} steady states, {nres.wall_time_s:.2f} s), "
                   f"limits: {nres.limits.describe()}")
        if not nres.notches:
            click.echo("  no notch needed: the response is within every limit")
        for n in nres.notches:
            click.echo(f"  notch {n.f_start_hz:.4g}-{n.f_end_hz:.4g} Hz, deepest "
                       f"{n.depth_dB:.1f} dB (x{n.depth_factor:.3f}) at {n.f_deepest_hz:.4g} Hz "
                       f"-> {n.input_g_at_deepest:.3g} g, limited by {n.limited_by}")
        _summary(nres.notched, "  notched")
    for r in swept:
        a = r.attrs
        click.echo(f"swept sine {r.direction} {a['rate_oct_per_min']:g} oct/min: "
                   f"{a['duration_s']:.1f} s simulated, {a['cycles']} cycles, "
                   f"{a['steps']} steps, wall {r.wall_time_s:.1f} s")
        _summary(r, "   ")


def _summary(r, lead) -> None:
    for line in r.summary_lines(lead):
        click.echo(line)


def _dataset(stepped, swept, nres, spec):
    import xarray as xr

    # the results' own Datasets, side by side: stepped along direction, the notched
    # input and response on the same grid, each swept sine on its own cycle frequencies
    ds = xr.concat([r.to_xarray() for r in stepped], dim="direction",
                   combine_attrs="override").assign_coords(direction=["up", "down"])
    if nres is not None:
        n = nres.to_xarray()
        ds = ds.merge(n[["notched_input_g", "notch_factor"]
                        + [v for v in n.data_vars if v.startswith("notched_")
                           and v != "notched_input_g"]], combine_attrs="override")
    for r in swept:
        dim = f"swept_{r.direction}_frequency"
        sw = r.to_xarray().rename({"frequency": dim})
        sw[dim].attrs["long_name"] = "cycle frequency of the swept sine"
        ds = ds.merge(sw.rename({v: f"swept_{r.direction}_{v}" for v in sw.data_vars}),
                      combine_attrs="override")
    caps = stepped[0].capacities
    ds.attrs = {"spec_name": spec.name, "spec_description": spec.description,
                "spec_bands": spec.describe(), **caps.to_json(), **stepped[0].limits.attrs(),
                **{f"param_{k}": v for k, v in stepped[0].attrs.items() if isinstance(v, str)}}
    return ds


COMMANDS = [sine_command]
