"""The paper's parameter studies: wedge angle (Fig. 15) and preload (Fig. 16).

- :func:`wedge_study`: primary resonance frequency and amplitude against the
  wedge angle ``alpha`` (Sec. 5.2), from up sweeps with local refinement
  (``sweep`` analysis: 20-600 Hz every 5 Hz, peaks re-stepped every 0.5 Hz and
  placed at the parabola vertex).
  With ``analysis="branch"`` the resonance comes from continuation of the
  period-1 branch instead (harmonic balance, 60-200 Hz by default).
- :func:`preload_study`: payload amplitude against the belt preload ``S`` at
  several excitation frequencies (Sec. 5.3), each a steady state from rest.

:func:`wedge_trends` and :func:`preload_trends` state, as numbers, how the
results compare with the trends the paper describes.
"""

from __future__ import annotations

import numpy as np

from ..parameters import JointParameters
from .runner import Study

WEDGE_SETTINGS = {"f_min": 20.0, "f_max": 600.0, "step": 5.0, "refine_step": 0.5,
                  "direction": "up"}
PRELOAD_FREQS = (60.0, 120.0, 300.0, 500.0)


def wedge_study(alphas, base: JointParameters | None = None, settings: dict | None = None,
                method: str = "auto", analysis: str = "sweep", excitation=None) -> Study:
    """Fig. 15: a ``sweep`` (or ``branch``: continuation) study over ``alpha`` (degrees)."""
    if analysis == "branch":
        s = {k: v for k, v in (settings or {}).items() if k in ("f_min", "f_max")}
        s = {"f_min": 60.0, "f_max": 200.0, **s}
    else:
        s = {**WEDGE_SETTINGS, **(settings or {})}
    return Study.grid_study({"alpha": alphas}, analysis, s, base=base, method=method,
                            name="wedge", excitation=excitation)


def preload_study(S_values, freqs=PRELOAD_FREQS, base: JointParameters | None = None,
                  method: str = "auto", excitation=None) -> Study:
    """Fig. 16: a ``steady`` study over ``S`` (N) at the excitation frequencies ``freqs``."""
    return Study.grid_study({"S": S_values}, "steady", {"freqs": list(freqs)}, base=base,
                            method=method, name="preload", excitation=excitation)


def _case_status(ds, dim: str) -> dict:
    """Each case's ``status`` (``ok``, ``partial: ...`` or why it failed) and its count of
    points without a steady state (None where the study does not count them)."""
    def per_case(name):
        if name not in ds:
            return None
        da = ds[name]
        extra = [d for d in da.dims if d != dim]
        return (da.max(extra) if extra else da).values.tolist()

    n = per_case("n_failed_points")
    return {"status": [str(v) for v in np.ravel(ds["status"].values)],
            "n_failed_points": None if n is None else
            [None if v != v else int(v) for v in n]}


def wedge_json(ds) -> dict:
    """``{"alpha_deg", "resonance_hz", "resonance_amplitude_m", "status",
    "n_failed_points"}`` of a wedge study."""
    return {"alpha_deg": ds["alpha"].values.tolist(),
            "resonance_hz": ds["resonance_hz"].values.tolist(),
            "resonance_amplitude_m": ds["resonance_amplitude_m"].values.tolist(),
            **_case_status(ds, "alpha")}


def preload_json(ds) -> dict:
    """``{"S_N", "frequency_hz", "amplitude_m": rows per frequency, "status",
    "n_failed_points"}`` of a preload study (status per preload)."""
    return {"S_N": ds["S"].values.tolist(),
            "frequency_hz": ds["frequency"].values.tolist(),
            "amplitude_m": ds["amplitude_m"].transpose("frequency", "S").values.tolist(),
            **_case_status(ds, "S")}


def _rate_decreasing(x, y) -> bool | None:
    """Does |dy/dx| fall along x (first half steeper than second half)?"""
    if len(x) < 3:
        return None
    d = np.abs(np.diff(y) / np.diff(x))
    h = len(d) // 2
    return bool(np.mean(d[:h]) > np.mean(d[-h:]))


def wedge_trends(ds) -> dict:
    """The Fig. 15 trends, checked: frequency falls, amplitude rises, rates decrease."""
    a = ds["alpha"].values
    f = ds["resonance_hz"].values
    A = ds["resonance_amplitude_m"].values
    df, dA = np.diff(f), np.diff(A)
    return {
        "frequency_change_hz": float(f[-1] - f[0]),
        "frequency_change_rel": float((f[-1] - f[0]) / f[0]),
        "amplitude_change_rel": float((A[-1] - A[0]) / A[0]),
        "frequency_falls": bool(np.all(df <= 0)),
        "frequency_falls_overall": bool(f[-1] < f[0]),
        "amplitude_rises": bool(np.all(dA >= 0)),
        "amplitude_rises_overall": bool(A[-1] > A[0]),
        "frequency_rate_decreasing": _rate_decreasing(a, f),
        "amplitude_rate_decreasing": _rate_decreasing(a, A),
    }


def preload_trends(ds) -> dict:
    """The Fig. 16 trend, checked: relative spread of the amplitude over S per frequency."""
    amp = ds["amplitude_m"].transpose("frequency", "S").values
    spread = np.full(amp.shape[0], np.nan)
    for i, row in enumerate(amp):
        a = row[np.isfinite(row)]
        if a.size >= 2:  # a spread needs two steady states; else NaN, not a warning
            spread[i] = (a.max() - a.min()) / a.mean()
    return {"frequency_hz": ds["frequency"].values.tolist(),
            "relative_spread": spread.tolist(),
            "max_relative_spread": (float(np.nanmax(spread)) if np.isfinite(spread).any()
                                    else float("nan"))}
