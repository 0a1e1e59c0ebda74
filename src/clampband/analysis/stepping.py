"""The stepped sine: one loop that every sweep, study, sine test and jump search uses.

A stepped-sine test holds each frequency until the response is steady, then
steps to the next one, so every steady state starts from the previous one's
state at phase 0. That is how the jumps of a nonlinear response appear, and
why up and down sweeps differ inside hysteresis regions.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from ..errors import InputError
from ..solvers.base import (
    Status,
    SteadyState,
    SteadyStateSolver,
    carried_state,
    get_solver,
    solver_names,
)

#: the directions of a stepped sweep and the passes each makes
DIRECTIONS = {"up": ("up",), "down": ("down",), "both": ("up", "down")}


def check_sweep(direction: str, freqs) -> np.ndarray:
    """``freqs`` as ascending finite frequencies > 0 (Hz), ``direction`` one of
    :data:`DIRECTIONS`; an InputError (one line) otherwise."""
    if direction not in DIRECTIONS:
        raise InputError(f"direction = {direction!r}; allowed: {', '.join(DIRECTIONS)}")
    freqs = np.asarray(freqs, float)
    if freqs.ndim != 1 or freqs.size == 0 or not np.all(np.isfinite(freqs)) \
            or np.any(freqs <= 0) or np.any(np.diff(freqs) <= 0):
        raise InputError("frequencies: expected ascending finite values > 0 (Hz)")
    return freqs


def assembly_solver(method: str, what: str):
    """The solver class ``method``, refused unless it takes assembled systems (``what``:
    the system in the message, e.g. ``"coupled structures"``)."""
    cls = get_solver(method)
    if not cls.takes_assemblies:
        raise InputError(f"method = '{method}' does not take {what}; allowed: "
                         f"{', '.join(solver_names('takes_assemblies'))}")
    return cls


def stepped_sine(solver: SteadyStateSolver, freqs: Iterable[float], x0=None,
                 ) -> Iterator[SteadyState]:
    """Steady states over ``freqs`` in the order given, each from the last one's state.

    Parameters
    ----------
    solver : a solver instance (``get_solver(name)(system, **options)``), or a callable
        ``solver(frequency_hz) -> solver instance`` when the excitation changes with the
        frequency (a constant base acceleration)
    freqs : frequencies (Hz), stepped in this order (up, down or any schedule)
    x0 : state at phase 0 at the first frequency (default rest)

    Yields
    ------
    SteadyState
        One per frequency; a failed point is flagged by its status, and the
        stepping goes on from its last finite state (see :func:`carried_state`).
    """
    at = (lambda f: solver) if hasattr(solver, "solve") else solver
    ss = earlier = None
    for f in freqs:
        s = at(float(f))
        if ss is None or not hasattr(s, "solve_after"):
            new = s.solve(float(f), x0 if ss is None else carried_state(ss))
        else:
            new = s.solve_after(float(f), ss, earlier)
        earlier, ss = ss, new
        yield ss


#: a job estimated longer than this (s) is announced before it starts
ANNOUNCE_ABOVE_S = 30.0


def announce_estimate(cls, system, n_points: int, what: str, enabled: bool,
                      stream=None) -> float | None:
    """Say on stderr, before a long job starts, how long it will take: ``n_points``
    steady states of ``system`` with solver class ``cls``, from the system's size
    (:meth:`~clampband.solvers.base.SteadyStateSolver.seconds_per_frequency`). Only
    when the estimate exceeds :data:`ANNOUNCE_ABOVE_S` and ``enabled``; returns it (s)."""
    import sys

    from ..progress import duration_text

    n = int(getattr(system, "n_dofs", 0))
    each = cls.seconds_per_frequency(n) if n > 50 else None
    if each is None:
        return None
    total = each * n_points
    if enabled and total > ANNOUNCE_ABOVE_S:
        states = "steady state" if n_points == 1 else "steady states"
        print(f"{what}: {n_points} {states} of {n} DOFs with method '{cls.name}': "
              f"about {duration_text(total)} ({duration_text(each)} each, estimated from "
              "the size; reduce the structure to go faster: clampband structure reduce)",
              file=stream or sys.stderr, flush=True)
    return total


def amplitude_solver(cls, system, freqs, amplitudes_m, options=None):
    """What :func:`stepped_sine` takes for a base amplitude per frequency: one solver when
    the amplitudes are all equal, else ``f -> solver`` at that frequency's amplitude (a
    sine spec's, or a constant acceleration's ``a / w^2``)."""
    amps = np.asarray(amplitudes_m, dtype=float)
    opts = options or {}
    if np.all(amps == amps.flat[0]):
        return cls(system, float(amps.flat[0]), **opts)
    amp_at = dict(zip(np.asarray(freqs, dtype=float).tolist(), amps.tolist()))
    first = cls(system, float(amps.flat[0]), **opts)

    def solver(f):
        return first.at_excitation(amp_at[f])

    return solver


def status_codes(statuses) -> np.ndarray:
    """Integer codes of status texts (the order of :class:`~clampband.solvers.base.Status`)."""
    index = {st.value: i for i, st in enumerate(Status)}
    return np.array([index.get(str(v), len(index)) for v in statuses], dtype=np.int8)


def status_attributes() -> dict:
    """CF ``flag_values``/``flag_meanings`` attributes of a status variable."""
    names = [st.name.lower() for st in Status] + ["unknown"]
    return {"long_name": "outcome of the steady-state computation",
            "flag_values": np.arange(len(names), dtype=np.int8),
            "flag_meanings": " ".join(names)}


class SteppedSweep:
    """Mixin of a stepped sweep's result in one direction: ``direction``, ``freqs`` and
    ``status`` (one :class:`Status` value per frequency) are its attributes."""

    @property
    def converged(self) -> np.ndarray:
        """True where the point converged to a steady state."""
        return np.array([s == Status.PERIODIC.value for s in self.status])

    def period_multiples(self) -> np.ndarray:
        """The response period in excitation periods, NaN where no periodic steady state
        was found (a failed point carries no number)."""
        k = np.asarray(self.period_multiple, float).copy()
        k[~self.converged] = np.nan
        return k

    def period_multiples_listed(self) -> list:
        """:meth:`period_multiples` for JSON: an int, or None where there is none."""
        return [None if not np.isfinite(v) else int(v) for v in self.period_multiples()]

    def status_variable(self) -> tuple:
        """The per-frequency status as an xarray variable: integer codes with CF
        ``flag_values``/``flag_meanings`` (see :func:`status_codes`)."""
        return ("frequency", status_codes(self.status), status_attributes())


class SteppedSweeps:
    """Mixin of a result holding stepped sweeps (``sweeps``, each a :class:`SteppedSweep`)."""

    def failed_points(self) -> list[tuple[str, float, str]]:
        """``(direction, frequency_hz, status)`` of every point that failed numerically
        (a response named quasi-periodic or still transient is not a failure)."""
        return [(sw.direction, float(f), s) for sw in self.sweeps
                for f, s in zip(sw.freqs, sw.status) if Status(s).failed]

    def failed_json(self) -> list[dict]:
        """The failed points for JSON: direction, frequency, status and the solver's
        message (why it failed; empty where it gave none)."""
        out = []
        for sw in self.sweeps:
            messages = getattr(sw, "message", None) or [""] * len(sw.status)
            out += [{"direction": sw.direction, "frequency_hz": float(f), "status": s,
                     "message": m} for f, s, m in zip(sw.freqs, sw.status, messages)
                    if Status(s).failed]
        return out
