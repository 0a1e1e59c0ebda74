"""The report's capacity section: each row's words follow from the numbers beside them."""

import ast
import html
import json
import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from clampband import JointParameters
from clampband.analysis.joint_margins import JointLimits
from clampband.analysis.response import JumpSimulation
from clampband.cli import main
from clampband.coefficients import derive, static_line_load
from clampband.report import capacity as C
from clampband.report import sections as S
from clampband.report.context import ReportContext
from clampband.report.templating import render

P0 = JointParameters()
LIM = JointLimits.of(P0)


# --- synthetic results ------------------------------------------------------------------

@dataclass
class _Sweep:
    direction: str


class _FakeFRF:
    """What :func:`clampband.report.capacity.sweep_points` reads of a FrequencyResponse."""

    def __init__(self, freqs, loads: dict, openings: dict):
        self.frequency_hz = np.asarray(freqs, float)
        self._m = {d: LIM.assess(loads[d], openings[d]) for d in loads}

    def sweeps(self):
        return [_Sweep(d) for d in self._m]

    def margins(self, direction):
        return self._m[direction]


@dataclass
class _Summary:
    frequency_hz: float


class _FakeSteady:
    """What :func:`clampband.report.capacity.steady_points` reads of a SteadyResponse."""

    def __init__(self, f, load, opening):
        self.summary = _Summary(f)
        self._m = LIM.assess(load, opening)

    def margins(self):
        return self._m


def _beyond_frf():
    """Sweeps up and down, 20-200 Hz: above slip-out at 100-140 Hz (up to 1.8 MN/m) and
    one point without a steady state; the opening above its limit at 120 Hz."""
    f = np.arange(20.0, 200.0 + 1e-9, 10.0)
    load = np.where((f >= 100) & (f <= 140), 1.8e6 - 1e3 * np.abs(f - 120), 5e4)
    z = np.where(f == 120, 2.0 * LIM.opening_limit_m, 0.5e-3)
    down = load.copy()
    down[0] = np.nan
    return _FakeFRF(f, {"up": load, "down": down}, {"up": z, "down": z})


def _within_steady():
    """Four steady states, all below slip-out and within the opening limit."""
    return [_FakeSteady(f, p, 0.2e-3) for f, p in ((60.0, 2e4), (120.0, 9e4), (300.0, 1.2e5),
                                                    (500.0, 3e4))]


def _ctx() -> ReportContext:
    return ReportContext(params=P0, preset="baseline", out=Path(tempfile.mkdtemp()), quick=True)


