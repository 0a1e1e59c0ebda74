"""The front door: one function per question, exported as ``clampband.<name>``.

Each takes the joint as a :class:`~clampband.parameters.JointParameters` or the
name (or TOML path) of a preset, checks its input (an
:class:`~clampband.errors.InputError` names the argument, its value and the
allowed range) and returns a result object with ``to_xarray()`` (labelled
data with units) and ``plot(ax=None, path=None)``.

===================  ================================================================
``steady_state``     the steady state at one frequency (Fig. 12)
``sweep``            the stepped-sine frequency response, up and down (Fig. 13)
``branches``         continued branches, stable and unstable (Fig. 13)
``simulate``         a time history at a frequency or under a frequency schedule
``find_attractors``  every stable steady state at one frequency, basin shares
``attractor_map``    attractors over a frequency range and every branch through them
===================  ================================================================

Examples
--------
>>> import clampband
>>> r = clampband.steady_state("baseline", 300.0)
>>> r.summary.period_multiple
2
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import validation as V
from .errors import InputError
from .parameters import JointParameters

SOLVER_METHODS = ("exact", "time", "hbm")


def _params(params) -> JointParameters:
    """A parameter set from a JointParameters, a preset name or a TOML path."""
    if isinstance(params, JointParameters):
        return params
    if isinstance(params, str):
        from . import presets

        return presets.get(params)
    raise InputError(f"params = {params!r}: expected JointParameters or a preset name/path "
                     "(e.g. 'baseline', 'paper-calibrated')")


def steady_state(params, frequency_hz: float, method: str = "exact", x0=None,
                 settings: dict | None = None, contact=None):
    """The steady state of Eq. (22) at one frequency, from rest (or from ``x0``).

    Parameters
    ----------
    params : JointParameters or preset name
    frequency_hz : excitation frequency (Hz), > 0
    method : ``exact`` (piecewise-exact, set-valued friction, Floquet stability),
        ``time`` (compiled time integration of the smoothed law) or ``hbm``
        (harmonic balance with Hill stability; a periodic solution near the
        guess, not settled, possibly unstable)
    x0 : state ``(z, z_r, dz/dt, dz_r/dt)`` at phase 0 (default: rest)
    settings : solver settings (see ``docs/exact_solver.md``; unknown keys are refused)
    contact : an identified contact law (``clampband fe identify``)

    Returns
    -------
    clampband.analysis.response.SteadyResponse
        ``.steady`` (the :class:`~clampband.solvers.base.SteadyState`) and ``.summary``.
    """
    from .analysis.response import steady_response

    V.choice("method", method, SOLVER_METHODS)
    return steady_response(_params(params), frequency_hz, method, settings, x0, contact)


def sweep(params, freqs, direction: str = "both", method: str = "exact",
          settings: dict | None = None, start_state=None, progress: bool = False,
          contact=None):
    """Stepped-sine sweep(s) over ``freqs`` (Hz): the frequency response (Fig. 13).

    Each steady state starts from the previous one (from rest, or ``start_state``, at
    the first frequency of each direction). Jumps are confirmed by re-stepping, folds
    and period doublings located from the Floquet data (method ``exact``).

    Returns
    -------
    clampband.analysis.frf.FrequencyResponse
    """
    from .analysis.frf import frequency_sweep

    V.choice("method", method, SOLVER_METHODS)
    return frequency_sweep(_params(params), freqs, direction, method, settings,
                           progress=progress, contact=contact, start_state=start_state)


def branches(params, f_from: float = 20.0, f_to: float = 600.0, method: str = "shooting",
             harmonics: int | None = None, follow_subharmonics: bool = True):
    """Continued branches of periodic solutions over ``[f_from, f_to]`` Hz, stable and
    unstable, with folds and period doublings (``shooting``: exact return map; ``hbm``:
    harmonic balance with Hill stability).

    Returns
    -------
    clampband.analysis.branches.BranchSet
    """
    from .analysis.branches import frequency_response_branches

    return frequency_response_branches(_params(params), f_from, f_to, method, harmonics,
                                       follow_subharmonics=follow_subharmonics)


@dataclass
class TimeHistory:
    """A simulated time history of Eq. (22): states on a uniform time grid.

    Attributes
    ----------
    t : sample times (s)
    x : states ``(z, z_r, dz/dt, dz_r/dt)`` at ``t``, shape ``(n, 4)`` (m, m/s)
    frequency_hz : excitation frequency at each sample (Hz)
    method : the solver (``exact`` or ``time``)
    contact_state : per sample, for ``exact``: 0 closed, 1 open-opening,
        2 open-closing, 3 stick (else None)
    """

    t: np.ndarray
    x: np.ndarray
    frequency_hz: np.ndarray
    method: str
    contact_state: np.ndarray | None = None
    params: JointParameters | None = field(default=None, repr=False)

    def to_xarray(self):
        import xarray as xr

        data = {
            "z": ("time", self.x[:, 0], {"units": "m", "long_name": "payload displacement"}),
            "z_r": ("time", self.x[:, 1], {"units": "m", "long_name": "flange opening z_r"}),
            "dz": ("time", self.x[:, 2], {"units": "m/s"}),
            "dz_r": ("time", self.x[:, 3], {"units": "m/s"}),
            "frequency": ("time", self.frequency_hz, {"units": "Hz",
                                                      "long_name": "excitation frequency"})}
        if self.contact_state is not None:
            data["contact_state"] = ("time", self.contact_state.astype(np.int8),
                                     {"flag_values": np.arange(4, dtype=np.int8),
                                      "flag_meanings": "closed open_opening open_closing "
                                                       "stick"})
        attrs = {"method": self.method}
        if self.params is not None:
            attrs.update({f"param_{k}": v for k, v in self.params.to_dict().items()})
        return xr.Dataset(data, coords={"time": ("time", self.t, {"units": "s"})}, attrs=attrs)

    def plot(self, ax=None, path=None):
        """Payload displacement and flange opening against time (mm).

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from .plotting.common import finish
        from .plotting.response import plot_time_history

        return finish(plot_time_history(self, ax=ax), path)


