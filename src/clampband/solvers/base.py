"""The contract every steady-state solver follows.

A solver turns ``(DynamicSystem, frequency, initial state)`` into a
:class:`SteadyState`: one period ``k T`` of the periodic response, sampled
uniformly, with the period multiple ``k`` found by the return map (or by
shooting), the transient used, and a status. Solvers register themselves
in :data:`REGISTRY` by name (``"time"``, ``"exact"``, ...); analyses look them
up there, so every analysis works with every solver.

Failures are values of :class:`Status`, and :meth:`SteadyState.raise_for_status`
turns them into :class:`SolverError` with a message naming the frequency.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError  # re-exported: solvers raise it


class Status(enum.Enum):
    """Outcome of a steady-state computation."""

    PERIODIC = "periodic"
    NOT_PERIODIC = "not periodic within the bound"  # quasi-periodic or chaotic
    DIVERGED = "diverged (state not finite)"
    NO_CONVERGENCE = "no convergence"
    TOO_MANY_SWITCHES = "too many contact/friction switches"


@dataclass
class SteadyState:
    """One period of a steady-state response at one excitation frequency.

    Attributes
    ----------
    frequency_hz : excitation frequency f (Hz)
    period_multiple : k, the response period is k / f (1: period-1, 2: 1/2 subharmonic)
    t : sample times over one response period, from 0, uniform, endpoint excluded (s)
    x : states at ``t``, shape (len(t), 4): z, z_r, dz/dt, dz_r/dt
    x0 : state at the start of the period (phase 0 of the excitation)
    status : :class:`Status`
    message : human-readable detail (reason of a failure)
    transient_time : simulated time spent before the steady state was accepted (s)
    periods_used : number of excitation periods integrated in all
    stable, floquet_max_abs : stability, where the solver computes it (else None)
    extra : solver-specific diagnostics (steps, switches, ...)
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

    @property
    def ok(self) -> bool:
        return self.status is Status.PERIODIC

    def raise_for_status(self) -> SteadyState:
        if not self.ok:
            raise SolverError(f"at {self.frequency_hz:g} Hz: {self.status.value}"
                              + (f" ({self.message})" if self.message else ""))
        return self


BUILTIN_SOLVERS = ("time_integration", "exact")

# name -> callable(system, frequency_hz, x0, settings) -> SteadyState
REGISTRY: dict[str, Callable] = {}


def register(name: str):
    """Decorator: add a steady-state solver to :data:`REGISTRY`."""

    def deco(fn):
        REGISTRY[name] = fn
        return fn

    return deco


def get_solver(name: str) -> Callable:
    """The steady-state solver called ``name`` (importing the built-in ones)."""
    import importlib

    for module in BUILTIN_SOLVERS:  # registration is a side effect of the import
        try:
            importlib.import_module(f"{__package__}.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__package__}.{module}":
                raise
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"method = '{name}' is not known; allowed: "
                         f"{', '.join(sorted(REGISTRY))}") from None
