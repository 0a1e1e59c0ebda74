"""What a response that is not periodic is: quasi-periodic, chaotic, or still transient.

Where the exact solver finds no stable periodic orbit (``k <= kmax``, after its
retries and the flip search), the trajectory is followed further on its one-period
(Poincaré) map ``x_{n+1} = P(x_n)``, whose exact Jacobian ``M_n`` (segment transition
and saltation matrices) the solver gives with each period. The evidence:

* **recurrence**: Poincaré points that repeat after ``p <= 64`` periods are a periodic
  orbit the solver did not converge on: no verdict (the failure stands);
* the **largest Lyapunov exponent**, by Benettin's method on the exact variational
  equations: a tangent vector ``v`` is carried by ``v <- M_n v`` and renormalised each
  period, ``lambda = sum log |M_n v_n| / (N T)`` (1/s), in the state's scaled units, with
  the estimates of the run's four quarters;
* the **Poincaré points** ``x_n``: on an invariant closed curve (a torus of the flow,
  born at a Neimark-Sacker bifurcation) they circle their centroid in one sense, at a
  mean rotation number ``rho`` (turns per period), in the plane of their two leading
  principal directions.

The verdicts: **quasi-periodic** where ``|lambda T|`` is below :data:`NEUTRAL_PER_PERIOD`
over the run and four times that in each quarter (a zero exponent: the tangent along the
curve neither grows nor decays, its log-stretch sum stays bounded) and the points circle
a hole; **chaotic** where the exponent is positive beyond that band in every quarter of
the run and then of a longer confirmation run (:data:`CHAOS_PERIODS` more periods, the
tangent carried on): a chaotic *transient* looks chaotic over a short run and then falls
onto an orbit (Shaw and Holmes's piecewise-linear oscillator, stiffness ratio 30,
zeta = 0.02, w = 2.69: positive over 400 periods, -0.05 to -0.03 per period in the
quarters of the 2000 after), so a short run alone names nothing; **still transient**
where every quarter's exponent is clearly negative (the trajectory still converges to
something the solver did not reach), over the first run or over the confirmation run
after a chaotic transient. Anything else stays unclassified (not periodic within the
bound). A chaotic transient longer than both runs is named chaotic: the verdict holds
for the periods it gives (Shaw and Holmes's oscillator at w = 2.70 falls onto an orbit
after some 3000 periods).
"""


from __future__ import annotations

import math

import numpy as np

from .base import Status

#: periods followed before the evidence is taken (the trajectory settles onto the torus)
SETTLE_PERIODS = 100
#: periods of evidence (Poincaré points and Lyapunov sums)
EVIDENCE_PERIODS = 400
#: ``|lambda T|`` below this: neutral (quasi-periodic, with circling points). The finite-time
#: estimate of a zero exponent is ``O(1/N)``: the tangent's stretch along the curve is bounded
NEUTRAL_PER_PERIOD = 0.01
#: the fraction of Poincaré steps that must turn the majority way round the centroid
CIRCLING_FRACTION = 0.95
#: the points' smallest radius over their largest, at least: a curve round a hole (a cloud
#: through its centroid has none)
HOLE_MIN = 0.05
#: Poincaré points that repeat after p <= RECURRENCE_MAX periods within RECURRENCE_TOL (scaled)
#: are a periodic orbit: the solver's failure to converge on it is numerical, not named here
RECURRENCE_MAX = 64
RECURRENCE_TOL = 1e-6
#: periods of the confirmation run of a positive exponent (its quarters: 500 periods each,
#: where a chaotic transient of Shaw and Holmes's oscillator ends after 1000-2000)
CHAOS_PERIODS = 2000
#: ``lambda T`` over the confirmation run above this (and every quarter above
#: :data:`NEUTRAL_PER_PERIOD`): chaotic. Twice the neutral band: a zero exponent's
#: finite-time estimate does not reach it
CHAOS_PER_PERIOD = 0.02