def _cells(table_html: str) -> list[list[str]]:
    rows = re.findall(r"<tr>(.*?)</tr>", table_html)
    return [[html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<td>(.*?)</td>", r)]
            for r in rows if "<td>" in r]


def _check_row(cells: list[str]) -> bool:
    """Each cell's words against the numbers beside them; returns the row's 'beyond'."""
    col = dict(zip(C.HEADER, cells))
    n = int(col["points"])
    load = float(col["largest line load (kN/m)"])
    levels = [float(v) for v in col["slip-out level (kN/m)"].split("-")]
    margin = float(col["smallest margin to slip-out (kN/m)"])
    verdict = col["verdict"]
    beyond = col["beyond capacity (points: where)"]
    small = col["beyond small displacements (points: where)"]
    is_beyond = margin < 0
    assert (C.BEYOND in verdict) is is_beyond and (C.WITHIN in verdict) is not is_beyond
    assert (beyond != "none") is is_beyond
    if len(levels) == 1:  # one level: the margin is it less the largest load
        assert margin == pytest.approx(levels[0] - load, abs=2e-3 * max(load, levels[0]))
        assert (load > levels[0]) is is_beyond
    if is_beyond:
        k = int(beyond.split(" of ")[0])
        assert beyond.startswith(f"{k} of {n}: ") and f"at {k} of {n} points" in verdict
    else:
        assert f"smallest margin to slip-out {margin:.4g} kN/m" in verdict
    zmax, zlim = col["largest opening / limit (mm)"].split(" / ")
    if "-" not in zlim and zmax != "-":
        assert (float(zmax) > float(zlim)) is (small != "none")
    assert (C.SMALL in verdict) is (small != "none")
    if small != "none":
        assert f"{C.SMALL} at {int(small.split(' of ')[0])} of {n} points" in verdict
    return is_beyond


# --- the section from synthetic results --------------------------------------------------

def test_section_rows_say_what_their_numbers_say():
    ctx = _ctx()
    frf = _beyond_frf()
    notes = {
        "fig13": S._capacity_note(ctx, C.CapacityRow.of("Fig. 13", "fig13", "sweeps",
                                                        C.sweep_points(frf))),
        "fig12": S._capacity_note(ctx, C.CapacityRow.of(
            "Fig. 12", "fig12", "steady states", [C.steady_points(_within_steady())]))}
    notes = {k: html.unescape(v) for k, v in notes.items()}
    sec = S.joint_capacity(ctx)
    page = render("section.html.j2", s=sec)
    rows = _cells(page.split("id='capacity-table'")[1].split("</table>")[0])
    assert [r[0].split(":")[0] for r in rows] == ["Fig. 12", "Fig. 13"]  # the figures' order
    assert [_check_row(r) for r in rows] == [False, True]
    within, beyond = rows
    # the numbers are the results': the largest load, the counts, where
    assert float(beyond[2]) == pytest.approx(1.8e3, rel=1e-3)
    assert beyond[5] == "10 of 37: up, down: 100-140 Hz"  # 37 points with a steady state
    assert beyond[7] == "2 of 37: up, down: 120 Hz"
    assert float(within[2]) == pytest.approx(120.0) and within[5] == "none"
    assert float(within[4]) == pytest.approx((LIM.slip_out_N_per_m - 1.2e5) / 1e3, rel=1e-3)
    # the sentence names the figure beyond capacity and the one within it
    head, _, rest = sec.verdict.partition("Within it:")
    assert "Fig. 13 (10 of 37 points" in head and "Fig. 12" not in head
    assert "Fig. 12 (smallest margin" in rest
    assert "Not assessed (no result in this run): Fig. 14, Fig. 15, Fig. 16." in sec.verdict
    # the levels table: the three levels and the opening limit of these parameters
    levels = _cells(page.split("</table>")[0])
    got = {r[0]: r[1] for r in levels}
    assert got["slip-out"] == f"{LIM.slip_out_N_per_m / 1e3:.4g} kN/m"
    assert got["gap onset"] == f"{LIM.gap_onset_N_per_m / 1e3:.4g} kN/m"
    assert got["slip onset"] == f"{LIM.slip_onset_N_per_m / 1e3:.4g} kN/m"
    assert got["opening limit"] == f"{LIM.opening_limit_m * 1e3:.4g} mm"
    # each figure's own line, and its finding in the summary table
    assert C.BEYOND in notes["fig13"] and "100-140 Hz" in notes["fig13"]
    assert C.WITHIN in notes["fig12"] and C.BEYOND not in notes["fig12"]
    assert "href='#capacity'" in notes["fig13"]
    found = {f.item.split(":")[0]: f for f in ctx.findings}
    assert {k: f.verdict for k, f in found.items()} == {
        "(beyond the paper) Fig. 12": "within capacity",
        "(beyond the paper) Fig. 13": "beyond capacity"}
    for f, row in zip(found.values(), rows):  # the finding's numbers are the row's
        assert f"up to {row[2]} kN/m, margin to slip-out {row[4]} kN/m" in f.ours
    saved = json.loads((ctx.out / "data" / "capacity.json").read_text())
    assert saved["limits"]["slip_out_N_per_m"] == LIM.slip_out_N_per_m
    assert [r["n_beyond"] for r in saved["figures"]] == [0, 10]


def test_nothing_beyond_says_so():
    r = C.CapacityRow.of("Fig. 12", "fig12", "x", [C.steady_points(_within_steady())])
    text = C.capacity_sentence([r])
    assert text.startswith("No figure of this run lies beyond the joint's capacity.")
    assert "Not assessed" not in text and not r.beyond and r.n_points == 4


def test_studies_have_each_case_its_own_levels():
    """Fig. 15/16: the line load is the studies' total force over 2 pi R0, the slip-out
    level that of the case; the margin is the studies' slip margin over 2 pi R0."""
    alphas = np.array([10.0, 15.0, 20.0])
    T = np.array([2e5, 5e5, 6e5])  # N: within, within, beyond (20 deg slips out lowest)
    cap = np.array([derive(P0.replace(alpha=a)).slip_capacity_N for a in alphas])
    ds = xr.Dataset({"tension_max_N": ("alpha", T), "gap_max_m": ("alpha", [1e-3] * 3),
                     "slip_margin_N": ("alpha", cap - T)}, coords={"alpha": alphas})
    pts = C.wedge_points(ds, P0)
    circ = 2.0 * math.pi * P0.R0
    assert pts.margin * circ == pytest.approx(ds["slip_margin_N"].values, rel=1e-9)
    assert pts.beyond_capacity.tolist() == (ds["slip_margin_N"].values < 0).tolist()
    row = C.CapacityRow.of("Fig. 15", "fig15", "wedge", [pts])
    assert row.where_beyond == "alpha: 20 deg" and row.n_beyond == 1
    assert _check_row(list(C.row_cells(row)))
    S_ = np.array([10e3, 40e3])
    f = np.array([60.0, 120.0])
    Tp = np.array([[1e4, 1e6], [1e4, 1e6]])
    dp = xr.Dataset({"tension_max_N": (("S", "frequency"), Tp),
                     "gap_max_m": (("S", "frequency"), [[1e-4, 5e-3], [1e-4, 1e-4]])},
                    coords={"S": S_, "frequency": f})
    row = C.CapacityRow.of("Fig. 16", "fig16", "preload", C.preload_points(dp, P0))
    assert row.where_beyond == "S = 10, 40 kN: 120 Hz" and row.where_small == "S = 10 kN: 120 Hz"
    assert row.slip_out_min < row.slip_out_max  # the preload moves the level
    assert _check_row(list(C.row_cells(row)))


def test_jump_segments_with_the_phase_continuous_base():
    """Fig. 14: per segment, the shell's largest line load with the base's phase carried
    over the frequency steps."""
    sched = [(100.0, 0.05), (150.0, 0.05), (100.0, 0.05)]
    Z, A = 1e-3, np.array([3e-3, 5e-3, 2e-3])  # the payload in phase with the base
    t, z, phase, t0 = [], [], 0.0, 0.0
    for (f, d), a in zip(sched, A):
        ts = t0 + np.arange(int(round(d * f * 64))) / (64 * f)
        t.append(ts)
        z.append(a * np.sin(phase + 2 * math.pi * f * (ts - t0)))
        phase += 2 * math.pi * f * d
        t0 += d
    t, z = np.concatenate(t), np.concatenate(z)
    x = np.column_stack([z, np.zeros_like(z), np.zeros_like(z), np.zeros_like(z)])
    sim = JumpSimulation(P0, sched, t, x, np.zeros_like(t), np.zeros(0), np.zeros(0))
    loads, openings = sim.segment_loads()
    want = [static_line_load(P0, derive(P0).k_s * 0.5 * (a - Z)) for a in A]
    assert loads == pytest.approx(want, rel=1e-6)
    assert openings == pytest.approx([0.0, 0.0, 0.0])
    pts = C.jump_points(sim)
    assert pts.names == ("100 Hz (first)", "150 Hz", "100 Hz (back)")


def test_no_paper_number_written_in_the_capacity_module():
    tree = ast.parse(Path(C.__file__).read_text())
    from test_report_paper import DISTINCT

    found = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
             and isinstance(n.value, int | float) and not isinstance(n.value, bool)
             and float(n.value) in DISTINCT]
    assert not found