def simulate(params, frequency_hz, duration_s: float | None = None, x0=None,
             method: str = "exact", samples_per_period: int = 64,
             settings: dict | None = None) -> TimeHistory:
    """A time history from ``x0`` (default rest).

    Parameters
    ----------
    params : JointParameters or preset name
    frequency_hz : a frequency (Hz) held for ``duration_s``, or a schedule of
        ``(frequency_hz, duration_s)`` steps (stepped sine, phase continuous)
    duration_s : length of the run for a single frequency (s)
    x0 : initial state (default rest)
    method : ``exact`` (piecewise-exact) or ``time`` (smoothed law, time integration)
    samples_per_period : output samples per period of the first frequency

    Returns
    -------
    TimeHistory
    """
    from .dynamics import DynamicSystem

    p = _params(params)
    V.choice("method", method, SOLVER_METHODS)
    spp = V.integer("samples_per_period", samples_per_period, 4, 100000)
    if np.ndim(frequency_hz) == 0:
        f = V.frequency("frequency_hz", frequency_hz)
        if duration_s is None:
            raise InputError("duration_s: give the length of the run (s) for one frequency")
        schedule = [(f, V.number("duration_s", duration_s, 0.0))]
    else:
        if duration_s is not None:
            raise InputError("duration_s: not used with a schedule of (frequency, duration)")
        try:
            schedule = [(V.frequency("schedule frequency", a),
                         V.number("schedule duration", b, 0.0)) for a, b in frequency_hz]
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError("frequency_hz: expected a frequency or (frequency_hz, "
                             "duration_s) pairs") from None
        if not schedule:
            raise InputError("frequency_hz: the schedule is empty")
    x0 = None if x0 is None else V.state("x0", x0)
    from .solvers.base import get_solver

    solver = get_solver(method)(DynamicSystem.from_params(p), **(settings or {}))
    t, x, f, codes = solver.simulate(schedule, x0, spp)
    return TimeHistory(t=t, x=x, frequency_hz=f, method=method, contact_state=codes, params=p)


def find_attractors(params, frequency_hz: float, samples: int = 256, kmax: int = 6,
                    seed: int | None = 0, box_factor: float = 5.0, **search_options):
    """Every stable steady state at one frequency with its basin share (see
    ``docs/attractors.md``). ``params`` may also be an
    :class:`~clampband.attractors.model.OrbitModel` (e.g. a reference oscillator).

    Returns
    -------
    clampband.attractors.search.AttractorSet
        ``.attractors`` sorted by amplitude, largest first; ``.largest()``, ``.to_json()``.
    """
    from .attractors import search

    return search.find_attractors(_model(params, box_factor), frequency_hz, samples, kmax,
                                  seed, **search_options)


def attractor_map(params, freqs, samples: int = 64, kmax: int = 6, seed: int | None = 0,
                  continue_branches: bool = True, box_factor: float = 5.0, **search_options):
    """Attractors on a frequency grid and every branch through them, continued.

    Returns
    -------
    clampband.attractors.diagram.AttractorDiagram
        ``.largest_amplitude()`` (the worst case per frequency), ``.from_rest_amplitude()``,
        ``.branch_summary()``, ``.to_xarray()``, ``.plot()``.
    """
    from .attractors.diagram import attractor_diagram

    return attractor_diagram(_model(params, box_factor), freqs, samples, kmax, seed,
                             continue_branches, **search_options)


def _model(params, box_factor):
    from .attractors.model import JointModel, OrbitModel

    if isinstance(params, OrbitModel):
        return params
    return JointModel(_params(params), box_factor=box_factor)
