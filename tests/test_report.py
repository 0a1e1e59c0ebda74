"""The reproduction report: its sections, what it says without CalculiX, as a browser shows it."""

import json
import os
import re
import shutil
import subprocess
import sys

import conftest
import numpy as np
import pytest

from clampband import JointParameters
from clampband.cli import main
from clampband.report import sections as S
from clampband.report.compare import change_text, converged_note, match_distinct
from clampband.report.reproduce import reproduce

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]
CCX_NOT_RUN = "not run: CalculiX not installed (apt-get install calculix-ccx)"


@pytest.fixture
def no_ccx_path(tmp_path, monkeypatch):
    """A PATH on which ``ccx`` is not found (whatever this machine has installed)."""
    bare = tmp_path / "bin"
    bare.mkdir()
    keep = [d for d in os.environ.get("PATH", "").split(os.pathsep)
            if d and not os.path.exists(os.path.join(d, "ccx"))]
    monkeypatch.setenv("PATH", os.pathsep.join([str(bare), *keep]))
    assert shutil.which("ccx") is None


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The quick report, as the README's main job writes it (with or without CalculiX)."""
    out = tmp_path_factory.mktemp("rep") / "report"
    code = main(["reproduce", "--quick", "--out", str(out), "--quiet", "--json"])
    assert code == 0
    return out


def _top(text: str) -> str:
    """The part of the report above the summary table."""
    return text.split("<h2 id='summary'>")[0]


