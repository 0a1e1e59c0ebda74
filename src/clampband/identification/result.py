"""The result of an identification: the estimate, the posterior, the predictive FRFs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..io import to_jsonable
from ..parameters import FIELDS

IDENTIFIED_RATIO = 0.5
"""An unknown counts as identified by the data when its posterior standard deviation is
below this share of its prior's; otherwise the posterior is (nearly) its prior, and the
summaries say so."""


@dataclass(frozen=True)
class PredictiveSweeps:
    """The quantiles of the model's transmissibility modulus at the points of ``sweeps``: the
    measured ones first (``n_measured``), then those of the predicted level."""

    sweeps: tuple
    n_measured: int
    sizes: tuple[int, ...]
    quantiles: object  # sampling.PredictiveBands

    def band(self, i: int) -> np.ndarray:
        """``(3, n)``: the 5, 50 and 95 % quantiles along sweep ``i``'s frequencies."""
        start = sum(self.sizes[:i])
        return np.asarray(self.quantiles.quantiles)[:, start:start + self.sizes[i]]


@dataclass
class IdentificationResult:
    """What :func:`clampband.identify` found.

    ``lsq`` is the least-squares estimate (:class:`~.fit.LeastSquaresFit`), ``chain``
    the posterior samples (:class:`~.sampling.Chain`, None without sampling), and
    ``predictive`` the model's transmissibility quantiles at the measured points and at
    the predicted level.
    """

    names: tuple[str, ...]
    params: object
    data: tuple
    bounds: dict
    priors: tuple
    noise: object
    lsq: object
    chain: object | None
    predictive: PredictiveSweeps
    method: str
    wall_time_s: float
    use_phase: bool = True
    use_jumps: bool = True
    extra: dict = field(default_factory=dict)

    # --- numbers ---------------------------------------------------------------
    def units(self) -> list[str]:
        return [FIELDS[n].unit for n in self.names]

    def table(self) -> list[dict]:
        """One row per unknown: least-squares value and sd, posterior median, mean and
        90 % credible interval (the least-squares ones when not sampled)."""
        rows = []
        post = {r["name"]: r for r in self.chain.summary()} if self.chain is not None else {}
        prior_sd = np.sqrt(prior_variances(self.priors)) if post else None
        for i, (n, u) in enumerate(zip(self.names, self.units())):
            row = {"name": n, "unit": u, "lsq": float(self.lsq.theta[i]),
                   "lsq_sd": _finite(self.lsq.sd[i]), "prior": self.priors[i].describe()}
            if n in post:
                p = post[n]
                row.update(median=float(p["median"]), mean=float(p["mean"]),
                           sd=float(p["sd"]), low_5=float(p["low"]), high_95=float(p["high"]))
                ratio = float(p["sd"]) / prior_sd[i] if prior_sd[i] > 0 else math.nan
                row.update(prior_sd=float(prior_sd[i]), sd_over_prior=ratio,
                           identified=bool(ratio < IDENTIFIED_RATIO))
            rows.append(row)
        return rows

    def diagnostics(self) -> dict:
        """The sampler's convergence diagnostics (empty without sampling)."""
        return {} if self.chain is None else self.chain.diagnostics()

    def correlation(self) -> np.ndarray:
        """The unknowns' posterior correlation (Laplace's without sampling)."""
        if self.chain is not None:
            return np.asarray(self.chain.correlation())
        c = self.lsq.covariance
        d = np.sqrt(np.clip(np.diag(c), 1e-300, None))
        return c / np.outer(d, d)

    def identified_params(self):
        """The parameter set at the posterior median (the least-squares one without)."""
        vals = ([r.get("median", r["lsq"]) for r in self.table()])
        return self.params.replace(**dict(zip(self.names, vals)))

    def provenance(self) -> dict:
        """Where the identified values come from (for a preset's ``[provenance]``)."""
        import datetime as dt

        return {"kind": "identification", "unknowns": list(self.names),
                "date": dt.date.today().isoformat(), "method": self.method,
                "values": "posterior median" if self.chain is not None
                else "least-squares estimate",
                "sources": sorted({d.source for d in self.data if d.source}),
                "levels": levels_text(self.data),
                "table": [{k: v for k, v in r.items() if v is not None}
                          for r in self.table()]}

    def save_preset(self, path) -> object:
        """Write the identified parameter set as a preset TOML with its provenance."""
        import tomli_w

        from ..io import atomic_write

        doc = {"provenance": self.provenance(),
               "parameters": self.identified_params().to_dict()}
        return atomic_write(path, lambda tmp: tmp.write_text(tomli_w.dumps(doc)))

    # --- text ------------------------------------------------------------------
    def summary_lines(self) -> list[str]:
        out = [f"identified from {len(self.data)} measured sweeps "
               f"({sum(d.frequency_hz.size for d in self.data)} points; levels "
               f"{', '.join(levels_text(self.data))}), "
               f"{self.method} solver, {self.wall_time_s:.0f} s"]
        noise = ", ".join(f"{ch} {s * 100:.2g} %" for ch, s in self.lsq.sigma.items())
        out.append(f"noise ({'estimated' if self.noise.estimated else 'given'}): {noise}")
        head = f"{'unknown':8s} {'least squares':>22s}"
        if self.chain is not None:
            head += f" {'median':>11s} {'90 % credible interval':>26s}"
        out.append(head)
        for r in self.table():
            sd = "" if r["lsq_sd"] is None else f" +/- {r['lsq_sd']:.3g}"
            line = f"{r['name']:8s} {r['lsq']:>11.5g}{sd:<11s}"
            if "median" in r:
                line += f" {r['median']:>11.5g} [{r['low_5']:.5g}, {r['high_95']:.5g}]"
            line += f" {r['unit']}"
            if r.get("identified") is False:
                line += (f"  not identified by the data: the posterior is its prior "
                         f"(sd {r['sd_over_prior'] * 100:.0f} % of the prior's)")
            out.append(line)
        d = self.diagnostics()
        if d:
            tau = ", ".join(f"{n} {t:.3g}" for n, t in zip(self.names, d["tau"]))
            ess = ", ".join(f"{n} {e:.0f}" for n, e in zip(self.names, d["ess"]))
            out.append(f"sampler: acceptance {d['acceptance_fraction']:.2f}, "
                       f"autocorrelation time (steps) {tau}; effective samples {ess}")
            out.append(f"converged: {'yes' if d['converged'] else 'no'}"
                       + (f" ({d['note']})" if d.get("note") else ""))
            if self.chain.n_failed:
                out.append(f"{self.chain.n_failed} proposals rejected: the model had no "
                           f"periodic steady state at some measured point")
        if self.lsq.n_failed:
            out.append(f"at the least-squares estimate {self.lsq.n_failed} measured points "
                       f"have no periodic steady state")
        return out

    # --- outputs ---------------------------------------------------------------
    def to_json(self) -> dict:
        out = {"unknowns": list(self.names), "table": self.table(),
               "least_squares": self.lsq.to_json(),
               "correlation": to_jsonable(self.correlation()),
               "diagnostics": to_jsonable(self.diagnostics()),
               "method": self.method, "wall_time_s": self.wall_time_s,
               "noise": {"estimated": self.noise.estimated, "sigma": self.lsq.sigma},
               "use_phase": self.use_phase, "use_jumps": self.use_jumps,
               "sweeps": []}
        for i, s in enumerate(self.predictive.sweeps):
            b = self.predictive.band(i)
            entry = {"level_g": _number(s.level_g),
                     "displacement_m": _number(getattr(s, "displacement_m", None)),
                     "direction": s.direction,
                     "channel": s.channel, "measured": i < self.predictive.n_measured,
                     "frequency_hz": to_jsonable(s.frequency_hz),
                     "model_q05": to_jsonable(b[0]), "model_q50": to_jsonable(b[1]),
                     "model_q95": to_jsonable(b[2])}
            if i < self.predictive.n_measured:
                entry["measured_magnitude"] = to_jsonable(np.abs(s.response))
            out["sweeps"].append(entry)
        if self.chain is not None:
            out["sampler"] = {"walkers": int(self.chain.samples.shape[1]),
                              "steps_kept": int(self.chain.samples.shape[0]),
                              "burn": int(self.chain.burn), "thin": int(self.chain.thin),
                              "rejected": int(self.chain.n_failed)}
        return out

    def to_xarray(self):
        """A Dataset: the posterior samples (with the sampler's), the table, the
        correlation, and per sweep the measured and predicted transmissibility."""
        import xarray as xr

        table = self.table()
        pdim = ("parameter",)
        data = {"lsq": (pdim, [r["lsq"] for r in table],
                        {"long_name": "least-squares estimate"}),
                "lsq_sd": (pdim, [np.nan if r["lsq_sd"] is None else r["lsq_sd"]
                                  for r in table], {"long_name": "its Laplace sd"}),
                "correlation": (("parameter", "parameter_2"), self.correlation(),
                                {"long_name": "posterior correlation"})}
        for key, text in (("median", "posterior median"), ("low_5", "5 % quantile"),
                          ("high_95", "95 % quantile")):
            if table and key in table[0]:
                data[key] = (pdim, [r[key] for r in table], {"long_name": text})
        coords = {"parameter": list(self.names), "parameter_2": list(self.names),
                  "unit": ("parameter", self.units())}
        ds = xr.Dataset(data, coords=coords)
        pts = self._points()
        ds = ds.merge(xr.Dataset(pts[0], coords=pts[1]))
        if self.chain is not None:
            ch = self.chain.to_xarray()
            ds = ds.merge(ch.drop_vars([v for v in ch.coords if v == "parameter"],
                                       errors="ignore"), compat="override")
        ds.attrs.update({"kind": "identification", "method": self.method,
                         "unknowns": ",".join(self.names),
                         "noise_estimated": int(self.noise.estimated),
                         "wall_time_s": self.wall_time_s})
        return ds

    def _points(self):
        f, lv, dm, dr, sw, meas, q = [], [], [], [], [], [], []
        for i, s in enumerate(self.predictive.sweeps):
            n = s.frequency_hz.size
            f.append(s.frequency_hz)
            lv.append(np.full(n, np.nan if s.level_g is None else float(s.level_g)))
            dm.append(np.full(n, np.nan if getattr(s, "displacement_m", None) is None
                              else float(s.displacement_m)))
            dr += [s.direction] * n
            sw.append(np.full(n, i))
            meas.append(np.abs(s.response) if i < self.predictive.n_measured
                        else np.full(n, np.nan))
            q.append(self.predictive.band(i))
        d = ("point",)
        q = np.concatenate(q, axis=1)
        data = {"measured": (d, np.concatenate(meas),
                             {"units": "1", "long_name": "measured |transmissibility|"}),
                "model_q05": (d, q[0], {"units": "1", "long_name": "model 5 % quantile"}),
                "model_q50": (d, q[1], {"units": "1", "long_name": "model median"}),
                "model_q95": (d, q[2], {"units": "1", "long_name": "model 95 % quantile"})}
        coords = {"frequency": (d, np.concatenate(f), {"units": "Hz"}),
                  "level_g": (d, np.concatenate(lv), {"units": "g", "long_name":
                              "base acceleration amplitude (NaN: constant displacement)"}),
                  "displacement_m": (d, np.concatenate(dm), {"units": "m", "long_name":
                                     "base displacement amplitude (NaN: constant "
                                     "acceleration)"}),
                  "direction": (d, np.asarray(dr, str)),
                  "sweep": (d, np.concatenate(sw))}
        return data, coords

    def plot(self, ax=None, path=None):
        """Measured and predicted transmissibility modulus per level, the 90 % band shaded."""
        from ..plotting.identification import plot_identified

        curves = []
        for i, s in enumerate(self.predictive.sweeps):
            curves.append({"frequency_hz": s.frequency_hz, "level": level_text(s),
                           "direction": s.direction,
                           "measured": (np.abs(s.response) if i < self.predictive.n_measured
                                        else None),
                           "band": self.predictive.band(i)})
        return plot_identified(curves, ax=ax, path=path)

    def corner_plot(self, path=None):
        """The posterior's corner plot (the least-squares estimate marked)."""
        from ..plotting.posterior import corner_plot

        if self.chain is None:
            raise InputError("no posterior samples to plot: the identification ran the "
                             "least-squares fit only (sample=False, --lsq-only)")
        return corner_plot(self.chain.flat(), list(self.names), units=self.units(),
                           truths=list(self.lsq.theta), path=path)


def prior_variances(priors, seed: int = 0, n: int = 4000) -> np.ndarray:
    """Each prior's variance (from ``n`` draws: any prior kind)."""
    rng = np.random.default_rng(seed)
    return np.array([float(np.var(pr.sample(rng, n))) for pr in priors])


def level_text(d) -> str:
    """A sweep's input as text: ``"0.5 g"`` or ``"1 mm"``."""
    disp = getattr(d, "displacement_m", None)
    return f"{disp * 1e3:g} mm" if disp is not None else f"{float(d.level_g):g} g"


def levels_text(sweeps) -> list[str]:
    """The distinct inputs of ``sweeps`` as text, accelerations then displacements, each
    ascending."""
    keys = {(getattr(d, "displacement_m", None) is not None,
             float(getattr(d, "displacement_m", None) or d.level_g)): level_text(d)
            for d in sweeps}
    return [keys[k] for k in sorted(keys)]


def _number(v):
    return None if v is None else float(v)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None

