"""On-disk cache of study cases, keyed by a hash of everything that decides a result.

A case's key is the SHA-256 of a canonical JSON text of its full parameter
set, the analysis, its settings, the solver method and
:data:`~clampband.studies.features.FEATURES_VERSION`. Each entry is one small
JSON file ``<root>/<key[:2]>/<key>.json`` written atomically
(:func:`clampband.io.atomic_write`): an interrupted study leaves whole entries
only, so it resumes where it stopped, and a repeated study costs nothing.

Every entry stores the SHA-256 of its own result; an entry that is a folder,
cannot be read, does not parse, belongs to another key or fails that check is
ignored with its reason (:attr:`CaseCache.problems`, :func:`collect_problems`) and
recomputed. A bad entry file is replaced; but a folder where an entry file goes, or a
file where an entry's folder goes, was not written by the cache: it is left as it is,
and that case is not stored. Temporary files of interrupted writes are never read
as entries (and are removed by the next write of their entry).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path

from ..io import atomic_write, is_temp_name, writes_in_place

DEFAULT_DIR = Path("~/.cache/clampband/studies")


def default_dir() -> Path:
    """``$CLAMPBAND_CACHE`` if set, else ``~/.cache/clampband/studies``."""
    env = os.environ.get("CLAMPBAND_CACHE")
    return Path(env).expanduser() if env else DEFAULT_DIR.expanduser()


def canonical(obj) -> str:
    """Deterministic JSON text (sorted keys, floats by repr: exact round trip)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def case_key(description: dict) -> str:
    """SHA-256 hex digest of a case description (see the module docstring)."""
    return hashlib.sha256(canonical(description).encode()).hexdigest()


_collectors: list[list[tuple[str, str]]] = []


@contextlib.contextmanager
def collect_problems():
    """Gather ``(entry path, reason)`` of every bad entry a :class:`CaseCache` meets in the block.

    Yields the list (filled as entries are read), so a command can say what was wrong.
    """
    found: list[tuple[str, str]] = []
    _collectors.append(found)
    try:
        yield found
    finally:
        _collectors.remove(found)


def describe_problems(found) -> str:
    """One line: how many entries of each reason, e.g. ``2 is a folder, 1 checksum mismatch``."""
    counts: dict[str, int] = {}
    for _, reason in found:
        counts[reason] = counts.get(reason, 0) + 1
    return ", ".join(f"{n} {reason}" for reason, n in counts.items())


class CaseCache:
    """A folder of cached case results.

    Parameters
    ----------
    root : folder (created on first write)

    Attributes
    ----------
    corrupted : keys of entries found bad since this object was made
    problems : the reason for each of them: "is a folder", "its folder is a file",
        "unreadable: <system message>", "not valid JSON", "not a cache entry",
        "belongs to another key" or "checksum mismatch"
    """

    def __init__(self, root: str | Path):
        self.root = Path(root).expanduser()
        self.corrupted: list[str] = []
        self.problems: dict[str, str] = {}

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def _bad(self, key: str, reason: str) -> None:
        self.corrupted.append(key)
        self.problems[key] = reason
        for found in _collectors:
            found.append((str(self.path(key)), reason))

    def load(self, key: str) -> dict | None:
        """The cached result of ``key``, or None (missing, or bad: see :attr:`problems`)."""
        path = self.path(key)
        try:
            text = path.read_bytes().decode()
        except FileNotFoundError:
            return None
        except IsADirectoryError:
            return self._bad(key, "is a folder")
        except NotADirectoryError:
            return self._bad(key, "its folder is a file")
        except UnicodeDecodeError:
            return self._bad(key, "not valid JSON")
        except OSError as exc:
            return self._bad(key, f"unreadable: {exc.strerror or exc}")
        try:
            entry = json.loads(text)
        except ValueError:
            return self._bad(key, "not valid JSON")
        if not isinstance(entry, dict) or not isinstance(entry.get("result"), dict):
            return self._bad(key, "not a cache entry")
        if entry.get("key") != key:
            return self._bad(key, "belongs to another key")
        result = entry["result"]
        if entry.get("sha256") != hashlib.sha256(canonical(result).encode()).hexdigest():
            return self._bad(key, "checksum mismatch")
        return result

    def store(self, key: str, result: dict, description: dict | None = None) -> Path | None:
        """Write ``result`` for ``key`` atomically (with its checksum and description).

        A bad entry file (or a link) of the key's own name is replaced; a folder or file
        that stands in the entry's way is left as it is, and None is returned (not stored).

        Safe with other studies writing the same cache at the same time: the entry is
        written under a name of this process's own and renamed into place, so that a
        reader sees a whole entry or none; an entry or folder that another study makes
        meanwhile is fine (the same key holds the same result: the last rename wins).
        The entry is in place on return, also while a command's outputs wait for its end
        (an interrupted study keeps what it computed).
        """
        entry = {"key": key, "sha256": hashlib.sha256(canonical(result).encode()).hexdigest(),
                 "result": result, "case": description}
        path = self.path(key)
        # no looking first: what is there is told by what creating and renaming meet
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            return None  # a file (or a broken link) where the entry's folder goes
        try:
            with writes_in_place():
                return atomic_write(path, lambda tmp: tmp.write_text(canonical(entry)),
                                    follow_links=False)
        except (IsADirectoryError, NotADirectoryError):
            return None  # a folder where the entry goes, or the folder became a file

    def __len__(self) -> int:
        if not self.root.exists():
            return 0
        return sum(1 for p in self.root.glob("??/*.json")
                   if not is_temp_name(p.name) and p.is_file())
