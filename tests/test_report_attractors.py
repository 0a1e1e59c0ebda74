"""The report's "Coexisting responses": verdicts from computed folds/attractors, the section."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from clampband.analysis.continuation import Branch, SpecialPoint
from clampband.report import sections as S
from clampband.report import verdicts as PA
from clampband.studies.calibration import PENALTY, Target, stable_ends


def _branch(f, stable, k=1, special=()):
    f = np.asarray(f, float)
    n = len(f)
    return Branch(parameter="frequency_hz", period_multiple=k, lam=f, value=f,
                  y=np.zeros((n, 4)), amplitude=np.linspace(1e-3, 2e-3, n),
                  stable=np.asarray(stable, bool), floquet_max_abs=np.zeros(n),
                  multipliers=[None] * n,
                  special=[SpecialPoint(kind, 0.0, v, i, np.zeros(4)) for kind, v, i in special],
                  extra={"states": np.zeros((n, 4))})


def _isola(fold_hz):
    """A k = 3 branch: stable up to a fold at ``fold_hz`` (located one point early), then
    unstable back down."""
    f = [fold_hz - 3, fold_hz - 2, fold_hz - 1, fold_hz - 0.1, fold_hz - 0.05, fold_hz - 1.5]
    return _branch(f, [1, 1, 1, 1, 0, 0], 3, [("fold", fold_hz, 2)])


def test_stable_ends_direction_and_kinds():
    ends = stable_ends([_isola(461.17),
                        _branch([380, 384, 386, 390], [0, 0, 1, 1], 1,
                                [("period_doubling", 384.7, 1)]),
                        _branch([100, 101, 102], [0, 0, 0], 1, [("fold", 101.5, 1)])])
    assert [(round(e["frequency_hz"], 2), e["kind"], e["direction"], e["period_multiple"])
            for e in ends] == [(384.7, "period_doubling", "down", 1), (461.17, "fold", "up", 3)]
    # the same fold met on two branches (continued from two attractors) is one end
    assert len(stable_ends([_isola(461.17), _isola(461.17)])) == 1


@pytest.mark.parametrize("fold, verdict", [(461.17, "agrees"), (430.0, "close"),
                                           (300.0, "differs")])
def test_jump_verdict_follows_the_computed_fold(fold, verdict):
    ends = stable_ends([_isola(fold)])
    v = PA.jump_verdicts([463.0], ends)[0]
    assert v["verdict"] == verdict
    assert f"{fold:.2f} Hz" in v["text"] and "1/3 subharmonic" in v["text"]
    assert math.isclose(v["rel"], (fold - 463.0) / 463.0)


def test_jump_verdicts_use_each_end_once_and_say_when_none():
    ends = stable_ends([_isola(461.17)])
    v412, v463 = PA.jump_verdicts([412.0, 463.0], ends)
    assert v463["end"] is not None and v412["end"] is None and v412["verdict"] == "differs"
    none = PA.jump_verdicts([412.0], [])[0]
    assert none["verdict"] == "differs" and "no branch" in none["text"]


def test_hysteresis_verdict():
    ok, text = PA.hysteresis_verdict([(461.07, 3, 0.755e-3), (461.27, 1, 0.086e-3),
                                      (461.07, 1, 0.086e-3)])
    assert ok and "stays on that lower branch" in text and "461.07 -> 461.27" in text
    back, _ = PA.hysteresis_verdict([(461.07, 3, 0.755e-3), (461.27, 1, 0.086e-3),
                                     (461.07, 3, 0.755e-3)])
    same, why = PA.hysteresis_verdict([(100, 1, 1e-3), (100.2, 1, 1.01e-3), (100, 1, 1e-3)])
    failed, _ = PA.hysteresis_verdict([(100, 1, 1e-3), (100.2, 0, float("nan")),
                                       (100, 1, 1e-3)])
    assert not back and not same and "no jump" in why and not failed


def test_subharmonic_verdict():
    a = [SimpleNamespace(period_multiple=1, amplitude=4e-3, basin_fraction=1.0)]
    v, t = PA.subharmonic_verdict(a, 120.0, 2, [210.0, 220.0, 380.0])
    assert v == "differs" and "nearest grid frequency" in t and "210 Hz" in t
    a.append(SimpleNamespace(period_multiple=2, amplitude=1e-3, basin_fraction=0.2))
    assert PA.subharmonic_verdict(a, 120.0, 2, [])[0] == "agrees"


def _diagram(largest, rest):
    sets = []
    for big, r in zip(largest, rest):
        atts = [SimpleNamespace(amplitude=big, period_multiple=3),
                SimpleNamespace(amplitude=r, period_multiple=1)] if big != r else \
            [SimpleNamespace(amplitude=r, period_multiple=1)]
        sets.append(SimpleNamespace(attractors=atts, from_rest=len(atts) - 1))
    return SimpleNamespace(frequencies_hz=np.array([400.0, 420.0, 440.0]), sets=sets,
                           largest_amplitude=lambda: np.array(largest),
                           from_rest_amplitude=lambda: np.array(rest))


def test_largest_ratios_sorted():
    rows = PA.largest_ratios(_diagram([3e-3, 1e-4, 1e-3], [1e-4, 1e-4, 1e-4]), 2)
    assert [r["frequency_hz"] for r in rows] == [400.0, 440.0]
    assert rows[0]["ratio"] == pytest.approx(30.0) and rows[0]["k"] == 3


def test_calibration_jump_target_may_use_branch_folds():
    t = Target("jump_463", "jump", 463.0)
    feats = {"jumps_up_hz": [383.75], "jumps_down_hz": []}
    assert t.residual(feats) == PENALTY
    assert t.model_value({**feats, "branch_folds_hz": [461.17]}) == 461.17
    assert abs(t.residual({**feats, "branch_folds_hz": [461.17]})) <= 1.0


def test_section_renders_with_figures_and_rows(tmp_path, monkeypatch):
    """The section on made-up diagrams (no solver): figures, tables, every finding."""
    from clampband import presets
    from clampband.attractors.diagram import AttractorDiagram
    from clampband.report.context import ReportContext

    def fake_search(f, k2=False):
        amp = [3e-3, 1e-4] if 380 <= f <= 460 else [1e-4]
        ks = [3, 1] if len(amp) == 2 else [2 if k2 else 1]
        atts = [SimpleNamespace(frequency_hz=f, period_multiple=k, amplitude=a,
                                basin_fraction=1.0 / len(amp), basin_ci=(0, 1), mean=0.0,
                                floquet_max_abs=0.5) for k, a in zip(ks, amp)]
        return SimpleNamespace(attractors=atts, from_rest=len(atts) - 1, samples=8,
                               not_settled=0)

    def fake_diagram(model, grid, cs):
        sets = [fake_search(float(f), k2=200 < f < 380) for f in grid]
        return AttractorDiagram(frequencies_hz=np.asarray(grid, float), sets=sets,
                                branches=[_isola(461.17)], samples=8, kmax=6)

    fig = SimpleNamespace(savefig=lambda *a, **k: None)
    monkeypatch.setattr(S, "_coexist_diagram", fake_diagram)
    monkeypatch.setattr(S, "_step_across", lambda model, d, e, kmax: [
        (461.07, 3, 7.5e-4), (461.27, 1, 8.6e-5), (461.07, 1, 8.6e-5)])
    monkeypatch.setattr(AttractorDiagram, "to_xarray", lambda self: None)
    monkeypatch.setattr(AttractorDiagram, "plot", lambda self, sweep=None: fig)
    import clampband.analysis.frf as frf
    import clampband.attractors.basins as basins
    import clampband.attractors.search as search

    monkeypatch.setattr(frf, "frequency_sweep", lambda *a, **k: None)
    monkeypatch.setattr(search, "find_attractors", lambda m, f, *a, **k: fake_search(f))
    monkeypatch.setattr(basins, "basin_map", lambda *a, **k: SimpleNamespace(
        plot=lambda: fig))
    saved = []
    ctx = ReportContext(params=presets.get("baseline"), preset="baseline", out=tmp_path,
                        quick=True)
    monkeypatch.setattr(ctx, "save_fig", lambda f, name: saved.append(name) or
                        f"figures/{name}.png")
    monkeypatch.setattr(ctx, "save_data", lambda ds, name: f"data/{name}.nc")
    sec = S.coexisting(ctx)
    assert S.coexisting in S.SECTIONS
    assert S.SECTIONS.index(S.coexisting) < S.SECTIONS.index(S.jump_in_time)
    assert {"attractors_baseline", "attractors_paper-calibrated", "attractors_largest_vs_rest",
            "basins_412Hz", "basins_440Hz"} <= set(saved)
    rows = {f.item: f for f in ctx.findings}
    j = rows["Fig. 13: jump near 463 Hz, every branch (paper-calibrated)"]
    assert j.verdict == "agrees" and "461.17 Hz" in j.reason
    assert rows["Fig. 13: jump near 412 Hz, every branch (paper-calibrated)"].verdict == \
        "differs"
    h = rows["Fig. 14: 462.8 -> 462.9 -> 462.8 Hz hysteresis, every branch (paper-calibrated)"]
    assert h.verdict == "agrees" and "stays on that lower branch" in h.reason
    sub = rows["Fig. 12b: 1/2 subharmonic at 120 Hz, every attractor (baseline)"]
    assert sub.verdict == "differs" and "202 Hz" not in sub.reason
    worst = rows["(beyond the paper) largest stable response / from-rest response (baseline)"]
    assert worst.ours.startswith("30 x")
    assert "Ends of stable parts" in sec.body and "461.17" in sec.body
    # the calibration and Fig. 14 sections now read the measured verdicts
    assert ctx.cache["coexisting"]["paper-calibrated"]["jumps"][1]["verdict"] == "agrees"
