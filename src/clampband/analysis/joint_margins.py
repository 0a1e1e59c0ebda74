"""The joint's capacity along a dynamic result: margins, slip-out and small-displacement flags.

Beyond the paper. Eq. (22) holds while the V-segment stays on the flanges. Every point
of a dynamic result (a steady state at one frequency, an attractor, a sine-test level)
is compared with three line-load levels of the static joint (Eq. (23), per unit length
of ``2 pi R0``, :class:`clampband.capacity.JointStatics`):

* gap onset: the contact pressure between the rings vanishes;
* slip onset: the wedge slips and the joint opens (Eq. (18));
* slip-out: ``T_max / (2 pi R0)``, the rigid-wedge load at which the V-segment slides
  off the flanges (Eq. (18) with the friction opposing opening). Beyond it the model's
  assumption no longer holds: the point is flagged ``beyond_capacity``.

A dynamic line load (Eq. (22) per unit length of ``2 pi Rbar``) is put into that
convention by :func:`clampband.coefficients.static_line_load` (the same total force).
The margin to a level is ``level - p_max`` (N/m): negative where the level is exceeded.

The model is also one of small displacements. Two limits, stated here as our choice
(the paper gives none; docs/errata.md):

* the opening ``Z_R = 2 z_r``: the flanges opening by ``Z_R`` push the V-segment out
  radially by ``Z_R / (2 tan alpha)``; its wedge head, at ``Rf0``, leaves the flank at
  the flange's outer edge ``R1``. So ``Z_R <= 2 (R1 - Rf0) tan alpha`` (2.63 mm at the
  paper's baseline);
* the payload's rocking rotation (the sector model): ``|beta| <= 0.1 rad``, where
  ``sin beta`` and ``beta`` differ by 0.17 %, the small-angle kinematics of the
  sector model (:mod:`clampband.model.bending`).

A point beyond either is flagged ``beyond_small_displacement``, with the limit named.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..capacity import JointStatics
from ..coefficients import ROTATION_LIMIT_RAD, opening_limit
from ..parameters import JointParameters


@dataclass(frozen=True)
class JointLimits:
    """The levels a dynamic result is compared with, for one parameter set."""

    gap_onset_N_per_m: float
    slip_onset_N_per_m: float
    slip_out_N_per_m: float
    opening_limit_m: float  # 2 (R1 - Rf0) tan(alpha)
    rotation_limit_rad: float = ROTATION_LIMIT_RAD

    @classmethod
    def of(cls, params: JointParameters) -> JointLimits:
        """The static levels of ``params`` (:class:`clampband.capacity.JointStatics`) and
        its small-displacement limits (:func:`clampband.coefficients.opening_limit`)."""
        return _limits_of(params)

    def to_json(self) -> dict:
        return {"gap_onset_N_per_m": self.gap_onset_N_per_m,
                "slip_onset_N_per_m": self.slip_onset_N_per_m,
                "slip_out_N_per_m": self.slip_out_N_per_m,
                "opening_limit_m": self.opening_limit_m,
                "rotation_limit_rad": self.rotation_limit_rad}

    def attrs(self) -> dict:
        """The limits as NetCDF attributes."""
        return {f"capacity_{k}": v for k, v in self.to_json().items()}

    def assess(self, line_load_max, opening_max=None, rotation_max=None) -> JointMargins:
        """Margins and flags of points with largest tension line loads ``line_load_max``
        (N/m, per unit length of ``2 pi R0``), largest openings ``opening_max`` (m) and
        largest rotations ``rotation_max`` (rad), any shape (NaN: no steady state)."""
        p = np.asarray(line_load_max, float)
        z = None if opening_max is None else np.broadcast_to(
            np.asarray(opening_max, float), p.shape)
        r = None if rotation_max is None else np.broadcast_to(
            np.abs(np.asarray(rotation_max, float)), p.shape)
        return JointMargins(self, p, z, r)


@functools.lru_cache(maxsize=64)
def _limits_of(params: JointParameters) -> JointLimits:
    lv = JointStatics(params).levels
    return JointLimits(gap_onset_N_per_m=float(lv.gap_onset),
                       slip_onset_N_per_m=float(lv.slip_onset),
                       slip_out_N_per_m=float(lv.ultimate),
                       opening_limit_m=opening_limit(params))


@dataclass(frozen=True)
class JointMargins:
    """Margins and flags of a set of points (arrays of one shape)."""

    limits: JointLimits
    line_load_max: np.ndarray  # N/m, per unit length of 2 pi R0
    opening_max: np.ndarray | None = None  # m
    rotation_max: np.ndarray | None = None  # rad

    @property
    def margin_gap_onset(self) -> np.ndarray:
        return self.limits.gap_onset_N_per_m - self.line_load_max

    @property
    def margin_slip_onset(self) -> np.ndarray:
        return self.limits.slip_onset_N_per_m - self.line_load_max

    @property
    def margin_slip_out(self) -> np.ndarray:
        return self.limits.slip_out_N_per_m - self.line_load_max

    @property
    def beyond_capacity(self) -> np.ndarray:
        """True where the line load exceeds the slip-out level (NaN points: False)."""
        with np.errstate(invalid="ignore"):
            return np.asarray(self.line_load_max > self.limits.slip_out_N_per_m)

    def _above(self, values, limit: float) -> np.ndarray:
        """True where ``values`` exceed ``limit``; all False without values (NaN: False)."""
        if values is None:
            return np.zeros(self.line_load_max.shape, bool)
        with np.errstate(invalid="ignore"):
            return np.asarray(values > limit)

    @property
    def beyond_opening(self) -> np.ndarray:
        return self._above(self.opening_max, self.limits.opening_limit_m)

    @property
    def beyond_rotation(self) -> np.ndarray:
        return self._above(self.rotation_max, self.limits.rotation_limit_rad)

    @property
    def beyond_small_displacement(self) -> np.ndarray:
        """True where the opening or the rotation exceeds its small-displacement limit."""
        return self.beyond_opening | self.beyond_rotation

    def to_json(self) -> dict:
        """Per point: the three margins (N/m, None for a point without a steady state)
        and the two flags."""
        out = {"line_load_max_N_per_m": _listed(self.line_load_max),
               "margin_gap_onset_N_per_m": _listed(self.margin_gap_onset),
               "margin_slip_onset_N_per_m": _listed(self.margin_slip_onset),
               "margin_slip_out_N_per_m": _listed(self.margin_slip_out),
               "beyond_capacity": self.beyond_capacity.ravel().tolist(),
               "beyond_small_displacement": self.beyond_small_displacement.ravel().tolist()}
        return out

    def data_vars(self, dims: tuple[str, ...]) -> dict:
        """The margins and flags as xarray variables over ``dims``."""
        lim = self.limits

        def var(a, units, long):
            return (dims, np.asarray(a), {"units": units, "long_name": long})

        return {
            "line_load_max": var(self.line_load_max, "N/m", "largest tension line load "
                                 "(per unit length of 2 pi R0)"),
            "margin_gap_onset": var(self.margin_gap_onset, "N/m", "gap onset level "
                                    f"{lim.gap_onset_N_per_m:.6g} N/m less line_load_max"),
            "margin_slip_onset": var(self.margin_slip_onset, "N/m", "slip onset level "
                                     f"{lim.slip_onset_N_per_m:.6g} N/m less line_load_max"),
            "margin_slip_out": var(self.margin_slip_out, "N/m", "slip-out level "
                                   f"{lim.slip_out_N_per_m:.6g} N/m less line_load_max "
                                   "(negative: the V-segment slides out)"),
            "beyond_capacity": var(self.beyond_capacity.astype(np.int8), "1",
                                   "1: line load above slip-out, the model's assumption "
                                   "(the V-segment stays on) no longer holds"),
            "beyond_small_displacement": var(
                self.beyond_small_displacement.astype(np.int8), "1",
                f"1: opening above {lim.opening_limit_m:.4g} m (the V-segment leaves the "
                f"flank) or rotation above {lim.rotation_limit_rad:g} rad"),
        }

    def where(self, freqs) -> str:
        """The frequencies beyond capacity, as ranges of consecutive points of ``freqs``
        (``"100-140 Hz, 300 Hz"``; ``""`` if none). ``freqs`` is 1-D, as the points."""
        return frequency_ranges(freqs, self.beyond_capacity)

    def where_small_displacement(self, freqs) -> str:
        return frequency_ranges(freqs, self.beyond_small_displacement)


def _listed(a) -> list:
    return [None if not math.isfinite(float(x)) else float(x) for x in np.ravel(a)]


def frequency_ranges(freqs, mask, unit: str = "Hz") -> str:
    """Runs of consecutive True points of ``mask`` as ``"100-140 Hz, 300 Hz"`` (in the
    order of ``freqs``; each run shown low-high; ``unit`` for values other than
    frequencies)."""
    f = np.asarray(freqs, float).ravel()
    m = np.asarray(mask, bool).ravel()
    runs, i = [], 0
    while i < m.size:
        if not m[i]:
            i += 1
            continue
        j = i
        while j + 1 < m.size and m[j + 1]:
            j += 1
        lo, hi = f[i:j + 1].min(), f[i:j + 1].max()
        runs.append(f"{lo:.5g} {unit}" if i == j else f"{lo:.5g}-{hi:.5g} {unit}")
        i = j + 1
    return ", ".join(runs)


def summary_lines(limits: JointLimits, parts) -> list[str]:
    """Text lines for a sweep's summary: where the points lie beyond capacity and beyond
    the small-displacement range. ``parts`` is ``[(label, freqs, JointMargins), ...]``
    (one per sweep direction). No line when no point is beyond either."""
    lines = []
    total = sum(np.size(m.line_load_max) for _l, _f, m in parts)
    n_cap = sum(int(m.beyond_capacity.sum()) for _l, _f, m in parts)
    if n_cap:
        where = "; ".join(f"{label} {m.where(f)}" if label else m.where(f)
                          for label, f, m in parts if m.beyond_capacity.any())
        worst = max(float(np.nanmax(m.line_load_max)) for _l, _f, m in parts
                    if m.beyond_capacity.any())
        lines.append(f"beyond the joint's capacity at {n_cap} of {total} points ({where}): "
                     f"line load up to {worst:.4g} N/m, above the slip-out level "
                     f"{limits.slip_out_N_per_m:.4g} N/m, where the V-segment slides out "
                     "and the model no longer holds")
    n_sd = sum(int(m.beyond_small_displacement.sum()) for _l, _f, m in parts)
    if n_sd:
        where = "; ".join(f"{label} {m.where_small_displacement(f)}" if label
                          else m.where_small_displacement(f)
                          for label, f, m in parts if m.beyond_small_displacement.any())
        named = []
        if any(m.beyond_opening.any() for _l, _f, m in parts):
            named.append(f"opening above {limits.opening_limit_m:.4g} m (the V-segment "
                         "leaves the flank)")
        if any(m.beyond_rotation.any() for _l, _f, m in parts):
            named.append(f"rotation above {limits.rotation_limit_rad:g} rad (small angles)")
        lines.append(f"beyond the small-displacement range at {n_sd} of {total} points "
                     f"({where}): {' and '.join(named)}")
    return lines


def axisymmetric_loads(ss, system) -> tuple[float, float]:
    """Largest tension line load (N/m, per unit length of ``2 pi R0``) and largest
    opening ``Z_R = 2 z_r`` (m) of a steady state of Eq. (22) (``system``, a
    :class:`~clampband.dynamics.DynamicSystem`) under its base sine; NaN for a point
    without a steady state.

    The line load is the shell's ``k_s ((z - z_H)/2 - z_r)`` of Eq. (22) (per
    ``2 pi Rbar``), in the static convention: the joint block's rows.
    """
    if not ss.ok or len(ss.x) == 0 or not np.all(np.isfinite(ss.x[:, :2])):
        return math.nan, math.nan
    zh = system.amplitude_m * np.sin(2.0 * math.pi * ss.frequency_hz * np.asarray(ss.t))
    q = ss.x[:, :2]
    return float(system.band.line_loads(q, zh).max()), float(system.band.openings(q).max())
