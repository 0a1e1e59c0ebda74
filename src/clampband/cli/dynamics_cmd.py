"""``clampband simulate``, ``frf`` and ``jump``: the dynamic response of Eq. (22)."""

from __future__ import annotations

import math

import click
import numpy as np

from .. import api
from ..progress import Heartbeat
from .options import (
    PathType,
    announce_kernels,
    base_amplitude,
    check_outputs,
    check_writable,
    emit_json,
    exit_if_failed,
    info,
    parameter_options,
    save_figure,
    sector_options,
    show_progress,
    structure_options,
)

UFF_SUFFIXES = (".uff", ".unv")


def _method_option(fn):
    return click.option("--method", default=None,
                        help="Steady-state solver: 'exact' (piecewise-exact, set-valued "
                             "friction, shooting with Floquet stability; the default of the "
                             "axisymmetric model) or 'time' (compiled Rosenbrock time "
                             "integration of the paper's smoothed law; the default with "
                             "--sectors/--input lateral and --payload/--adapter, where the "
                             "exact solver still leaves some points unsolved).")(fn)


def default_method(method: str | None, *, sectors: int = 1, input_axes: str = "axial",
                   accel_g=None, structures: bool = False) -> str:
    """``--method`` as given, or the default for the model the options choose.

    The exact solver answers every point of the axisymmetric model's sweeps, studies and
    presets (``benchmarks/no_failed_points.py``: 0 failed), 20-600 Hz in 1.7 s against
    the time integrator's 50 s; on the structures it still fails at some points (9 of 468
    in that benchmark) and a 16-sector lateral sweep stalls near the rocking resonance,
    so those models keep the time integrator.
    """
    if method is not None:
        return method
    axisymmetric = sectors == 1 and input_axes == "axial" and accel_g is None
    return "exact" if axisymmetric and not structures else "time"


def _check_method(method: str) -> None:
    try:
        api.solver(method)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--method") from None


def _settings(rtol, tol, method="time", budget=None):
    """The solver settings of the accuracy options, in the names of ``method``'s solver.

    ``--tol`` is the steady-state tolerance: ``tol`` of the time solver's return map,
    ``newton_tol`` of the exact solver's shooting; ``--rtol`` and ``--budget`` (the
    wall-clock budget ``max_wall_s`` of each steady state) exist for the time solver
    only (the exact solver is bounded by its step budget ``max_steps``).
    """
    s = {}
    options = api.solver(method).OPTIONS
    if rtol is not None:
        if "rtol" not in options:
            raise click.BadParameter(f"--rtol applies to --method time only (the {method} "
                                     "solver has no integrator tolerance)", param_hint="--rtol")
        if not (0 < rtol < 1e-2):
            raise click.BadParameter(f"--rtol {rtol}: allowed (0, 1e-2)", param_hint="--rtol")
        s["rtol"] = rtol
    if tol is not None:
        if not (0 < tol < 1e-1):
            raise click.BadParameter(f"--tol {tol}: allowed (0, 0.1)", param_hint="--tol")
        s["newton_tol" if "newton_tol" in options else "tol"] = tol
    if budget is not None:
        if "max_wall_s" not in options:
            raise click.BadParameter(f"--budget applies to --method time only (the {method} "
                                     "solver is bounded by its step budget, setting max_steps)",
                                     param_hint="--budget")
        if not (0 < budget < 1e9):
            raise click.BadParameter(f"--budget {budget}: allowed (0, 1e9) s",
                                     param_hint="--budget")
        s["max_wall_s"] = budget
    return s


def _contact_option(fn):
    return click.option("--contact", "contact_path", type=PathType(dir_okay=False),
                        help="Identified contact law (.json/.nc from 'clampband fe identify') "
                             "in place of R_f = R_f0, r_c = 0 and Eq. (14)'s k_p.")(fn)


def _load_contact(path):
    if not path:
        return None
    from pathlib import Path

    if not Path(path).is_file():
        raise click.BadParameter(f"--contact {path}: no such file")
    from ..fe.identified import IdentifiedContact

    try:
        return IdentifiedContact.load(path)
    except Exception as exc:  # noqa: BLE001  (any unreadable file is bad input)
        raise click.BadParameter(f"--contact {path}: not a contact law ({exc})") from None


def _accuracy_options(fn):
    fn = click.option("--rtol", type=float, default=None,
                      help="Integrator relative tolerance (time method; default 3e-5).")(fn)
    fn = click.option("--tol", type=float, default=None,
                      help="Steady-state tolerance: time method, return map relative to Z_H "
                           "(default 1e-5); exact method, shooting residual (newton_tol, "
                           "default 1e-9).")(fn)
    fn = click.option("--budget", type=float, default=None, metavar="SECONDS",
                      help="Wall-clock budget of each steady state (time method; default "
                           "300 s); when it runs out the command says so and exits 1.")(fn)
    return fn


