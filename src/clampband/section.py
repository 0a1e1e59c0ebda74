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
from dataclasses import dataclass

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


@dataclass(frozen=True)
class FlangeSection:
    """The flange's radial cross-section, its integrals computed once (Sec. 2.2).

    Attributes
    ----------
    area : ``A`` (m^2), Eqs. (4) and (6)
    I_r : ``int int z^2 dz dr`` (m^4), Eq. (1)
    I_p : ``int int [(R1 - r)^2 + z^2] dz dr`` about the outer edge C (m^4), Eq. (1)
    t_f : thickness at the wedge head ``R_f0`` (m), Eq. (2)
    """

    area: float
    I_r: float
    I_p: float
    t_f: float


def flange_section(p: JointParameters) -> FlangeSection:
    """The :class:`FlangeSection` of ``p``, in closed form.

    ``A``: rectangle ``t0 (R2 - R3)`` plus taper ``t0 L - k L^2`` (``L = R1 - R2``,
    ``k = tan(alpha/2)``). ``I_r``: rectangle ``t0^3 (R2 - R3) / 12`` plus taper
    ``int t(r)^3/12 dr = (t0^4 - t_edge^4) / (96 k)``. ``I_p``: the rectangle's and the
    taper's ``(R1 - r)^2`` moments (``u = R1 - r``, ``t = t_edge + 2 k u``) plus ``I_r``.
    ``t_f = t0 - 2 (R_f0 - R2) tan(alpha/2)``.
    """
    L = p.R1 - p.R2
    k = taper_slope(p)
    t_edge = p.t0 - 2.0 * k * L  # thickness at r = R1
    rect_z2 = p.t0**3 * (p.R2 - p.R3) / 12.0
    taper_z2 = p.t0**3 * L / 12.0 if k == 0.0 else (p.t0**4 - t_edge**4) / (96.0 * k)
    a = p.R1 - p.R3
    rect_r2 = p.t0 * (a**3 - L**3) / 3.0
    taper_r2 = t_edge * L**3 / 3.0 + k * L**4 / 2.0
    I_r = rect_z2 + taper_z2
    return FlangeSection(
        area=p.t0 * (p.R2 - p.R3) + p.t0 * L - k * L**2,
        I_r=I_r,
        I_p=rect_r2 + taper_r2 + I_r,
        t_f=p.t0 - 2.0 * (p.Rf0 - p.R2) * k,
    )