def _summary_rows(text: str) -> list[tuple[str, ...]]:
    table = text.split("id='summary-table'")[1].split("</table>")[0]
    rows = re.findall(r"<tr>(.*?)</tr>", table)
    return [tuple(re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td[^>]*>(.*?)</td>", r))
            for r in rows if "<td" in r]


def test_report_written_with_every_section(report):
    text = (report / "index.html").read_text()
    assert "id='summary-table'" in text
    for key in ("table1", "selflock", "static", "fig12", "fig13", "stability", "branches",
                "fig14", "fig15", "fig16", "calibration", "fe", "convergence", "bending"):
        assert f"id='{key}'" in text, key
    assert "This section failed" not in text
    assert (report / "parameters.toml").exists()
    assert list((report / "data").glob("*.nc"))
    rows = _summary_rows(text)
    assert len(rows) >= 15 and all(r[4] for r in rows)  # every row carries a verdict
    # section times say what they are
    assert "Section wall time:" in text
    assert not re.search(r"<p style='color:#777;font-size:.8em'>[\d.]+ s</p>", text)


def test_report_does_not_contradict_itself(report):
    text = (report / "index.html").read_text()
    rows = {r[0]: r for r in _summary_rows(text)}
    # a paper test load above our slip capacity is not "agrees" beside the warning
    static = rows["static test: max load at S = 0.4 kN vs slip capacity T_max"]
    if "exceeds the slip capacity" in text.split("id='static'")[1].split("<h2")[0]:
        assert static[4] == "differs" and "below the paper" in static[5]
        assert static[3].lstrip("-+") in static[5]  # the reason states the difference shown
    # each paper jump is matched to a distinct model jump, or to none
    j412, j463 = rows["Fig. 13: jump near 412 Hz"], rows["Fig. 13: jump near 463 Hz"]
    assert j412[2] != j463[2] or "no model jump" in j412[2] + j463[2]
    # the friction smoothing's convergence is one measured number, given as a percentage
    conv = text.split("id='convergence'")[1]
    assert re.search(r"friction smoothing: \d+\.\d+% at the default eps", conv)
    # folds: sweep and continuation either agree or the branches section says why
    br = text.split("id='branches'")[1].split("<h2")[0]
    stab = text.split("id='stability'")[1].split("<h2")[0]
    if "Folds (turning points of the continued branches): none" in br and \
            re.search(r"ends of a swept branch[^<]*</td><td>\d", stab):
        assert "Why the folds differ" in br
    # the FE table: labels with units, no raw keys, no nan
    fe = text.split("id='fe'")[1].split("<h2")[0]
    assert "nan" not in re.sub(r"<[^>]+>", " ", fe).split()
    assert "k_p_fe" not in fe and "cycle_change" not in fe
    assert "moves it from 120 to 120" not in fe


def test_fe_table_labels_and_missing_values():
    rows = dict(S._fe_rows({"k_p_fe": 6.1e8, "cycle_change": float("nan"), "cycles": 1,
                            "mesh_size_m": 2.5e-3, "ccx_version": "2.20"}))
    assert rows["full-contact stiffness k_p, FE (N/m)"] == "6.1e+08"
    assert rows["mesh size (mm)"] == "2.5"
    assert rows["change of z_r between the last two cycles / z_r range (-)"] == \
        "not computed: needs two load cycles (this run has one)"
    assert "nan" not in " ".join(v for _, v in rows.items())


def test_match_distinct_never_shares_a_feature():
    assert match_distinct([412.0, 463.0], [302.5]) == [302.5, None]
    assert match_distinct([412.0, 463.0], [212.5, 217.5, 302.5]) == [217.5, 302.5]
    assert match_distinct([463.0, 412.0], [213.7, 302.4]) == [302.4, 213.7]
    assert match_distinct([412.0], []) == [None]


def test_fold_note_explains_sweep_folds_the_continuation_does_not_have():
    from types import SimpleNamespace as NS

    ex = NS(bifurcations={"folds_hz": [214.5, 302.0], "period_doublings_hz": [213.63]},
            frequency_hz=np.arange(20.0, 601.0))
    note = S._fold_note(ex, NS(folds_hz=[], period_doublings_hz=[213.68, 302.44]))
    assert "Why the folds differ" in note and "214.50, 302.00 Hz" in note
    assert "no fold" in note and "within 0.82 Hz of a period doubling" in note
    same = S._fold_note(ex, NS(folds_hz=[214.7, 302.3], period_doublings_hz=[]))
    assert "lie within one sweep step" in same


def test_change_text_has_enough_digits():
    assert "unchanged within the grid step (5 Hz" in change_text(122.0, 122.0, 5.0)
    assert change_text(120.0, 125.0, 5.0) == "moves it from 120.0 to 125.0 Hz"
    assert change_text(122.25, 122.5, 0.25) == "moves it from 122.25 to 122.50 Hz"


def test_without_ccx_the_main_job_succeeds(tmp_path, monkeypatch, capsys, no_ccx_path):
    monkeypatch.setattr(S, "SECTIONS", [S.self_lock, S.fe_identification])
    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    fe = [s for s in d["sections"] if s["key"] == "fe"][0]
    assert not fe["failed"] and fe["not_run"] == CCX_NOT_RUN
    assert "section not run" in err and "section failed" not in err
    text = (tmp_path / "r" / "index.html").read_text()
    assert CCX_NOT_RUN in _top(text)  # flagged at the top
    fe_row = [r for r in _summary_rows(text) if r[0].startswith("Parameter identification")]
    assert fe_row and fe_row[0][4] == "not run" and "apt-get install calculix-ccx" in fe_row[0][5]
    assert "This section failed" not in text


def test_a_real_failure_still_fails_and_is_flagged_at_the_top(tmp_path, monkeypatch, capsys,
                                                               no_ccx_path):
    def broken(ctx):
        raise ValueError("no luck")

    monkeypatch.setattr(S, "SECTIONS", [S.self_lock, broken, S.fe_identification])
    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"])
    out, err = capsys.readouterr()
    assert code == 1
    d = json.loads(out)
    assert [s["failed"] for s in d["sections"]] == [False, True, False]
    assert "section failed" in err
    top = _top((tmp_path / "r" / "index.html").read_text())
    assert "Failed:" in top and "no luck" in top and CCX_NOT_RUN in top


def test_failed_section_is_shown_and_the_rest_written(tmp_path):
    def broken(ctx):
        raise RuntimeError("deliberate failure")

    res = reproduce(JointParameters(), tmp_path / "r", quick=True,
                    sections=[S.self_lock, broken, S.table1])
    text = res.index.read_text()
    assert "This section failed" in text and "deliberate failure" in text
    assert "id='table1'" in text  # the sections after it were still written
    assert [s.key for s in res.failed] == ["broken"]


def test_crash_leaves_no_half_report(tmp_path, monkeypatch):
    from clampband.report import reproduce as R

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "_render", boom)
    with pytest.raises(KeyboardInterrupt):
        reproduce(JointParameters(), tmp_path / "r", quick=True, sections=[S.self_lock])
    assert not (tmp_path / "r").exists()
    assert not any(p.name.startswith(".r.") for p in tmp_path.iterdir())


