"""The paper's numbers in one table; no report sentence hard-codes a result of the model."""

import ast
import re
import tempfile
from pathlib import Path

import pytest

from clampband import presets
from clampband.report import paper as P
from clampband.report import sections as S
from clampband.report.context import ReportContext
from clampband.studies.calibration import PAPER_TARGETS

REPORT = Path(S.__file__).parent
#: numbers only the paper reports: no report module but paper.py may write one
DISTINCT = {242.0, 130.0, 66.0, 254.0, 412.0, 463.0, 462.8, 462.9, 7.1, 0.125, 120.0, 9e3,
            15e3, 40e3, 171.7, 122.0, 7.125}


def test_every_number_says_where_it_comes_from():
    assert len(P.PAPER) >= 20
    for p in P.PAPER.values():
        assert re.match(r"(Fig\.|Eq\.|Sec\.|Table) ", p.source), p
        assert p.what and isinstance(p.value, float)
    assert P.number("primary_resonance").cite() == "130 Hz (Fig. 13)"
    assert P.jumps_hz() == (412.0, 463.0)
    with pytest.raises(KeyError, match="known are"):
        P.value("no_such_number")


def test_calibration_targets_are_the_tables_numbers():
    names = {"linear_resonance": "linear_resonance", "primary_resonance": "primary_resonance",
             "superharmonic_peak": "superharmonic_peak", "subharmonic_peak": "subharmonic_peak",
             "jump_412": "jump_low", "jump_463": "jump_high"}
    assert {t.name for t in PAPER_TARGETS} == set(names)
    for t in PAPER_TARGETS:
        assert t.value == P.value(names[t.name]), t


@pytest.mark.parametrize("module", ["sections.py", "reproduce.py", "verdicts.py", "compare.py",
                                    "context.py", "templating.py"])
def test_no_paper_number_written_outside_the_table(module):
    tree = ast.parse((REPORT / module).read_text())
    found = [(n.lineno, n.value) for n in ast.walk(tree) if isinstance(n, ast.Constant)
             and isinstance(n.value, int | float) and not isinstance(n.value, bool)
             and float(n.value) in DISTINCT]
    assert not found, f"{module}: paper or baseline numbers as literals: {found}"


def test_templates_escape_and_ship_with_the_package():
    from clampband.report.templating import environment, table

    assert environment().autoescape
    assert {"index.html.j2", "section.html.j2", "table.html.j2"} <= set(
        environment().list_templates())
    html = table([("<b>", "a & b")], ["x<"])
    assert "&lt;b&gt;" in html and "a &amp; b" in html and "x&lt;" in html
    text = Path(REPORT.parents[2] / "pyproject.toml").read_text()
    assert '"report/templates/*.j2"' in text and '"jinja2' in text


def test_fig13_verdict_is_computed():
    good = S.fig13_verdict(240.0, 130.0, 65.0, 258.0, [300.0], [(300.0, 350.0)], 5.0)
    assert "does not show" not in good and "130 Hz against 240.0 Hz" in good
    bad = S.fig13_verdict(240.0, 250.0, float("nan"), 300.0, [], [], 5.0)
    assert bad.count("does not show") == 1 and "softened" in bad.split("does not show")[1]
    assert "no peak found" in bad and "no jump" in bad


def test_sections_under_another_preset_say_nothing_of_the_baseline():
    """table1, self-lock and Fig. 13 on paper-calibrated: no baseline result in any text."""
    base = S.derive(presets.get("baseline"))
    ctx = ReportContext(params=presets.get("paper-calibrated"), preset="paper-calibrated",
                        out=Path(tempfile.mkdtemp()), quick=True, method="exact")
    secs = [fn(ctx) for fn in (S.table1, S.self_lock, S.frequency_response)]
    words = " ".join([s.claim + " " + s.verdict for s in secs]
                     + [f.reason + " " + f.ours for f in ctx.findings])
    frf = ctx.cache["frf"]
    f_res = frf.primary_resonance("up")[0]
    for baseline_only in (f"{base.linear_resonance_hz:.1f}", "122 Hz", "122.0"):
        assert baseline_only not in words, baseline_only
    assert f"{S.derive(ctx.params).linear_resonance_hz:.1f} Hz" in words
    assert f"({f_res:g} Hz)" in words  # the ratios are to this run's primary resonance
