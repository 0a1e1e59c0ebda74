"""The report's section "Identified from the test": run when ``reproduce`` is given
measured sweeps (``--data``), it identifies the joint's parameters from them
(:func:`clampband.identification.identify`) and shows the posterior and the FRFs."""

from __future__ import annotations

from ..identification import identify
from ..identification.result import levels_text
from ..io import dumps
from .context import ReportContext, Section
from .templating import paragraph, table

KEY = "identified"
TITLE = "Identified from the test"

#: the sampler's walkers and steps in the report (quick and full runs)
SAMPLER = {True: (8, 60), False: (16, 400)}


def verdict(diag: dict, n_failed_lsq: int, rows=()) -> str:
    """The section's verdict from the numbers shown beside it: the sampler's diagnostics,
    the unknowns the data do not identify, the points the model could not answer."""
    if not diag:
        return "least-squares estimate only (no posterior sampled)"
    words = ("posterior converged" if diag["converged"] else
             "posterior NOT converged: " + diag.get("note", "run longer"))
    lost = [r["name"] for r in rows if r.get("identified") is False]
    if lost:
        words += f"; not identified by the data (posterior = prior): {', '.join(lost)}"
    if n_failed_lsq:
        words += f"; {n_failed_lsq} measured points without a periodic model response"
    return words


def identified_text(row: dict) -> str:
    """Whether the data identify an unknown, from its posterior sd against its prior's
    (the ratio shown): "yes", or "no: the posterior is its prior"."""
    if "sd_over_prior" not in row:
        return "-"
    ratio = f"posterior sd {row['sd_over_prior'] * 100:.0f} % of the prior's"
    return f"yes ({ratio})" if row["identified"] else f"no: the posterior is its prior ({ratio})"


def identified_from_test(ctx: ReportContext) -> Section:
    """The parameters identified from ``ctx.test_data``, with credible intervals."""
    walkers, steps = SAMPLER[bool(ctx.quick)]
    opts = dict(ctx.identify_options)
    walkers, steps = opts.pop("walkers", walkers), opts.pop("steps", steps)
    unknowns = opts.pop("unknowns", ("S", "xi"))
    res = identify(list(ctx.test_data), unknowns, ctx.params, walkers=walkers, steps=steps,
                   **opts)
    rows = []
    for r in res.table():
        sd = "" if r["lsq_sd"] is None else f" +/- {r['lsq_sd']:.3g}"
        rows.append((r["name"], r["unit"], f"{getattr(ctx.params, r['name']):.5g}",
                     f"{r['lsq']:.5g}{sd}", f"{r.get('median', float('nan')):.5g}",
                     f"[{r.get('low_5', float('nan')):.5g}, {r.get('high_95', float('nan')):.5g}]",
                     r["prior"], identified_text(r)))
    diag = res.diagnostics()
    figs = [(ctx.save_fig(res.plot(), "identified_frf"),
             "measured |transmissibility| (markers) and the identified model's median with "
             "its 90 % predictive band")]
    if res.chain is not None:
        figs.append((ctx.save_fig(res.corner_plot(), "identified_corner"),
                     "the posterior (corner plot; the least-squares estimate marked)"))
    (ctx.data / "identified.json").write_text(dumps(res.to_json()))
    data = ["data/identified.json", ctx.save_data(res.to_xarray(), "identified")]
    levels = levels_text(res.data)
    body = (paragraph(
        f"{len(res.data)} measured sweeps ({sum(d.frequency_hz.size for d in res.data)} "
        f"points; levels {', '.join(levels)}) fitted at once: "
        f"least squares first, then the posterior with {walkers} walkers x {steps} steps "
        f"(emcee), the likelihood on log-amplitude, phase and jump frequencies, the noise "
        f"{'estimated' if res.noise.estimated else 'given'} "
        f"({', '.join(f'{ch} {s * 100:.2g} %' for ch, s in res.lsq.sigma.items())}).")
        + table(rows, ["unknown", "unit", "start", "least squares", "posterior median",
                       "90 % credible interval", "prior", "identified by the data"],
                 id="identified-table"))
    if diag:
        body += paragraph(
            "sampler: acceptance " + f"{diag['acceptance_fraction']:.2f}; autocorrelation "
            "time " + ", ".join(f"{n} {t:.3g}" for n, t in zip(res.names, diag["tau"]))
            + " steps; effective samples "
            + ", ".join(f"{n} {e:.0f}" for n, e in zip(res.names, diag["ess"]))
            + "; split R-hat " + ", ".join(f"{n} {h:.3f}" for n, h in zip(res.names,
                                                                            diag["rhat"])))
    return Section(KEY, TITLE,
                   claim="(not in the paper) the paper fits its model to its test by eye; "
                         "here the unknowns are identified from the measured sweeps with "
                         "their uncertainty.",
                   body=body, figures=figs, data=data,
                   verdict=verdict(diag, res.lsq.n_failed, res.table()))


__all__ = ["KEY", "SAMPLER", "TITLE", "identified_from_test", "identified_text", "verdict"]