class Tangent:
    """Benettin's tangent vector, carried period by period in the state's scaled units.

    ``scale`` is the state's scale (the tangent is carried in ``x / scale``): :meth:`push`
    applies one period's Jacobian ``M`` (state units), renormalises, and returns the
    log-stretch (NaN where the stretch is not finite or zero).
    """

    def __init__(self, scale):
        self.s = np.asarray(scale, float)
        self.v = np.ones(len(self.s)) / math.sqrt(len(self.s))

    def push(self, M) -> float:
        v = (np.asarray(M, float) * self.s[None, :] / self.s[:, None]) @ self.v  # S^-1 M S
        n = float(np.linalg.norm(v))
        if not (n > 0.0 and math.isfinite(n)):
            return math.nan
        self.v = v / n
        return math.log(n)


def exponent(logs, T: float) -> tuple[float, np.ndarray]:
    """The largest Lyapunov exponent (1/s) of a run's log-stretches per period ``T`` (s),
    and the estimates of the run's four quarters (1/s); NaN where a stretch is."""
    logs = np.asarray(logs, float)
    if not np.all(np.isfinite(logs)):
        return float("nan"), np.full(4, np.nan)
    quarters = np.array([q.mean() for q in np.array_split(logs, 4)]) / T
    return float(logs.mean()) / T, quarters


def lyapunov(matrices, scale, T: float) -> tuple[float, np.ndarray]:
    """Largest Lyapunov exponent (1/s) of a sequence of one-period Jacobians, and the
    estimates of the run's four quarters (1/s).

    ``matrices`` are ``M_n`` in the state's units, ``scale`` the state's scale (the
    tangent is carried in ``x / scale``), ``T`` the period (s).
    """
    tangent = Tangent(scale)
    logs = []
    for M in matrices:
        logs.append(tangent.push(M))
        if not math.isfinite(logs[-1]):
            break
    return exponent(logs, T)


def rotation(points, scale) -> tuple[float, float, float]:
    """``(rho, circling, hole)`` of Poincaré points about their centroid.

    In the plane of their two leading principal directions (scaled state): ``rho`` the
    mean turn per period (in turns, signed), ``circling`` the fraction of steps that
    turn the majority way, ``hole`` the smallest radius over the largest (0 where the
    points pass through the centroid, as a point cloud does).
    """
    p = np.asarray(points, float) / np.asarray(scale, float)
    p = p - p.mean(axis=0)
    _u, _s, vt = np.linalg.svd(p, full_matrices=False)
    xy = p @ vt[:2].T
    th = np.arctan2(xy[:, 1], xy[:, 0])
    d = np.angle(np.exp(1j * np.diff(th)))
    sign = 1.0 if np.sum(d > 0) >= np.sum(d < 0) else -1.0
    circling = float(np.mean(sign * d > 0))
    r = np.hypot(xy[:, 0], xy[:, 1])
    hole = float(r.min() / r.max()) if r.max() > 0 else 0.0
    return float(d.mean() / (2.0 * math.pi)), circling, hole


