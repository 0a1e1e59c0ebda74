"""What the exact solvers share: the kernel error, its message, and a point's last steps.

Both :mod:`clampband.solvers.exact` (the paper's two-mass model) and
:mod:`clampband.solvers.exact_assembled` (any assembled system) run the compiled
kernels of :mod:`clampband.solvers._exact_kernels` and report their failures, name a
non-periodic response and check a repeated orbit the same way; this module is that
common part, so that neither imports the other.
"""

from __future__ import annotations

import math

import numpy as np

from . import _exact_kernels as K
from .base import SolverError, Status
from .nonperiodic import classify

_ERR_STATUS = {K.ERR_SWITCHES: Status.TOO_MANY_SWITCHES, K.ERR_STEPS: Status.NO_CONVERGENCE,
               K.ERR_NONFINITE: Status.DIVERGED, K.ERR_BUDGET: Status.BUDGET_EXHAUSTED}


class KernelError(SolverError):
    """A failure inside the compiled integration (``status``: a :class:`Status`)."""


def _err_message(err, s, t, t_stop, t_reached=None, frequency_hz=None):
    """The one-line message of kernel error code ``err`` between ``t`` and ``t_stop``."""
    if err == K.ERR_BUDGET:
        where = f" at {frequency_hz:g} Hz" if frequency_hz is not None else ""
        return (f"computation budget exhausted{where}: step budget of {s['max_steps']} "
                f"bounded steps (setting max_steps) used up between t = {t:.6g} s and "
                f"{t_stop:.6g} s; raise max_steps, or lower max_retries / retry_periods")
    if err == K.ERR_SWITCHES:
        return (f"more than {s['max_switches_per_period']} contact/friction switches per "
                f"period between t = {t:.6g} s and {t_stop:.6g} s"
                + (f", stopped at t = {t_reached:.9g} s" if t_reached is not None else "")
                + " (Zeno-like accumulation, "
                "chatter); raise max_switches_per_period to go on")
    if err == K.ERR_STEPS:
        return (f"more than {s['max_steps_per_period']} bounded steps per period between "
                f"t = {t:.6g} s and {t_stop:.6g} s (persistent grazing)")
    return f"state not finite between t = {t:.6g} s and {t_stop:.6g} s"


def _kernel_error(err, s, frequency_hz=None):
    """The :class:`KernelError` of a kernel error record ``(code, t, t_stop, t_reached)``."""
    code = int(err[K.E_CODE])
    tr = float(err[K.E_TREACHED])
    return KernelError(_err_message(code, s, float(err[K.E_TA]), float(err[K.E_TB]),
                                    None if math.isnan(tr) else tr, frequency_hz),
                       _ERR_STATUS[code])




#: bounded steps the flip search may take in all (a converged point takes ~1e4 to 5e4)
FLIP_STEP_BUDGET = 400_000
#: sizes of the push off the unstable orbit along its flip eigenvector (in units of the
#: state's scale): past a subcritical doubling the stable period-2k orbit lies far from
#: the period-k one (0.63 of the scale at alpha = 10 deg, 218.75 Hz), where the
#: trajectory would take ~600 periods to get to (the multiplier is -1.0095)
FLIP_PUSHES = (1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0)




def classified(one_period, scales, x, T: float, status, message: str, extra: dict):
    """``(status, message)`` of a point with no stable periodic orbit from ``x``.

    Named by its evidence where :func:`clampband.solvers.nonperiodic.classify` settles
    it (the evidence goes into ``extra``); else the given ones, with what the evidence
    found (a recurrence) added to the message, or unchanged on a numerical failure while
    following the trajectory. ``one_period(x) -> (P(x), M)``, ``scales(starts)`` the
    state's scale over some period starts.
    """
    try:
        scale = scales(np.vstack([x, one_period(x)[0]]))
        kind, text, evidence = classify(one_period, x, scale, T)
    except KernelError:
        return status, message
    if kind is None:
        return status, message + (f"; {text}" if text else "")
    extra.update(evidence)
    return kind, text


def repeat_tolerance(s) -> float:
    """The scaled distance below which a sampled orbit repeats itself: the kernels' own
    test of a minimal period (``_minimal_period``), for ``shoot``'s check.

    Newton on the ``k T`` map also converges to an orbit of a shorter period run ``k/d``
    times (past a period doubling, the period-2 branch's guess falls onto the period-1
    orbit): such an orbit is not on the period-``k`` branch.
    """
    return max(K.MINIMAL_PERIOD_FACTOR * float(s["newton_tol"]), K.MINIMAL_PERIOD_FLOOR)




def _point_args(s):
    """The typed settings arguments of :func:`_exact_kernels.steady_point`."""
    return (int(s["kmax"]), float(s["newton_tol"]), int(s["max_newton"]),
            int(s["max_switches_per_period"]), int(s["samples_per_period"]),
            int(s["settle_periods"]), float(s["detect_tol"]), int(s["retry_periods"]),
            int(s["max_retries"]), float(s["t_tol"]), float(s["h_floor"]),
            int(s["max_steps_per_period"]), int(s["max_steps"]))


