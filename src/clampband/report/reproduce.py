"""``clampband reproduce``: run every paper item and write a static HTML report.

The report folder is built in a temporary sibling folder and moved into place at
the end, so a crashed or interrupted run leaves no half report, nor that temporary
folder. It lists the files it wrote in
:data:`MANIFEST`; a later report into the same folder replaces those files only, and
never touches anything else there. A folder that is neither empty nor a previous report
is refused before any computing (``force`` writes the report's files into it, keeping the
rest). A section that
fails is shown as failed, with its error, and the run exits non-zero after
writing the rest. A section that cannot run on this machine (CalculiX not
installed) is marked "not run" with the reason and the install command; it
does not fail the run. Both are flagged at the top of the report and in the
summary table.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..io import forget_temp, interrupts_deferred, note_temp, writes_in_place
from ..parameters import JointParameters
from .context import ReportContext, Section, SectionSkipped

#: the list of the files a report wrote, inside its folder (relative paths, JSON)
MANIFEST = ".clampband-report.json"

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
.close,.uncertain{color:#9a6700}.differs{color:#cf222e}.not-run{color:#777}
.beyond-capacity{color:#cf222e}.within-capacity{color:#1a7f37}
.capacity-note{border-left:4px solid #c9a;padding:.2em .8em}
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


def check_report_folder(out: str | Path, force: bool = False) -> None:
    """Refuse (one line) a report folder that exists, is not empty and is no previous report.

    A previous report is one with its :data:`MANIFEST`; its files are the ones a new
    report replaces. With ``force`` any folder is taken: the report's files are written
    into it and nothing else there is touched.
    """
    p = Path(out)
    if force or not p.is_dir() or (p / MANIFEST).is_file() or not any(p.iterdir()):
        return
    raise InputError(f"--out {out}: the folder holds files that no clampband report wrote "
                     f"(no {MANIFEST}); allowed: a new or empty folder or a previous report, "
                     "or --force to write the report's files into it and keep the rest")


def _written(root: Path) -> list[str]:
    """Relative paths of the files under ``root`` (links not followed), sorted."""
    out = []
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            out.append(str((Path(dirpath) / name).relative_to(root)))
    return sorted(out)


def _previous_files(out: Path) -> list[Path]:
    """The files a previous report in ``out`` listed, that are still files inside it."""
    try:
        listed = json.loads((out / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    root = out.resolve()
    found = []
    for rel in listed if isinstance(listed, list) else []:
        p = out / str(rel)
        inside = p.parent.resolve() == root or root in p.parent.resolve().parents
        if inside and (p.is_file() or p.is_symlink()) and not p.is_dir():
            found.append(p)
    return found


def _install(tmp: Path, out: Path) -> None:
    """Move the finished report ``tmp`` into ``out``, replacing a previous report's files
    only (its :data:`MANIFEST`); a folder of the previous report left empty is removed.

    Call with Ctrl-C held back: stopped halfway, it would leave a mix of two reports.
    """
    if not out.exists():
        os.rename(tmp, out)
        forget_temp(tmp)
        return
    for p in _previous_files(out):
        p.unlink()
        d = p.parent
        while d != out and d.is_dir() and not any(d.iterdir()):
            d.rmdir()  # a subfolder that only the old report's files filled
            d = d.parent
    for rel in _written(tmp):
        dest = out / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp / rel, dest)
    shutil.rmtree(tmp)  # our own temporary folder, emptied above
    forget_temp(tmp)


def _make_temp_folder(out: Path) -> Path:
    """A new hidden folder ``.<name>.<random>`` beside ``out``, noted as this process's
    (:func:`~clampband.io.note_temp`); call with Ctrl-C held back. The kernel applies the
    umask to its mode, as for any new folder."""
    for _ in range(100):
        tmp = out.parent / f".{out.name}.{secrets.token_hex(6)}"
        try:
            os.mkdir(tmp, 0o777)
        except FileExistsError:
            continue  # not ours: never touched
        note_temp(tmp, folder=True)
        return tmp
    raise FileExistsError(f"no free temporary name beside {out}")


def reproduce(params: JointParameters, out: str | Path = "report", preset: str = "baseline",
              quick: bool = False, method: str = "exact", sections=None,
              progress=None, force: bool = False, test_data=(),
              identify_options: dict | None = None) -> ReportResult:
    """Run the report's sections and write ``out/index.html`` atomically.

    ``progress(i, n, title)`` is called before each section when given. The report is
    built in a hidden temporary folder beside ``out``; whatever stops the run (an error,
    Ctrl-C at any moment, a second Ctrl-C during the cleanup) removes that folder and
    leaves ``out`` as it was, unless the report was already being moved into place: that
    move finishes first (Ctrl-C is held back for its few renames).

    With ``test_data`` (measured sweeps, or ``--data`` texts) the report gains the
    section "Identified from the test" (:mod:`.identified`), run with
    ``identify_options`` (``unknowns``, ``walkers``, ``steps``, ``channel``, ...).
    """
    from .identified import identified_from_test
    from .sections import SECTIONS

    check_report_folder(out, force)
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    done: list[Section] = []
    todo = list(sections or SECTIONS)
    if test_data and identified_from_test not in todo:
        todo.append(identified_from_test)
    tmp = None
    try:
        with interrupts_deferred():  # made and known here, or not made
            tmp = _make_temp_folder(out)
        ctx = ReportContext(params=params, preset=preset, out=tmp, quick=quick, method=method,
                            test_data=tuple(test_data),
                            identify_options=dict(identify_options or {}))
        with writes_in_place():  # inside our own folder, the whole of which is the output
            for i, fn in enumerate(todo):
                name = fn.__name__.replace("_", " ")
                if progress:
                    progress(i, len(todo), name)
                ts = time.perf_counter()
                try:
                    sec = fn(ctx)
                except SectionSkipped as skip:
                    sec = Section(skip.key, skip.title, skipped=skip.reason)
                except Exception as exc:  # noqa: BLE001  (a failed section is reported)
                    if _caused_by_interrupt(exc):
                        raise  # Ctrl-C inside compiled code: stop the report, not a section
                    sec = Section(fn.__name__, name, error="".join(
                        traceback.format_exception_only(type(exc), exc)).strip())
                sec.seconds = time.perf_counter() - ts
                done.append(sec)
        seconds = time.perf_counter() - t0
        (tmp / "index.html").write_text(_render(ctx, done, seconds))
        (tmp / MANIFEST).write_text(json.dumps({"files": _written(tmp) + [MANIFEST]}))
        with interrupts_deferred():
            _install(tmp, out)
    finally:
        if tmp is not None:
            with interrupts_deferred():  # a second Ctrl-C must not stop the cleanup
                if tmp.exists():
                    shutil.rmtree(tmp, ignore_errors=True)
                forget_temp(tmp)
    return ReportResult(out / "index.html", done, time.perf_counter() - t0)
