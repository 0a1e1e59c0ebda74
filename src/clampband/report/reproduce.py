"""``clampband reproduce``: run every paper item and write a static HTML report.

The report folder is built in a temporary sibling folder and renamed into
place at the end, so a crashed run leaves no half report. A section that
fails is shown as failed, with its error, and the run exits non-zero after
writing the rest. A section that cannot run on this machine (CalculiX not
installed) is marked "not run" with the reason and the install command; it
does not fail the run. Both are flagged at the top of the report and in the
summary table.
"""

from __future__ import annotations

import html
import shutil
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from ..parameters import JointParameters
from .context import ReportContext, Section, SectionSkipped

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.7em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.88em}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}.claim{background:#f7f7ff;border-left:4px solid #88c;padding:.5em 1em}
.verdict{font-weight:600}.failed{background:#fff0f0;border-left:4px solid #c44;padding:.5em 1em}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85em;color:#555}.agrees,.trend-agrees{color:#1a7f37}
.close{color:#9a6700}.differs{color:#cf222e}.not-run{color:#777}
.notrun{background:#f6f6f6;border-left:4px solid #999;padding:.5em 1em}
.time{color:#777;font-size:.8em}
"""


@dataclass
class ReportResult:
    """Where the report went, and which sections failed."""

    index: Path
    sections: list[Section]
    seconds: float

    @property
    def failed(self) -> list[Section]:
        """Sections that raised: the run fails."""
        return [s for s in self.sections if s.error]

    @property
    def skipped(self) -> list[Section]:
        """Sections that could not run here (a missing optional tool): the run still succeeds."""
        return [s for s in self.sections if s.skipped]


def _last_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else text


def _status_notes(sections: list[Section]) -> str:
    """The boxes at the top: every failed section, every section not run, with why."""
    out = []
    for s in sections:
        if s.error:
            out.append(f"<div class='failed' id='status-{s.key}'><b>Failed:</b> "
                       f"<a href='#{s.key}'>{html.escape(s.title)}</a>: "
                       f"{html.escape(_last_line(s.error))}</div>")
        elif s.skipped:
            out.append(f"<div class='notrun' id='status-{s.key}'>"
                       f"<a href='#{s.key}'>{html.escape(s.title)}</a>: "
                       f"<b>not run: {html.escape(s.skipped)}</b></div>")
    return "\n".join(out)


def _caused_by_interrupt(exc: BaseException) -> bool:
    """True if ``exc`` stems from a KeyboardInterrupt (numba wraps one in a SystemError)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _render(ctx: ReportContext, sections: list[Section], seconds: float) -> str:
    p = ctx.params
    out = [f"<!doctype html><html lang='en'><head><meta charset='utf-8'>"
           f"<title>clampband reproduction report</title><style>{CSS}</style></head><body>",
           "<h1>Reproduction report: <i>Dynamic analysis of clamp band joint system "
           "subjected to axial vibration</i> (Qin, Yan &amp; Chu, JSV 2010)</h1>",
           f"<p>Preset <b>{html.escape(ctx.preset)}</b>, method <b>{ctx.method}</b>, "
           f"{'quick (coarse grids)' if ctx.quick else 'full'} run in {seconds:.0f} s. "
           f"Parameters: <a href='parameters.toml'>parameters.toml</a> (alpha = "
           f"{p.alpha:g} deg, S = {p.S:g} N, t0 = {p.t0:g} m, R2 = {p.R2:g} m, R3 = "
           f"{p.R3:g} m). Errata and the equations as we read them: docs/errata.md and "
           "docs/equations.md of the clampband sources.</p>"]
    out.append(_status_notes(sections))
    out.append("<h2 id='summary'>Summary: every number the paper reports</h2>")
    rows = []
    for s in sections:  # what could not be compared, first
        if s.error or s.skipped:
            state = "failed" if s.error else "not run"
            why = _last_line(s.error) if s.error else s.skipped
            rows.append(f"<tr><td><a href='#{s.key}'>{html.escape(s.title)}</a></td><td>-</td>"
                        f"<td>{state}</td><td></td><td class='{state.replace(' ', '-')}'>"
                        f"{state}</td><td>{html.escape(why)}</td></tr>")
    for f in ctx.findings:
        rel = "" if f.rel_diff is None else f"{f.rel_diff:+.1%}"
        cls = f.verdict.replace(" ", "-")
        rows.append(f"<tr><td>{html.escape(f.item)}</td><td>{html.escape(f.paper)}</td>"
                    f"<td>{html.escape(f.ours)}</td><td>{rel}</td>"
                    f"<td class='{cls}'>{html.escape(f.verdict)}</td>"
                    f"<td>{html.escape(f.reason)}</td></tr>")
    out.append("<table id='summary-table'><thead><tr><th>item</th><th>paper</th><th>ours</th>"
               "<th>rel. diff</th><th>verdict</th><th>reason where they differ</th></tr>"
               "</thead><tbody>" + "".join(rows) + "</tbody></table>")
    out.append("<p>Sections: " + ", ".join(f"<a href='#{s.key}'>{html.escape(s.title)}</a>"
                                           for s in sections) + "</p>")
    for s in sections:
        out.append(f"<h2 id='{s.key}'>{html.escape(s.title)}</h2>")
        if s.claim:
            out.append(f"<div class='claim'><b>Paper:</b> {html.escape(s.claim)}</div>")
        if s.error:
            out.append(f"<div class='failed'><b>This section failed.</b><pre>"
                       f"{html.escape(s.error)}</pre></div>")
            continue
        if s.skipped:
            out.append(f"<div class='notrun'><b>not run: {html.escape(s.skipped)}</b></div>")
            continue
        out.append(s.body)
        for path, caption in s.figures:
            out.append(f"<figure><img src='{path}' alt='{html.escape(caption)}'>"
                       f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        if s.data:
            out.append("<p>Data: " + ", ".join(f"<a href='{d}'>{d}</a>" for d in s.data)
                       + "</p>")
        out.append(f"<p class='verdict'>Verdict: {html.escape(s.verdict)}</p>"
                   f"<p class='time'>Section wall time: {s.seconds:.1f} s</p>")
    # a self-check a browser runs: how many images failed to load (read by the tests)
    out.append("<script>window.addEventListener('load',function(){var n=0,b=0;"
               "for(const i of document.images){n++;if(!(i.complete&&i.naturalWidth>0))b++;}"
               "document.body.setAttribute('data-images',n);"
               "document.body.setAttribute('data-broken-images',b);});</script>")
    out.append("</body></html>")
    return "\n".join(out)


def reproduce(params: JointParameters, out: str | Path = "report", preset: str = "baseline",
              quick: bool = False, method: str = "time", sections=None,
              progress=None) -> ReportResult:
    """Run the report's sections and write ``out/index.html`` atomically.

    ``progress(i, n, title)`` is called before each section when given.
    """
    from .sections import SECTIONS

    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    t0 = time.perf_counter()
    ctx = ReportContext(params=params, preset=preset, out=tmp, quick=quick, method=method)
    done: list[Section] = []
    todo = list(sections or SECTIONS)
    try:
        for i, fn in enumerate(todo):
            name = fn.__name__.replace("_", " ")
            if progress:
                progress(i, len(todo), name)
            ts = time.perf_counter()
            try:
                sec = fn(ctx)
            except SectionSkipped as skip:
                sec = Section(skip.key, skip.title, skipped=skip.reason)
            except Exception as exc:  # noqa: BLE001  (a failed section is reported, not fatal)
                if _caused_by_interrupt(exc):
                    raise  # Ctrl-C inside compiled code: stop the report, not one section
                sec = Section(fn.__name__, name, error="".join(
                    traceback.format_exception_only(type(exc), exc)).strip())
            sec.seconds = time.perf_counter() - ts
            done.append(sec)
        seconds = time.perf_counter() - t0
        (tmp / "index.html").write_text(_render(ctx, done, seconds))
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return ReportResult(out / "index.html", done, time.perf_counter() - t0)
