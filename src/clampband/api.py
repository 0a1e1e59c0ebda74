"""The front door: one function per question (the analyses also as ``clampband.<name>``).

Each takes the joint as a :class:`~clampband.parameters.JointParameters` or the
name (or TOML path) of a preset, checks its input (an
:class:`~clampband.errors.InputError` names the argument, its value and the
allowed range) and returns a result object with ``to_xarray()`` (labelled
data with units) and ``plot(ax=None, path=None)``.

======================  ================================================================
``steady_state``        the steady state at one frequency (Fig. 12)
``sweep``               the stepped-sine frequency response, up and down (Fig. 13)
``branches``            continued branches, stable and unstable (Fig. 13)
``simulate``            a time history at a frequency or under a frequency schedule
``find_attractors``     every stable steady state at one frequency, basin shares
``attractor_map``       attractors over a frequency range and every branch through them
``jump``                the jump in time between two frequencies (Fig. 14)
``stepped_sine``        the sine test under a launch-vehicle spec (also ``swept_sine``,
                        ``worst_case_sine``, ``notch``)
``wedge_study``         Figs. 15 and 16 (also ``preload_study``); any study:
                        ``define_study`` then ``run_defined_study`` (backends, cache)
``calibrate``           fit the parameters the paper does not give to its numbers
``damping_comparison``  the paper's numbers under each damping model
======================  ================================================================

Below them, what the command line parses and checks (``parse_frequencies``,
``check_harmonics``, ...), each a thin function that names a bad argument in one line.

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

from . import dynamics as _dynamics
from . import validation as V
from .errors import InputError
from .parameters import JointParameters


def _method(method) -> str:
    """``method`` if it names a registered solver (built-in or added with
    :func:`clampband.solvers.base.register`), else a one-line InputError naming them."""
    from .solvers.base import get_solver

    get_solver(method)
    return method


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
                 settings: dict | None = None, contact=None, excitation=None):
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
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    clampband.analysis.response.SteadyResponse
        ``.steady`` (the :class:`~clampband.solvers.base.SteadyState`) and ``.summary``.
    """
    from .analysis.response import steady_response

    _method(method)
    return steady_response(_params(params), frequency_hz, method, settings, x0, contact,
                           excitation)


def sweep(params, freqs, direction: str = "both", method: str = "exact",
          settings: dict | None = None, start_state=None, progress: bool = False,
          contact=None, *, parallel: bool = True, excitation=None):
    """Stepped-sine sweep(s) over ``freqs`` (Hz): the frequency response (Fig. 13).

    Each steady state starts from the previous one (from rest, or ``start_state``, at
    the first frequency of each direction). Jumps are confirmed by re-stepping, folds
    and period doublings located from the Floquet data (method ``exact``).
    ``parallel``: run the up and down sweeps side by side (threads or two processes);
    False keeps them in this process. ``excitation``: the base's, a HarmonicBase or an
    amplitude ``Z_H`` in m (default the paper's 1 mm, Sec. 5.1).

    Returns
    -------
    clampband.analysis.frf.FrequencyResponse
    """
    from .analysis.frf import frequency_sweep

    _method(method)
    return frequency_sweep(_params(params), freqs, direction, method, settings,
                           progress=progress, contact=contact, start_state=start_state,
                           parallel=V.flag("parallel", parallel), excitation=excitation)


