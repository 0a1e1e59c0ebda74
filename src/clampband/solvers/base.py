"""The contract every steady-state solver follows.

A solver (a :class:`SteadyStateSolver`, made for one system with its
options) turns ``(frequency, initial state)`` into a :class:`SteadyState`:
one period ``k T`` of the periodic response, sampled uniformly, with the
period multiple ``k`` (found by the return map or shooting, or given), the
transient used, and a status. Solvers register themselves
in :data:`REGISTRY` by name (``"time"``, ``"exact"``, ``"hbm"``); analyses look
them up there and ask their capabilities (class attributes), never their names.

Failures are values of :class:`Status`, and :meth:`SteadyState.raise_for_status`
turns them into :class:`SolverError` with a message naming the frequency.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..errors import InputError, SolverError  # re-exported: solvers raise them


class Status(enum.Enum):
    """Outcome of a steady-state computation."""

    PERIODIC = "periodic"
    NOT_PERIODIC = "not periodic within the bound"  # and not classified (nonperiodic.py)
    DIVERGED = "diverged (state not finite)"
    NO_CONVERGENCE = "no convergence"
    TOO_MANY_SWITCHES = "too many contact/friction switches"
    BUDGET_EXHAUSTED = "computation budget exhausted"  # steps or wall time (settings)
    # responses that are not periodic, named by their evidence (solvers.nonperiodic);
    # last, so that the earlier members keep their codes in saved files
    QUASI_PERIODIC = "quasi-periodic"
    TRANSIENT = "still transient at the bound"
    CHAOTIC = "chaotic"

    @property
    def failed(self) -> bool:
        """True for a numerical failure; False for a periodic steady state and for a
        response classified as not periodic (quasi-periodic, chaotic, still transient)."""
        return self is not Status.PERIODIC and self not in CLASSIFIED


#: the statuses of responses classified as not periodic (their values are not steady states)
CLASSIFIED = (Status.QUASI_PERIODIC, Status.CHAOTIC, Status.TRANSIENT)


@dataclass
class SteadyState:
    """One period of a steady-state response at one excitation frequency.

    Attributes
    ----------
    frequency_hz : excitation frequency f (Hz)
    period_multiple : k, the response period is k / f (1: period-1, 2: 1/2 subharmonic)
    t : sample times over one response period, from 0, uniform, endpoint excluded (s)
    x : states at ``t``, shape (len(t), 2 n) for a system of n DOFs: the displacements,
        then the velocities (the paper's model: z, z_r, dz/dt, dz_r/dt, in m and m/s)
    x0 : state at the start of the period (phase 0 of the excitation)
    status : :class:`Status`
    message : human-readable detail (reason of a failure)
    transient_time : simulated time spent before the steady state was accepted (s)
    periods_used : number of excitation periods integrated in all
    stable, floquet_max_abs : stability, where the solver computes it (else None)
    extra : solver-specific diagnostics (steps, switches, ...)

    Contract of a failed point (``ok`` False, any status but PERIODIC):
    ``period_multiple == 0``, ``stable is None``, ``floquet_max_abs is None``.
    Its ``t``/``x``, when not empty, are the last stretch of the simulated
    trajectory, kept as a diagnostic time history: they are *not* a steady
    state and no steady-state quantity may be derived from them. ``x0`` is the
    last finite state (a sweep may carry it on to the next frequency) or empty.
    """

    frequency_hz: float
    period_multiple: int
    t: np.ndarray
    x: np.ndarray
    x0: np.ndarray
    status: Status = Status.PERIODIC
    message: str = ""
    transient_time: float = 0.0
    periods_used: int = 0
    stable: bool | None = None
    floquet_max_abs: float | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status is not Status.PERIODIC:
            # a failed point carries no steady-state numbers (its trajectory is no steady state)
            self.period_multiple = 0
            self.stable = None
            self.floquet_max_abs = None

    @property
    def ok(self) -> bool:
        """True exactly when the status is :attr:`Status.PERIODIC`."""
        return self.status is Status.PERIODIC

    def raise_for_status(self) -> SteadyState:
        """``self`` if ok, else :class:`SolverError` naming the frequency and the reason."""
        if self.status is Status.BUDGET_EXHAUSTED and self.message:
            # the message names the frequency, the budget and what to try
            raise SolverError(self.message, self.status)
        if not self.ok:
            raise SolverError(f"at {self.frequency_hz:g} Hz: {self.status.value}"
                              + (f" ({self.message})" if self.message else ""), self.status)
        return self


#: the stability methods of the harmonic balance (see :mod:`clampband.solvers.hbm_stability`)
STABILITY_METHODS = ("auto", "hill", "monodromy")


def check_stability(value) -> str:
    """``value`` if it names a harmonic balance stability method (an InputError otherwise)."""
    if not isinstance(value, str) or value not in STABILITY_METHODS:
        raise InputError(f"harmonic balance stability = {value!r}: allowed "
                         f"{', '.join(STABILITY_METHODS)}")
    return value


def check_settings(what: str, given: dict | None, spec: dict, defaults: dict) -> dict:
    """``defaults`` updated by ``given``, every given key known and every value checked.

    Parameters
    ----------
    what : owner of the settings in the messages (``"time solver"``)
    given : the caller's settings (None: none)
    spec : name -> ``("int", low, high)`` or ``("float", low, high)`` (open bounds;
        ``None``: unbounded), ``("bool",)`` or ``("choice", allowed_values)``
    defaults : the values of the keys not given

    Raises
    ------
    InputError
        One line: an unknown key (with the valid ones), or a value of the wrong
        type or out of range (with the allowed range). NumPy scalars are numbers.
    """
    from .. import validation as V

    given = V.options(what, given, spec)
    s = dict(defaults)
    for key, value in given.items():
        kind = spec[key]
        name = f"{what} setting {key}"
        if kind[0] == "int":
            s[key] = V.integer(name, value, kind[1], kind[2])
        elif kind[0] == "float":
            lo = -math.inf if kind[1] is None else kind[1]
            hi = math.inf if kind[2] is None else kind[2]
            s[key] = V.number(name, value, lo, hi)
        elif kind[0] == "bool":
            s[key] = V.flag(name, value)
        else:
            allowed = kind[1]
            # a number among numbers, a name among names (bools are neither here)
            ok = [a for a in allowed if value == a and (
                (isinstance(value, str) and isinstance(a, str))
                or (V.is_number(value) and not isinstance(a, str)))]
            if not ok:
                raise InputError(f"{name} = {value!r} is not known; allowed: "
                                 f"{', '.join(str(a) for a in allowed)}")
            s[key] = ok[0]
    return s


class SteadyStateSolver:
    """Base class of the steady-state solvers, after :class:`scipy.integrate.OdeSolver`.

    A solver is made for one system with its options as keyword arguments,
    checked once (an unknown option is an :class:`InputError` listing the valid
    ones, a bad value one naming its range), and then answers
    :meth:`solve` at any number of frequencies::

        solver = get_solver("exact")(system, kmax=6)
        ss = solver.solve(120.0)            # from rest
        ss = solver.solve(121.0, ss.x0)     # a stepped sine: from the last state

    What a solver can do is said by class attributes, so that analyses ask the
    solver, never its name.

    Attributes
    ----------
    name : registry name (``"exact"``, ``"time"``, ``"hbm"``)
    label : the owner of the options in messages (``"exact solver"``)
    OPTIONS : option name -> kind and open range (see :func:`check_settings`)
    DEFAULTS : option name -> default value
    computes_stability : :meth:`solve` fills ``stable`` and ``floquet_max_abs``
    finds_period_multiple : the response period ``k T`` is found (else it is an option)
    releases_gil : :meth:`solve` runs without the GIL: sweeps may use threads
    resolves_contact_states : the contact state of every sample is known exactly
        (``extra["state_codes"]``); jumps can be confirmed and bifurcations located
        from the Floquet data
    shoots_orbits : has ``shoot(frequency_hz, x, k)``, Newton shooting of a period-k
        orbit from a guess without settling (continuation, bifurcation location)
    simulates : :meth:`simulate` gives time histories
    smooths_friction : solves the arc-tangent law of velocity scale ``eps`` (the joint
        element's); False: the set-valued law itself (no smoothing to report)
    takes_assemblies : takes any :class:`~clampband.model.system.MechanicalSystem`
        (n DOFs, m joint elements) with an ``excitation``; otherwise Eq. (22) only
        (a :class:`~clampband.dynamics.DynamicSystem`)

    Parameters
    ----------
    system : DynamicSystem (Eq. (22)) or MechanicalSystem
    excitation : HarmonicBase or an amplitude ``Z_H`` (m); default the
        DynamicSystem's own :attr:`~clampband.dynamics.DynamicSystem.excitation`
        (required with a MechanicalSystem)
    **options : the solver's options (``OPTIONS``)
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    OPTIONS: ClassVar[dict] = {}
    DEFAULTS: ClassVar[dict] = {}
    computes_stability: ClassVar[bool] = False
    finds_period_multiple: ClassVar[bool] = False
    releases_gil: ClassVar[bool] = False
    resolves_contact_states: ClassVar[bool] = False
    shoots_orbits: ClassVar[bool] = False
    simulates: ClassVar[bool] = False
    smooths_friction: ClassVar[bool] = True
    takes_assemblies: ClassVar[bool] = False

    def __init__(self, system, excitation=None, **options):
        self.system, self.excitation = resolve_problem(type(self), system, excitation)
        self.options = check_settings(self.label or f"{self.name} solver", options,
                                      self.OPTIONS, self.DEFAULTS)
        n = getattr(self.system, "n_dofs", 0)
        if n > 50:  # an assembled structure: refuse one too big for the machine, now
            from ..resources import check_memory

            check_memory(f"a system of {n} DOFs with method '{self.name}'",
                         self.memory_bytes(n, self.options),
                         "reduce the structure first (clampband structure reduce, "
                         "Craig-Bampton)")

    @classmethod
    def check_options(cls, options: dict | None) -> dict:
        """``DEFAULTS`` updated by ``options``, each key known and each value in range."""
        return check_settings(cls.label or f"{cls.name} solver", options, cls.OPTIONS,
                              cls.DEFAULTS)

    #: peak memory per squared DOF of an assembled system (bytes): see :meth:`memory_bytes`
    BYTES_PER_DOF_SQUARED: ClassVar[float] = 400.0

    @classmethod
    def memory_bytes(cls, n_dofs: int, options: dict | None = None) -> float:
        """Estimated peak memory (bytes) of solving an assembled system of ``n_dofs`` DOFs:
        the dense matrices of the system's size dominate, so ``c n^2`` with the solver's
        measured ``c`` (:attr:`BYTES_PER_DOF_SQUARED`)."""
        return cls.BYTES_PER_DOF_SQUARED * float(n_dofs) ** 2

    #: seconds per frequency of an assembled system of 300 DOFs on the reference machine,
    #: and the power of the size it grows with: see :meth:`seconds_per_frequency` (None:
    #: not measured)
    SECONDS_AT_300: ClassVar[float | None] = None
    SECONDS_EXPONENT: ClassVar[float] = 2.5

    @classmethod
    def seconds_per_frequency(cls, n_dofs: int) -> float | None:
        """Estimated time of one steady state of an assembled system of ``n_dofs`` DOFs (s):
        ``SECONDS_AT_300 (n / 300)^SECONDS_EXPONENT``, measured on the reference machine
        (``benchmarks/size_scaling.py``), times :func:`~clampband.resources.
        machine_speed_factor` (this machine's dense linear algebra against it). An order of
        magnitude, to say before a long job starts how long it will take; None when the
        method's cost was not measured."""
        if cls.SECONDS_AT_300 is None:
            return None
        from ..resources import machine_speed_factor

        return (cls.SECONDS_AT_300 * (float(n_dofs) / 300.0) ** cls.SECONDS_EXPONENT
                * machine_speed_factor())

    def solve(self, frequency_hz: float, x0=None) -> SteadyState:
        """The steady state at ``frequency_hz`` (Hz), starting from ``x0`` (default rest)."""
        raise NotImplementedError

    def at_excitation(self, excitation) -> SteadyStateSolver:
        """This solver, its options unchanged, for its system under another excitation (a
        HarmonicBase or an amplitude ``Z_H`` in m): what a stepped sine at a constant
        acceleration or under a spec needs at each frequency. A solver whose set-up does
        not depend on the amplitude overrides this to share it."""
        return type(self)(self.system, excitation, **self.options)

    def solve_after(self, frequency_hz: float, previous: SteadyState,
                    earlier: SteadyState | None = None) -> SteadyState:
        """The next point of a stepped sine: the steady state at ``frequency_hz`` started
        where ``previous`` (the last frequency's point) left the response
        (:func:`carried_state`). A solver that can also use the previous orbits as a
        predictor (``earlier``: the point before ``previous``) overrides this."""
        return self.solve(frequency_hz, carried_state(previous))

    def simulate(self, schedule, x0=None, samples_per_period: int = 64):
        """A time history under ``schedule``, a list of ``(frequency_hz, duration_s)``.

        The excitation's phase is continuous across a frequency step. Returns
        ``(t, x, f, codes)``: sample times (s), states, the excitation frequency
        at each sample (Hz), and the contact state of each sample where the solver
        resolves them (else None).
        """
        raise InputError(f"method = '{self.name}' gives no time histories; allowed: "
                         f"{', '.join(solver_names('simulates'))}")

    def warm_up(self, frequency_hz: float) -> None:
        """Compile what :meth:`solve` needs (before forking workers); default nothing."""


def carried_state(ss: SteadyState) -> np.ndarray | None:
    """The state a stepped sine carries to the next frequency, or None (restart from rest).

    A converged point hands on its orbit's state at phase 0; a failed one the
    last finite state of its trajectory, so the sweep goes on where the
    response was (as a shaker would); a diverged one restarts from rest.
    """
    x = np.asarray(ss.x0, dtype=float)
    if x.ndim == 1 and x.size >= 2 and np.all(np.isfinite(x)) \
            and ss.status is not Status.DIVERGED:
        return x
    return None


def resolve_problem(cls, system, excitation):
    """``(system, excitation)`` for a solver class: checked, with the defaults filled in.

    A DynamicSystem given another excitation becomes that system under it (cheap: no
    re-derivation). A MechanicalSystem needs a solver that takes assemblies
    and an excitation.
    """
    from ..dynamics import DynamicSystem
    from ..model.excitation import harmonic
    from ..model.system import MechanicalSystem

    if isinstance(system, DynamicSystem):
        if excitation is None:
            return system, system.excitation
        exc = harmonic(excitation)
        if exc != system.excitation:
            system = system.with_amplitude(exc)
        return system, exc
    if isinstance(system, MechanicalSystem):
        if not cls.takes_assemblies:
            raise InputError(f"method = '{cls.name}' takes Eq. (22) (a DynamicSystem) only; "
                             f"for a MechanicalSystem allowed: "
                             f"{', '.join(solver_names('takes_assemblies'))}")
        if excitation is None:
            raise InputError("excitation: a MechanicalSystem needs one (a HarmonicBase or an "
                             "amplitude Z_H in m)")
        return system, harmonic(excitation)
    raise InputError(f"system = {type(system).__name__}: expected a DynamicSystem or a "
                     "MechanicalSystem")


BUILTIN_SOLVERS = ("time_integration", "exact", "hbm_solver")
_BUILTIN_NAMES = {"time": "time_integration", "exact": "exact", "hbm": "hbm_solver"}

#: name -> solver class (a subclass of :class:`SteadyStateSolver`)
REGISTRY: dict[str, type[SteadyStateSolver]] = {}


def register(cls: type[SteadyStateSolver]) -> type[SteadyStateSolver]:
    """Class decorator: add a solver to :data:`REGISTRY` under ``cls.name``."""
    if not (isinstance(cls, type) and issubclass(cls, SteadyStateSolver) and cls.name):
        raise TypeError("register: expected a named SteadyStateSolver subclass")
    REGISTRY[cls.name] = cls
    return cls


def get_solver(name: str) -> type[SteadyStateSolver]:
    """The solver class called ``name`` (importing only the module that defines it)."""
    import importlib

    if not isinstance(name, str):
        raise InputError(f"method = {name!r} is not a solver name; allowed: exact, hbm, time")
    if name in REGISTRY:
        modules = ()
    else:
        modules = (_BUILTIN_NAMES[name],) if name in _BUILTIN_NAMES else BUILTIN_SOLVERS
    for module in modules:  # registration is a side effect of the import
        try:
            importlib.import_module(f"{__package__}.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__package__}.{module}":
                raise
    try:
        return REGISTRY[name]
    except KeyError:
        raise InputError(f"method = {name!r} is not known; allowed: "
                         f"{', '.join(sorted(REGISTRY))}") from None


def solver_names(capability: str | None = None) -> list[str]:
    """Names of the registered solvers (built-in ones included), with ``capability`` if given."""
    import importlib

    for module in BUILTIN_SOLVERS:
        importlib.import_module(f"{__package__}.{module}")
    return sorted(n for n, c in REGISTRY.items() if capability is None or getattr(c, capability))
