"""The report's verdicts: each from the numbers it is shown with (made-up input, no solver)."""

import html
import re
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from clampband import presets
from clampband.report import paper as P
from clampband.report import sections as S
from clampband.report import verdicts as PA
from clampband.report.context import ReportContext

P0 = presets.get("baseline")


def _ctx() -> ReportContext:
    return ReportContext(params=P0, preset="baseline", out=Path(tempfile.mkdtemp()), quick=True)


@pytest.mark.parametrize("rel, verdict", [(0.0, "agrees"), (0.049, "agrees"), (-0.05, "agrees"),
                                          (0.051, "close"), (-0.15, "close"), (0.151, "differs"),
                                          (None, "differs"), (float("nan"), "differs")])
def test_relative_verdict_bands(rel, verdict):
    assert PA.relative_verdict(rel) == verdict


def test_trend_verdict_partial_cases_are_uncertain():
    assert PA.trend_verdict(True, ["ok", "ok"]) == ("trend agrees", "")
    v, why = PA.trend_verdict(True, ["ok", "partial: 2 failed points", "ok"])
    assert v == "uncertain" and "1 of 3 cases are partial" in why
    v, why = PA.trend_verdict(False, ["ok", "partial: 1 failed point"])
    assert v == "differs" and "1 of 2 cases partial" in why


@pytest.mark.parametrize("load, cap", [(9e3, 8.1e3), (9e3, 9.2e3), (15e3, 19e3)])
def test_load_verdict_text_states_the_summary_difference(load, cap):
    v, why = PA.load_verdict(load, cap)
    rel = (cap - load) / load
    assert f"{abs(rel):.1%}" in why
    assert ("below" in why) is (cap < load) and ("above" in why) is (cap >= load)
    assert v == ("differs" if cap < load else PA.relative_verdict(rel))


def test_ratio_text_digits_tell_the_amplitudes_apart():
    same = PA.ratio_text({"ratio": 1.0002, "k": 1, "k_rest": 1, "largest_m": 1.0002e-3,
                          "from_rest_m": 1e-3})
    assert "is the largest stable one" in same and "1 mm" in same
    big = PA.ratio_text({"ratio": 1.234, "k": 3, "k_rest": 1, "largest_m": 1.234e-3,
                         "from_rest_m": 1e-3})
    assert "1.234 mm against 1 mm from rest" in big


def _end(f, kind="fold", k=1, direction="up"):
    return {"frequency_hz": f, "kind": kind, "period_multiple": k, "direction": direction}


def test_jump_verdicts_nearest_pairs_first():
    """An end near 463 goes to 463 even when listed first, and 412 takes the far one."""
    v412, v463 = PA.jump_verdicts([412.0, 463.0], [_end(461.17), _end(480.0)])
    assert v463["end"]["frequency_hz"] == 461.17 and v463["verdict"] == "agrees"
    assert v412["end"]["frequency_hz"] == 480.0 and v412["verdict"] == "differs"
    # one end only: the target it agrees with keeps it
    v412, v463 = PA.jump_verdicts([412.0, 463.0], [_end(461.17)])
    assert v412["end"] is None and v463["verdict"] == "agrees"
    assert "nearer another of the paper's jumps" in v412["text"]


def test_paper_number_of_a_calibration_target():
    assert P.of_target("jump_412", 412.0).name == "jump_low"
    assert P.of_target("jump_463", 463.0).name == "jump_high"
    assert P.of_target("primary_resonance", 130.0).name == "primary_resonance"
    assert P.of_target("unknown", 1234.5) is None


# --- sections on synthetic studies ---------------------------------------------------------

def _wedge_ds(status):
    a = np.array([10.0, 12.5, 15.0, 17.5, 20.0])
    f = np.array([134.0, 131.0, 129.0, 128.0, 127.5])
    amp = np.array([1.0, 1.3, 1.5, 1.6, 1.65]) * 1e-3
    return xr.Dataset({"resonance_hz": ("alpha", f), "resonance_amplitude_m": ("alpha", amp),
                       "tension_max_N": ("alpha", np.full(5, 1e4)),
                       "gap_max_m": ("alpha", np.full(5, 1e-4)),
                       "status": ("alpha", np.array(status, dtype=object))},
                      coords={"alpha": a}, attrs={"method": "exact"})