def _start_options(fn):
    fn = click.option("--samples", "start_samples", type=int, default=64, show_default=True,
                      help="With --start-k / --start-attractor: initial states of the "
                           "attractor search at --start-freq (as 'clampband attractors').")(fn)
    fn = click.option("--start-freq", type=float, default=None, metavar="F",
                      help="Frequency (Hz) at which the starting attractor is searched.")(fn)
    fn = click.option("--start-attractor", type=int, default=None, metavar="I",
                      help="Start on attractor I of 'clampband attractors --freq F' (sorted "
                           "by amplitude, largest first; needs --start-freq).")(fn)
    fn = click.option("--start-k", type=int, default=None, metavar="K",
                      help="Start on the stable period-K response (1/K subharmonic) found at "
                           "--start-freq (the largest one if several).")(fn)
    return fn


#: period multiples looked for by the attractor search of --start-k / --start-attractor
START_KMAX = 6


def _check_start(start_k, start_attractor, start_freq, samples):
    """True when a start on an attractor is asked for; bad combinations are one line."""
    if start_k is None and start_attractor is None:
        if start_freq is not None:
            raise click.UsageError("--start-freq needs --start-k K or --start-attractor I")
        return False
    if start_k is not None and start_attractor is not None:
        raise click.UsageError("give one of --start-k and --start-attractor, not both")
    name = "--start-k" if start_k is not None else "--start-attractor"
    if start_freq is None:
        raise click.UsageError(f"{name} needs --start-freq F (the frequency in Hz where the "
                               "attractor is searched)")
    if not (start_freq > 0 and math.isfinite(start_freq)):
        raise click.BadParameter(f"--start-freq {start_freq}: must be > 0 Hz and finite")
    if start_k is not None and not 1 <= start_k <= 64:
        raise click.BadParameter(f"--start-k {start_k}: allowed 1..64")
    if start_attractor is not None and start_attractor < 0:
        raise click.BadParameter(f"--start-attractor {start_attractor}: must be >= 0 (the "
                                 "index in the list of 'clampband attractors --freq F')")
    if samples < 1:
        raise click.BadParameter(f"--samples {samples}: must be >= 1")
    return True


def _start_kmax(start_k):
    return max(START_KMAX, start_k or 0)


def _find_start(params, start_k, start_attractor, start_freq, samples, quiet, excitation):
    """The attractor chosen by --start-k / --start-attractor at --start-freq (one line if none).

    The search is that of ``clampband attractors --freq F --samples N`` (seed 0), so
    ``--start-attractor I`` is entry ``#I`` of its list.
    """
    kmax = _start_kmax(start_k)
    info(quiet, f"searching attractors at {start_freq:g} Hz: {samples} samples, "
                f"k <= {kmax} ...")
    res = api.find_attractors(params, start_freq, samples, kmax, 0, excitation=excitation)
    found = ", ".join(f"#{i} k = {a.period_multiple} ({a.amplitude * 1e3:.4g} mm)"
                      for i, a in enumerate(res.attractors)) or "none"
    if start_attractor is not None:
        if start_attractor >= len(res.attractors):
            raise click.BadParameter(
                f"--start-attractor {start_attractor}: {len(res.attractors)} attractor(s) "
                f"at {start_freq:g} Hz ({found}); allowed 0..{len(res.attractors) - 1}")
        i = start_attractor
    else:
        idx = [j for j, a in enumerate(res.attractors) if a.period_multiple == start_k]
        if not idx:
            raise click.BadParameter(
                f"--start-k {start_k}: no stable period-{start_k} attractor at "
                f"{start_freq:g} Hz from {samples} samples (found: {found}); try another "
                "--start-freq or more --samples")
        i = idx[0]  # sorted by amplitude: the largest one
    a = res.attractors[i]
    info(quiet, f"starting on #{i}: k = {a.period_multiple}, amplitude "
                f"{a.amplitude * 1e3:.4g} mm at {start_freq:g} Hz (found: {found})")
    return i, a, res


def _start_json(i, a, res) -> dict:
    return {"frequency_hz": res.frequency_hz, "attractor": i,
            "period_multiple": a.period_multiple, "amplitude_m": a.amplitude,
            "mean_m": a.mean, "floquet_max_abs": a.floquet_max_abs,
            "basin_fraction": a.basin_fraction,
            "state_at_phase0": [float(v) for v in a.points[0]],
            "search": {"samples": res.samples, "kmax": res.kmax, "seed": res.seed,
                       "attractors": len(res.attractors)}}


def _matplotlib():
    import matplotlib

    matplotlib.use("Agg")


