"""``clampband simulate``, ``frf`` and ``jump``: the dynamic response of Eq. (22)."""

from __future__ import annotations

import math

import click

from ..solvers.base import get_solver
from .options import (
    announce_kernels,
    check_outputs,
    emit_json,
    exit_if_failed,
    info,
    parameter_options,
    save_figure,
    show_progress,
)


def _method_option(fn):
    return click.option("--method", default="time", show_default=True,
                        help="Steady-state solver: 'time' (compiled Rosenbrock time integration"
                             " of the smoothed law) or 'exact' (piecewise-exact, set-valued "
                             "friction, shooting with Floquet stability).")(fn)


def _check_method(method: str) -> None:
    try:
        get_solver(method)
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
    if rtol is not None:
        if method != "time":
            raise click.BadParameter(f"--rtol applies to --method time only (the {method} "
                                     "solver has no integrator tolerance)", param_hint="--rtol")
        if not (0 < rtol < 1e-2):
            raise click.BadParameter(f"--rtol {rtol}: allowed (0, 1e-2)", param_hint="--rtol")
        s["rtol"] = rtol
    if tol is not None:
        if not (0 < tol < 1e-1):
            raise click.BadParameter(f"--tol {tol}: allowed (0, 0.1)", param_hint="--tol")
        s["tol" if method == "time" else "newton_tol"] = tol
    if budget is not None:
        if method != "time":
            raise click.BadParameter(f"--budget applies to --method time only (the {method} "
                                     "solver is bounded by its step budget, setting max_steps)",
                                     param_hint="--budget")
        if not (0 < budget < 1e9):
            raise click.BadParameter(f"--budget {budget}: allowed (0, 1e9) s",
                                     param_hint="--budget")
        s["max_wall_s"] = budget
    return s


def _contact_option(fn):
    return click.option("--contact", "contact_path", type=click.Path(dir_okay=False),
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


def _matplotlib():
    import matplotlib

    matplotlib.use("Agg")


@click.command("simulate")
@parameter_options
@click.option("--freq", type=float, required=True, help="Excitation frequency f (Hz).")
@_method_option
@_accuracy_options
@_contact_option
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Write the Fig. 12 analogue (time response and spectra).")
@click.option("--out", "out_path", type=click.Path(dir_okay=False),
              help="Write the steady period as data (.nc, .csv or .json).")
def simulate_command(params, as_json, quiet, freq, method, rtol, tol, budget, contact_path,
                     plot_path, out_path):
    """Steady-state time response at one frequency, its period and harmonic content."""
    from ..analysis.response import steady_response
    from ..io import save_dataset

    if not (freq > 0 and math.isfinite(freq)):
        raise click.BadParameter(f"--freq {freq}: must be > 0 Hz and finite")
    _check_method(method)
    check_outputs(out_path, plot_path)
    announce_kernels(quiet, method)
    resp = steady_response(params, freq, method, _settings(rtol, tol, method, budget),
                           contact=_load_contact(contact_path))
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
@click.option("--out", "out_path", type=click.Path(dir_okay=False),
              help="Write the sweep as data (.nc, .csv or .json).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Write the Fig. 13 analogue.")
@click.option("--linear-scale", is_flag=True, help="Linear amplitude axis in the plot.")
def frf_command(params, as_json, quiet, freqs, direction, method, rtol, tol, budget,
                contact_path, serial, out_path, plot_path, linear_scale):
    """Stepped-sine frequency response, up and/or down, with jumps and the linear reference."""
    from ..analysis.frf import frequency_sweep, parse_frequencies
    from ..io import save_dataset

    grid = parse_frequencies(freqs)
    _check_method(method)
    check_outputs(out_path, plot_path)
    announce_kernels(quiet, method)
    frf = frequency_sweep(params, grid, direction, method, _settings(rtol, tol, method, budget),
                          progress=show_progress(quiet), parallel=not serial,
                          contact=_load_contact(contact_path))
    failed = frf.failed_points()
    for d, pt in failed[:10]:
        info(quiet, f"note: {d} sweep at {pt.frequency_hz:g} Hz: {pt.status}"
                    + (f" ({pt.message})" if pt.message else ""))
    if len(failed) > 10:
        info(quiet, f"note: ... and {len(failed) - 10} more points that did not converge")
    if out_path:
        save_dataset(frf.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(frf.plot(log=not linear_scale), plot_path)
    if as_json:
        emit_json(frf.to_json())
    else:
        _print_frf(frf, grid, direction, method, failed)
    exit_if_failed(len(failed), frf.n_points, "steady states")


def _print_frf(frf, grid, direction, method, failed) -> None:
    """The text summary of a sweep: features of its converged points only."""
    click.echo(f"{len(grid)} frequencies, {direction}, method {method}: "
               f"{frf.wall_time_s:.2f} s")
    if failed:
        click.echo(f"  {len(failed)} of {frf.n_points} points did not converge: left out of "
                   "everything below (status and message in --json / --out)")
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


@click.command("jump")
@parameter_options
@click.option("--f1", type=float, required=True, help="First and last frequency (Hz).")
@click.option("--f2", type=float, required=True, help="Frequency stepped to (Hz).")
@click.option("--hold", type=float, default=0.2, show_default=True,
              help="Time at each frequency (s).")
@_accuracy_options
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False),
              help="Write the Fig. 14 analogue.")
@click.option("--out", "out_path", type=click.Path(dir_okay=False),
              help="Write the time history (.nc, .csv or .json).")
def jump_command(params, as_json, quiet, f1, f2, hold, rtol, tol, budget, plot_path,
                 out_path):
    """Time simulation stepping the frequency f1 -> f2 -> f1 across a jump (Fig. 14)."""
    from ..analysis.response import jump_in_time
    from ..io import save_dataset

    for name, v in (("--f1", f1), ("--f2", f2), ("--hold", hold)):
        if not (v > 0 and math.isfinite(v)):
            raise click.BadParameter(f"{name} {v}: must be > 0 and finite")
    if hold * max(f1, f2) > 20_000:
        raise click.BadParameter(f"--hold {hold}: at most 20000 excitation periods per step")
    check_outputs(out_path, plot_path)
    info(quiet, f"simulating {f1:g} -> {f2:g} -> {f1:g} Hz, {hold:g} s each ...")
    announce_kernels(quiet, "time")
    sim = jump_in_time(params, f1, f2, hold, settings=_settings(rtol, tol, "time", budget))
    if out_path:
        save_dataset(sim.to_xarray(), out_path)
    if plot_path:
        _matplotlib()
        save_figure(sim.plot(), plot_path)
    j = sim.to_json()
    if as_json:
        emit_json(j)
        return
    a = j["segment_end_amplitude_m"]
    click.echo(f"amplitude at the end of each step: {f1:g} Hz {a[0]:.4g} m, {f2:g} Hz "
               f"{a[1]:.4g} m, back at {f1:g} Hz {a[2]:.4g} m")
    click.echo(f"verdict: {j['verdict']}")


COMMANDS = [simulate_command, frf_command, jump_command]