def test_plot_methods_return_the_figure_and_save(tmp_path):
    import matplotlib.figure

    from clampband.analysis.frf import frequency_sweep
    from clampband.analysis.response import JumpSimulation
    from clampband.static import load_cycle

    frf = frequency_sweep(JointParameters(), [100.0, 110.0], "up", "exact", parallel=False)
    fig = frf.plot(path=tmp_path / "frf.png", log=False)
    assert isinstance(fig, matplotlib.figure.Figure) and (tmp_path / "frf.png").stat().st_size
    assert fig.axes[0].get_yscale() == "linear"
    fig = load_cycle(JointParameters(), 1e4, points_per_phase=20).plot(path=tmp_path / "s.svg")
    assert isinstance(fig, matplotlib.figure.Figure) and (tmp_path / "s.svg").exists()
    # Fig. 14: a peak-hold envelope over the raw trace (per period), not only a solid band
    f, n_per, periods = 300.0, 32, 200
    t = np.arange(periods * n_per) / (f * n_per)
    z = 1e-3 * np.where(t < t[-1] / 2, 1.0, 0.3) * np.sin(2 * np.pi * f * t)
    sim = JumpSimulation(JointParameters(), [(f, t[-1] / 2), (f + 1, t[-1] / 2)], t,
                         np.column_stack([z, z]), np.full(t.size, f), t[::n_per],
                         np.abs(z[::n_per]))
    # a period-2 response: the 4-period envelope is steady, not alternating
    from clampband.plotting.response import period_envelope

    z2 = np.sin(np.pi * f * t) + 0.5 * np.sin(2 * np.pi * f * t)
    _, hi, lo = period_envelope(t, z2, t[::n_per])
    assert np.ptp(hi) < 0.01 * np.ptp(z2) and np.ptp(lo) < 0.01 * np.ptp(z2)
    fig = sim.plot(path=tmp_path / "j.png")
    lines = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) == periods - 3]
    assert len(lines) == 2  # upper and lower envelope, one point per 4-period window
    top = lines[0].get_ydata()
    assert np.allclose(top[: periods // 2 - 4], 1.0, rtol=0.02)
    assert np.allclose(top[periods // 2 + 1:], 0.3, rtol=0.02)


def test_cli_plot_calls_still_work(tmp_path, capsys):
    png = tmp_path / "f.png"
    code = main(["frf", "--freqs", "100:110:10", "--method", "exact", "--serial", "--quiet",
                 "--plot", str(png), "--linear-scale"])
    assert code == 0 and png.stat().st_size > 5_000


@pytest.mark.needs_ccx
def test_fe_section_runs_with_ccx(report):
    text = (report / "index.html").read_text()
    fe = text.split("id='fe'")[1].split("<h2")[0]
    assert "not run" not in fe and "CalculiX version" in fe


@pytest.fixture(scope="module")
def chromium():
    """Chromium's path; skipped (a failure under CI) before the report is built.

    Module scope, and first among the test's arguments, so that it is set up
    before the module-scoped ``report`` (pytest sets up wider scopes first).
    """
    return conftest.require_tool("needs_chromium")


def test_report_in_headless_chromium(chromium, report, tmp_path):
    exe = chromium
    index = (report / "index.html").as_uri()
    base = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
            "--virtual-time-budget=10000"]
    dom = subprocess.run([*base, "--dump-dom", index], capture_output=True, text=True,
                         timeout=120).stdout
    n = int(re.search(r'data-images="(\d+)"', dom).group(1))
    broken = int(re.search(r'data-broken-images="(\d+)"', dom).group(1))
    assert n >= 8 and broken == 0
    assert "summary-table" in dom
    shot = tmp_path / "report.png"
    subprocess.run([*base, "--window-size=1200,2400", f"--screenshot={shot}", index],
                   capture_output=True, timeout=120)
    assert shot.stat().st_size > 20_000
    shutil.copy(shot, report / "screenshot.png")


def test_converged_note_counts_left_out_points():
    class Fake:
        n_points = 10

        def failed_points(self):
            return [("up", None), ("down", None)]

    assert converged_note(Fake()).startswith("2 of 10 steady states did not converge")


def test_docs_are_the_projects_own():
    """README and docs point to docs/errata.md and docs/equations.md, never to ../shared."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    assert "shared/" not in readme and "docs/errata.md" in readme and \
        "docs/equations.md" in readme
    for p in (root / "docs").glob("*.md"):
        assert "shared/paper" not in p.read_text(), p
    eqs = (root / "docs" / "equations.md").read_text()
    for n in range(1, 25):
        assert re.search(rf"^#+ .*Eq\. \({n}\)", eqs, re.M), f"Eq. ({n}) missing"
    # every implementing function named there exists
    import importlib

    names = set(re.findall(r"`(clampband(?:\.\w+)+)`", eqs + (root / "docs" / "errata.md")
                           .read_text()))
    assert len(names) >= 10
    for name in sorted(names):
        parts = name.split(".")
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            for attr in parts[i:]:
                obj = getattr(obj, attr)
            break
        else:  # pragma: no cover
            raise AssertionError(name)
    assert sys.modules.get("clampband")


def test_without_the_fe_extra_the_main_job_succeeds(tmp_path, monkeypatch, capsys):
    """The README's first command installs no extras: without gmsh the FE section is
    "not run" (what to install), not failed, and the main job exits 0."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "gmsh" else real(name, *a))
    monkeypatch.setattr("shutil.which", lambda name, *a, **k: "/usr/bin/ccx")  # ccx there
    monkeypatch.setattr(S, "SECTIONS", [S.self_lock, S.fe_identification])
    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    fe = [s for s in json.loads(out)["sections"] if s["key"] == "fe"][0]
    assert not fe["failed"] and fe["not_run"] == "not run: " + S.GMSH_MISSING
    assert "pip install" in fe["not_run"] and "section failed" not in err
