"""The reproduction report, rendered in headless Chromium as a user would see it."""

import json
import re
import shutil
import subprocess

import pytest

from clampband import JointParameters
from clampband.cli import main
from clampband.report import sections as S
from clampband.report.reproduce import reproduce

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail("Chromium is needed to test the report as a user sees it: "
                "apt-get install -y chromium (CI's .ci/run installs it)")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    code = main(["reproduce", "--quick", "--out", str(out), "--quiet", "--json"])
    assert code == 0
    return out


def test_report_written_with_every_section(report):
    index = report / "index.html"
    text = index.read_text()
    assert "id='summary-table'" in text
    for key in ("table1", "selflock", "static", "fig12", "fig13", "stability", "branches",
                "fig14", "fig15", "fig16", "calibration", "fe", "convergence"):
        assert f"id='{key}'" in text, key
    assert "This section failed" not in text
    assert (report / "parameters.toml").exists()
    assert list((report / "data").glob("*.nc"))
    # every number of the summary carries a verdict
    rows = re.findall(r"<tr><td>(.*?)</td>.*?<td class='([^']*)'>", text)
    assert len(rows) >= 15 and all(cls for _, cls in rows)


def test_report_in_headless_chromium(report, tmp_path):
    exe = chromium()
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


def test_failed_section_is_shown_and_exit_nonzero(tmp_path):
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


def test_cli_reproduce_exit_code_on_failure(tmp_path, monkeypatch, capsys):
    def broken(ctx):
        raise ValueError("no luck")

    monkeypatch.setattr(S, "SECTIONS", [S.self_lock, broken])
    code = main(["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"])
    out, err = capsys.readouterr()
    assert code == 1
    d = json.loads(out)
    assert [s["failed"] for s in d["sections"]] == [False, True]
    assert "section failed" in err
