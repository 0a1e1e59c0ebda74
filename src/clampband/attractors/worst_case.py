"""The worst case over a band: the largest stable response at each frequency.

A stepped sine from rest sees one response per frequency; where several
stable responses coexist (e.g. a 1/3 subharmonic beside the small period-1
response) the largest one can be far above it. :func:`worst_case_response`
searches every stable steady state on a frequency grid
(:func:`~clampband.attractors.diagram.attractor_diagram` without
continuation: each grid frequency is seeded with the attractors of its
neighbours) and reports, per frequency, the largest stable amplitude, its
period multiple, the from-rest amplitude, how many stable responses were
found and how many samples did not settle; and the joint's largest line load and
opening of any stable response there, with its margins to gap onset, slip onset and
slip-out (:mod:`clampband.analysis.joint_margins`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..analysis.joint_margins import JointLimits, JointMargins, summary_lines

#: name -> (units, meaning) of the per-frequency arrays of :class:`WorstCase`
QUANTITIES = {
    "largest_amplitude_m": ("m", "largest stable response amplitude (half peak-to-peak of z; "
                                 "NaN: no stable response found)"),
    "largest_period_multiple": ("1", "period multiple k of that response (0: none)"),
    "from_rest_amplitude_m": ("m", "amplitude of the response reached from rest (NaN: none)"),
    "n_attractors": ("1", "stable responses found"),
    "not_settled": ("1", "samples that reached no attractor"),
}


@dataclass
class WorstCase:
    """Largest stable response per grid frequency (arrays along ``frequency_hz``).

    Attributes
    ----------
    frequency_hz : grid frequencies (Hz), ascending
    largest_amplitude_m, largest_period_multiple, from_rest_amplitude_m,
    n_attractors, not_settled : see :data:`QUANTITIES`
    samples, kmax, seed : of the search at each frequency
    wall_time_s : time of the whole search (s)
    line_load_max_N_per_m, opening_max_m : the largest tension line load (per unit length
        of ``2 pi R0``) and opening ``Z_R`` of any stable response found at each frequency
        (NaN: none; None: not computed)
    limits : the joint's levels they are compared with
    """

    frequency_hz: np.ndarray
    largest_amplitude_m: np.ndarray
    largest_period_multiple: np.ndarray
    from_rest_amplitude_m: np.ndarray
    n_attractors: np.ndarray
    not_settled: np.ndarray
    samples: int
    kmax: int
    seed: int | None
    wall_time_s: float = 0.0
    line_load_max_N_per_m: np.ndarray | None = None
    opening_max_m: np.ndarray | None = None
    limits: JointLimits | None = None

    def margins(self) -> JointMargins | None:
        """The joint's margins and flags per grid frequency (None: not computed)."""
        if self.limits is None or self.line_load_max_N_per_m is None:
            return None
        return self.limits.assess(self.line_load_max_N_per_m, self.opening_max_m)

    def capacity_lines(self) -> list[str]:
        """Where the worst case lies beyond the joint's capacity or the small-displacement
        range, as summary lines (none if nowhere)."""
        m = self.margins()
        return [] if m is None else summary_lines(self.limits, [("", self.frequency_hz, m)])

    def worst(self) -> tuple[float, float, int]:
        """``(amplitude m, frequency Hz, k)`` of the largest stable response over the band,
        ``(nan, nan, 0)`` if none was found."""
        a = self.largest_amplitude_m
        if not np.any(np.isfinite(a)):
            return math.nan, math.nan, 0
        i = int(np.nanargmax(a))
        return float(a[i]), float(self.frequency_hz[i]), int(self.largest_period_multiple[i])

    def to_json(self) -> dict:
        def clean(v):
            return [None if not math.isfinite(x) else float(x) for x in np.asarray(v, float)]

        out = {"frequency_hz": self.frequency_hz.tolist(),
               "units": {"frequency_hz": "Hz", **{k: u for k, (u, _) in QUANTITIES.items()}},
               "long_names": {k: d for k, (_, d) in QUANTITIES.items()}}
        for name in QUANTITIES:
            v = getattr(self, name)
            out[name] = (clean(v) if name.endswith("_m")
                         else [int(x) for x in np.asarray(v)])
        a, f, k = self.worst()
        out["worst"] = {"amplitude_m": None if not math.isfinite(a) else a,
                        "frequency_hz": None if not math.isfinite(f) else f,
                        "period_multiple": k}
        m = self.margins()
        if m is not None:
            out.update(m.to_json())
            out["opening_max_m"] = clean(self.opening_max_m)
            out["capacity_limits"] = self.limits.to_json()
            out["units"].update({k: "N/m" for k in m.to_json() if k.endswith("_N_per_m")})
            out["units"]["opening_max_m"] = "m"
        out.update(samples=self.samples, kmax=self.kmax, seed=self.seed,
                   wall_time_s=self.wall_time_s)
        return out

    def to_xarray(self):
        """The per-frequency arrays of :data:`QUANTITIES` along ``frequency``, with units."""
        import xarray as xr

        data = {name: ("frequency", np.asarray(getattr(self, name)),
                       {"units": u, "long_name": d}) for name, (u, d) in QUANTITIES.items()}
        attrs = {"samples": self.samples, "kmax": self.kmax,
                 "seed": -1 if self.seed is None else self.seed,
                 "wall_time_s": self.wall_time_s}
        m = self.margins()
        if m is not None:
            data.update(m.data_vars(("frequency",)))
            data["line_load_max"][2]["long_name"] = (
                "largest tension line load of any stable response (per unit length of "
                "2 pi R0)")
            data["opening_max"] = ("frequency", np.asarray(self.opening_max_m, float),
                                   {"units": "m", "long_name": "largest joint opening Z_R "
                                                               "of any stable response"})
            attrs.update(self.limits.attrs())
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"})}, attrs=attrs)

    def plot(self, ax=None, path=None):
        """Largest stable amplitude and the from-rest amplitude against frequency.

        Draws into ``ax`` (a new figure without it), saves to ``path`` when given
        (.png, .svg, .pdf) and returns the :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.attractors import plot_worst_case
        from ..plotting.common import finish

        return finish(plot_worst_case(self, ax=ax), path)


def worst_case_response(params, freqs, samples: int = 32, kmax: int = 6, seed: int | None = 0,
                        progress=None, excitation=None, **search) -> WorstCase:
    """The largest stable response at each frequency of ``freqs`` (see the module doc).

    Parameters
    ----------
    params : JointParameters
    freqs : grid frequencies (Hz, > 0; sorted here)
    samples : initial states of each search (>= 1)
    kmax : largest period multiple looked for (>= 1)
    seed : seed of the designs (same seed, same result)
    progress : object with ``update(n)`` (one per frequency), optional
    excitation : HarmonicBase or an amplitude ``Z_H`` (m); default the paper's 1 mm
    **search : further keywords of :func:`~clampband.attractors.search.find_attractors`

    Returns
    -------
    WorstCase
    """
    from .diagram import attractor_diagram
    from .model import JointModel

    t0 = time.perf_counter()
    d = attractor_diagram(JointModel(params, excitation=excitation), freqs, samples, kmax, seed,
                          continue_branches=False, progress=progress, **search)
    k = np.array([s.attractors[0].period_multiple if s.attractors else 0 for s in d.sets])
    return WorstCase(
        frequency_hz=np.asarray(d.frequencies_hz, float),
        largest_amplitude_m=d.largest_amplitude(), largest_period_multiple=k,
        from_rest_amplitude_m=d.from_rest_amplitude(),
        n_attractors=np.array([len(s.attractors) for s in d.sets]),
        not_settled=np.array([s.not_settled for s in d.sets]),
        samples=d.samples, kmax=d.kmax, seed=seed, wall_time_s=time.perf_counter() - t0,
        line_load_max_N_per_m=d.largest_line_load(), opening_max_m=d.largest_opening(),
        limits=d.limits)
