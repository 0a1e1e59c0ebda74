"""Example inputs shipped with the package: sine specs, response limits, UQ inputs.

The files are package data, so they are found wherever clampband is installed,
not only from the repository root. The CLI takes their short names::

    clampband sine --spec acceptance --limits default
    clampband study uq --inputs uq

Every example is ILLUSTRATIVE (not any launcher's official levels); copy one
to start your own file, e.g. ``clampband.examples.path("acceptance")``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import InputError

#: short name -> (kind, file name); ``kind`` is what the file is an input for
EXAMPLES: dict[str, tuple[str, str]] = {
    "acceptance": ("spec", "sine_spec_acceptance.toml"),
    "qualification": ("spec", "sine_spec_qualification.toml"),
    "default": ("limits", "sine_limits.toml"),
    "uq": ("uq", "uq.toml"),
}


def names(kind: str | None = None) -> list[str]:
    """Short names of the shipped examples (of one ``kind``: spec, limits, uq)."""
    return [n for n, (k, _) in EXAMPLES.items() if kind is None or k == kind]


def path(name: str) -> Path:
    """Path of the shipped example ``name`` (a short name or its file name).

    Raises
    ------
    InputError
        ``name`` is not a shipped example; the message lists the known ones.
    """
    for short, (_, file) in EXAMPLES.items():
        if name in (short, file, Path(file).stem):
            return Path(str(resources.files(__name__).joinpath(file)))
    raise InputError(f"example '{name}': unknown; known: {', '.join(EXAMPLES)}")


def resolve(value: str | Path, kind: str, option: str, extra: tuple[str, ...] = ()) -> Path:
    """An existing file path, or the shipped example of that ``kind`` named ``value``.

    Parameters
    ----------
    value : str or Path
        What the user gave: a file path or a short name (``acceptance``).
    kind : str
        ``spec``, ``limits`` or ``uq``: which examples are candidates.
    option : str
        The option's name for the message (``--spec``).
    extra : tuple of str
        Further names the caller accepts itself (listed in the message).

    Raises
    ------
    InputError
        Neither an existing file nor a known name: one line listing the known names.
    """
    p = Path(value)
    if p.is_file():
        return p
    text = str(value)
    if text in names(kind):
        return path(text)
    known = ", ".join([*extra, *names(kind)])
    if p.exists():
        raise InputError(f"{option} {text}: not a file (give a TOML file or one of: {known})")
    raise InputError(f"{option} {text}: file does not exist and is not a built-in {kind} "
                     f"name (known: {known})")
