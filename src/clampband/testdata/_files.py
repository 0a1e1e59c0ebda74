"""The file checks the test-data readers and writers share (one-line InputErrors)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .measured import MeasuredFRF


def check_file(path: Path) -> None:
    """Refuse a file to read that does not exist or is a folder."""
    if not path.exists():
        raise InputError(f"no such file: '{path}'")
    if path.is_dir():
        raise InputError(f"'{path}' is a folder, not a file")


def output_frfs(path, frfs, writer: str) -> tuple[Path, list[MeasuredFRF]]:
    """The arguments of a writer, checked before anything is written.

    Parameters
    ----------
    path : str or path-like
        The file to write; its folder must exist.
    frfs : iterable of MeasuredFRF
        At least one.
    writer : str
        The writer's name, in the message of bad ``frfs``.

    Returns
    -------
    tuple
        ``(Path(path), list(frfs))``.
    """
    path = Path(path)
    frfs = list(frfs)
    if not path.parent.is_dir():
        raise InputError(f"cannot write '{path}': no folder '{path.parent}'")
    if not frfs or not all(isinstance(fr, MeasuredFRF) for fr in frfs):
        raise InputError(f"{writer} '{path}': expected a non-empty list of MeasuredFRF")
    return path, frfs
