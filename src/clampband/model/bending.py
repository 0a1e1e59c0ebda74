"""The joint under bending: circumferential sectors and a rocking rigid payload.

Beyond the paper. The paper's model (Eq. (22)) is axisymmetric: every radial
section deforms alike. Here the joint is divided into ``N`` equal
circumferential sectors at angles ``theta_i = 2 pi (i - 1) / N``, each
carrying the paper's per-unit-circumference model: its own flange DOF
``z_r<i>``, shell, contact state and wedge friction (Eqs. (15)-(21)), with a
``1/N`` share of the flange's mass, stiffness, damping, contact and wedge
(the shares of :func:`clampband.model.paper.paper_system`).

The payload is a rigid body (mass ``M``, moment of inertia ``I_cg`` about its
centre of gravity, at the height ``h_cg`` above the separation plane) with an
axial displacement ``z`` and a rocking angle ``phi`` about the lateral axis
in the separation plane that is normal to the plane of bending (at the angle
``psi`` from sector 1). At sector ``i`` the payload's axial displacement is

    w_i = z + R0 cos(theta_i - psi) phi,

so ``phi > 0`` lifts the side at ``theta = psi``. The interface is rigid in
shear (friction carries it): the payload's lateral motion at the plane is the
base's ``x_H``, and its centre of gravity moves by ``x_H - h_cg phi``. The
kinetic energy ``M (x_H' - h_cg phi')^2 / 2 + I_cg phi'^2 / 2`` gives the
rocking row ``(I_cg + M h_cg^2) phi'' - M h_cg x_H'' + ...``: the lateral base
acceleration loads the rocking DOF through the payload's inertia.

Assumptions, stated:

* the sectors are independent around the circumference (discrete
  V-segments; no hoop coupling through the band or the rings). This fails
  where the band's tension varies around the circumference (friction of the
  band on the segments) or the rings are stiff in bending between sectors;
* the payload rocks in the plane of the load; out-of-plane rocking is not a
  DOF. It is not excited when the sectors are symmetric about that plane
  (``psi`` a multiple of ``pi / N``), and for large ``N`` hardly otherwise;
* gravity is left out, as in the paper's dynamics;
* the paper takes the payload's mass per unit length at the flange's mean
  radius ``Rbar`` (``m = M / (2 pi Rbar)``, Sec. 2.3); the rocking inertia is
  spread the same way (``(I_cg + M h_cg^2) / (2 pi Rbar)``), and the lever of
  a sector's force about the rocking axis is the shell's radius ``R0``.

The rows follow :mod:`clampband.model.paper`: everything per unit
circumference, the payload's two rows weighted by ``r0/2`` so that ``M``,
``C`` and ``K`` are symmetric. ``N = 1`` is the axisymmetric model itself
(:func:`~clampband.model.paper.paper_system`), without a rocking DOF.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..parameters import JointParameters
from .band_block import add_clamp_band, line_loads
from .paper import eq22_coefficients, modal_damping_matrix, paper_assembly
from .structure import LinearStructure
from .system import MechanicalSystem

#: the base input's axes: axial (z_H), lateral (x_H, in the plane of bending) or both
INPUT_AXES = ("axial", "lateral", "both")
MAX_SECTORS = 4096

def smoothing_eps(p: JointParameters, input_axes: str) -> float:
    """The friction smoothing (m/s) of the sector model's joint elements (smoothed solvers).

    ``eps`` under an axial input only (the paper's case, that it is converged for),
    ``eps_rocking`` under a lateral one: a rocking sector slides at a fraction of the axial
    speeds, so the axial smoothing acts on it as a large viscous damper. Measured (time
    solver, 0.5 g lateral, 20-80 Hz up every 1 Hz, against 1e-7 m/s): 16 sectors, the
    rocking amplitude 11.8 % low at 40 Hz with 1e-4 m/s and within 0.19 % with 1e-6 m/s,
    in the same time (17.9 s and 18.1 s); 8 sectors, 1e-4 m/s moves the jump (111 % at
    41 Hz), 1e-6 m/s within 0.57 %; both axes (16 sectors) 13.9 % and 0.19 %; 1e-7 m/s
    takes 3 to 11 times longer.
    """
    return p.eps if input_axes == "axial" else p.eps_rocking


def check_sectors(sectors, rocking: bool) -> int:
    """``sectors`` as an int: 1..4096, and not 2 when the payload rocks (one line otherwise)."""
    ok = not isinstance(sectors, bool) and isinstance(sectors, int | np.integer)
    if ok and rocking:
        ok = sectors == 1 or 3 <= sectors <= MAX_SECTORS
    elif ok:
        ok = 1 <= sectors <= MAX_SECTORS
    if not ok:
        allowed = ("1 (axisymmetric) or an integer in 3..4096 (two sectors carry no moment "
                   "about the axis through both)" if rocking else "an integer in 1..4096")
        raise InputError(f"sectors = {sectors!r}; allowed: {allowed}")
    return int(sectors)


def sector_angles(sectors: int) -> np.ndarray:
    """``theta_i = 2 pi (i - 1) / N`` (rad): sector 1 at ``theta = 0``."""
    return 2.0 * math.pi * np.arange(sectors) / sectors


@dataclass(frozen=True, eq=False)  # arrays inside: identity, not ==
class BendingModel:
    """The sector model as a :class:`MechanicalSystem`, with its outputs.

    Attributes
    ----------
    system : MechanicalSystem
        DOFs ``z`` (m), ``phi`` (rad; absent for ``N = 1``), ``z_r1 .. z_rN`` (m).
    sectors : N
    theta : (N,) sector angles (rad)
    direction_rad : ``psi``, the plane of bending (rad from sector 1)
    input_axes : the base input: ``axial``, ``lateral`` or ``both``
    line_load_rows : (N, n) and line_load_base : (N,)
        The tension line load of sector ``i`` (N/m, positive pulling the payload from
        the base) is ``line_load_rows[i] @ q + line_load_base[i] * z_H``, per unit length
        of ``2 pi R0`` like the static levels it is compared with (the dynamics' force
        per unit length of ``2 pi Rbar`` times ``Rbar / R0``: the same total force, see
        :func:`clampband.coefficients.dynamic_circumference`).
    opening_rows : (N, n)
        The sector's relative axial displacement ``Z_R,i = 2 z_r<i>`` (m) is
        ``opening_rows[i] @ q`` (Eq. (23)'s ``Z_R``).
    rocking_inertia : ``I_cg + M h_cg^2`` (kg m^2), about the axis in the plane
    """

    system: MechanicalSystem
    sectors: int
    theta: np.ndarray
    direction_rad: float
    input_axes: str
    line_load_rows: np.ndarray
    line_load_base: np.ndarray
    opening_rows: np.ndarray
    rocking_inertia: float

    def line_loads(self, q: np.ndarray, z_H) -> np.ndarray:
        """Line loads (N/m) of every sector, ``(..., N)``, for states ``q`` ``(..., n)``."""
        return line_loads(self.line_load_rows, self.line_load_base, q, z_H)

    def openings(self, q: np.ndarray) -> np.ndarray:
        """``Z_R`` (m) of every sector, ``(..., N)``."""
        return np.asarray(q, float) @ self.opening_rows.T


def check_input(input_axes: str, direction_deg: float) -> None:
    """Refuse an unknown input axis or a non-finite plane of bending (one line each)."""
    if input_axes not in INPUT_AXES:
        raise InputError(f"input = {input_axes!r}; allowed: {', '.join(INPUT_AXES)}")
    if isinstance(direction_deg, bool) or not isinstance(direction_deg, int | float) \
            or not math.isfinite(direction_deg):
        raise InputError(f"direction = {direction_deg!r} deg; allowed: a finite angle")


def bending_system(p: JointParameters, sectors: int, input_axes: str = "axial",
                   direction_deg: float = 0.0, contact=None) -> BendingModel:
    """The joint in ``sectors`` circumferential sectors under a rocking rigid payload.

    Parameters
    ----------
    p : the joint and payload (``M``, ``I_cg``, ``h_cg`` for the payload's rigid body)
    sectors : N; 1 gives the axisymmetric Eq. (22) exactly (no rocking DOF), else >= 3
    input_axes : the base moves ``axial`` (``z_H``), ``lateral`` (``x_H``, in the plane of
        bending) or ``both`` (``z_H = x_H``: one sine on both axes). The excitation
        given to a solver is that sine (amplitude in m).
    direction_deg : ``psi``, the plane of bending, from sector 1 (deg)
    contact : an identified contact law, see :func:`clampband.model.paper.eq22_coefficients`
    """
    check_input(input_axes, direction_deg)
    N = check_sectors(sectors, rocking=True)
    e = eq22_coefficients(p, contact)
    psi = math.radians(direction_deg)
    axial = 0.0 if input_axes == "lateral" else 1.0
    lateral = 0.0 if input_axes == "axial" else 1.0
    theta = sector_angles(N)
    if N == 1:
        if lateral:
            raise InputError("input = lateral needs sectors >= 3 (one sector has no "
                             "rocking DOF); allowed with sectors = 1: axial")
        ms, block = paper_assembly(p, contact)
        return BendingModel(system=ms, sectors=1, theta=theta, direction_rad=psi,
                            input_axes=input_axes, line_load_rows=block.line_load_rows,
                            line_load_base=block.line_load_base,
                            opening_rows=block.opening_rows,
                            rocking_inertia=p.I_cg + p.M * p.h_cg ** 2)
    w = e.r0 / 2.0  # the payload rows' weight: symmetric matrices (as in paper_system)
    length = p.M / e.m  # 2 pi Rbar: the circumference of the paper's payload mass per length
    n = N + 2
    Mm, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    b, bv, ba = np.zeros(n), np.zeros(n), np.zeros(n)
    inertia = p.I_cg + p.M * p.h_cg ** 2
    Mm[0, 0] = w * e.m
    Mm[1, 1] = w * inertia / length
    ba[1] = lateral * w * p.M * p.h_cg / length
    # the payload's axial displacement at sector i: z + R0 cos(theta_i - psi) phi
    attach = np.zeros((N, n))
    attach[:, 0] = 1.0
    attach[:, 1] = p.R0 * np.cos(theta - psi)
    names = ("z", "phi") + tuple(f"z_r{i}" for i in range(1, N + 1))
    block = add_clamp_band(p, e, Mm, C, K, b, attach, np.full(N, -axial), range(2, n), names,
                           smoothing_eps(p, input_axes), bv=bv, payload_damping=True,
                           base_velocity=axial)
    if int(p.damping_model) == 3:
        # the ratio on every closed mode of the assembled system, the rocking mode too, on
        # the velocities relative to the base: the axial input's rigid motion is z = z_H
        # (the lateral input enters as the base's acceleration: q is relative already)
        C = modal_damping_matrix(Mm, K + np.diag(np.r_[0.0, 0.0, np.full(N, e.k_p / N)]),
                                 p.xi)
        bv = axial * C[:, 0]
    structure = LinearStructure(M=Mm, C=C, K=K, base=b, base_velocity=bv, base_acceleration=ba,
                                dof_names=names, name=f"bending structure ({N} sectors)")
    ms = MechanicalSystem(structure, block.joints, name=f"bending model, {N} sectors")
    return BendingModel(system=ms, sectors=N, theta=theta, direction_rad=psi,
                        input_axes=input_axes, line_load_rows=block.line_load_rows,
                        line_load_base=block.line_load_base,
                        opening_rows=block.opening_rows, rocking_inertia=inertia)


def linear_rocking_frequency_hz(p: JointParameters, contact=None) -> float:
    """The rocking frequency of the joint-closed model without flange inertia (Hz).

    Closed form: ``k_theta / (I_cg + M h_cg^2)`` with ``k_theta = k_line pi Rbar R0^2``,
    ``k_line`` the closed joint's static stiffness per unit length (the shell and
    the flange with its contact in series, Eq. (22) with ``z_r`` condensed) and
    ``2 pi Rbar`` the circumference of the paper's payload mass per length.
    """
    e = eq22_coefficients(p, contact)
    k_line = 1.0 / (2.0 / e.k_s + 2.0 * e.r0 / (e.k_r + e.k_p))
    rbar = p.M / e.m / (2.0 * math.pi)
    k_theta = k_line * math.pi * rbar * p.R0 ** 2
    return math.sqrt(k_theta / (p.I_cg + p.M * p.h_cg ** 2)) / (2.0 * math.pi)