def _rows(section_html: str) -> list[list[str]]:
    return [[html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<td>(.*?)</td>", r)]
            for r in re.findall(r"<tr>(.*?)</tr>", section_html) if "<td>" in r]


@pytest.mark.parametrize("partial", [False, True])
def test_wedge_section_trends_over_partial_cases_are_uncertain(monkeypatch, partial):
    status = ["ok", "partial: 3 failed points", "ok", "ok", "ok"] if partial else ["ok"] * 5
    monkeypatch.setattr(S.api, "wedge_study",
                        lambda *a, **k: SimpleNamespace(dataset=_wedge_ds(status)))
    ctx = _ctx()
    sec = S.wedge_study(ctx)
    trends = [f for f in ctx.findings if f.item.startswith("Fig. 15")]
    assert len(trends) == 3
    want = "uncertain" if partial else "trend agrees"
    assert all(f.verdict == want for f in trends), [f.verdict for f in trends]
    assert all(("1 of 5 cases are partial" in f.reason) is partial for f in trends)
    assert [r[-1] for r in _rows(sec.body)] == status


def _preload_ds(amp):
    S_ = np.array([10e3, 20e3, 30e3, 40e3])
    f = np.array([60.0, 120.0])
    amp = np.asarray(amp, float)
    k = np.where(np.isfinite(amp), 1.0, np.nan)
    return xr.Dataset({"amplitude_m": (("S", "frequency"), amp),
                       "period_multiple": (("S", "frequency"), k),
                       "tension_max_N": (("S", "frequency"), np.full(amp.shape, 1e4)),
                       "gap_max_m": (("S", "frequency"), np.full(amp.shape, 1e-4)),
                       "status": ("S", np.array(["ok"] * 4, dtype=object))},
                      coords={"S": S_, "frequency": f})


def test_preload_section_without_any_spread_says_so(monkeypatch):
    nan = float("nan")
    amp = [[1e-3, nan], [nan, nan], [nan, nan], [nan, 2e-3]]  # one steady state per frequency
    monkeypatch.setattr(S.api, "preload_study",
                        lambda *a, **k: SimpleNamespace(dataset=_preload_ds(amp)))
    ctx = _ctx()
    sec = S.preload_study(ctx)
    (f,) = [f for f in ctx.findings if f.item.startswith("Fig. 16")]
    assert f.verdict == "differs" and "fewer than two steady states" in f.ours
    rows = _rows(sec.body)
    assert rows[0] == ["60", "1", "-", "-", "-", "-"] and rows[1][-1] == "-"
    assert "nan" not in sec.body.lower() and "fewer than two" in sec.verdict


def test_preload_section_spread_over_the_steady_states(monkeypatch):
    nan = float("nan")
    amp = [[1e-3, 2e-3], [1.1e-3, nan], [1.2e-3, 2e-3], [1.0e-3, 2e-3]]
    monkeypatch.setattr(S.api, "preload_study",
                        lambda *a, **k: SimpleNamespace(dataset=_preload_ds(amp)))
    ctx = _ctx()
    sec = S.preload_study(ctx)
    (f,) = [f for f in ctx.findings if f.item.startswith("Fig. 16")]
    spread = (1.2 - 1.0) / np.mean([1.0, 1.1, 1.2, 1.0])
    assert f.verdict == "trend agrees" and f"{spread:.1%} (at 60 Hz)" in f.ours
    assert _rows(sec.body)[1] == ["120", "2", "-", "2", "2", "0.0%"]


def test_every_judged_finding_verdict_is_that_of_its_difference(monkeypatch):
    """A finding that carries a tolerance shows the verdict of its own relative difference."""
    ctx = _ctx()
    ctx.find("a", 100.0, 104.0, "Hz")
    ctx.find("b", 100.0, 110.0, "Hz")
    ctx.find("c", 100.0, 101.0, "Hz", verdict="differs")  # a verdict from elsewhere
    ctx.find("d", 100.0, 103.0, "Hz", tol=0.02)
    judged = [f for f in ctx.findings if f.tol is not None]
    assert [f.item for f in judged] == ["a", "b", "d"]
    for f in judged:
        assert f.verdict == PA.relative_verdict(f.rel_diff, f.tol)