@click.command("simulate")
@parameter_options
@click.option("--freq", type=float, required=True, help="Excitation frequency f (Hz).")
@_method_option
@_accuracy_options
@_contact_option
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the Fig. 12 analogue (time response and spectra).")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the steady period as data (.nc, .csv or .json).")
@structure_options()
def simulate_command(params, as_json, quiet, freq, method, rtol, tol, budget, contact_path,
                     plot_path, out_path, payload, adapter, outputs, excitation):
    """Steady-state time response at one frequency, its period and harmonic content."""
    from ..io import save_dataset

    method = default_method(method, structures=bool(payload or adapter or outputs))
    if not (freq > 0 and math.isfinite(freq)):
        raise click.BadParameter(f"--freq {freq}: must be > 0 Hz and finite")
    _check_method(method)
    check_outputs(out_path, plot_path)
    settings = _settings(rtol, tol, method, budget)  # bad options: before any compiling
    if payload or adapter or outputs:
        if contact_path:
            raise click.BadParameter("--contact applies to the paper's rigid payload only")
        api.check_coupled(params, payload, adapter, outputs)
        announce_kernels(quiet, "exact-assembled" if method == "exact" else method)
        with Heartbeat(f"steady state at {freq:g} Hz ({method})", show_progress(quiet)):
            res = api.coupled_steady_state(params, freq, payload, adapter, outputs, method,
                                           settings, amplitude_m=excitation.amplitude_m)
        if out_path:
            save_dataset(res.to_xarray(), out_path)
        if plot_path and res.ok:
            _matplotlib()
            save_figure(res.plot(), plot_path)
        d = res.to_json()
        if as_json:
            emit_json(d)
        elif res.ok:
            click.echo(f"f = {freq:g} Hz  [{res.status}]  period = {res.period_multiple} T")
            for o, a in zip(res.outputs, d["output_amplitude_m"]):
                click.echo(f"  {o}: amplitude {a:.6g} m")
            for line in res.capacity_lines():
                click.echo(f"  {line}")
        else:
            click.echo(f"f = {freq:g} Hz  [{res.status}]: no steady state"
                       + (f" ({res.message})" if res.message else ""))
        exit_if_failed(0 if res.ok else 1, 1, "steady states")
        return
    contact = _load_contact(contact_path)
    announce_kernels(quiet, method)
    with Heartbeat(f"steady state at {freq:g} Hz ({method})", show_progress(quiet)):
        resp = api.steady_state(params, freq, method, settings=settings, contact=contact,
                                excitation=excitation)
    if out_path:
        save_dataset(resp.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(resp.plot(), plot_path)
    s = resp.summary
    if as_json:
        emit_json(resp.to_json())
    elif s.converged:
        click.echo(f"f = {s.frequency_hz:g} Hz  [{s.status}]  period = {s.period_multiple} T")
        click.echo(f"  payload amplitude {s.amplitude:.6g} m, mean (balance) {s.mean:.6g} m")
        click.echo(f"  flange opening z_r in [{s.zr_min:.4g}, {s.zr_max:.4g}] m")
        click.echo(f"  transient {s.transient_time:.4g} s ({resp.steady.periods_used} periods)")
        for line in resp.capacity_lines():
            click.echo(f"  {line}")
        click.echo("  harmonics of z:  " + ", ".join(
            f"{h.label}: {h.amplitude:.3g} m" for h in sorted(s.harmonics_z,
                                                             key=lambda h: -h.amplitude)[:6]))
    else:
        click.echo(f"f = {s.frequency_hz:g} Hz  [{s.status}]: no steady state, so no amplitude, "
                   f"mean or harmonics" + (f" ({s.message})" if s.message else ""))
        click.echo(f"  simulated {s.transient_time:.4g} s ({resp.steady.periods_used} periods)"
                   + ("; the last stretch of the time history is in --out"
                      if out_path and len(resp.steady.t) else ""))
    exit_if_failed(0 if s.converged else 1, 1, "steady states")


@click.command("frf")
@parameter_options
@click.option("--freqs", required=True,
              help="START:STOP:STEP or F1,F2,... in Hz, e.g. 20:600:1.")
@click.option("--direction", type=click.Choice(["up", "down", "both"]), default="both",
              show_default=True)
@_method_option
@_accuracy_options
@_contact_option
@click.option("--serial", is_flag=True, help="Run up and down sweeps in this process.")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the sweep as data (.nc, .csv or .json), or the payload "
                   "transmissibility as UFF 58 records (.uff or .unv: axisymmetric model).")
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the Fig. 13 analogue.")
@click.option("--linear-scale", is_flag=True, help="Linear amplitude axis in the plot.")
@_start_options
@sector_options(">= 3 the sector model (needed for --input lateral|both; with "
                "--payload/--adapter the structures rock on the sectors).")
