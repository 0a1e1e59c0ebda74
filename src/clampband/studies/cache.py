"""On-disk cache of study cases, keyed by a hash of everything that decides a result.

A case's key is the SHA-256 of a canonical JSON text of its full parameter
set, the analysis, its settings, the solver method and
:data:`~clampband.studies.features.FEATURES_VERSION`. Each entry is one small
JSON file ``<root>/<key[:2]>/<key>.json`` written atomically
(:func:`clampband.io.atomic_write`): an interrupted study leaves whole entries
only, so it resumes where it stopped, and a repeated study costs nothing.

Every entry stores the SHA-256 of its own result; an entry that does not
parse, belongs to another key or fails that check is reported as corrupted,
ignored and recomputed (then overwritten).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ..io import atomic_write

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


class CaseCache:
    """A folder of cached case results.

    Parameters
    ----------
    root : folder (created on first write)

    Attributes
    ----------
    corrupted : keys of entries found corrupted since this object was made
    """

    def __init__(self, root: str | Path):
        self.root = Path(root).expanduser()
        self.corrupted: list[str] = []

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def load(self, key: str) -> dict | None:
        """The cached result of ``key``, or None (missing or corrupted)."""
        path = self.path(key)
        try:
            text = path.read_text()
        except FileNotFoundError:
            return None
        except OSError:
            self.corrupted.append(key)
            return None
        try:
            entry = json.loads(text)
            result = entry["result"]
            ok = (entry.get("key") == key and entry.get("sha256")
                  == hashlib.sha256(canonical(result).encode()).hexdigest())
        except (ValueError, KeyError, TypeError, AttributeError):
            ok = False
        if not ok:
            self.corrupted.append(key)
            return None
        return result

    def store(self, key: str, result: dict, description: dict | None = None) -> Path:
        """Write ``result`` for ``key`` atomically (with its checksum and description)."""
        entry = {"key": key, "sha256": hashlib.sha256(canonical(result).encode()).hexdigest(),
                 "result": result, "case": description}
        return atomic_write(self.path(key), lambda tmp: tmp.write_text(canonical(entry)))

    def __len__(self) -> int:
        return sum(1 for _ in self.root.glob("??/*.json")) if self.root.exists() else 0
