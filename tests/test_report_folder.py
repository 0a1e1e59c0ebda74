"""The report folder: a report replaces only the files it wrote, and never a user's folder.

A report lists its files in ``.clampband-report.json``; the next report into the same
folder removes exactly those (and the subfolders they alone filled) and writes its own.
A folder that holds anything else is refused before any computing, unless ``--force``,
which writes the report's files beside the user's.
"""

from __future__ import annotations

import json
import os

import pytest

from clampband import JointParameters
from clampband.cli import main
from clampband.errors import InputError
from clampband.report import sections as S
from clampband.report.reproduce import MANIFEST, reproduce


def _report(out, **kw):
    return reproduce(JointParameters(), out, quick=True, sections=[S.self_lock], **kw)


def test_a_folder_of_someone_else_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    user = tmp_path / "precious"
    (user / "sub").mkdir(parents=True)
    (user / "mine.txt").write_text("keep")
    (user / "sub" / "data.csv").write_text("1,2")
    monkeypatch.setattr(S, "self_lock", None)  # any computing would fail loudly
    with pytest.raises(InputError, match="--force"):
        reproduce(JointParameters(), user, quick=True, sections=[lambda ctx: 1 / 0])
    assert main(["reproduce", "--quick", "--out", str(user), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert sorted(p.name for p in user.rglob("*")) == ["data.csv", "mine.txt", "sub"]
    assert not any(p.name.startswith(".precious.") for p in tmp_path.iterdir())


def test_the_current_folder_is_refused_too(tmp_path, monkeypatch, capsys):
    (tmp_path / "notes.txt").write_text("keep")
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--quick", "--out", ".", "--quiet"]) == 2
    assert (tmp_path / "notes.txt").read_text() == "keep"


def test_force_writes_beside_the_users_files(tmp_path):
    user = tmp_path / "shared"
    user.mkdir()
    (user / "mine.txt").write_text("keep")
    res = _report(user, force=True)
    assert res.index == user.resolve() / "index.html" and res.index.is_file()
    assert (user / "mine.txt").read_text() == "keep"
    listed = json.loads((user / MANIFEST).read_text())["files"]
    assert "mine.txt" not in listed and "index.html" in listed


def test_a_new_report_replaces_only_the_previous_reports_files(tmp_path):
    out = tmp_path / "report"
    _report(out)
    first = json.loads((out / MANIFEST).read_text())["files"]
    assert set(first) == {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    # the user adds a file; the old report had a file the new one does not write, and
    # its list names a file outside the folder
    (out / "my-notes.txt").write_text("keep")
    (out / "figures").mkdir(exist_ok=True)
    (out / "figures" / "old.png").write_text("old")
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    (out / MANIFEST).write_text(json.dumps({"files": [*first, "figures/old.png",
                                                      "../outside.txt"]}))
    _report(out)
    assert (out / "my-notes.txt").read_text() == "keep"
    assert outside.read_text() == "keep"
    assert not (out / "figures" / "old.png").exists()
    assert (out / "index.html").is_file()
    assert json.loads((out / MANIFEST).read_text())["files"] == first


def test_the_folder_follows_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        _report(tmp_path / "r")
    finally:
        os.umask(old)
    assert (tmp_path / "r").stat().st_mode & 0o777 == 0o755
