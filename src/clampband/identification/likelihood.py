"""How well a prediction explains the measured sweeps: residuals and the likelihood.

Noise model: the measured transmissibility is the true one times ``(1 + e)``, ``e``
complex with independent parts of standard deviation ``sigma`` (relative noise, one
``sigma`` per channel). For small ``sigma`` this is Gaussian noise of standard
deviation ``sigma`` on ``log|H|`` and on the phase (radians), which is what the
residuals below measure:

* amplitude: ``log|H_model| - log|H_measured|`` at every point;
* phase (records with phase): the wrapped difference of the phases (rad);
* jumps: where a sweep jumps (a step of ``|log|H||`` larger than
  :data:`JUMP_STEP` between neighbouring points), the model's jump frequency minus
  the measured one, in units of the grid step there (the resolution of both). A jump
  that the other side does not show within :data:`JUMP_WINDOW` gives
  :data:`JUMP_PENALTY` steps (see :func:`jump_residuals`). The jumps are what
  identifies the nonlinearity: a fit on amplitudes alone can trade a shifted jump for
  amplitude error elsewhere.

With ``sigma`` given (:class:`NoiseModel`), the log-likelihood is Gaussian. With
``sigma`` estimated, each channel's ``sigma`` is integrated out under Jeffreys'
prior ``p(sigma) ~ 1/sigma``, which gives ``-(n/2) log(sum r^2)`` per channel (n
residuals): no extra dimension for the sampler, and ``sigma`` is reported as the
RMS residual.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

JUMP_STEP = 0.4
"""A step of ``|log|H||`` between neighbouring points above which a sweep jumps (a
factor 1.5 in amplitude)."""

JUMP_WINDOW = 0.1
"""Relative distance within which a model jump matches a measured one."""

JUMP_PENALTY = 3.0
"""Residual (in grid steps) of a jump the other side does not show."""

FAILED_RESIDUAL = 10.0
"""Residual (in noise standard deviations) of a point where the model has no periodic
steady state, for the least-squares fit (the sampler rejects such a model instead)."""


@dataclass(frozen=True)
class NoiseModel:
    """The relative noise of each channel: given (``sigma``) or estimated (None)."""

    sigma: dict[str, float] | None = None

    def __post_init__(self):
        if self.sigma is not None:
            for ch, s in self.sigma.items():
                if not (isinstance(s, int | float) and math.isfinite(s) and 0 < s < 1):
                    raise InputError(f"noise sigma = {s!r} for channel {ch!r}: must be in "
                                     f"(0, 1) (relative noise of the transmissibility)")

    @property
    def estimated(self) -> bool:
        return self.sigma is None

    def of(self, channel: str, fallback: float) -> float:
        """``sigma`` of ``channel`` (``fallback`` when estimated)."""
        if self.sigma is None:
            return fallback
        if channel in self.sigma:
            return float(self.sigma[channel])
        if "*" in self.sigma:
            return float(self.sigma["*"])
        raise InputError(f"noise: no sigma for channel {channel!r}; give one for every "
                         f"channel ({', '.join(sorted(self.sigma))} given) or '*'")


def parse_noise(text: str | float | None) -> NoiseModel:
    """``--noise`` as given: ``estimate`` (or None), one number for every channel, or
    ``CH=0.03,CH2=0.05``."""
    if text is None or (isinstance(text, str) and text.strip().lower() in ("", "estimate")):
        return NoiseModel()
    if isinstance(text, int | float):
        return NoiseModel({"*": float(text)})
    out = {}
    for item in str(text).split(","):
        key, _, val = item.rpartition("=")
        try:
            out[key.strip() or "*"] = float(val)
        except ValueError:
            raise InputError(f"--noise {text!r}: {val!r} is not a number; use 'estimate', "
                             f"0.03 or CHANNEL=0.03,...") from None
    return NoiseModel(out)


def jumps(freqs: np.ndarray, h: np.ndarray) -> list[tuple[float, float]]:
    """``(frequency, grid step)`` of each jump of a sweep: the midpoint and width of a
    step of ``|log|H||`` above :data:`JUMP_STEP` (points without a value skipped)."""
    ok = np.isfinite(h) & (np.abs(h) > 0)
    f, a = freqs[ok], np.log(np.abs(h[ok]))
    d = np.diff(a)
    idx = np.nonzero(np.abs(d) > JUMP_STEP)[0]
    return [(0.5 * (f[i] + f[i + 1]), f[i + 1] - f[i]) for i in idx]


def jump_residuals(model: list, measured: list) -> np.ndarray:
    """Residuals between the model's and the measured jumps of one sweep (grid steps).

    One per measured jump, and one more for the model's jumps that match none: its
    square is :data:`JUMP_PENALTY` squared times their number, so that the vector's
    length does not change with the parameters (the least-squares fit needs that).
    """
    out = []
    for fm, step in measured:
        near = [f for f, _ in model if abs(f - fm) <= JUMP_WINDOW * fm]
        out.append((min(near, key=lambda f: abs(f - fm)) - fm) / step if near
                   else JUMP_PENALTY)
    extra = sum(not any(abs(fm - f) <= JUMP_WINDOW * f for f, _ in measured)
                for fm, _ in model)
    out.append(JUMP_PENALTY * math.sqrt(extra))
    return np.asarray(out, float)


@dataclass
class Residuals:
    """The residuals of a prediction, per channel, before any noise scaling."""

    by_channel: dict[str, np.ndarray] = field(default_factory=dict)
    jumps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_failed: int = 0

    def scaled(self, noise: NoiseModel, fallback: float) -> np.ndarray:
        """All residuals in units of their standard deviation (failed points
        :data:`FAILED_RESIDUAL`), for the least-squares fit."""
        parts = [np.where(np.isfinite(r), r / noise.of(ch, fallback), FAILED_RESIDUAL)
                 for ch, r in self.by_channel.items()]
        return np.concatenate(parts + [self.jumps])

    def rms(self) -> dict[str, float]:
        """RMS of each channel's finite residuals (the noise estimate)."""
        return {ch: float(np.sqrt(np.mean(r[np.isfinite(r)] ** 2)))
                if np.isfinite(r).any() else math.nan for ch, r in self.by_channel.items()}

    def log_likelihood(self, noise: NoiseModel) -> float:
        """Log-likelihood (up to a constant); -inf where the model failed a point."""
        if self.n_failed:
            return -math.inf
        total = -0.5 * float(np.sum(self.jumps ** 2))
        for ch, r in self.by_channel.items():
            n = r.size
            if noise.estimated:
                total -= 0.5 * n * math.log(max(float(np.sum(r * r)), 1e-300))
            else:
                s = noise.of(ch, 1.0)
                total -= 0.5 * float(np.sum(r * r)) / s ** 2 + n * math.log(s)
        return total


def residuals(data, prediction, use_phase: bool = True, use_jumps: bool = True
              ) -> Residuals:
    """The residuals of ``prediction`` (:class:`~.forward.Prediction`) against ``data``."""
    out = Residuals(n_failed=prediction.n_failed)
    by: dict[str, list] = {}
    jr = []
    for d, hm in zip(data, prediction.response):
        meas = np.asarray(d.response)
        parts = [np.log(np.abs(hm)) - np.log(np.abs(meas))]
        if use_phase and d.has_phase:
            parts.append(np.angle(hm / meas))  # wrapped to (-pi, pi]
        by.setdefault(d.channel, []).extend(parts)
        if use_jumps:
            jr.append(jump_residuals(jumps(d.frequency_hz, hm),
                                     jumps(d.frequency_hz, meas)))
    out.by_channel = {ch: np.concatenate(v) for ch, v in by.items()}
    out.jumps = np.concatenate(jr) if jr else np.zeros(0)
    return out