def branches(params, f_from: float = 20.0, f_to: float = 600.0, method: str = "shooting",
             harmonics: int | None = None, follow_subharmonics: bool = True,
             payload=None, adapter=None, hill_modes: int | None = 4,
             stability: str = "auto", excitation=None):
    """Continued branches of periodic solutions over ``[f_from, f_to]`` Hz, stable and
    unstable, with folds and period doublings (``shooting``: exact return map; ``hbm``:
    harmonic balance, its stability by ``stability``: ``auto``, the exact one-period map
    from each orbit where the balance's law is the exact solver's (no friction, or the
    sign law), Hill's method otherwise; or ``hill`` / ``monodromy`` explicitly).

    With a ``payload`` and/or ``adapter`` structure (beyond the paper; see
    :func:`coupled_sweep`): ``hbm`` with the linear DOFs condensed, Hill's stability on a
    Craig-Bampton reduction to the joint and ``hill_modes`` modes (None: the full
    system); ``shooting`` on the exact solver's general path (its monodromy gives the
    stability); the amplitude that of the payload's interface. ``excitation``: the base's,
    a HarmonicBase or an amplitude ``Z_H`` in m (default the paper's 1 mm).

    Returns
    -------
    clampband.analysis.branches.BranchSet
    """
    from .analysis.branches import frequency_response_branches
    from .solvers.base import check_stability

    p = _params(params)
    if payload is None and adapter is None:
        return frequency_response_branches(p, f_from, f_to, method, harmonics,
                                           follow_subharmonics=follow_subharmonics,
                                           stability_method=check_stability(stability),
                                           excitation=excitation)
    from .analysis.coupled import coupled_branches

    return coupled_branches(p, f_from, f_to, method, harmonics, follow_subharmonics,
                            payload, adapter, hill_modes, check_stability(stability),
                            excitation=excitation)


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
    amplitude_m: float | None = None  # the base excitation's Z_H (m)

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
        if self.amplitude_m is not None:
            attrs["excitation_Z_H_m"] = self.amplitude_m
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
             settings: dict | None = None, excitation=None) -> TimeHistory:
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
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    TimeHistory
    """
    from .dynamics import DynamicSystem

    p = _params(params)
    _method(method)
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

    system = DynamicSystem.from_params(p, excitation=excitation)
    solver = get_solver(method)(system, **(settings or {}))
    t, x, f, codes = solver.simulate(schedule, x0, spp)
    return TimeHistory(t=t, x=x, frequency_hz=f, method=method, contact_state=codes, params=p,
                       amplitude_m=system.amplitude_m)


def find_attractors(params, frequency_hz: float, samples: int = 256, kmax: int = 6,
                    seed: int | None = 0, box_factor: float = 5.0, excitation=None,
                    **search_options):
    """Every stable steady state at one frequency with its basin share (see
    ``docs/attractors.md``). ``params`` may also be an
    :class:`~clampband.attractors.model.OrbitModel` (e.g. a reference oscillator);
    ``excitation``: the base's for Eq. (22) (default the paper's 1 mm).

    Returns
    -------
    clampband.attractors.search.AttractorSet
        ``.attractors`` sorted by amplitude, largest first; ``.largest()``, ``.to_json()``.
    """
    from .attractors import search

    V.options("attractor search", search_options,
              search.SEARCH_OPTIONS + ("box_factor", "excitation"))
    return search.find_attractors(_model(params, box_factor, excitation), frequency_hz,
                                  samples, kmax, seed, **search_options)


def attractor_map(params, freqs, samples: int = 64, kmax: int = 6, seed: int | None = 0,
                  continue_branches: bool = True, box_factor: float = 5.0, excitation=None,
                  **search_options):
    """Attractors on a frequency grid and every branch through them, continued
    (``excitation``: as :func:`find_attractors`).

    Returns
    -------
    clampband.attractors.diagram.AttractorDiagram
        ``.largest_amplitude()`` (the worst case per frequency), ``.from_rest_amplitude()``,
        ``.branch_summary()``, ``.to_xarray()``, ``.plot()``.
    """
    from .attractors.diagram import attractor_diagram

    return attractor_diagram(_model(params, box_factor, excitation), freqs, samples, kmax, seed,
                             continue_branches, **search_options)


def _model(params, box_factor, excitation=None):
    from .attractors.model import JointModel, OrbitModel

    if isinstance(params, OrbitModel):
        if excitation is not None:
            raise InputError("excitation: give it to the model (an OrbitModel carries its own)")
        return params
    return JointModel(_params(params), box_factor=box_factor, excitation=excitation)


# --- front-door helpers for the CLI and the report (they compute through these) ----------
# Thin: each checks its input and hands over to the module that computes, imported when
# called, so that ``import clampband`` (and ``clampband --help``) stays light.

#: the state of Eq. (22) at phase 0, in this order (m, m, m/s, m/s)
STATE_NAMES = _dynamics.STATE_NAMES


def solver(method: str):
    """The steady-state solver class registered as ``method``.

    Parameters
    ----------
    method : str
        A registered solver name (``exact``, ``time``, ``hbm``, or one registered
        with :func:`clampband.solvers.base.register`).

    Returns
    -------
    type
        The :class:`~clampband.solvers.base.SteadyStateSolver` subclass: its
        ``OPTIONS``, ``DEFAULTS`` and capabilities (``shoots_orbits``, ...).

    Raises
    ------
    InputError
        ``method`` is not a registered name (the message lists them).
    """
    from .solvers.base import get_solver

    return get_solver(method)


def parse_frequencies(text: str) -> np.ndarray:
    """A frequency grid (Hz) from ``START:STOP:STEP`` (STOP included when on the grid) or
    ``F1,F2,...``.

    Parameters
    ----------
    text : str
        The grid as written on a command line.

    Returns
    -------
    numpy.ndarray
        The frequencies (Hz), each finite and > 0.

    Raises
    ------
    InputError
        Anything else, quoting the text (at most 100 000 points).
    """
    from .analysis.frf import parse_frequencies as parse

    return parse(text)


def linear_reference(params, freqs, shell_factor: float = 0.5, excitation=None) -> np.ndarray:
    """The payload amplitude of the rings-fixed linear system, Eq. (24), in closed form.

    Parameters
    ----------
    params : JointParameters or preset name
    freqs : frequencies (Hz), each finite and > 0
    shell_factor : float
        Shell stiffness as a fraction of ``k_s`` (0.5 as printed; 1.0 gives the
        paper's 242 Hz, see ``docs/errata.md``), > 0.
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    numpy.ndarray
        Amplitude (m) at each frequency.
    """
    from .dynamics import linear_reference_amplitude

    f = V.frequencies("freqs", freqs)
    return linear_reference_amplitude(_params(params), f,
                                      V.number("shell_factor", shell_factor, 0.0), excitation)


def jump(params, f1: float, f2: float, hold_s: float = 0.2, x0=None, settle: bool = True,
         settings: dict | None = None, samples_per_period: int = 32, excitation=None):
    """A time simulation whose frequency steps ``f1 -> f2 -> f1``, ``hold_s`` each (Fig. 14).

    Parameters
    ----------
    params : JointParameters or preset name
    f1, f2 : float
        First (and last) frequency and the frequency stepped to (Hz), > 0.
    hold_s : float
        Time at each frequency (s), > 0.
    x0 : 4 numbers, optional
        Initial state ``(z, z_r, dz/dt, dz_r/dt)``; default: with ``settle``, the
        steady state a stepped sine up to ``f1`` reaches, else rest.
    settle : bool
        Start on the branch an upward sweep is on at ``f1`` (when ``x0`` is None).
    settings : dict, optional
        Time-solver settings (unknown keys are refused).
    samples_per_period : int
        Output samples per excitation period, >= 2.
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    clampband.analysis.response.JumpSimulation
        ``.to_json()`` (segment-end amplitudes, the hysteresis verdict),
        ``.to_xarray()``, ``.plot()``.
    """
    from .analysis.response import jump_in_time

    return jump_in_time(_params(params), f1, f2, hold_s, x0=x0, settle=V.flag("settle", settle),
                        settings=settings, samples_per_period=samples_per_period,
                        excitation=excitation)


def check_harmonics(harmonics: int) -> int:
    """``harmonics`` as the number of harmonics of a harmonic balance (1..the HBM maximum).

    Raises
    ------
    InputError
        Not an integer in range (booleans and floats refused).
    """
    from .solvers.hbm import check_hbm_arguments

    check_hbm_arguments(harmonics)
    return int(harmonics)


def check_attractor_search(samples: int, kmax: int, seed: int | None = 0,
                           frequencies: int = 1, dim: int = 4,
                           names: dict | None = None) -> tuple[int, int]:
    """Check the size and the seed of an attractor search before running one.

    Parameters
    ----------
    samples : int
        Initial states per frequency, >= 1, that fit in the available memory.
    kmax : int
        Largest period multiple looked for, 1..64.
    seed : int or None
        Seed of the design: an integer >= 0, or None.
    frequencies : int
        Frequencies searched (a diagram keeps each one's states), for the memory estimate.
    dim : int
        Components of the state (4 for Eq. (22)), for the memory estimate.
    names : dict, optional
        How messages name ``samples``, ``kmax`` and ``seed`` (the command line's options:
        ``{"samples": "--samples", ...}``).

    Returns
    -------
    tuple of int
        ``(samples, kmax)``.

    Raises
    ------
    InputError
        Out of range, not a seed, or more samples than the memory holds (the estimate
        and the available memory in the message).
    """
    from .attractors.search import check_search_arguments

    return check_search_arguments(samples, kmax, seed=seed, dim=dim,
                                  frequencies=frequencies, names=names)[:2]


def parse_basin_grid(grid, name: str = "basin grid", dim: int = 4) -> tuple[int, int]:
    """A basin grid ``"NxM"`` (or a pair of ints) as ``(columns, rows)``, each 2..2000.

    ``name`` names the grid in messages (``--basin-grid``); ``dim``, the components of
    the state, enters the memory estimate.

    Raises
    ------
    InputError
        Not of that form, out of range, or more initial states than the memory holds.
    """
    from .attractors.basins import parse_grid

    return parse_grid(grid, name, dim)


def joint_model(params, box_factor: float = 5.0, excitation=None):
    """The joint as the attractor analyses see it: Eq. (22) with the exact solver.

    Parameters
    ----------
    params : JointParameters or preset name
    box_factor : float
        Half-widths of the box of initial states in units of the response scale, > 0.
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    clampband.attractors.model.JointModel
        Pass it as ``params`` to :func:`find_attractors`, :func:`attractor_map` and
        :func:`basin_map` (one model, its caches shared); ``steady_state(f, x0, kmax)``,
        ``describe(samples)``.
    """
    from .attractors.model import JointModel

    return JointModel(_params(params), box_factor=box_factor, excitation=excitation)


def basin_map(params, frequency_hz: float, axes=("z", "z_r"), grid=None, samples: int = 64,
              kmax: int = 6, seed: int | None = 0, box_factor: float = 5.0, excitation=None,
              **search_options):
    """Basins of attraction of every attractor on a 2-D slice of initial states.

    Parameters
    ----------
    params : JointParameters, preset name or an OrbitModel (see :func:`joint_model`)
    frequency_hz : float
        Excitation frequency (Hz), > 0.
    axes : two of :data:`STATE_NAMES`
        The state components along the columns and the rows; the others are the
        box centre with zero velocities.
    grid : ``"NxM"`` or ``(columns, rows)``, optional
        Default 60 x 60.
    samples, kmax, seed : as :func:`find_attractors`, for the preliminary search
        whose attractors seed the map
    box_factor, excitation
        As :func:`find_attractors` (ignored for an OrbitModel).
    **search_options
        Further keywords of :func:`clampband.attractors.basins.basin_map`.

    Returns
    -------
    clampband.attractors.basins.BasinMap
        ``.shares()``, ``.to_json()``, ``.to_xarray()``, ``.plot()``.
    """
    from .attractors import basins

    if grid is not None:
        search_options["grid"] = parse_basin_grid(grid)
    return basins.basin_map(_model(params, box_factor, excitation), frequency_hz, axes, kmax=kmax,
                            samples=samples, seed=seed, **search_options)


def local_peak(frf, f_lo: float, f_hi: float, direction: str = "up",
               period_multiple: int | None = None) -> tuple[float, float]:
    """The largest interior local maximum of a sweep's amplitude within ``[f_lo, f_hi]`` Hz.

    Parameters
    ----------
    frf : clampband.analysis.frf.FrequencyResponse
        A result of :func:`sweep`.
    f_lo, f_hi : float
        The band searched (Hz).
    direction : ``up`` or ``down``
    period_multiple : int, optional
        Only points of this response period count.

    Returns
    -------
    tuple of float
        ``(frequency_hz, amplitude_m)``, NaN for both when the band has no local maximum.
    """
    from .analysis.features import local_peak as peak

    V.choice("direction", direction, ("up", "down"))
    return peak(frf, V.number("f_lo", f_lo), V.number("f_hi", f_hi), direction,
                period_multiple)


def subharmonic_ranges(frf, direction: str = "up") -> list[tuple[float, float]]:
    """The frequency intervals (Hz) where a sweep's response has period multiple k > 1.

    Parameters
    ----------
    frf : clampband.analysis.frf.FrequencyResponse
        A result of :func:`sweep`.
    direction : ``up`` or ``down``

    Returns
    -------
    list of (float, float)
    """
    from .analysis.features import subharmonic_ranges as ranges

    return ranges(frf, V.choice("direction", direction, ("up", "down")))


def stable_ends(branches) -> list[dict]:
    """Where a stepped sine along the stable part of each branch leaves it.

    Parameters
    ----------
    branches : list of clampband.analysis.continuation.Branch
        E.g. ``attractor_map(...).branches``.

    Returns
    -------
    list of dict
        ``{"frequency_hz", "kind", "period_multiple", "direction", "amplitude_m",
        "branch"}`` per fold, period doubling or Neimark-Sacker point where the
        stability changes, sorted by frequency (``direction`` ``up``: a sweep up on
        the stable side jumps off there).
    """
    from .studies.calibration import stable_ends as ends

    return ends(branches)


def harmonic_balance(params, frequency_hz: float, samples, harmonics: int = 10,
                     period_multiple: int = 1, excitation=None) -> float:
    """The payload amplitude of the harmonic-balance solution started from ``samples``.

    Newton on the AFT residual of Eq. (22) with ``harmonics`` harmonics of
    ``f / period_multiple``, from the Fourier coefficients of ``samples`` (e.g.
    ``steady_state(p, f, "time").steady.x``): a convergence study in ``harmonics``
    of one orbit (single-threaded BLAS, as for every small dense system).

    Parameters
    ----------
    params : JointParameters or preset name
    frequency_hz : float
        Excitation frequency (Hz), > 0.
    samples : array (n, 4)
        States sampled uniformly over one period ``k T``.
    harmonics : int
        Harmonics of the base frequency ``f / k``.
    period_multiple : int
        ``k``.
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    float
        Half peak-to-peak of ``z`` (m).

    Raises
    ------
    SolverError
        Newton did not converge (the message says where).
    """
    from .dynamics import DynamicSystem
    from .errors import SolverError
    from .solvers.hbm import HarmonicBalance, check_hbm_arguments, single_thread_blas

    f = V.frequency("frequency_hz", frequency_hz)
    check_hbm_arguments(harmonics, period_multiple)
    x = np.asarray(samples, float)
    if x.ndim != 2 or x.shape[0] < 4 or x.shape[1] < 2:
        raise InputError(f"samples: shape {x.shape}; expected (n >= 4, 4) states over a period")
    hb = HarmonicBalance(DynamicSystem.from_params(_params(params), excitation=excitation),
                         harmonics,
                         period_multiple)
    with single_thread_blas():
        sol = hb.solve(hb.guess_from_samples(x), f)
    if not sol.converged:
        raise SolverError(f"harmonic balance at {f:g} Hz, H = {harmonics}, k = "
                          f"{period_multiple}: no convergence ({sol.message or 'Newton'})")
    return hb.amplitude(sol.coefficients)


def wedge_study(params, alphas, method: str = "auto", settings: dict | None = None,
                analysis: str = "sweep", backend="serial", cache=False, progress: bool = False,
                excitation=None):
    """Fig. 15: the primary resonance (frequency, amplitude) against the wedge angle.

    Parameters
    ----------
    params : JointParameters or preset name
        The base set; ``alpha`` is varied.
    alphas : wedge angles (deg)
    method : ``auto`` (exact if it agrees with time on a spot check), ``time`` or ``exact``
    settings : dict, optional
        Of the analysis: ``f_min``, ``f_max``, ``step``, ``refine_step``, ``direction``
        (``sweep``) or ``f_min``, ``f_max`` (``branch``).
    analysis : ``sweep`` (stepped sweeps, refined at the peak) or ``branch`` (continuation)
    backend, cache, progress
        As :func:`clampband.studies.runner.run_study` (default: in this process, no cache).
    excitation : HarmonicBase or an amplitude ``Z_H`` (m), optional
        The base excitation (default the paper's 1 mm, Sec. 5.1)

    Returns
    -------
    clampband.studies.runner.StudyResult
        ``.dataset`` along ``alpha``; :func:`wedge_trends` of it.
    """
    from .studies.paper_studies import wedge_study as study
    from .studies.runner import run_study

    V.choice("analysis", analysis, ("sweep", "branch"))
    return run_study(study(alphas, _params(params), settings, method, analysis, excitation),
                     backend=backend, cache=cache, progress=progress)


def preload_study(params, S_values, freqs=None, method: str = "auto",
                  backend="serial", cache=False, progress: bool = False, excitation=None):
    """Fig. 16: the steady-state payload amplitude against the preload ``S`` at ``freqs``.

    Parameters
    ----------
    params : JointParameters or preset name
        The base set; ``S`` is varied.
    S_values : preloads (N)
    freqs : excitation frequencies (Hz); default those of Fig. 12 (60, 120, 300, 500)
    method, backend, cache, progress, excitation : as :func:`wedge_study`

    Returns
    -------
    clampband.studies.runner.StudyResult
        ``.dataset`` along ``S`` and ``frequency``; :func:`preload_trends` of it.
    """
    from .studies.paper_studies import PRELOAD_FREQS
    from .studies.paper_studies import preload_study as study
    from .studies.runner import run_study

    f = V.frequencies("freqs", PRELOAD_FREQS if freqs is None else freqs).tolist()
    return run_study(study(S_values, f, _params(params), method, excitation), backend=backend,
                     cache=cache, progress=progress)


def wedge_trends(dataset) -> dict:
    """The Fig. 15 trends of a :func:`wedge_study` Dataset, checked: frequency falls,
    amplitude rises, both at a decreasing rate (``*_change_*``, ``*_falls*``,
    ``*_rises*``, ``*_rate_decreasing``)."""
    from .studies.paper_studies import wedge_trends as trends

    return trends(dataset)


def preload_trends(dataset) -> dict:
    """The Fig. 16 trend of a :func:`preload_study` Dataset: the relative spread of the
    amplitude over ``S`` per frequency (``frequency_hz``, ``relative_spread``,
    ``max_relative_spread``)."""
    from .studies.paper_studies import preload_trends as trends

    return trends(dataset)


# --- sine tests (clampband.sine) ---------------------------------------------------------

def sine_spec(source="paper"):
    """A launch-vehicle sine spec: ``"paper"`` (the paper's 1 mm, 20-600 Hz) or a TOML path.

    Parameters
    ----------
    source : str or path
        ``"paper"``, or a TOML file of ``[[band]]`` tables (``f_lo_hz``, ``f_hi_hz``,
        ``level``, ``unit`` = g | m/s^2 | mm | m).

    Returns
    -------
    clampband.sine.spec.SineSpec
    """
    from .sine.spec import load_spec, paper_spec

    if isinstance(source, str) and source == "paper":
        return paper_spec()
    return load_spec(source)


def sine_limits(path):
    """Response limits (``payload_g``, ``interface_force_kN``, ``zr_max_mm``) from TOML.

    Returns
    -------
    clampband.sine.notching.Limits
    """
    from .sine.notching import load_limits

    return load_limits(path)


def sine_grid(spec, points_per_octave: int = 48) -> np.ndarray:
    """The stepped-sine grid of a spec: log-spaced, with the band edges.

    Parameters
    ----------
    spec : SineSpec (see :func:`sine_spec`)
    points_per_octave : int
        Grid density, 4..1000.

    Returns
    -------
    numpy.ndarray
        Frequencies (Hz), ascending.
    """
    from .sine.stepped import default_grid

    return default_grid(spec, V.integer("points_per_octave", points_per_octave, 4, 1000))


def sine_sweep_duration(spec, rate_oct_per_min: float) -> float:
    """The simulated time of a logarithmic sweep over the spec's frequency range.

    Parameters
    ----------
    spec : SineSpec (see :func:`sine_spec`)
    rate_oct_per_min : float
        Sweep rate (octaves per minute), > 0.

    Returns
    -------
    float
        Duration (s).
    """
    from .sine.swept import sweep_duration_s

    rate = V.number("rate_oct_per_min", rate_oct_per_min, 0.0)
    return sweep_duration_s(spec.f_min_hz, spec.f_max_hz, rate)


def stepped_sine(params, spec, freqs=None, direction: str = "up", method: str = "exact",
                 settings: dict | None = None, progress: bool = False):
    """The stepped-sine response to a sine spec: payload g, interface force, joint
    opening and the slip and gap margins at each frequency.

    Parameters
    ----------
    params : JointParameters or preset name
    spec : SineSpec (see :func:`sine_spec`)
    freqs : frequencies (Hz); default :func:`sine_grid`
    direction : ``up`` or ``down``
    method, settings : the steady-state solver and its options
    progress : a progress bar on stderr

    Returns
    -------
    clampband.sine.stepped.SineResponse
    """
    from .sine.stepped import stepped_sine as run

    return run(_params(params), spec, freqs, direction, method, settings, progress)


def worst_case_sine(params, spec, freqs=None, samples: int = 32, kmax: int = 6,
                    seed: int | None = 0, seed_responses=(), progress: bool = False):
    """The largest stable response to a sine spec at each frequency (every coexisting
    steady state searched, as :func:`find_attractors`), with its margins.

    Parameters
    ----------
    params : JointParameters or preset name
    spec : SineSpec
    freqs : frequencies (Hz); default :func:`sine_grid`
    samples, kmax, seed : of the attractor search at each frequency
    seed_responses : stepped-sine responses whose states seed the searches
    progress : a progress bar on stderr

    Returns
    -------
    clampband.sine.stepped.SineResponse
    """
    from .sine.stepped import worst_case_sine as run

    return run(_params(params), spec, freqs, samples, kmax, seed,
               seed_responses=seed_responses, progress=progress)


def notch(params, spec, limits, freqs=None, direction: str = "up", method: str = "exact",
          progress: bool = False):
    """The notched input: the spec lowered where the stepped-sine response exceeds
    ``limits`` (see :func:`sine_limits`).

    Returns
    -------
    clampband.sine.notching.NotchResult
        ``.notches``, ``.notched_spec()``, ``.notched`` (the response to it).
    """
    from .sine.notching import notch as run

    return run(_params(params), spec, limits, freqs, direction, method, progress=progress)


def swept_sine(params, spec, rate_oct_per_min: float = 2.0, direction: str = "up",
               progress: bool = False):
    """A swept-sine time simulation of the spec at ``rate_oct_per_min`` (the transient a
    real sweep sees), reduced to one point per cycle.

    Returns
    -------
    clampband.sine.stepped.SineResponse
        Kind ``swept``: one point per excitation cycle.
    """
    from .sine.swept import swept_sine as run

    return run(_params(params), spec, rate_oct_per_min, direction, progress=progress)


def damping_comparison(params, freqs=None):
    """The paper's numbers under each damping model (parameter ``damping_model``).

    Parameters
    ----------
    params : JointParameters or preset name
    freqs : the up sweep's grid (Hz; default 20-600 Hz every 2 Hz)

    Returns
    -------
    clampband.studies.damping.DampingComparison
        Primary resonance, subharmonic region and the 5 Hz interface load per model;
        ``.rows()``, ``.to_xarray()``, ``.plot()``.
    """
    from .studies.damping import damping_comparison as compare

    if freqs is not None:
        freqs = V.frequencies("freqs", freqs, 100_000)
    return compare(_params(params), freqs)



# --- studies with a backend and a cache, UQ and calibration (clampband.studies) -----------
# The command line's `study` and `calibrate` go through these; a study is first defined
# (so that its size and method can be announced), then run.

def define_study(kind: str, params, method: str = "auto", excitation=None, **spec):
    """A study, defined but not run: the cases, the analysis and its settings.

    Parameters
    ----------
    kind : ``wedge`` (Fig. 15: ``alphas``, ``settings``, ``analysis``), ``preload``
        (Fig. 16: ``S_values``, ``freqs``), ``grid`` (``grid`` = {symbol: values},
        ``analysis``, ``settings``, ``name``) or ``uq`` (``dists``, ``samples``, ``seed``,
        ``settings``, ``sobol``)
    params : JointParameters or preset name (the base set)
    method : ``auto``, ``time`` or ``exact``
    excitation : the base excitation of every case (a HarmonicBase or an amplitude ``Z_H``
        in m; default the paper's 1 mm); a ``grid`` over ``Z_H`` varies it

    Returns
    -------
    clampband.studies.runner.Study
        Run it with :func:`run_defined_study`.
    """
    V.choice("kind", kind, ("wedge", "preload", "grid", "uq"))
    p = _params(params)
    if kind == "wedge":
        from .studies.paper_studies import wedge_study as study

        return study(spec["alphas"], p, spec.get("settings"), method,
                     spec.get("analysis", "sweep"), excitation)
    if kind == "preload":
        from .studies.paper_studies import preload_study as study

        return study(spec["S_values"], spec["freqs"], p, method, excitation)
    if kind == "grid":
        from .studies.runner import Study

        return Study.grid_study(spec["grid"], spec.get("analysis", "sweep"),
                                spec.get("settings"), p, method, name=spec.get("name", "grid"),
                                excitation=excitation)
    from .studies.uq import uq_study

    return uq_study(spec["dists"], spec["samples"], spec["seed"], p, spec.get("settings"),
                    method, spec.get("sobol"), excitation)


def run_defined_study(study, backend=None, cache=None, progress: bool = False):
    """Run a :func:`define_study` study: ``(StudyResult, cache_problems)``.

    ``backend``: a :func:`study_backend` (default: in this process); ``cache``: a folder,
    None (the default folder) or False (none). ``cache_problems`` describes the cache
    entries that were unreadable and recomputed ("" if none).
    """
    from .studies.cache import collect_problems, describe_problems
    from .studies.runner import run_study

    with collect_problems() as bad:
        res = run_study(study, backend=backend, cache=cache, progress=progress)
    return res, (describe_problems(bad) if bad else "")


def study_backend(serial: bool = False, scheduler: str | None = None,
                  workers: int | None = None):
    """Where a study runs: in this process (``serial``), on a Dask scheduler at an address
    (or ``$DASK_SCHEDULER_ADDRESS``), else on a local cluster of ``workers`` processes.

    Returns the backend (``.describe()``, ``.close()``; ``.start()`` for a scheduler).
    """
    from .studies.backends import make_backend

    return make_backend(V.flag("serial", serial), scheduler, workers)


def study_cache_dir():
    """The default case-cache folder of the studies (``~/.cache/clampband/studies``)."""
    from .studies.cache import default_dir

    return default_dir()


def study_method_reason() -> str:
    """Why ``method = "auto"`` chose the solver it chose (a spot check, run once)."""
    from .studies.runner import auto_method_reason

    return auto_method_reason()


def parse_study_values(symbol: str, text: str) -> np.ndarray:
    """The values of parameter ``symbol`` from ``START:STOP:STEP`` or ``V1,V2,...``,
    each checked against the parameter's range."""
    from .studies.runner import parse_values

    return parse_values(symbol, text)


def parse_study_grid(text: str):
    """``(symbol, values)`` from ``SYM=START:STOP:STEP`` (or ``SYM=V1,V2,...``)."""
    from .studies.runner import parse_grid_option

    return parse_grid_option(text)


def study_json(kind: str, dataset) -> dict:
    """The Fig. 15 (``wedge``) or Fig. 16 (``preload``) numbers of a study's Dataset."""
    V.choice("kind", kind, ("wedge", "preload"))
    from .studies.paper_studies import preload_json, wedge_json

    return (wedge_json if kind == "wedge" else preload_json)(dataset)


def uq_inputs(source, params):
    """``(distributions, seed)`` of a UQ inputs TOML file (None: the built-in set)."""
    from .studies.uq import parse_inputs

    return parse_inputs(source, _params(params))


def have_salib() -> bool:
    """Whether SALib (the ``uq`` extra) is installed: Sobol indices need it."""
    from .studies.uq import have_salib as have

    return have()


def uq_summary(dataset, dists, sobol: bool = True):
    """``(dataset, summary)`` of a UQ study: feature distributions and Sobol indices."""
    from .studies.uq import summarise

    return summarise(dataset, dists, sobol=sobol)


def calibration_targets(texts=()):
    """Calibration targets from ``NAME=VALUE`` texts (none: the paper's numbers)."""
    from .studies import calibration as cal

    return [cal.parse_target(t) for t in texts] if texts else list(cal.PAPER_TARGETS)


def calibration_unknowns() -> tuple[str, ...]:
    """The parameters fitted by default: those the paper does not give (R2, R3, t0, l_s)."""
    from .studies.calibration import DEFAULT_UNKNOWNS

    return tuple(DEFAULT_UNKNOWNS)


def calibrate(params, targets, unknowns, bounds=None, settings=None, method: str = "auto",
              max_nfev: int = 25, starts: int = 2, explain: bool = True, log=None,
              branch_folds: bool = False):
    """Fit ``unknowns`` to ``targets`` by bounded least squares from ``params``.

    Returns
    -------
    clampband.studies.calibration.CalibrationResult
        ``.fitted``, ``.to_json()``, ``.save_preset(path)``, ``.plot()``.
    """
    from .studies.calibration import calibrate as fit

    return fit(targets, list(unknowns), _params(params), bounds, settings, method, max_nfev,
               starts, explain=explain, log=log, branch_folds=branch_folds)


def capacity_envelope(params, sectors: int = 32, axial_N=None, direction_deg: float = 0.0):
    """The joint's F-M capacity envelope under bending (beyond the paper).

    For each axial load (N, tension positive; default 50 levels from ``-T_max/2`` to
    ``T_max``) the bending moment (N m) at which the most loaded of ``sectors``
    circumferential sectors reaches gap onset, slip onset and the wedge's slip-out,
    with the line-load formula's values beside. See :mod:`clampband.capacity`.

    Returns
    -------
    clampband.capacity.CapacityEnvelope
    """
    from .capacity import capacity_envelope as envelope

    return envelope(_params(params), sectors, axial_N, direction_deg)


def line_load_distribution(params, axial_N: float, moment_Nm: float, sectors: int = 32,
                           direction_deg: float = 0.0):
    """Line load, opening and state of every sector under ``axial_N`` then ``moment_Nm``.

    Returns
    -------
    clampband.capacity.LineLoadDistribution
    """
    from .capacity import SectorRing

    return SectorRing(_params(params), sectors, direction_deg).distribution(axial_N,
                                                                            moment_Nm)


def parse_loads(text: str, option: str = "--axial", unit: str = "N") -> np.ndarray:
    """Loads from ``START:STOP:STEP`` or ``V1,V2,...`` (negative allowed), checked."""
    from .capacity import parse_loads as parse

    return parse(text, option, unit)


def bending_sweep(params, freqs, sectors: int = 16, input_axes: str = "lateral",
                  amplitude_m: float | None = None, accel_g: float | None = None,
                  direction: str = "up", method: str = "time", options=None, progress=None,
                  direction_deg: float = 0.0):
    """Stepped sine of the joint under bending (sector model, rocking payload).

    ``input_axes``: ``lateral``, ``axial`` or ``both``; the base amplitude ``amplitude_m``
    (m, default ``Z_H``) or a constant acceleration ``accel_g`` (g). ``progress``: a
    progress bar on stderr.

    Returns
    -------
    clampband.analysis.bending.BendingResponse
    """
    from .analysis.bending import bending_sweep as run

    return run(_params(params), freqs, sectors, input_axes, amplitude_m, accel_g, direction,
               method, direction_deg, options, bool(progress))


def bending_sine(params, spec, freqs=None, sectors: int = 16, axis: str = "lateral",
                 direction: str = "up", method: str = "time", options=None,
                 progress: bool = False):
    """Stepped sine of the sector model under a sine spec on ``axis`` (beyond the paper).

    The spec's level at each frequency (:class:`clampband.sine.spec.SineSpec`) is the base
    motion's amplitude on the axis (``lateral``, ``axial`` or ``both``); ``freqs``
    default the spec's stepped grid (48 points per octave).

    Returns
    -------
    clampband.analysis.bending.BendingResponse
    """
    from .analysis.bending import bending_sweep as run

    grid = sine_grid(spec) if freqs is None else np.asarray(freqs, float)
    return run(_params(params), grid, sectors, axis, spec.displacement_m(grid), None,
               direction, method, 0.0, options, bool(progress))


def rocking_vs_level(params, levels_g, freqs, sectors: int = 8, method: str = "time",
                     options=None, progress: bool = False):
    """The rocking resonance against the lateral level (up sweeps at constant g).

    Returns
    -------
    clampband.analysis.bending.RockingLevels
    """
    from .analysis.bending import rocking_vs_level as run

    return run(_params(params), levels_g, freqs, sectors, method, options, bool(progress))


def linear_rocking_frequency_hz(params) -> float:
    """The joint-closed rocking frequency of the payload (Hz), closed form (bending model)."""
    from .model.bending import linear_rocking_frequency_hz as f

    return f(_params(params))


def check_bending(params, sectors: int, input_axes: str, accel_g: float | None = None) -> None:
    """Check the sector model's inputs (an InputError naming the bad one); cheap, so the
    command line checks before it compiles anything."""
    from .analysis.bending import check_acceleration
    from .model.bending import bending_system

    bending_system(_params(params), sectors, input_axes)
    check_acceleration(accel_g)


def load_structure(source):
    """A payload or adapter structure from a ``.npz``/``.toml`` file or a built-in example.

    Returns
    -------
    clampband.structures.model.StructureModel
    """
    from .structures.files import load_structure as load

    return load(source)


def reduce_structure(source, modes: int):
    """Craig-Bampton reduction of a structure to its interface/base DOFs and ``modes`` modes.

    Returns
    -------
    clampband.structures.craig_bampton.Reduction
    """
    from .structures.craig_bampton import craig_bampton

    return craig_bampton(load_structure(source), modes)


def save_structure(structure, path) -> None:
    """Write a structure as ``.npz`` (the format :func:`load_structure` reads)."""
    from .structures.files import save_npz

    save_npz(structure, path)


def coupled_sweep(params, freqs, payload=None, adapter=None, outputs=(), direction: str = "up",
                  method: str = "time", options=None, amplitude_m: float | None = None,
                  contact=None, progress: bool = False):
    """Stepped sine of the joint between a payload and an adapter structure (beyond the paper).

    ``payload``/``adapter``: structures, files or built-in example names (default the rigid
    payload and base of the paper); ``outputs``: DOF names (``payload.<name>``) to report.

    Returns
    -------
    clampband.analysis.coupled.CoupledResponse
    """
    from .analysis.coupled import coupled_sweep as run

    return run(_params(params), freqs, payload, adapter, outputs, direction, method, options,
               amplitude_m, contact, bool(progress))


def check_coupled(params, payload=None, adapter=None, outputs=()) -> None:
    """Build the coupled system once (cheap) so that bad structures or DOF names are refused
    before anything compiles."""
    from .analysis.coupled import output_matrix
    from .structures.coupling import coupled_system

    output_matrix(coupled_system(_params(params), payload, adapter), outputs, "--output")


def coupled_sine(params, spec, freqs=None, payload=None, adapter=None, outputs=(),
                 direction: str = "up", method: str = "time", options=None,
                 progress: bool = False):
    """Stepped sine of the joint between structures under a sine spec (beyond the paper).

    The spec's base displacement at each frequency (``freqs`` default its stepped grid,
    48 points per octave); see :func:`coupled_sweep`.

    Returns
    -------
    clampband.analysis.coupled.CoupledResponse
    """
    grid = sine_grid(spec) if freqs is None else np.asarray(freqs, float)
    return coupled_sweep(params, grid, payload, adapter, outputs, direction, method, options,
                         spec.displacement_m(grid), progress=progress)


def coupled_steady_state(params, frequency_hz: float, payload=None, adapter=None,
                         outputs=(), method: str = "time", options=None,
                         amplitude_m: float | None = None):
    """The steady period at one frequency of the joint between structures, from rest.

    Returns
    -------
    clampband.analysis.coupled.CoupledSteadyState
    """
    from .analysis.coupled import coupled_steady_state as run

    return run(_params(params), frequency_hz, payload, adapter, outputs, method, options,
               amplitude_m)


def check_coupled_bending(params, payload=None, adapter=None, sectors: int = 8,
                          input_axes: str = "lateral", outputs=(),
                          acceleration_g: float | None = None) -> None:
    """Check the inputs of :func:`coupled_bending_sweep` (an InputError naming the bad one;
    nothing is compiled)."""
    from .analysis.coupled import check_coupled_bending as check

    check(_params(params), payload, adapter, sectors, input_axes, outputs, acceleration_g)


def coupled_bending_sweep(params, freqs, payload=None, adapter=None, sectors: int = 8,
                          input_axes: str = "lateral", outputs=(), **options):
    """The sector model (joint under bending) between a payload and an adapter structure:
    :func:`clampband.analysis.coupled.coupled_bending_sweep`."""
    from .analysis.coupled import coupled_bending_sweep as run

    return run(_params(params), freqs, payload, adapter, sectors, input_axes, outputs,
               **options)


def with_structures(study, payload=None, adapter=None):
    """A defined study (:func:`define_study`) with a payload and/or an adapter structure on
    the joint of every case: :func:`clampband.studies.runner.with_structures`."""
    from .studies.runner import with_structures as put

    return put(study, payload, adapter)


def bending_swept_sine(params, spec, sectors: int = 16, axis: str = "lateral",
                       rate_oct_per_min: float = 2.0, direction: str = "up",
                       progress: bool = False):
    """The swept sine of a sine spec on the sector model (joint under bending):
    :func:`clampband.sine.swept.bending_swept_sine`."""
    from .sine.swept import bending_swept_sine as run

    return run(_params(params), spec, sectors, axis, rate_oct_per_min, direction,
               progress=bool(progress))


def sector_model(params, sectors: int, input_axes: str = "lateral",
                 accel_g: float | None = None, box_factor: float = 5.0,
                 amplitude_m: float | None = None):
    """The sector model as an orbit model for the attractor search
    (:class:`clampband.attractors.sectors.SectorModel`; :func:`find_attractors` and the
    basin maps take it); the base amplitude ``amplitude_m`` (m, default the paper's 1 mm)
    or a constant acceleration ``accel_g`` (g)."""
    from .attractors.sectors import SectorModel

    return SectorModel(_params(params), sectors, input_axes, amplitude_m=amplitude_m,
                       accel_g=accel_g, box_factor=box_factor)


# --- the separation shock (beyond the paper) ------------------------------------------

def release(params="baseline", release_time: float | None = None, profile=None,
            settings=None, payload=None, adapter=None, outputs=None, Q: float = 10.0,
            freqs=None, spec=None, sectors: int = 1, bolts: int = 1,
            front_speed: float | None = None):
    """Release the band of the preloaded joint: the histories, the energy ledger and the
    SRS at each output, against an SRS spec (:func:`clampband.separation.run.release`).

    ``settings``: a :class:`~clampband.separation.settings.ReleaseSettings` or a mapping of
    its fields (band and V-segment masses, flank stiffness, window, step). ``sectors``,
    ``bolts``, ``front_speed``: the release as a front travelling from the bolts along the
    band, on the sector model.

    Returns
    -------
    clampband.separation.result.ReleaseResult
    """
    return prepare_release(params, release_time, profile, settings, payload, adapter,
                           outputs, Q, freqs, spec, sectors, bolts, front_speed).run()


def prepare_release(params="baseline", release_time: float | None = None, profile=None,
                    settings=None, payload=None, adapter=None, outputs=None, Q: float = 10.0,
                    freqs=None, spec=None, sectors: int = 1, bolts: int = 1,
                    front_speed: float | None = None):
    """:func:`release` checked and built, not run: a
    :class:`~clampband.separation.run.ReleaseJob` whose ``run()`` gives the result (the CLI
    says it will compile before running, after every argument is known good)."""
    from .separation.run import prepare

    return prepare(_params(params), release_time=release_time, profile=profile,
                   settings=release_settings(settings), payload=payload, adapter=adapter,
                   outputs=outputs, Q=Q, freqs=freqs, spec=spec, sectors=sectors,
                   bolts=bolts, front_speed=front_speed)


def release_settings(values=None):
    """A :class:`~clampband.separation.settings.ReleaseSettings` from None, itself or a mapping
    of its fields (each checked, one line naming a bad one)."""
    from collections.abc import Mapping

    from .separation.settings import FIELDS, ReleaseSettings

    if values is None or isinstance(values, ReleaseSettings):
        return values or ReleaseSettings()
    if not isinstance(values, Mapping):
        raise InputError(f"settings = {values!r}: expected ReleaseSettings or a mapping of "
                         f"{', '.join(FIELDS)}")
    return ReleaseSettings().replace(**dict(values))


def srs_spec(path):
    """An SRS specification read from a TOML of breakpoints
    (:class:`clampband.separation.srs.SRSSpec`)."""
    from .separation.srs import SRSSpec

    return SRSSpec.from_toml(path)


def shock_response_spectrum(accel, sample_rate: float, freqs, Q: float = 10.0) -> dict:
    """The absolute-acceleration SRS of a record: :func:`clampband.separation.srs.srs`."""
    from .separation.srs import srs

    return srs(accel, sample_rate, freqs, Q)