def classify(one_period, x, scale, T: float):
    """The kind of a non-periodic response from state ``x`` at phase 0.

    Parameters
    ----------
    one_period : callable ``x -> (P(x), M)``, the exact one-period map and its Jacobian
        (raises the solver's KernelError on a numerical failure)
    x : the trajectory's last state at phase 0
    scale : the state's scale (per component)
    T : the excitation period (s)

    Returns
    -------
    ``(status, message, evidence)``: a :class:`Status` (QUASI_PERIODIC, CHAOTIC or
    TRANSIENT, or None when the evidence does not settle it), a one-line message, and
    a dict (``lyapunov_per_s``, ``lyapunov_spread_per_s``, ``rotation_number``,
    ``circling``, ``poincare_points``, ``periods``).
    """
    x = np.array(x, float)
    for _ in range(SETTLE_PERIODS):
        x, _M = one_period(x)
    points, logs = [x.copy()], []
    tangent = Tangent(scale)
    for _ in range(EVIDENCE_PERIODS):
        x, M = one_period(x)
        points.append(x.copy())
        logs.append(tangent.push(M))
    points = np.asarray(points)
    scaled = points / np.asarray(scale, float)
    for p in range(1, RECURRENCE_MAX + 1):
        if np.max(np.abs(scaled[-p:] - scaled[-2 * p:-p])) < RECURRENCE_TOL:
            return None, (f"the trajectory repeats after {p} periods (a periodic orbit "
                          "Newton did not close)"), {}
    lam, quarters = exponent(logs, T)
    rho, circling, hole = rotation(points, scale)
    spread = float(np.ptp(quarters))
    ev = dict(lyapunov_per_s=lam, lyapunov_spread_per_s=spread, rotation_number=rho,
              circling=circling, poincare_points=points,
              periods=SETTLE_PERIODS + EVIDENCE_PERIODS)
    lt, qt = lam * T, quarters * T
    if not math.isfinite(lt):
        return None, "", ev
    # a zero exponent: the log-stretch sum stays bounded, so a quarter's estimate may be
    # up to four times the whole run's
    if abs(lt) < NEUTRAL_PER_PERIOD and np.all(np.abs(qt) < 4.0 * NEUTRAL_PER_PERIOD) \
            and circling >= CIRCLING_FRACTION and hole > HOLE_MIN:
        return (Status.QUASI_PERIODIC, f"quasi-periodic (a torus): Poincaré points circle "
                f"a closed curve, rotation number {abs(rho):.4f} per period, largest "
                f"Lyapunov exponent {lam:.3g} 1/s ({lt:.2g} per period)", ev)
    if np.all(qt > NEUTRAL_PER_PERIOD):
        return _confirmed_chaos(one_period, x, tangent, T, ev)
    if np.all(qt < -NEUTRAL_PER_PERIOD):
        return (Status.TRANSIENT, f"still transient at the bound: the trajectory converges "
                f"(largest Lyapunov exponent {lam:.3g} 1/s, {lt:.2g} per period) but no "
                "periodic orbit was reached", ev)
    return None, "", ev


def _confirmed_chaos(one_period, x, tangent: Tangent, T: float, ev: dict):
    """The verdict on a positive exponent: chaotic if it stays positive in every quarter
    of :data:`CHAOS_PERIODS` more periods (the tangent carried on), else none (a chaotic
    transient that ended). The evidence becomes the confirmation run's."""
    logs, points = [], []
    for i in range(CHAOS_PERIODS):
        x, M = one_period(x)
        logs.append(tangent.push(M))
        if i >= CHAOS_PERIODS - EVIDENCE_PERIODS - 1:
            points.append(x.copy())
    lam, quarters = exponent(logs, T)
    lt, qt = lam * T, quarters * T
    ev.update(lyapunov_per_s=lam, lyapunov_spread_per_s=float(np.ptp(quarters)),
              poincare_points=np.asarray(points), periods=ev["periods"] + CHAOS_PERIODS)
    lo, hi = float(np.min(qt)), float(np.max(qt))
    if math.isfinite(lt) and lt > CHAOS_PER_PERIOD and lo > NEUTRAL_PER_PERIOD:
        return (Status.CHAOTIC, f"chaotic: largest Lyapunov exponent {lam:.3g} 1/s "
                f"({lt:.2g} per period, {lo:.2g} to {hi:.2g} in the quarters of "
                f"{CHAOS_PERIODS} periods), positive throughout", ev)
    fell = (f"chaotic for {EVIDENCE_PERIODS} periods, then the exponent fell ({lo:.2g} to "
            f"{hi:.2g} per period in the quarters of {CHAOS_PERIODS} more)")
    if math.isfinite(lt) and hi < -NEUTRAL_PER_PERIOD:
        return (Status.TRANSIENT, f"still transient at the bound: {fell}, the trajectory "
                "converges but no periodic orbit was reached", ev)
    return None, f"{fell}: a chaotic transient", ev
