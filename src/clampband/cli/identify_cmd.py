"""``clampband identify``: the joint's parameters, with their uncertainty, from a sine test."""

from __future__ import annotations

import click

from .options import (
    PLOT_SUFFIXES,
    PathType,
    check_outputs,
    check_suffix,
    check_writable,
    emit_json,
    info,
    parameter_options,
    save_figure,
    show_progress,
)


@click.command("identify")
@parameter_options
@click.option("--data", "data", multiple=True, required=True, metavar="FILE[@LEVEL[,DIR]]",
              help="Measured FRFs: UFF 58 (.uff/.unv), CSV or clampband NetCDF; repeat for "
              "several files (one per level, or one holding several). A level and sweep "
              "direction missing from the file go after '@', e.g. low.uff@0.5g,up.")
@click.option("--channel", default=None, help="The response channel to fit, when the files "
              "hold several.")
@click.option("--unknowns", required=True, metavar="SYM,SYM,...",
              help="Parameters to identify, among R2, R3, t0, l_s, S, mu, xi, alpha.")
@click.option("--prior", "prior_path", type=PathType(dir_okay=False, exists=True),
              help="TOML of priors per unknown, e.g. [S] prior = 'normal', mean = 25e3, "
              "sd = 3e3 (default uniform within the geometric bounds).")
@click.option("--noise", default="estimate", show_default=True,
              help="Relative noise of the transmissibility: 'estimate' (integrated out per "
              "channel), one number (0.03 = 3 %), or CHANNEL=0.03,...")
@click.option("--walkers", type=int, default=32, show_default=True,
              help="Ensemble sampler walkers (at least twice the unknowns).")
@click.option("--steps", type=int, default=2000, show_default=True,
              help="Sampler steps per walker.")
@click.option("--burn", type=int, default=None,
              help="Steps dropped at the start (default twice the autocorrelation time).")
@click.option("--lsq-only", is_flag=True, help="The least-squares fit only, no posterior.")
@click.option("--predict-level", default=None, metavar="LEVEL",
              help="Also predict the response at this base acceleration, e.g. 0.8g.")
@click.option("--no-phase", is_flag=True, help="Fit the magnitudes only.")
@click.option("--no-jumps", is_flag=True, help="Leave the jump frequencies out of the fit.")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Threads (or with --dask, processes) evaluating the model.")
@click.option("--dask", "use_dask", is_flag=True,
              help="Evaluate on a local Dask cluster of --workers processes (the study "
              "backend) instead of threads.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Evaluate on this Dask scheduler (e.g. tcp://host:8786).")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True)
@click.option("--plot", "plot_path", type=PathType(dir_okay=False),
              help="Write the posterior's corner plot (PNG/SVG/PDF).")
@click.option("--plot-frf", "frf_path", type=PathType(dir_okay=False),
              help="Write the measured and predicted FRFs with the 90 % band.")
@click.option("--out", "out_path", type=PathType(dir_okay=False),
              help="Write the posterior and the predictions (.nc, .csv or .json).")
@click.option("--save-preset", "preset_path", type=PathType(dir_okay=False),
              help="Write the parameter set at the posterior median as a preset TOML.")
def identify_command(params, as_json, quiet, data, channel, unknowns, prior_path, noise,
                     walkers, steps, burn, lsq_only, predict_level, no_phase, no_jumps,
                     workers, use_dask, scheduler, seed, plot_path, frf_path, out_path,
                     preset_path):
    """Identify joint parameters from a measured sine test, with credible intervals.

    All levels and both sweep directions are fitted at once: a least-squares fit first
    (the start), then the posterior with an ensemble sampler (emcee), the likelihood
    on the log-amplitude and phase with relative noise, and on the jump frequencies.
    The time of one model evaluation and of the whole run are said before it starts.
    """
    from .. import identification as ident
    from ..io import read_toml
    from ..testdata.measured import parse_level

    check_outputs(out_path, plot_path)
    check_suffix(frf_path, PLOT_SUFFIXES, "--plot-frf")
    check_writable(frf_path, "--plot-frf")
    check_suffix(preset_path, ("toml",), "--save-preset")
    check_writable(preset_path, "--save-preset")
    if plot_path and lsq_only:
        raise click.BadParameter("--plot draws the posterior: not with --lsq-only "
                                 "(--plot-frf draws the fit)")
    names = ident.forward.check_unknowns(unknowns)
    noise_model = ident.parse_noise(noise)
    level = None if predict_level is None else parse_level(predict_level,
                                                                    "--predict-level")
    priors = None
    if prior_path:
        from ..errors import InputError

        priors = read_toml(prior_path, "prior file", InputError)
    backend = None
    if (use_dask or scheduler) and not lsq_only:
        from .. import api

        backend = api.study_backend(scheduler=scheduler, workers=workers)
        info(quiet, f"model evaluations on {backend.describe()}")
    try:
        res = _identify(ident, data, names, params, priors, noise_model, channel, walkers,
                        steps, burn, lsq_only, level, workers, backend, seed, no_phase,
                        no_jumps, quiet)
    finally:
        if backend is not None:
            backend.close()
    if out_path:
        from ..io import save_dataset

        save_dataset(res.to_xarray(), out_path)
    if plot_path or frf_path:
        import matplotlib

        matplotlib.use("Agg")
        if plot_path:
            save_figure(res.corner_plot(), plot_path)
        if frf_path:
            save_figure(res.plot(), frf_path)
    if preset_path:
        res.save_preset(preset_path)
    if as_json:
        emit_json(res.to_json())
        return
    for line in res.summary_lines():
        click.echo(line)


def _identify(ident, data, names, params, priors, noise_model, channel, walkers, steps, burn,
              lsq_only, level, workers, backend, seed, no_phase, no_jumps, quiet):
    return ident.identify(list(data), names, params, priors, noise_model, channel=channel,
                          walkers=walkers, steps=steps, burn=burn, sample=not lsq_only,
                          predict_level_g=level, workers=workers, backend=backend, seed=seed,
                          use_phase=not no_phase, use_jumps=not no_jumps,
                          progress=show_progress(quiet), log=lambda line: info(quiet, line))


COMMANDS = [identify_command]
