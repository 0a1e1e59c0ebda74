"""The least-squares fit: a fast first estimate of the unknowns, and the sampler's start.

Bounded least squares (:func:`scipy.optimize.least_squares`, trust region reflective,
finite-difference Jacobian) on the residuals of :mod:`.likelihood` in units of the
noise, over the unknowns scaled to ``[0, 1]`` between their bounds. With the noise
estimated, the residuals are first scaled by :data:`FIRST_SIGMA` and the noise is
then the fit's RMS residual per channel. The covariance is the Gauss-Newton one,
``(J^T J)^-1`` with the residuals in units of the (estimated) noise: the Laplace
approximation of the posterior under flat priors, which the sampler refines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..parameters import ParameterError
from .likelihood import FAILED_RESIDUAL, NoiseModel, residuals

FIRST_SIGMA = 0.05
"""Relative noise the fit assumes while it estimates the noise (5 %)."""


@dataclass
class LeastSquaresFit:
    """The least-squares estimate of the unknowns."""

    names: tuple[str, ...]
    theta: np.ndarray  # the estimate, in the unknowns' units
    covariance: np.ndarray  # Gauss-Newton covariance (NaN where J^T J is singular)
    information: np.ndarray  # J^T J, the data's Fisher information (noise units)
    sigma: dict[str, float]  # the noise per channel: given, or the RMS residual
    cost: float  # 0.5 * sum of squared scaled residuals
    n_residuals: int
    nfev: int
    n_failed: int  # model points without a periodic steady state at the estimate
    message: str

    @property
    def sd(self) -> np.ndarray:
        """Standard deviation of each unknown (Laplace approximation)."""
        return np.sqrt(np.clip(np.diag(self.covariance), 0, None))

    def to_json(self) -> dict:
        return {"unknowns": {n: {"value": float(v), "sd": float(s) if math.isfinite(s)
                                 else None}
                             for n, v, s in zip(self.names, self.theta, self.sd)},
                "noise_sigma": self.sigma, "cost": self.cost,
                "n_residuals": self.n_residuals, "evaluations": self.nfev,
                "failed_points": self.n_failed, "message": self.message}


def least_squares_fit(model, data, bounds: dict, start: dict, noise: NoiseModel,
                      use_phase: bool = True, use_jumps: bool = True,
                      max_nfev: int = 60) -> LeastSquaresFit:
    """Fit ``model``'s unknowns to ``data`` (see the module docstring).

    ``bounds`` and ``start`` map each unknown to ``(low, high)`` and its first value.
    """
    from scipy.optimize import least_squares

    names = model.unknowns
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    width = hi - lo
    u0 = np.clip((np.array([start[n] for n in names], float) - lo) / width, 0.0, 1.0)
    fallback = FIRST_SIGMA
    n_res = [0]

    def scaled(u):
        try:
            pred = model(lo + width * np.clip(u, 0.0, 1.0))
        except ParameterError:  # a combination the geometry refuses: far from the data
            return np.full(n_res[0] or 1, FAILED_RESIDUAL)
        r = residuals(data, pred, use_phase, use_jumps).scaled(noise, fallback)
        n_res[0] = r.size
        return r

    r0 = scaled(u0)
    if not n_res[0]:
        raise InputError("the model gives no prediction at the start values "
                         f"{dict(zip(names, (lo + width * u0).tolist()))}; start elsewhere")
    del r0
    sol = least_squares(scaled, u0, bounds=(0.0, 1.0), method="trf", diff_step=1e-3,
                        x_scale=1.0, max_nfev=max_nfev, xtol=1e-6, ftol=1e-8)
    theta = lo + width * sol.x
    pred = model(theta)
    res = residuals(data, pred, use_phase, use_jumps)
    sigma = res.rms() if noise.estimated else {ch: noise.of(ch, FIRST_SIGMA)
                                               for ch in res.by_channel}
    # the Jacobian in units of the noise found: rescale the channel rows
    J = sol.jac / width
    if noise.estimated:
        row = 0
        for ch, r in res.by_channel.items():
            J[row:row + r.size] *= FIRST_SIGMA / sigma[ch] if sigma[ch] > 0 else 1.0
            row += r.size
    info = J.T @ J
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        cov = np.full((len(names), len(names)), math.nan)
    return LeastSquaresFit(names, theta, cov, info, sigma, float(sol.cost),
                           int(sol.fun.size), int(sol.nfev), pred.n_failed, str(sol.message))
