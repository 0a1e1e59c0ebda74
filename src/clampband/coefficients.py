"""Derived coefficients of the joint model, one function per equation.

All quantities are per unit length of circumference where the paper makes
them so (Sec. 2.3). The payload equation is a force balance per unit length
(N/m), so ``m`` is kg/m and ``k_s`` N/m^2; the flange equation (8) is a
moment balance per unit length (N m/m = N), so ``m_r`` is kg and ``k_r``,
``k_p`` are N/m (N per metre of ``z_r``). Units are in each docstring.
:func:`derive` collects everything in a
:class:`Coefficients` record.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .parameters import JointParameters
from .section import FlangeSection, flange_section


def mean_flange_radius(p: JointParameters) -> float:
    """``Rbar = (R1 + R2) / 2`` (m), Sec. 2.2.

    ERRATA: printed ``R1 + R2/2``; "average radius of the flange" is meant.
    """
    return 0.5 * (p.R1 + p.R2)


def dynamic_circumference(p: JointParameters) -> float:
    """``2 pi Rbar`` (m): the length over which Eq. (22) spreads the payload
    (``m = M / (2 pi Rbar)``, Sec. 2.3).

    The one circumference convention of clampband's dynamic results: a force per unit
    length of Eq. (22) (the shell's tension ``k_s ((z - z_H)/2 - z_r)``, equal to
    ``-(m z'' + c z')`` by the payload's own equation) times this length is the total
    interface force (N), ``-(M z'' + c 2 pi Rbar z')``. A line load compared with the
    static levels (gap onset, slip onset, slip-out, per unit length of ``2 pi R0``,
    Eq. (5)'s ``p_t = T / (2 pi R0)``) is that total force over ``2 pi R0``
    (:func:`static_line_load`). docs/errata.md states it.
    """
    return 2.0 * math.pi * mean_flange_radius(p)


def static_line_load(p: JointParameters, dynamic_line_load):
    """The line load of Eq. (5)'s convention (per unit length of ``2 pi R0``, N/m) of a
    force per unit length of Eq. (22) (per ``2 pi Rbar``): the same total force."""
    return dynamic_line_load * (mean_flange_radius(p) / p.R0)


#: the small-angle limit of a rotation (rad) in the sector model's kinematics:
#: sin(0.1) / 0.1 = 0.9983 (our choice, docs/errata.md)
ROTATION_LIMIT_RAD = 0.1


def opening_limit(p: JointParameters) -> float:
    """``2 (R1 - Rf0) tan(alpha)`` (m): the opening ``Z_R`` at which the V-segment, pushed
    out radially by ``Z_R / (2 tan alpha)``, has its wedge head (at ``Rf0``) at the
    flange's outer edge ``R1`` and leaves the flank. Beyond the paper: the end of the
    model's small-displacement range (our choice, docs/errata.md)."""
    return 2.0 * (p.R1 - p.Rf0) * math.tan(math.radians(p.alpha))


def lever_arm(p: JointParameters) -> float:
    """``Delta R = R1 - R0`` (m), Sec. 2.2: shell mid-surface to rotation centre C."""
    return p.R1 - p.R0


def attenuation_beta(p: JointParameters) -> float:
    """Shell attenuation coefficient ``beta = (3 (1 - nu^2) / (R0 t_s)^2)^(1/4)`` (1/m), Eq. (3).

    ERRATA: printed as a square root; only the fourth root has units of 1/m
    (the classical thin-shell decay coefficient).
    """
    return (3.0 * (1.0 - p.nu**2) / (p.R0 * p.t_s) ** 2) ** 0.25


def _shell_denominator(p: JointParameters, sec: FlangeSection) -> float:
    """``2 beta^2 R0^2 A + 2 beta Rbar^2 t_s`` shared by Eqs. (6)-(8)."""
    b = attenuation_beta(p)
    Rbar = mean_flange_radius(p)
    return 2.0 * b**2 * p.R0**2 * sec.area + 2.0 * b * Rbar**2 * p.t_s


# The coefficients of the flange take its section (``sec``, :func:`flange_section`) when
# the caller has it: :func:`derive` computes it once for them all.

def flange_mass_m_r(p: JointParameters, sec: FlangeSection | None = None) -> float:
    """``m_r = rho I_p / Delta R`` (kg), Eq. (8)."""
    sec = sec or flange_section(p)
    return p.rho * sec.I_p / lever_arm(p)


def flange_stiffness_k_r(p: JointParameters, sec: FlangeSection | None = None) -> float:
    """Flange torsional stiffness in terms of ``z_r`` (N/m per unit circumference), Eq. (8).

    ``k_r = E I_r / (Rbar^2 DR) + E A t_s (2 + beta t0 + Rbar^2 t_s / (beta R0^2 A))
    / (4 beta^3 R0^2 DR A + 4 beta^2 Rbar^2 DR t_s)``.
    """
    sec = sec or flange_section(p)
    E, A, ts, t0 = p.E, sec.area, p.t_s, p.t0
    b = attenuation_beta(p)
    Rbar = mean_flange_radius(p)
    dR = lever_arm(p)
    ring = E * sec.I_r / (Rbar**2 * dR)
    shell = (E * A * ts * (2.0 + b * t0 + Rbar**2 * ts / (b * p.R0**2 * A))
             / (4.0 * b**3 * p.R0**2 * dR * A + 4.0 * b**2 * Rbar**2 * dR * ts))
    return ring + shell


def lever_r0(p: JointParameters, sec: FlangeSection | None = None) -> float:
    """Lever ``r_0`` (m), Eq. (8).

    ``r_0 = R1 - R0 - nu R0 A (beta t0 + 1) / (2 beta^2 R0^2 A + 2 beta Rbar^2 t_s)``.
    """
    sec = sec or flange_section(p)
    b = attenuation_beta(p)
    return (p.R1 - p.R0
            - p.nu * p.R0 * sec.area * (b * p.t0 + 1.0) / _shell_denominator(p, sec))


def lever_t_r(p: JointParameters, sec: FlangeSection | None = None) -> float:
    """``t_r = Rbar^2 t_s (beta t0 + 1) / (2 beta^2 R0^2 A + 2 beta Rbar^2 t_s)`` (m), Eq. (8)."""
    sec = sec or flange_section(p)
    b = attenuation_beta(p)
    Rbar = mean_flange_radius(p)
    return Rbar**2 * p.t_s * (b * p.t0 + 1.0) / _shell_denominator(p, sec)


def contact_stiffness_k_p(p: JointParameters) -> float:
    """Full-contact stiffness between the rings ``k_p`` (N/m per unit circumference), Eq. (14).

    ``k_p = E (R1 - R3)^3 (R1 + 3 R3) / (6 t0 Rbar DR)``.
    """
    return (p.E * (p.R1 - p.R3) ** 3 * (p.R1 + 3.0 * p.R3)
            / (6.0 * p.t0 * mean_flange_radius(p) * lever_arm(p)))


def payload_mass_per_length(p: JointParameters) -> float:
    """``m = M / (2 pi Rbar)`` (kg/m), Sec. 2.3."""
    return p.M / (2.0 * math.pi * mean_flange_radius(p))


def shell_stiffness_total(p: JointParameters) -> float:
    """Axial stiffness of one shell ``E A_s / l_s``, ``A_s = 2 pi R0 t_s`` (N/m), Sec. 2.3."""
    return p.E * 2.0 * math.pi * p.R0 * p.t_s / p.l_s


def shell_stiffness_k_s(p: JointParameters) -> float:
    """Shell stiffness per unit circumference ``k_s = E A_s / (l_s 2 pi Rbar)`` N/m^2, Sec. 2.3."""
    return shell_stiffness_total(p) / (2.0 * math.pi * mean_flange_radius(p))


def belt_pressure_p_s(p: JointParameters) -> float:
    """``p_s = S / R_b`` (N/m), Eq. (5): belt-to-V-segment force per unit length."""
    return p.S / p.Rb


def damping_c(p: JointParameters) -> float:
    """Payload damping ``c = xi sqrt(2 k_s m)`` (N s/m^2), Eq. (21)."""
    return p.xi * math.sqrt(2.0 * shell_stiffness_k_s(p) * payload_mass_per_length(p))


def wedge_ratio(s, half_ps: float, ca: float, sa: float, mu: float):
    """Eq. (18) open: ``f_v = (p_s/2) (cos a + s mu sin a) / (sin a - s mu cos a)`` (N/m).

    ``s``: friction direction(s) in ``[-1, 1]`` (a number or an array; 0 gives the
    closed value ``(p_s/2) cot(alpha)``); ``half_ps = p_s / 2``.
    """
    return half_ps * (ca + s * mu * sa) / (sa - s * mu * ca)


def wedge_force_f_v(p: JointParameters, direction: float) -> float:
    """Eq. (18) for ``p`` and a friction direction in ``[-1, 1]`` (0: closed) (N/m)."""
    a = p.alpha_rad
    return float(wedge_ratio(float(direction), belt_pressure_p_s(p) / 2.0, math.cos(a),
                             math.sin(a), p.mu))


def damping_c_r(p: JointParameters, closed: bool, sec: FlangeSection | None = None) -> float:
    """Flange damping ``c_r = 2 xi sqrt((k_r + k_p + k_s r0) m_r)`` (N s/m), Eq. (21).

    ERRATA reading: ``k_p`` is that of the current contact state, so the open
    (``k_p = 0``) and closed values differ.
    """
    sec = sec or flange_section(p)
    kp = contact_stiffness_k_p(p) if closed else 0.0
    K = flange_stiffness_k_r(p, sec) + kp + shell_stiffness_k_s(p) * lever_r0(p, sec)
    return 2.0 * p.xi * math.sqrt(K * flange_mass_m_r(p, sec))


def self_lock_angle(mu: float) -> float:
    """Self-locking wedge angle ``arctan(mu)`` (rad), Sec. 5.2 (7.1 deg for mu = 0.125)."""
    return math.atan(mu)


def slip_capacity_T_max(p: JointParameters) -> float:
    """Axial tension at which the wedge slips open (N), ERRATA closed form of Eq. (18).

    With a rigid wedge, opening needs ``p_t = f_v`` at the slip value:
    ``T_max = 2 pi R0 (p_s/2) (cos a + mu sin a) / (sin a - mu cos a)``.
    """
    a = p.alpha_rad
    ratio = (math.cos(a) + p.mu * math.sin(a)) / (math.sin(a) - p.mu * math.cos(a))
    return 2.0 * math.pi * p.R0 * belt_pressure_p_s(p) / 2.0 * ratio


def linear_resonance_hz(p: JointParameters, shell_factor: float = 0.5) -> float:
    """Resonance of the linear system with the rings fixed together (Hz), Eq. (24).

    ``f = sqrt(shell_factor * k_s / m) / (2 pi)``. Eq. (24) as printed has
    ``k_s/2`` (``shell_factor = 0.5``: two shells in series), which with
    Table 1 gives 171.7 Hz; the paper reports 242 Hz, which is
    ``shell_factor = 1`` (ERRATA, "Known inconsistency").
    """
    return math.sqrt(shell_factor * shell_stiffness_k_s(p) / payload_mass_per_length(p)) / (
        2.0 * math.pi
    )


@dataclass(frozen=True)
class Coefficients:
    """Every derived coefficient of the model (SI; per unit circumference)."""

    A: float
    I_r: float
    I_p: float
    Rbar: float
    dR: float
    beta: float
    t_f: float
    m: float
    m_r: float
    k_s: float
    k_r: float
    k_p: float
    r0: float
    t_r: float
    p_s: float
    c: float
    c_r_open: float
    c_r_closed: float
    f_v_closed: float
    f_v_opening: float
    f_v_closing: float
    self_lock_angle_deg: float
    slip_capacity_N: float
    linear_resonance_hz: float
    linear_resonance_paper_hz: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def derive(p: JointParameters) -> Coefficients:
    """Compute all derived coefficients of ``p``.

    Examples
    --------
    >>> from clampband import JointParameters
    >>> round(derive(JointParameters()).self_lock_angle_deg, 3)
    7.125
    """
    sec = flange_section(p)
    return Coefficients(
        A=sec.area,
        I_r=sec.I_r,
        I_p=sec.I_p,
        Rbar=mean_flange_radius(p),
        dR=lever_arm(p),
        beta=attenuation_beta(p),
        t_f=sec.t_f,
        m=payload_mass_per_length(p),
        m_r=flange_mass_m_r(p, sec),
        k_s=shell_stiffness_k_s(p),
        k_r=flange_stiffness_k_r(p, sec),
        k_p=contact_stiffness_k_p(p),
        r0=lever_r0(p, sec),
        t_r=lever_t_r(p, sec),
        p_s=belt_pressure_p_s(p),
        c=damping_c(p),
        c_r_open=damping_c_r(p, False, sec),
        c_r_closed=damping_c_r(p, True, sec),
        f_v_closed=wedge_force_f_v(p, 0.0),
        f_v_opening=wedge_force_f_v(p, +1.0),
        f_v_closing=wedge_force_f_v(p, -1.0),
        self_lock_angle_deg=math.degrees(self_lock_angle(p.mu)),
        slip_capacity_N=slip_capacity_T_max(p),
        linear_resonance_hz=linear_resonance_hz(p, 0.5),
        linear_resonance_paper_hz=linear_resonance_hz(p, 1.0),
    )
