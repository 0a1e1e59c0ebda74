"""The contact law identified from the FE model (Sec. 3.2), as a data object.

:class:`IdentifiedContact` tabulates the acting radius of the wedge force
``R_f(z_r)`` and the acting point of the ring-to-ring force ``r_c(z_r)``
(Fig. 7) on the tension loading branch of the stable FE load cycle, with the
full-contact stiffness ``k_p`` identified from the compression branch. It can
stand in for the paper's simplification ``R_f = R_f0, r_c = 0`` and
Eq. (14)'s ``k_p`` in the flange equation (8)/(19); :meth:`effective` gives
constant values for models that take constants.

It is pure numpy/xarray (no gmsh, no CalculiX), so the dynamic model can use
a saved law without the FE extra installed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import atomic_write, dumps, write_netcdf


@dataclass(frozen=True)
class IdentifiedContact:
    """Tabulated contact law from a CalculiX run.

    Attributes
    ----------
    z_r : relative axial displacement at the shell mid-surface (m), increasing.
    R_f : radius of the acting point of the wedge force ``f_v`` (m), Eq. (2).
    r_c : distance of the acting point of the ring-to-ring force ``f_c`` from the
        flange's outer edge ``R1`` (m), Eq. (2); NaN where the rings do not touch.
    k_p : full-contact stiffness (N/m per unit circumference), Eq. (15), identified
        from the compression branch through Eq. (23).
    k_p_eq14 : the closed form of Eq. (14) for the same parameters (N/m), for comparison.
    Rf0 : wedge-head radius of the parameter set (m), the paper's constant ``R_f``.
    meta : provenance (parameters, mesh size, ccx version, branch).
    """

    z_r: np.ndarray
    R_f: np.ndarray
    r_c: np.ndarray
    k_p: float
    k_p_eq14: float = math.nan
    Rf0: float = math.nan
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        z = np.asarray(self.z_r, dtype=float)
        Rf = np.asarray(self.R_f, dtype=float)
        rc = np.asarray(self.r_c, dtype=float)
        if not (z.ndim == 1 and z.shape == Rf.shape == rc.shape and z.size >= 2):
            raise InputError(f"IdentifiedContact: z_r, R_f, r_c have shapes {z.shape}, "
                             f"{Rf.shape}, {rc.shape}; allowed: 1-D arrays of one length >= 2")
        if not np.all(np.diff(z) > 0):
            raise InputError("IdentifiedContact: z_r must be strictly increasing")
        if not (np.all(np.isfinite(Rf)) and math.isfinite(self.k_p) and self.k_p >= 0):
            raise InputError(f"IdentifiedContact: k_p = {self.k_p:g} N/m; allowed: "
                             f"R_f finite and k_p >= 0")
        object.__setattr__(self, "z_r", z)
        object.__setattr__(self, "R_f", Rf)
        object.__setattr__(self, "r_c", rc)

    # -- evaluation -------------------------------------------------------
    def R_f_at(self, z_r):
        """``R_f`` at ``z_r`` (m): linear interpolation, held constant outside the table."""
        return np.interp(z_r, self.z_r, self.R_f)

    def r_c_at(self, z_r):
        """``r_c`` at ``z_r`` (m), interpolated where the rings touch; 0 where they do not
        (no ring-to-ring force, so its acting point does not matter)."""
        rc = np.where(np.isfinite(self.r_c), self.r_c, 0.0)
        return np.interp(z_r, self.z_r, rc)

    def effective(self, z_r_min: float | None = None) -> dict[str, float]:
        """Constant values for a model with constant ``R_f``, ``r_c`` and ``k_p``.

        The mean of ``R_f`` and ``r_c`` over the table entries with
        ``z_r >= z_r_min`` (default: the upper half of the tabulated ``z_r``
        range, where the paper finds ``R_f ~ R_f0`` and ``r_c ~ 0``), and ``k_p``.

        Returns
        -------
        dict with ``R_f`` (m), ``r_c`` (m), ``k_p`` (N/m), ``z_r_min`` (m).
        """
        if z_r_min is None:
            z_r_min = 0.5 * (self.z_r[0] + self.z_r[-1])
        sel = self.z_r >= z_r_min
        if not np.any(sel):
            raise InputError(f"z_r_min = {z_r_min:g} m is above the tabulated range "
                             f"(max {self.z_r[-1]:g} m)")
        rc = self.r_c[sel]
        rc = rc[np.isfinite(rc)]
        return {"R_f": float(np.mean(self.R_f[sel])),
                "r_c": float(np.mean(rc)) if rc.size else 0.0,
                "k_p": float(self.k_p), "z_r_min": float(z_r_min)}

    # -- persistence ------------------------------------------------------
    def to_dict(self) -> dict:
        return {"kind": "clampband.IdentifiedContact", "z_r_m": self.z_r, "R_f_m": self.R_f,
                "r_c_m": self.r_c, "k_p_N_per_m": self.k_p, "k_p_eq14_N_per_m": self.k_p_eq14,
                "Rf0_m": self.Rf0, "meta": self.meta}

    @classmethod
    def from_dict(cls, d: dict) -> IdentifiedContact:
        def arr(key):
            return np.array([np.nan if v is None else v for v in d[key]], dtype=float)

        try:
            return cls(z_r=arr("z_r_m"), R_f=arr("R_f_m"), r_c=arr("r_c_m"),
                       k_p=float(d["k_p_N_per_m"]),
                       k_p_eq14=float(d.get("k_p_eq14_N_per_m") or math.nan),
                       Rf0=float(d.get("Rf0_m") or math.nan), meta=dict(d.get("meta", {})))
        except KeyError as exc:
            raise InputError(f"not an identified contact law: missing {exc}") from None

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"R_f": ("z_r", self.R_f, {"units": "m", "long_name": "acting radius of f_v"}),
             "r_c": ("z_r", self.r_c, {"units": "m", "long_name": "acting point of f_c "
                                       "from R1"})},
            coords={"z_r": ("z_r", self.z_r, {"units": "m"})},
            attrs={"k_p_N_per_m": self.k_p, "k_p_eq14_N_per_m": self.k_p_eq14,
                   "Rf0_m": self.Rf0, "meta_json": dumps(self.meta),
                   "kind": "clampband.IdentifiedContact"})

    def plot(self, ax=None, path=None):
        """``R_f`` and ``r_c`` against ``z_r``, the paper's constant ``R_f`` dotted.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.fe import plot_identified_contact

        return finish(plot_identified_contact(self, ax=ax), path)

    def save(self, path: str | Path) -> Path:
        """Write as JSON (``.json``) or NetCDF (``.nc``), atomically."""
        path = Path(path)
        if path.suffix.lower() == ".json":
            return atomic_write(path, lambda tmp: tmp.write_text(dumps(self.to_dict())))
        if path.suffix.lower() == ".nc":
            ds = self.to_xarray()
            return atomic_write(path, lambda tmp: write_netcdf(ds, tmp))
        raise InputError(f"file '{path}': unknown format (allowed .json, .nc)")

    @classmethod
    def load(cls, path: str | Path) -> IdentifiedContact:
        """Read a law written by :meth:`save`."""
        path = Path(path)
        if not path.exists():
            raise InputError(f"identified contact file '{path}' does not exist")
        if path.suffix.lower() == ".json":
            return cls.from_dict(json.loads(path.read_text()))
        if path.suffix.lower() == ".nc":
            import xarray as xr

            with xr.open_dataset(path, engine="h5netcdf") as ds:
                return cls(z_r=ds["z_r"].values, R_f=ds["R_f"].values, r_c=ds["r_c"].values,
                           k_p=float(ds.attrs["k_p_N_per_m"]),
                           k_p_eq14=float(ds.attrs.get("k_p_eq14_N_per_m", math.nan)),
                           Rf0=float(ds.attrs.get("Rf0_m", math.nan)),
                           meta=json.loads(ds.attrs.get("meta_json", "{}")))
        raise InputError(f"file '{path}': unknown format (allowed .json, .nc)")
