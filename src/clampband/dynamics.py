"""The dynamic model of the clamp band joint system, Eq. (22), and Eq. (24).

State ``x = (z, z_r, dz/dt, dz_r/dt)``: payload displacement and flange
relative displacement at the shell mid-surface (m, m/s). Eq. (22):

    m z''   + c z'     + (k_s/2) z - k_s z_r                      = (k_s/2) z_H
    m_r z_r'' + c_r z_r' - (k_s r0/2) z + (k_r + k_p + k_s r0) z_r
                       = -(k_s r0/2) z_H - (R1 - R_f) f_v + (t_r - t_f/2) p_s/2

with ``k_p`` of Eq. (15), ``f_v`` of Eq. (18), ``c, c_r`` of Eq. (21)
(``c_r`` of the current contact state, ERRATA), ``R_f = R_f0`` and
``r_c = 0`` (Sec. 3.2), and base motion ``z_H = Z_H sin(2 pi f t)``: the system's
:attr:`~DynamicSystem.excitation`, stored once (default the paper's 1 mm, Sec. 5.1),
not a joint parameter.

The first equation is a force per unit length, the second a moment per unit
length; multiplying the first by ``r0/2`` makes mass, damping and stiffness
matrices symmetric (used for the energy invariant and modal analysis).

:class:`DynamicSystem` packs the coefficients into a float array ``P`` read
by the exact and harmonic-balance kernels (the index names ``I_*`` are the
contract with them; ``P[I_ZH]`` is the excitation's amplitude, written from
:attr:`~DynamicSystem.excitation` by :meth:`~DynamicSystem.from_params` and
:meth:`~DynamicSystem.with_amplitude` only); its :attr:`~DynamicSystem.assembly` is
the same Eq. (22) as a :class:`~clampband.model.system.MechanicalSystem`, whose equation of
motion is compiled once for every assembly
(:func:`clampband.solvers.time_integration.state_derivative`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .coefficients import derive
from .contact import REGULARISATIONS
from .errors import InputError
from .model.excitation import HarmonicBase, harmonic
from .model.paper import eq22_coefficients, paper_assembly
from .parameters import JointParameters

# --- layout of the packed coefficient array P ---------------------------------
I_M, I_C, I_KS, I_MR, I_R0, I_KR, I_KP, I_CRO, I_CRC, I_A, I_FW, I_HPS, I_CA, I_SA, \
    I_MU, I_EPS, I_ZH, I_CB, I_CPR, I_CRP, I_CBR = range(21)
# I_CB, I_CBR: the payload row's and the flange row's damping on the base velocity (damping
# models "relative" and "modal", which damp the velocity relative to the base);
# I_CPR, I_CRP: the payload row's damping on z_r' and the flange row's on z' ("modal")
N_P = 21

#: the state of Eq. (22), in this order, and its units
STATE_NAMES = ("z", "z_r", "dz", "dz_r")
STATE_UNITS = ("m", "m", "m/s", "m/s")


@dataclass(frozen=True)
class DynamicSystem:
    """Coefficients of Eq. (22) for one parameter set (SI, per unit circumference), under
    one harmonic base excitation.

    Build it with :meth:`from_params`; ``P[I_ZH]`` mirrors ``excitation`` for the
    compiled kernels and is written nowhere else.
    """

    params: JointParameters
    P: np.ndarray  # packed coefficients, see the I_* indices
    rest: np.ndarray  # rest state with z_H = 0 (frictionless, as after preloading)
    contact: object = field(default=None, repr=False, compare=False)  # identified law
    excitation: HarmonicBase = field(default_factory=harmonic)  # z_H = Z_H sin(2 pi f t)
    # what is built from the system once, shared by with_amplitude's systems (the same
    # equations under another base amplitude): its assembly
    _shared: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        # P[I_ZH] is derived from the excitation: a system built by hand that disagrees
        # would run one amplitude in the kernels and report another
        if self.P[I_ZH] != self.excitation.amplitude_m:
            raise InputError(f"DynamicSystem: P[I_ZH] = {self.P[I_ZH]!r} m differs from its "
                             f"excitation's Z_H = {self.excitation.amplitude_m!r} m; build it "
                             "with from_params or with_amplitude")

    @property
    def amplitude_m(self) -> float:
        """The base displacement amplitude ``Z_H`` (m) of :attr:`excitation`."""
        return self.excitation.amplitude_m

    @classmethod
    def from_params(cls, p: JointParameters, contact=None, excitation=None) -> DynamicSystem:
        """Pack Eq. (22) for ``p`` (coefficients: :func:`clampband.model.paper.eq22_coefficients`).

        ``contact``: optional identified contact law (see ``eq22_coefficients``);
        ``excitation``: a :class:`~clampband.model.excitation.HarmonicBase` or an amplitude
        ``Z_H`` in m (default the paper's 1 mm, Sec. 5.1).
        """
        e = eq22_coefficients(p, contact)
        P = np.empty(N_P)
        P[I_M] = e.m
        P[I_C] = e.c
        P[I_KS] = e.k_s
        P[I_MR] = e.m_r
        P[I_R0] = e.r0
        P[I_KR] = e.k_r
        P[I_KP] = e.k_p
        P[I_CRO] = e.c_r_open
        P[I_CRC] = e.c_r_closed
        P[I_A] = e.lever
        P[I_FW] = e.preload_moment
        P[I_HPS] = e.half_ps
        P[I_CA] = math.cos(e.alpha_rad)
        P[I_SA] = math.sin(e.alpha_rad)
        P[I_MU] = e.mu
        P[I_EPS] = e.eps
        exc = harmonic(excitation)
        P[I_ZH] = exc.amplitude_m
        P[I_CB] = e.c_base
        P[I_CPR] = e.c_pr
        P[I_CRP] = e.c_rp
        P[I_CBR] = e.c_base_r
        P.setflags(write=False)
        from .static import zero_load_state

        zr = zero_load_state(p, derive(p)) / 2.0
        rest = np.array([2.0 * zr, zr, 0.0, 0.0])
        rest.setflags(write=False)
        return cls(params=p, P=P, rest=rest, contact=contact, excitation=exc)

    def with_amplitude(self, displacement_m) -> DynamicSystem:
        """The system under base displacement amplitude ``Z_H`` (m) (cheap: no re-derivation;
        a :class:`~clampband.model.excitation.HarmonicBase` is taken as it is)."""
        exc = harmonic(displacement_m)
        P = self.P.copy()
        P[I_ZH] = exc.amplitude_m
        P.setflags(write=False)
        return DynamicSystem(params=self.params, P=P, rest=self.rest, contact=self.contact,
                             excitation=exc, _shared=self._shared)

    @property
    def assembly(self):
        """Eq. (22) as a :class:`~clampband.model.system.MechanicalSystem` (same coefficients;
        built once, and shared with :meth:`with_amplitude`'s systems)."""
        return self._assembled()[0]

    @property
    def band(self):
        """The joint block of :attr:`assembly`: its line-load and opening rows
        (:class:`~clampband.model.band_block.BandBlock`)."""
        return self._assembled()[1]

    def _assembled(self):
        # the excitation is not part of the assembly: one for all amplitudes
        if "assembly" not in self._shared:
            self._shared["assembly"] = paper_assembly(self.params, self.contact)
        return self._shared["assembly"]

    # --- linear pieces (one per contact state) --------------------------------
    def matrices(self, closed: bool, symmetric: bool = False):
        """Mass, damping, stiffness of Eq. (22) in one contact state, friction left out.

        With ``symmetric=True`` the payload row is weighted by ``r0/2``.
        """
        P = self.P
        w = P[I_R0] / 2.0 if symmetric else 1.0
        kp = P[I_KP] if closed else 0.0
        cr = P[I_CRC] if closed else P[I_CRO]
        M = np.diag([w * P[I_M], P[I_MR]])
        C = np.array([[w * P[I_C], w * P[I_CPR]], [P[I_CRP], cr]])
        K = np.array([[w * P[I_KS] / 2.0, -w * P[I_KS]],
                      [-P[I_KS] * P[I_R0] / 2.0, P[I_KR] + kp + P[I_KS] * P[I_R0]]])
        return M, C, K

    def base_forcing(self) -> np.ndarray:
        """Right-hand side per unit ``z_H``: ``(k_s/2, -k_s r0/2)``."""
        P = self.P
        return np.array([P[I_KS] / 2.0, -P[I_KS] * P[I_R0] / 2.0])

    def base_velocity_forcing(self) -> np.ndarray:
        """Right-hand side per unit ``z_H'``: ``(c_base, c_base_r)``, the damping of the
        velocity relative to the base (``(c, 0)`` for the relative damping model, the first
        column of the modal damping matrix for the modal one, else 0)."""
        return np.array([self.P[I_CB], self.P[I_CBR]])

    def constant_forcing(self, f_v: float) -> np.ndarray:
        """Constant right-hand side for a wedge force ``f_v``: ``(0, -(R1-R_f) f_v + F_w)``."""
        return np.array([0.0, -self.P[I_A] * f_v + self.P[I_FW]])

    def eigenfrequencies_hz(self, closed: bool) -> np.ndarray:
        """Undamped natural frequencies of the linear state (Hz), ascending."""
        from scipy.linalg import eigh

        M, _, K = self.matrices(closed, symmetric=True)
        return np.sqrt(eigh(K, M, eigvals_only=True)) / (2.0 * math.pi)

    def static_state(self) -> np.ndarray:
        """Rest state with ``z_H = 0`` (frictionless, as after preloading), a copy."""
        return self.rest.copy()


def linear_reference_amplitude(p: JointParameters, freq_hz, shell_factor: float = 0.5,
                               excitation=None):
    """Payload amplitude of the rings-fixed linear system, Eq. (24), in closed form (m).

    ``m z'' + c z' + (k_s/2) z = (k_s/2) z_H``: ``|z| = Z_H k / |k - m w^2 + i c w|``
    with ``k = shell_factor * k_s`` (0.5 as printed; 1.0 reproduces the paper's
    242 Hz, see ERRATA) and ``Z_H`` the amplitude of ``excitation`` (default the
    paper's 1 mm).
    """
    c = derive(p)
    w = 2.0 * math.pi * np.asarray(freq_hz, dtype=float)
    k = shell_factor * c.k_s
    return harmonic(excitation).amplitude_m * k / np.abs(k - c.m * w**2 + 1j * c.c * w)


def regularisation_mode(name: str) -> int:
    """Kernel code of a friction regularisation name (``atan`` or ``sign``)."""
    try:
        return REGULARISATIONS[name]
    except KeyError:
        raise InputError(f"regularisation = '{name}' is not known; allowed: "
                         f"{', '.join(REGULARISATIONS)}") from None
