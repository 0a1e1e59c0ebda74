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
    """The page, through ``templates/index.html.j2`` (autoescaped)."""
    from .paper import rows as paper_rows
    from .templating import render

    return render("index.html.j2", css=CSS, preset=ctx.preset, method=ctx.method,
                  quick=ctx.quick, seconds=seconds, p=ctx.params, sections=sections,
                  findings=ctx.findings, paper_rows=paper_rows())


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