# --- the real quick report ----------------------------------------------------------------

def test_quick_report_has_the_capacity_section(tmp_path, monkeypatch):
    """``reproduce --quick`` with the dynamic figures' sections (about a minute): the section,
    a row per figure consistent with its words, each figure's own line, and the numbers
    those of the figures' data."""
    monkeypatch.setattr(S, "SECTIONS", [S.time_responses, S.frequency_response,
                                        S.jump_in_time, S.wedge_study, S.preload_study,
                                        S.joint_capacity])
    out = tmp_path / "r"
    assert main(["reproduce", "--quick", "--out", str(out), "--quiet"]) == 0
    text = (out / "index.html").read_text()
    sec = text.split(f"<h2 id='{C.KEY}'>")[1].split("<h2")[0]
    rows = _cells(sec.split("id='capacity-table'")[1].split("</table>")[0])
    assert [r[0].split(":")[0] for r in rows] == [f for _k, f in S.CAPACITY_FIGURES]
    beyond = {r[0].split(":")[0]: _check_row(r) for r in rows}
    for key, fig in S.CAPACITY_FIGURES:
        part = text.split(f"<h2 id='{key}'>")[1].split("<h2")[0]
        note = html.unescape(re.search(r"<p class='capacity-note'>(.*?)</p>", part).group(1))
        assert (C.BEYOND in note) is beyond[fig], key
    # the Fig. 13 row is the sweep's data: its largest line load and its count beyond
    frf = xr.open_dataset(out / "data" / "frf.nc")
    fig13 = rows[1]
    assert float(fig13[2]) == pytest.approx(float(frf["line_load_max"].max()) / 1e3, rel=1e-3)
    n_beyond = int(frf["beyond_capacity"].sum())
    assert fig13[5].startswith(f"{n_beyond} of ") if n_beyond else fig13[5] == "none"
    # Fig. 12: the largest of the four steady states' line loads
    loads = [xr.open_dataset(p).attrs["line_load_max_N_per_m"]
             for p in sorted((out / "data").glob("response_*Hz.nc"))]
    assert float(rows[0][2]) == pytest.approx(max(loads) / 1e3, rel=1e-3)
    verdict = html.unescape(re.search(r"<p class='verdict'>Verdict: (.*?)</p>", sec).group(1))
    for fig, b in beyond.items():
        head = verdict.split("Within it:")[0]
        assert (f"{fig} (" in head) is b, fig
