"""Integrals over the flange's radial cross-section (Sec. 2.2, Eq. (1)).

The section is a rectangle ``R3 <= r <= R2`` of axial thickness ``t0`` and a
trapezoid ``R2 <= r <= R1`` whose thickness decreases with the wedge,
``t(r) = t0 - 2 (r - R2) tan(alpha/2)`` (the paper's expression for ``t_f``,
Sec. 2.2), both symmetric about ``z = 0``. Closed forms are used; a test
checks them against numerical quadrature.

ERRATA: the paper calls ``I_r`` a "mass moment of inertia"; its integrals
define the second moment of area ``int z^2 dz dr``, which is what is coded.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import JointParameters


def taper_slope(p: JointParameters) -> float:
    """``tan(alpha/2)``: the thickness lost per unit radius on each face."""
    return math.tan(p.alpha_rad / 2.0)


def flange_thickness(r, p: JointParameters):
    """Axial thickness ``t(r)`` of the flange section (m), Sec. 2.2.

    ``t0`` on the rectangular part, ``t0 - 2 (r - R2) tan(alpha/2)`` on the taper.
    """
    r = np.asarray(r, dtype=float)
    t = p.t0 - 2.0 * (r - p.R2) * taper_slope(p)
    return np.where(r <= p.R2, p.t0, t)


def thickness_at_wedge_head(p: JointParameters) -> float:
    """``t_f = t0 - 2 (R_f - R2) tan(alpha/2)`` at ``R_f = R_f0`` (m), Eq. (2)."""
    return p.t0 - 2.0 * (p.Rf0 - p.R2) * taper_slope(p)


def _trapezoid(p: JointParameters):
    L = p.R1 - p.R2
    k = taper_slope(p)
    t_edge = p.t0 - 2.0 * k * L  # thickness at r = R1
    return L, k, t_edge


def area(p: JointParameters) -> float:
    """Area ``A`` of the flange radial section (m^2), used in Eqs. (4) and (6)."""
    L, k, _ = _trapezoid(p)
    return p.t0 * (p.R2 - p.R3) + p.t0 * L - k * L**2


def second_moment_Ir(p: JointParameters) -> float:
    """``I_r = I_r1 + I_r2 = int int z^2 dz dr`` (m^4), Eq. (1).

    Rectangle: ``t0^3 (R2 - R3) / 12``; taper: ``int t(r)^3/12 dr``.
    """
    L, k, t_edge = _trapezoid(p)
    rect = p.t0**3 * (p.R2 - p.R3) / 12.0
    if k == 0.0:
        taper = p.t0**3 * L / 12.0
    else:
        taper = (p.t0**4 - t_edge**4) / (96.0 * k)
    return rect + taper


def polar_moment_Ip(p: JointParameters) -> float:
    """``I_p = int int [(R1 - r)^2 + z^2] dz dr`` about the outer edge C (m^4), Eq. (1)."""
    L, k, t_edge = _trapezoid(p)
    a = p.R1 - p.R3
    rect = p.t0 * (a**3 - L**3) / 3.0 + p.t0**3 * (p.R2 - p.R3) / 12.0
    # taper, with u = R1 - r in [0, L] and t = t_edge + 2 k u
    taper_r2 = t_edge * L**3 / 3.0 + k * L**4 / 2.0
    taper_z2 = second_moment_Ir(p) - p.t0**3 * (p.R2 - p.R3) / 12.0
    return rect + taper_r2 + taper_z2
