"""Identify the joint's parameters from measured sine sweeps, with their uncertainty.

The steps of :func:`identify`:

1. the least-squares fit (:mod:`.fit`): a fast first estimate, from the parameter
   set's values;
2. the posterior (:mod:`.sampling`): an affine-invariant ensemble sampler (emcee)
   started in a small ball around the fit, the likelihood of :mod:`.likelihood`
   (all levels and both sweep directions at once: the change with level identifies
   the nonlinearity), the priors uniform within the bounds unless given;
3. the predictive transmissibility: the model at ``draws`` posterior samples, its
   5/50/95 % quantiles at every measured point and, with ``predict_level_g``, over the
   measured band at that level, up and down.

The model evaluations of the sampler and the predictive draws run in parallel on
``workers`` threads (the exact solver releases the GIL), or on a study backend
(:mod:`clampband.studies.backends`, Dask processes or a scheduler).
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .. import validation as V
from ..errors import InputError
from ..parameters import JointParameters, ParameterError
from ..studies.calibration import geometry_bounds
from .fit import least_squares_fit
from .forward import ForwardModel, check_unknowns
from .likelihood import NoiseModel, parse_noise, residuals
from .result import IdentificationResult, PredictiveSweeps, prior_variances
from .sampling import predictive_bands, priors_from_toml, sample_posterior

#: bounds of the unknowns that the geometry does not bound (see geometry_bounds)
EXTRA_BOUNDS = {"xi": (0.005, 0.3)}


def default_bounds(base: JointParameters) -> dict[str, tuple[float, float]]:
    """The bounds of every identifiable unknown: the calibration's geometric bounds
    (:func:`clampband.studies.calibration.geometry_bounds`) and :data:`EXTRA_BOUNDS`."""
    return {**geometry_bounds(base), **EXTRA_BOUNDS}


def _mapper(workers: int, backend):
    """An ordered ``map(fn, items)`` on ``workers`` threads or on a study backend."""
    if backend is not None:
        def backend_map(fn, items):
            items = list(items)
            out = [None] * len(items)
            for i, r in backend.map_unordered(fn, items):
                out[i] = r
            return out
        return backend_map, None
    if workers <= 1:
        return (lambda fn, items: list(map(fn, items))), None
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="identify")
    return (lambda fn, items: list(pool.map(fn, items))), pool


def _check_data(data, channel=None) -> tuple:
    """The measured sweeps: MeasuredFRFs as given, file names read
    (:func:`clampband.testdata.read_data`), the channel selected."""
    from .. import testdata

    if isinstance(data, str | Path | testdata.MeasuredFRF):
        data = [data]
    frfs = []
    for d in data:
        frfs += testdata.read_data(d) if isinstance(d, str | Path) else [d]
    data = tuple(testdata.select(frfs, channel)) if frfs else ()
    if not data:
        raise InputError("no measured sweep given (--data)")
    for d in data:
        if d.kind != "transmissibility":
            raise InputError(f"{d.source or d.channel}: a {d.kind} record; the base-driven "
                             f"model predicts transmissibility (payload over base "
                             f"acceleration): export that ratio of the test")
    return data


def identify(data, unknowns, params: JointParameters | str | None = None,
             priors: dict | None = None, noise=None, *, channel: str | None = None,
             walkers: int = 32, steps: int = 2000, burn: int | None = None,
             sample: bool = True, predict_level_g: float | None = None, method: str = "exact",
             settings: dict | None = None, workers: int = 2, backend=None, seed: int = 0,
             use_phase: bool = True, use_jumps: bool = True, draws: int = 50,
             max_nfev: int = 60, progress: bool = False, log=None) -> IdentificationResult:
    """Identify ``unknowns`` of ``params`` from the measured sweeps ``data``.

    Parameters
    ----------
    data : MeasuredFRFs or file names (``FILE[@LEVEL[,DIR]]``, see
        :func:`clampband.testdata.read_data`)
        Transmissibility records: any number of levels and both directions.
    unknowns : symbols (or ``"R2,t0,S"``) among :data:`.forward.IDENTIFIABLE`
    params : the parameter set of everything else, and the fit's start: a
        JointParameters or a preset's name (default baseline)
    priors : parsed TOML of priors per unknown (:func:`.sampling.priors_from_toml`);
        default uniform within :func:`default_bounds`
    noise : :class:`~.likelihood.NoiseModel`, a number, ``"CH=0.03,..."`` or None
        (estimated)
    channel : the response channel, when the data hold several
    walkers, steps, burn : the sampler's (see :func:`.sampling.sample_posterior`)
    sample : False: the least-squares fit only
    predict_level_g : a base acceleration (g) at which to predict the response too
    method, settings : the steady-state solver
    workers : threads evaluating the model; ``backend``: a study backend instead
    seed : the sampler's and the draws' seed
    use_phase, use_jumps : use the phase and the jump frequencies (see :mod:`.likelihood`)
    draws : posterior samples of the predictive bands
    max_nfev : evaluations of the least-squares fit at most
    progress : progress on stderr
    log : a callable taking one line (the time estimate and the steps), or None

    Returns
    -------
    IdentificationResult
    """
    from ..progress import Progress

    t_start = time.perf_counter()
    say = log or (lambda line: None)
    data = _check_data(data, channel)
    names = check_unknowns(unknowns)
    # the sampler's settings checked before any model evaluation
    walkers = V.integer("walkers", walkers, 2 * len(names))
    steps = V.integer("steps", steps, 1)
    burn = None if burn is None else V.integer("burn", burn, 0, steps - 1)
    draws = V.integer("draws", draws, 1)
    workers = V.integer("workers", workers, 1, 1024)
    max_nfev = V.integer("max_nfev", max_nfev, 1)
    if predict_level_g is not None:
        predict_level_g = V.number("predict_level_g", predict_level_g, 0.0, unit="g")
    if not isinstance(params, JointParameters):
        from .. import presets

        params = presets.get("baseline" if params is None else params)
    noise = noise if isinstance(noise, NoiseModel) else parse_noise(noise)
    bounds = default_bounds(params)
    prior_set = priors_from_toml(priors or {}, names, bounds)
    bounds = {n: tuple(float(b) for b in pr.bounds) for n, pr in zip(names, prior_set)}
    start = {n: float(np.clip(getattr(params, n), *bounds[n])) for n in names}
    model = ForwardModel(params, names, data, method, settings)

    t0 = time.perf_counter()
    model([start[n] for n in names])
    per_eval = time.perf_counter() - t0
    n_points = sum(d.frequency_hz.size for d in data)
    n_evals = walkers * steps + draws if sample else 0
    minutes = n_evals * per_eval / max(int(workers), 1) / 60
    lsq_minutes = max_nfev * (len(names) + 1) * per_eval / 60
    say(f"identify {','.join(names)} from {len(data)} sweeps ({n_points} points): "
        f"{per_eval:.2f} s per model evaluation; least squares up to {max_nfev} "
        f"evaluations (~{lsq_minutes:.1f} min)"
        + (f", then {walkers} walkers x {steps} steps (~{minutes:.1f} min on "
           f"{workers} workers)" if sample else ""))
    t_lsq = time.perf_counter()
    lsq = least_squares_fit(model, data, bounds, start, noise, use_phase, use_jumps,
                            max_nfev=max_nfev)
    times = {"evaluation_s": per_eval, "lsq_s": time.perf_counter() - t_lsq}
    say(f"least squares: {', '.join(f'{n} = {v:.6g}' for n, v in zip(names, lsq.theta))} "
        f"({lsq.nfev} evaluations)")

    chain = None
    map_fn, pool = _mapper(int(workers), backend)
    try:
        if sample:
            def log_prob(theta):
                try:
                    pred = model(theta)
                except ParameterError:
                    return -math.inf
                return residuals(data, pred, use_phase, use_jumps).log_likelihood(noise)

            bar = Progress(steps, "posterior sampling", enabled=progress, unit="step")
            with bar:
                def step_done(done, total):
                    bar.update(done - bar.n)
                chain = sample_posterior(log_prob, prior_set, lsq.theta, walkers=walkers,
                                         steps=steps, burn=burn, seed=seed, map_fn=map_fn,
                                         progress=step_done,
                                         start_cov=_start_cov(lsq, prior_set))
            samples = chain.flat()
            times["sample_s"] = time.perf_counter() - t_lsq - times["lsq_s"]
        else:
            samples = lsq.theta[None, :]
        predictive = _predict(model, data, samples, draws if sample else 1, seed, map_fn,
                              predict_level_g, params, names, method, settings)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return IdentificationResult(names=names, params=params, data=data, bounds=bounds,
                                priors=prior_set, noise=noise, lsq=lsq, chain=chain,
                                predictive=predictive, method=method,
                                wall_time_s=time.perf_counter() - t_start,
                                use_phase=use_phase, use_jumps=use_jumps, extra=times)


def _start_cov(lsq, priors):
    """The walkers' start: the Laplace covariance with the priors' precision added,
    ``(J^T J + diag(1 / var_prior))^-1``, so that an unknown the data do not constrain
    (a flat direction of the least squares) starts spread over its prior, not in a
    point; None when that is not usable."""
    try:
        c = np.linalg.inv(lsq.information + np.diag(1.0 / prior_variances(priors)))
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(c)) or np.any(np.diag(c) <= 0):
        return None
    return 0.5 * (c + c.T)


def _predict(model, data, samples, draws, seed, map_fn, level_g, params, names, method,
             settings) -> PredictiveSweeps:
    """The model's transmissibility quantiles at the measured points (and at ``level_g``)."""
    sweeps = list(data)
    if level_g is not None:
        f = np.unique(np.concatenate([d.frequency_hz for d in data]))
        for direction in ("up", "down"):
            sweeps.append(SimpleNamespace(frequency_hz=f, level_g=float(level_g),
                                          direction=direction, channel=data[0].channel,
                                          has_phase=False, source="predicted"))
    target = ForwardModel(params, names, sweeps, method, settings)
    sizes = [s.frequency_hz.size for s in sweeps]

    def magnitudes(theta):
        try:
            pred = target(theta)
        except ParameterError:
            return np.full(sum(sizes), np.nan)
        return np.abs(np.concatenate(pred.response))

    bands = predictive_bands(magnitudes, samples, n_draws=min(draws, len(samples)),
                             seed=seed, map_fn=map_fn)
    return PredictiveSweeps(sweeps=tuple(sweeps), n_measured=len(data), sizes=tuple(sizes),
                            quantiles=bands)