@structure_options()
def frf_command(params, as_json, quiet, freqs, direction, method, rtol, tol, budget,
                contact_path, serial, out_path, plot_path, linear_scale, start_k,
                start_attractor, start_freq, start_samples, input_axes, sectors, accel_g,
                payload, adapter, outputs, excitation):
    """Stepped-sine frequency response, up and/or down, with jumps and the linear reference.

    With --start-k K (or --start-attractor I) and --start-freq F both sweeps start on
    that attractor at F: the up sweep over the grid points >= F, the down sweep over
    those <= F, as a stepped sine along a subharmonic branch in a test, so that each
    shows where the response jumps off the branch (F must be a grid point; --direction
    is ignored).
    """
    from ..io import save_dataset

    grid = api.parse_frequencies(freqs)
    method = default_method(method, sectors=sectors, input_axes=input_axes, accel_g=accel_g,
                            structures=bool(payload or adapter or outputs))
    _check_method(method)
    uff_out = bool(out_path) and out_path.lower().endswith(UFF_SUFFIXES)
    if uff_out and (payload or adapter or outputs or input_axes != "axial" or sectors != 1
                    or accel_g is not None or start_k is not None
                    or start_attractor is not None):
        raise click.BadParameter(f"--out {out_path}: UFF 58 holds the axisymmetric model's "
                                 "payload transmissibility (frf without --sectors, --input, "
                                 "--accel, --payload, --adapter, --start-*); use .nc, .csv "
                                 "or .json here")
    check_outputs(None if uff_out else out_path, plot_path)
    if uff_out:
        check_writable(out_path, "--out")
    settings = _settings(rtol, tol, method, budget)  # bad options: before any compiling
    if payload or adapter or outputs:
        if start_k is not None or start_attractor is not None:
            raise click.BadParameter("--start-k and --start-attractor apply to the paper's "
                                     "rigid payload only (not with --payload/--adapter)")
        if input_axes != "axial" or sectors != 1:
            if contact_path:
                raise click.BadParameter("--contact applies to the axisymmetric model only "
                                         "(--sectors 1 --input axial)")
            _frf_coupled_bending(params, grid, direction, method, settings, input_axes,
                                 sectors, accel_g, payload, adapter, outputs, out_path,
                                 plot_path, as_json, quiet, excitation)
            return
        _frf_coupled(params, grid, direction, method, settings, payload, adapter, outputs,
                     contact_path, out_path, plot_path, as_json, quiet, excitation)
        return
    if input_axes != "axial" or sectors != 1 or accel_g is not None:
        if start_k is not None or start_attractor is not None or contact_path:
            raise click.BadParameter("--start-k, --start-attractor and --contact apply to the "
                                     "axisymmetric model only (--sectors 1 --input axial)")
        _frf_bending(params, grid, direction, method, settings, input_axes, sectors, accel_g,
                     out_path, plot_path, as_json, quiet, excitation)
        return
    if _check_start(start_k, start_attractor, start_freq, start_samples):
        on = np.nonzero(np.abs(grid - start_freq) <= 1e-9 * start_freq)[0]
        if not on.size:
            near = grid[int(np.argmin(np.abs(grid - start_freq)))]
            where = ("outside" if not grid[0] <= start_freq <= grid[-1] else "not a point of")
            raise click.BadParameter(f"--start-freq {start_freq:g}: {where} the grid --freqs "
                                     f"{freqs} ({grid[0]:g}..{grid[-1]:g} Hz; nearest point "
                                     f"{near:g} Hz)")
        announce_kernels(quiet, "exact", method)
        start = _find_start(params, start_k, start_attractor, start_freq, start_samples, quiet,
                            excitation)
        _frf_from_attractor(params, grid, int(on[0]), start, method,
                            settings, serial, contact_path,
                            out_path, plot_path, linear_scale, as_json, quiet, excitation)
        return
    contact = _load_contact(contact_path)
    announce_kernels(quiet, method)
    frf = api.sweep(params, grid, direction, method, settings,
                    progress=show_progress(quiet), contact=contact, parallel=not serial,
                    excitation=excitation)
    failed = frf.failed_points()
    for d, pt in failed[:10]:
        info(quiet, f"note: {d} sweep at {pt.frequency_hz:g} Hz: {pt.status}"
                    + (f" ({pt.message})" if pt.message else ""))
    if len(failed) > 10:
        info(quiet, f"note: ... and {len(failed) - 10} more points that did not converge")
    for d, pt in frf.not_periodic_points()[:10]:
        info(quiet, f"note: {d} sweep at {pt.frequency_hz:g} Hz: {pt.message}")
    if uff_out:
        from ..testdata import write_uff

        write_uff(out_path, frf.measured_frfs())
    elif out_path:
        save_dataset(frf.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(frf.plot(log=not linear_scale), plot_path)
    if as_json:
        emit_json(frf.to_json())
    else:
        _print_frf(frf, grid, direction, method, failed)
    exit_if_failed(len(failed), frf.n_points, "steady states")


def _write_result(resp, out_path, plot_path, quiet) -> list:
    """Notes on the failed points, then the data and the figure; returns the failed points."""
    from ..io import save_dataset

    failed = resp.failed_points()
    for pt in resp.failed_json()[:10]:
        info(quiet, f"note: {pt['direction']} sweep at {pt['frequency_hz']:g} Hz: "
                    f"{pt['status']}" + (f" ({pt['message']})" if pt["message"] else ""))
    if out_path:
        save_dataset(resp.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(resp.plot(), plot_path)
    return failed


def _frf_coupled(params, grid, direction, method, settings, payload, adapter, outputs,
                 contact_path, out_path, plot_path, as_json, quiet, excitation):
    """``frf --payload/--adapter``: the joint between structures, outputs at named DOFs."""
    api.check_coupled(params, payload, adapter, outputs)
    contact = _load_contact(contact_path)
    announce_kernels(quiet, "exact-assembled" if method == "exact" else method)
    resp = api.coupled_sweep(params, grid, payload, adapter, outputs, direction, method,
                             settings, contact=contact, progress=show_progress(quiet),
                             amplitude_m=excitation.amplitude_m)
    failed = _write_result(resp, out_path, plot_path, quiet)
    if as_json:
        emit_json(resp.to_json())
    else:
        for sw in resp.sweeps:
            click.echo(f"{sw.direction} sweep: acceleration transmissibility from the base")
            click.echo(f"{'f [Hz]':>9} " + " ".join(f"{o:>16}" for o in resp.outputs)
                       + f" {'Z_R max [m]':>12} {'force [N]':>11} {'slip-out margin':>15}"
                       "  status")
            tr = [resp.transmissibility(sw, o) for o in resp.outputs]
            slip_out = resp.margins(sw).margin_slip_out
            for i, f in enumerate(sw.freqs):
                click.echo(f"{f:9.4g} " + " ".join(f"{t[i]:16.5g}" for t in tr)
                           + f" {sw.opening_max_m[i]:12.4g} {sw.interface_force_N[i]:11.5g} "
                           f"{slip_out[i]:15.5g}  {sw.status[i]}")
        for line in resp.capacity_lines():
            click.echo(line)
    exit_if_failed(len(failed), sum(sw.freqs.size for sw in resp.sweeps), "steady states")


def _frf_coupled_bending(params, grid, direction, method, settings, input_axes, sectors,
                         accel_g, payload, adapter, outputs, out_path, plot_path, as_json,
                         quiet, excitation):
    """``frf --sectors N --input ... --payload/--adapter``: the sector model between
    structures (axial and rocking motion of the interfaces), outputs at named DOFs."""
    from .. import api

    # cheap checks first: bad structures, DOF names or levels before anything compiles
    api.check_coupled_bending(params, payload, adapter, sectors, input_axes, outputs, accel_g)
    announce_kernels(quiet, "exact-assembled" if method == "exact" else method)
    resp = api.coupled_bending_sweep(params, grid, payload, adapter, sectors, input_axes,
                                     outputs, acceleration_g=accel_g,
                                     amplitude_m=base_amplitude(excitation, accel_g),
                                     direction=direction,
                                     method=method, options=settings,
                                     progress=show_progress(quiet))
    failed = _write_result(resp, out_path, plot_path, quiet)
    if as_json:
        emit_json(resp.to_json())
    else:
        lv = resp.levels
        iface = resp.interface_dofs
        info(quiet, f"{resp.sectors} sectors, {input_axes} input; payload interface "
             f"{iface.get('axial')}, rotation {iface.get('rotation') or 'held'}; sector "
             f"levels (N/m): gap onset {lv['gap_onset']:.5g}, slip onset "
             f"{lv['slip_onset']:.5g}")
        for sw in resp.sweeps:
            click.echo(f"{sw.direction} sweep: rocking, line load and transmissibility from "
                       "the base")
            click.echo(f"{'f [Hz]':>9} {'rocking [deg]':>14} {'p_max [N/m]':>12} "
                       + " ".join(f"{o:>16}" for o in resp.outputs) + "  status")
            pmax = sw.line_load_max.max(axis=1)
            tr = [resp.transmissibility(sw, o) for o in resp.outputs]
            for i, f in enumerate(sw.freqs):
                click.echo(f"{f:9.4g} {sw.rocking_deg[i]:14.5g} {pmax[i]:12.5g} "
                           + " ".join(f"{t[i]:16.5g}" for t in tr) + f"  {sw.status[i]}")
        for line in resp.capacity_lines():
            click.echo(line)
    exit_if_failed(len(failed), sum(sw.freqs.size for sw in resp.sweeps), "steady states")


def _frf_bending(params, grid, direction, method, settings, input_axes, sectors, accel_g,
                 out_path, plot_path, as_json, quiet, excitation):
    """``frf`` of the sector model: rocking, line loads and margins per frequency."""
    api.check_bending(params, sectors, input_axes, accel_g)
    announce_kernels(quiet, "exact-assembled" if method == "exact" else method)
    bar = show_progress(quiet)
    resp = api.bending_sweep(params, grid, sectors, input_axes,
                             amplitude_m=base_amplitude(excitation, accel_g), accel_g=accel_g,
                             direction=direction, method=method, options=settings,
                             progress=bar)
    failed = _write_result(resp, out_path, plot_path, quiet)
    if as_json:
        emit_json(resp.to_json())
    else:
        lv = resp.levels
        smooth = "" if resp.eps is None else f", friction smoothing eps {resp.eps:g} m/s"
        info(quiet, f"{resp.sectors} sectors, {input_axes} input, method {method}{smooth}; "
             f"sector levels (N/m): gap onset {lv['gap_onset']:.5g}, slip onset "
             f"{lv['slip_onset']:.5g}")
        for sw in resp.sweeps:
            click.echo(f"{sw.direction} sweep")
            click.echo(f"{'f [Hz]':>9} {'rocking [deg]':>14} {'z [m]':>11} "
                       f"{'p_max [N/m]':>12} {'gap margin':>11} {'slip-out margin':>15}"
                       "  status")
            m = resp.margins(sw)
            for i, f in enumerate(sw.freqs):
                click.echo(f"{f:9.4g} {sw.rocking_deg[i]:14.5g} {sw.z_amplitude_m[i]:11.4g} "
                           f"{m.line_load_max[i]:12.5g} {m.margin_gap_onset[i]:11.4g} "
                           f"{m.margin_slip_out[i]:15.5g}  {sw.status[i]}")
        for line in resp.capacity_lines():
            click.echo(line)
        if resp.maps:
            f0, r0 = resp.rocking_peak(resp.sweeps[0].direction)
            info(quiet, f"rocking peak: {r0:.4g} deg at {f0:g} Hz")
    exit_if_failed(len(failed), sum(sw.freqs.size for sw in resp.sweeps), "steady states")


#: settling periods of the exact solver before each shooting in a sweep started on an
#: attractor: from the carried state of a k > 1 orbit, two periods leave residuals above
#: the detection tolerance and the period-1 Newton can land on the period-1 orbit, an
#: artificial jump off the branch (paper-calibrated, k = 3: at 452 Hz instead of the fold
#: at 461.17 Hz); ten periods follow the trajectory onto its own orbit first
START_SETTLE_PERIODS = 10


def _frf_from_attractor(params, grid, i0, start, method, settings, serial, contact_path,
                        out_path, plot_path, linear_scale, as_json, quiet, excitation):
    """``frf`` started on an attractor: up over ``grid[i0:]``, down over ``grid[:i0 + 1]``.

    Each half is a complete single-direction sweep over its own grid (its own
    :class:`~clampband.analysis.frf.FrequencyResponse`), so no point that was not
    swept appears anywhere, as a failure or otherwise.
    """
    i, a, res = start
    k = a.period_multiple
    settings = dict(settings)
    # the solver must look for the branch's own k (the search's kmax for the exact one)
    shooting = api.solver(method).shoots_orbits
    settings["kmax"] = _start_kmax(k) if shooting else max(4, k)
    if shooting:
        settings.setdefault("settle_periods", START_SETTLE_PERIODS)
    contact = _load_contact(contact_path)
    halves = {}
    for d, g in (("up", grid[i0:]), ("down", grid[:i0 + 1])):
        halves[d] = api.sweep(params, g, d, method, settings, start_state=a.points[0],
                              progress=show_progress(quiet), contact=contact,
                              parallel=not serial, excitation=excitation)
    failed = [(d, pt) for d, fr in halves.items() for d2, pt in fr.failed_points()]
    n_points = sum(fr.n_points for fr in halves.values())
    for d, pt in failed[:10]:
        info(quiet, f"note: {d} sweep at {pt.frequency_hz:g} Hz: {pt.status}"
                    + (f" ({pt.message})" if pt.message else ""))
    if len(failed) > 10:
        info(quiet, f"note: ... and {len(failed) - 10} more points that did not converge")
    leave = {d: _leaves_branch(fr, d, k) for d, fr in halves.items()}
    out = {"frequency_hz": grid.tolist(), "method": method,
           "start": _start_json(i, a, res),
           "solver_settings": {kk: v for kk, v in settings.items()
                               if isinstance(v, int | float)},
           "halves": "up: the grid points >= start frequency, down: those <= it; each a "
                     "complete single-direction sweep over its own frequency_hz",
           "up": halves["up"].to_json(), "down": halves["down"].to_json(),
           "leaves_branch_hz": leave, "points": n_points, "failed_points": len(failed)}
    if out_path:
        _save_halves(halves, out, out_path)
    if plot_path:
        _matplotlib()
        from ..plotting.frf import plot_started_sweeps

        ref = (grid, api.linear_reference(halves["up"].params, grid, 0.5, excitation))
        ax = plot_started_sweeps(halves, res.frequency_hz, a.amplitude, a.period_multiple, ref,
                                 log=not linear_scale)
        save_figure(ax.figure, plot_path)
    if as_json:
        emit_json(out)
    else:
        click.echo(f"{len(grid)} frequencies, method {method}, started on attractor #{i} at "
                   f"{res.frequency_hz:g} Hz: k = {k}, amplitude {a.amplitude * 1e3:.4g} mm")
        if failed:
            click.echo(f"  {len(failed)} of {n_points} points did not converge: left out of "
                       "everything below (status and message in --json / --out)")
        for d, fr in halves.items():
            g = fr.frequency_hz
            lv = leave[d]
            where = (f"leaves the k = {k} branch between {lv[0]:g} and {lv[1]:g} Hz"
                     if lv else f"stays on the k = {k} branch")
            folds = fr.bifurcations.get("folds_hz", [])
            click.echo(f"  {d:4s} {g[0]:g}..{g[-1]:g} Hz ({len(g)} points): {where}; jumps "
                       f"(Hz): {', '.join(f'{j:g}' for j in fr.jumps_hz) or 'none'}; folds "
                       f"(Hz): {', '.join(f'{v:g}' for v in folds) or 'none'}")
            for line in fr.capacity_lines():
                click.echo(f"    {line}")
    exit_if_failed(len(failed), n_points, "steady states")


def _leaves_branch(fr, direction, k):
    """``[last f on the branch, first f off it]`` of a sweep started on a period-``k``
    branch (sweep order; failed points skipped), or None if it stays on it."""
    sw = fr.up if direction == "up" else fr.down
    prev = None
    for f, pt in zip(sw.frequency_hz, sw.points):
        if not pt.converged:
            continue
        if pt.period_multiple != k:
            return None if prev is None else [float(prev), float(f)]
        prev = f
    return None


def _save_halves(halves, out, path):
    """Both halves in one file: .json as printed by --json; .nc with the dimensions
    ``frequency_up`` and ``frequency_down`` and the variables prefixed ``up_`` / ``down_``;
    .csv one row per point swept, indexed by (direction, frequency)."""
    import xarray as xr

    from ..io import atomic_write, dumps, save_dataset

    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix == "json":
        # write_text closes the file at once: an error of the last flush (a full disk) is
        # raised, not lost when a file left open is collected
        atomic_write(path, lambda tmp: tmp.write_text(dumps(out) + "\n"))
        return
    if suffix == "csv":  # one row per point swept, indexed by (direction, frequency)
        import pandas as pd

        df = pd.concat([fr.to_xarray().to_dataframe() for fr in halves.values()])
        atomic_write(path, lambda tmp: df.to_csv(tmp))
        return
    parts = []
    for d, fr in halves.items():
        ds = fr.to_xarray().isel(direction=0, drop=True)
        ds = ds.rename({v: f"{d}_{v}" for v in ds.data_vars}).rename(
            {"frequency": f"frequency_{d}"})
        ds.attrs = {}
        parts.append(ds)
    ds = xr.merge(parts)
    st = out["start"]
    ds.attrs = {"method": out["method"], "start_frequency_hz": st["frequency_hz"],
                "start_attractor": st["attractor"],
                "start_period_multiple": st["period_multiple"],
                "start_amplitude_m": st["amplitude_m"],
                "start_state_at_phase0": np.array(st["state_at_phase0"]),
                "points": out["points"], "failed_points": out["failed_points"]}
    save_dataset(ds, path)


def _print_frf(frf, grid, direction, method, failed) -> None:
    """The text summary of a sweep: features of its converged points only."""
    click.echo(f"{len(grid)} frequencies, {direction}, method {method}: "
               f"{frf.wall_time_s:.2f} s")
    if failed:
        click.echo(f"  {len(failed)} of {frf.n_points} points did not converge: left out of "
                   "everything below (status and message in --json / --out)")
    named = frf.not_periodic_text()
    if named:
        click.echo(f"  not periodic: {named} (named by their evidence; left out of the "
                   "features below)")
    f_res, a_res = frf.primary_resonance("up" if frf.up is not None else "down")
    if math.isfinite(f_res):
        click.echo(f"  primary resonance {f_res:g} Hz, amplitude {a_res:.4g} m")
    else:
        click.echo("  primary resonance: none (no converged point)")
    click.echo(f"  jumps (Hz): {', '.join(f'{j:g}' for j in frf.jumps_hz) or 'none'}")
    click.echo(f"  period changes (Hz): "
               f"{', '.join(f'{j:g}' for j in frf.period_changes_hz) or 'none'}")
    for key in ("folds_hz", "period_doublings_hz"):
        if key in frf.bifurcations:
            click.echo(f"  {key.replace('_hz', '').replace('_', ' ')} (Hz): "
                       f"{', '.join(f'{v:g}' for v in frf.bifurcations[key]) or 'none'}")
    click.echo(f"  up/down hysteresis (Hz): "
               f"{', '.join(f'{a:g}-{b:g}' for a, b in frf.hysteresis_hz) or 'none'}")
    for line in frf.capacity_lines():
        click.echo(f"  {line}")


@click.command("jump")
@parameter_options
@click.option("--f1", type=float, required=True, help="First and last frequency (Hz).")
@click.option("--f2", type=float, required=True, help="Frequency stepped to (Hz).")
@click.option("--hold", type=float, default=0.2, show_default=True,
              help="Time at each frequency (s).")
@_accuracy_options
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the Fig. 14 analogue.")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the time history (.nc, .csv or .json).")
@_start_options
def jump_command(params, as_json, quiet, f1, f2, hold, rtol, tol, budget, plot_path,
                 out_path, start_k, start_attractor, start_freq, start_samples, excitation):
    """Time simulation stepping the frequency f1 -> f2 -> f1 across a jump (Fig. 14).

    By default the run starts on the steady state an up sweep reaches at f1. With
    --start-k K (or --start-attractor I) and --start-freq F1 (= --f1) it starts on that
    attractor at f1 instead, e.g. on the upper (subharmonic) branch, to see whether the
    response drops at f2 and stays on the lower branch back at f1 (Fig. 14).
    """
    from ..io import save_dataset

    for name, v in (("--f1", f1), ("--f2", f2), ("--hold", hold)):
        if not (v > 0 and math.isfinite(v)):
            raise click.BadParameter(f"{name} {v}: must be > 0 and finite")
    if f1 == f2:  # no step: nothing could jump
        raise click.BadParameter(f"--f1 {f1:g} --f2 {f2:g}: the same frequency; allowed: "
                                 "--f2 other than --f1 (the run steps f1 -> f2 -> f1)")
    if hold * max(f1, f2) > 20_000:
        raise click.BadParameter(f"--hold {hold}: at most 20000 excitation periods per step")
    check_outputs(out_path, plot_path)
    start = None
    settings = _settings(rtol, tol, "time", budget)  # bad options: before any compiling
    if _check_start(start_k, start_attractor, start_freq, start_samples):
        if abs(start_freq - f1) > 1e-9 * f1:
            raise click.BadParameter(f"--start-freq {start_freq:g}: the schedule starts at "
                                     f"--f1 {f1:g} Hz; give --start-freq {f1:g}")
        announce_kernels(quiet, "exact")
        start = _find_start(params, start_k, start_attractor, start_freq, start_samples,
                            quiet, excitation)
    info(quiet, f"simulating {f1:g} -> {f2:g} -> {f1:g} Hz, {hold:g} s each ...")
    announce_kernels(quiet, "time")
    x0 = None if start is None else start[1].points[0]
    sim = api.jump(params, f1, f2, hold, x0=x0, settings=settings, excitation=excitation)
    if out_path:
        save_dataset(sim.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(sim.plot(), plot_path)
    j = sim.to_json()
    if start is not None:
        j["start"] = _start_json(*start)
    if as_json:
        emit_json(j)
        return
    if start is not None:
        i, att, _ = start
        click.echo(f"started on attractor #{i} at {f1:g} Hz: k = {att.period_multiple}, "
                   f"amplitude {att.amplitude:.4g} m (exact solver; the time history "
                   "integrates the smoothed law)")
    a = j["segment_end_amplitude_m"]
    click.echo(f"amplitude at the end of each step: {f1:g} Hz {a[0]:.4g} m, {f2:g} Hz "
               f"{a[1]:.4g} m, back at {f1:g} Hz {a[2]:.4g} m")
    click.echo(f"verdict: {j['verdict']}")
    for line in sim.capacity_lines():
        click.echo(line)


COMMANDS = [simulate_command, frf_command, jump_command]
