"""How much the paper's numbers move between the damping models.

For each damping model (parameter ``damping_model``: paper, constant, relative, modal)
the stepped-sine sweep up (exact solver) gives the primary resonance and the
subharmonic region (the frequencies whose steady state has ``k > 1``), and the
steady state at 5 Hz the interface load against the payload's inertia force
(the paper's model makes it mostly damping force there, docs/sine.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters import DAMPING_MODELS, JointParameters, check_joint_parameters


@dataclass
class DampingComparison:
    """The paper's numbers under each damping model (one row per model).

    Attributes
    ----------
    models : model names
    primary_resonance_hz, primary_amplitude_m : the largest response of the up sweep
    subharmonic_from_hz, subharmonic_to_hz : the first and last frequency of the up sweep
        with ``k > 1`` (NaN: none)
    interface_force_5hz_N : peak interface load at 5 Hz
    inertia_force_5hz_N : ``M`` times the peak payload acceleration at 5 Hz (the load
        without damping force, in the interface load's convention: total forces)
    frequency_hz : the sweep's grid
    """

    models: list[str]
    primary_resonance_hz: np.ndarray
    primary_amplitude_m: np.ndarray
    subharmonic_from_hz: np.ndarray
    subharmonic_to_hz: np.ndarray
    interface_force_5hz_N: np.ndarray
    inertia_force_5hz_N: np.ndarray
    frequency_hz: np.ndarray

    def rows(self) -> list[dict]:
        """One dict per model (for tables and JSON)."""
        return [dict(model=m, primary_resonance_hz=float(self.primary_resonance_hz[i]),
                     primary_amplitude_m=float(self.primary_amplitude_m[i]),
                     subharmonic_from_hz=float(self.subharmonic_from_hz[i]),
                     subharmonic_to_hz=float(self.subharmonic_to_hz[i]),
                     interface_force_5hz_N=float(self.interface_force_5hz_N[i]),
                     inertia_force_5hz_N=float(self.inertia_force_5hz_N[i]))
                for i, m in enumerate(self.models)]

    def to_xarray(self):
        import xarray as xr

        units = dict(primary_resonance_hz="Hz", primary_amplitude_m="m",
                     subharmonic_from_hz="Hz", subharmonic_to_hz="Hz",
                     interface_force_5hz_N="N", inertia_force_5hz_N="N")
        data = {k: ("damping_model", getattr(self, k), {"units": u}) for k, u in units.items()}
        return xr.Dataset(data, coords={"damping_model": self.models},
                          attrs={"sweep_from_hz": float(self.frequency_hz[0]),
                                 "sweep_to_hz": float(self.frequency_hz[-1])})

    def plot(self, ax=None, path=None):
        """Primary resonance amplitude and the 5 Hz interface load per model (bars)."""
        from ..plotting.common import finish
        from ..plotting.studies import plot_damping_comparison

        return finish(plot_damping_comparison(self, ax=ax), path)


def damping_comparison(params: JointParameters, freqs=None, models=DAMPING_MODELS
                       ) -> DampingComparison:
    """The paper's numbers under each damping model (see the module docstring).

    ``freqs``: the up sweep's grid (default 20-600 Hz every 2 Hz). The excitation is the
    paper's (``Z_H`` = 1 mm, Sec. 5.1).
    """
    from ..analysis.frf import frequency_sweep
    from ..dynamics import DynamicSystem
    from ..model.excitation import PAPER_AMPLITUDE_M
    from ..parameters import damping_code
    from ..sine.spec import G0_M_S2
    from ..sine.stepped import point_response

    check_joint_parameters("params", params)
    freqs = np.arange(20.0, 600.0 + 1e-9, 2.0) if freqs is None else np.asarray(freqs, float)
    models = [str(m) for m in models]
    n = len(models)
    out = {k: np.full(n, np.nan) for k in ("res_f", "res_a", "sub_lo", "sub_hi", "T5",
                                            "I5")}
    for i, m in enumerate(models):
        p = params.replace(damping_model=damping_code(m))
        fr = frequency_sweep(p, freqs, "up", "exact", parallel=False)
        out["res_f"][i], out["res_a"][i] = fr.primary_resonance("up")
        f = fr.up.frequency_hz
        k = fr.up.array("period_multiple")
        sub = f[(k > 1) & fr.up.converged]
        if sub.size:
            out["sub_lo"][i], out["sub_hi"][i] = sub.min(), sub.max()
        r = point_response(DynamicSystem.from_params(p), 5.0, PAPER_AMPLITUDE_M)
        if r.status == "periodic":
            out["T5"][i] = r.interface_force_N
            out["I5"][i] = p.M * r.payload_g * G0_M_S2  # the same total force convention
    return DampingComparison(models, out["res_f"], out["res_a"], out["sub_lo"], out["sub_hi"],
                             out["T5"], out["I5"], freqs)
