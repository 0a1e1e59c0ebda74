"""The clamp band joint element: contact and wedge friction on the flange opening.

The element acts on one DOF ``u`` of a structure, the flange opening (the
paper's ``z_r``: ``u <= 0`` rings in full contact, ``u > 0`` open). Its
generalised force on that DOF, Eqs. (15)-(21) (the flange row of Eq. (22)):

    f(u, u') = - k_p u - dc u'      (closed, u <= 0: Eq. (15); dc of Eq. (21))
               - a f_v(u, u') + F_w  (the wedge, Eq. (18), and the belt's moment)

with the lever ``a = R1 - R_f`` (Eq. (13)), ``F_w = (t_r - t_f/2) p_s/2``
(Eq. (19)), and ``f_v`` of Eq. (18): ``(p_s/2) cot(alpha)`` closed,
``(p_s/2) (cos a + s mu sin a) / (sin a - s mu cos a)`` open with the
friction direction ``s = sgn(u')`` (set-valued at ``u' = 0``: stick).

Inside each of its four states the force is affine in ``(u, u')``; the state
names and codes are those of the exact solver:

    0 closed           u <= 0            k_p, dc, f_v = (p_s/2) cot(alpha)
    1 open-opening     u > 0, u' > 0     f_v = f_v+ (s = +1)
    2 open-closing     u > 0, u' < 0     f_v = f_v- (s = -1)
    3 stick            u > 0, u' = 0     u frozen while f_v- <= f_v,required <= f_v+

``dc`` is the damping the element adds in contact: the paper's flange damping
``c_r`` switches with the contact state (Eq. (21), ERRATA), so the structure
carries ``c_r`` open and the element the difference to ``c_r`` closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..coefficients import wedge_ratio
from ..errors import InputError

CLOSED, OPENING, CLOSING, STICK = 0, 1, 2, 3
STATE_NAMES = ("closed", "open-opening", "open-closing", "stick")

#: layout of an element's parameters in the compiled kernels (one row per element)
J_KP, J_DC, J_LEVER, J_HPS, J_CA, J_SA, J_MU, J_EPS, J_FW = range(9)
N_JP = 9


@dataclass(frozen=True)
class ClampBandJoint:
    """One clamp band joint element (per unit circumference, or a sector's share).

    Parameters
    ----------
    dof : name of the structure's DOF it acts on (the flange opening ``z_r``, m)
    k_p : full-contact stiffness (N/m), Eq. (14)
    damping_closed : damping added in contact, ``c_r closed - c_r open`` (N s/m), Eq. (21)
    lever : ``R1 - R_f``, the wedge force's lever (m), Eq. (13)
    half_ps : ``p_s / 2``, half the belt pressure (N/m), Eq. (5)
    alpha_rad : wedge angle (rad), Table 1
    mu : friction coefficient (-), Table 1
    eps : velocity scale of the arc-tangent smoothing (m/s), Sec. 3.3 (smooth solvers)
    preload_moment : ``F_w = (t_r - t_f/2) p_s/2`` (N), Eq. (19)
    name : a label for messages
    """

    dof: str
    k_p: float
    damping_closed: float
    lever: float
    half_ps: float
    alpha_rad: float
    mu: float
    eps: float
    preload_moment: float
    name: str = "clamp band"

    def __post_init__(self):
        checks = (("k_p", self.k_p, 0.0, math.inf, False), ("damping_closed",
                  self.damping_closed, 0.0, math.inf, True), ("lever", self.lever, 0.0,
                  math.inf, False), ("half_ps", self.half_ps, 0.0, math.inf, True),
                  ("alpha_rad", self.alpha_rad, 0.0, math.pi / 2, False),
                  ("mu", self.mu, 0.0, math.inf, True), ("eps", self.eps, 0.0, math.inf, False))
        for label, v, lo, hi, closed_low in checks:
            ok = isinstance(v, int | float) and math.isfinite(v) and v < hi and (
                v >= lo if closed_low else v > lo)
            if not ok:
                lo_b = "[" if closed_low else "("
                raise InputError(f"{self.name} {label} = {v!r}; allowed: {lo_b}{lo:g}, {hi:g})")
        if not math.isfinite(self.preload_moment):
            raise InputError(f"{self.name} preload_moment = {self.preload_moment!r}; allowed: "
                             "a finite number")
        if self.mu * math.cos(self.alpha_rad) >= math.sin(self.alpha_rad):
            raise InputError(f"{self.name}: mu = {self.mu:g} locks the wedge at alpha = "
                             f"{math.degrees(self.alpha_rad):g} deg (mu cos a >= sin a); "
                             "allowed: mu < tan(alpha)")

    # --- Eq. (18) ---------------------------------------------------------------------
    def wedge_force(self, direction: float) -> float:
        """``f_v`` of Eq. (18) for a friction direction in ``[-1, 1]`` (0: closed) (N/m)."""
        return float(wedge_ratio(float(direction), self.half_ps, math.cos(self.alpha_rad),
                                 math.sin(self.alpha_rad), self.mu))

    def affine_force(self, state: int) -> tuple[float, float, float]:
        """``(k, c, f0)``: the force in ``state`` is ``-k u - c u' + f0`` (not for stick)."""
        if state == CLOSED:
            return self.k_p, self.damping_closed, (-self.lever * self.wedge_force(0.0)
                                                   + self.preload_moment)
        if state in (OPENING, CLOSING):
            s = 1.0 if state == OPENING else -1.0
            return 0.0, 0.0, -self.lever * self.wedge_force(s) + self.preload_moment
        raise InputError(f"state = {state!r}: the affine force is defined for the closed and "
                         "slipping states (0, 1, 2); stick (3) is a constraint")

    def force(self, u, v):
        """``f(u, u')`` for arrays of the opening ``u`` (m) and its rate ``u'`` (m/s), the
        friction direction smoothed to ``(2/pi) arctan(u'/eps)`` (Sec. 3.3): the law the
        time solver integrates, for quantities derived from a computed orbit."""
        u, v = np.asarray(u, float), np.asarray(v, float)
        s = (2.0 / math.pi) * np.arctan(v / self.eps)  # contact.py's ATAN direction
        ca, sa = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        f_open = -self.lever * wedge_ratio(s, self.half_ps, ca, sa, self.mu)
        f_closed = (-self.k_p * u - self.damping_closed * v
                    - self.lever * self.half_ps * ca / sa)
        return np.where(u <= 0.0, f_closed, f_open) + self.preload_moment

    def kernel_row(self) -> np.ndarray:
        """The element's parameters as one row of the compiled kernels (``J_*`` layout)."""
        r = np.empty(N_JP)
        r[J_KP] = self.k_p
        r[J_DC] = self.damping_closed
        r[J_LEVER] = self.lever
        r[J_HPS] = self.half_ps
        r[J_CA] = math.cos(self.alpha_rad)
        r[J_SA] = math.sin(self.alpha_rad)
        r[J_MU] = self.mu
        r[J_EPS] = self.eps
        r[J_FW] = self.preload_moment
        return r
