"""Argument checks shared by the library's public functions and the CLI.

Every check raises :class:`~clampband.errors.InputError` with one line naming the
argument, the value given and what is allowed, so ``frequency_sweep(p, None)``
and ``clampband frf --freqs ''`` fail alike. Numbers are Python or NumPy
integers and floats; booleans and strings are not numbers.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InputError


def is_number(value) -> bool:
    """True for a real number (Python or NumPy int/float), False for bool, str, None."""
    if isinstance(value, bool | np.bool_):
        return False
    return isinstance(value, numbers.Real)


def number(name: str, value, low: float = -math.inf, high: float = math.inf,
           low_inclusive: bool = False, high_inclusive: bool = False,
           unit: str = "") -> float:
    """``value`` as a float, checked against ``(low, high)``.

    Parameters
    ----------
    name : the argument's name, as the user wrote it (``"frequency_hz"``, ``"--freq"``)
    value : the value given
    low, high : the allowed range (infinite: unbounded)
    low_inclusive, high_inclusive : whether the bounds are allowed
    unit : unit text for the message

    Examples
    --------
    >>> number("frequency_hz", np.int64(120), low=0.0)
    120.0
    """
    u = f" {unit}" if unit else ""
    if not is_number(value):
        raise InputError(f"{name} = {value!r} is not a number; allowed "
                         f"{range_text(low, high, low_inclusive, high_inclusive)}{u}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        v = math.inf if value > 0 else -math.inf
    ok_low = v >= low if low_inclusive else v > low
    ok_high = v <= high if high_inclusive else v < high
    if not math.isfinite(v) or not (ok_low and ok_high):
        raise InputError(f"{name} = {v:g}{u} is outside the allowed range "
                         f"{range_text(low, high, low_inclusive, high_inclusive)}{u}")
    return v


def integer(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int (Python or NumPy integer, or a float with no fraction)."""
    lo = "-inf" if low is None else str(low)
    hi = "inf" if high is None else str(high)
    allowed = f"an integer in [{lo}, {hi}]"
    if not is_number(value) or not math.isfinite(float(value)) \
            or float(value) != int(float(value)):
        raise InputError(f"{name} = {value!r} is not an integer; allowed {allowed}")
    v = int(float(value))
    if (low is not None and v < low) or (high is not None and v > high):
        raise InputError(f"{name} = {v} is outside the allowed range: {allowed}")
    return v


def frequency(name: str, value) -> float:
    """One excitation frequency in Hz: a finite number > 0."""
    return number(name, value, low=0.0, unit="Hz")


def frequencies(name: str, values, max_points: int = 100_000) -> np.ndarray:
    """A 1-D array of excitation frequencies in Hz (a scalar is one frequency).

    Refuses None, strings, nested or empty sequences, and values that are not
    finite and > 0, naming the first bad entry.
    """
    if values is None or isinstance(values, str | bytes):
        raise InputError(f"{name} = {values!r}: expected frequencies in Hz (a number or a "
                         f"sequence of numbers > 0)")
    if is_number(values):
        values = [values]
    try:
        seq = list(values)
    except TypeError:
        raise InputError(f"{name} = {values!r}: expected frequencies in Hz (a number or a "
                         f"sequence of numbers > 0)") from None
    if not seq:
        raise InputError(f"{name}: the frequency list is empty")
    if len(seq) > max_points:
        raise InputError(f"{name}: {len(seq)} frequencies; at most {max_points}")
    out = np.empty(len(seq))
    for i, v in enumerate(seq):
        out[i] = frequency(f"{name}[{i}]", v)
    return out


def choice(name: str, value, allowed) -> str:
    """``value`` if it is one of ``allowed`` (strings)."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise InputError(f"{name} = {value!r} is not known; allowed: {', '.join(allowed)}")
    return value


def options(what: str, given: dict | None, allowed) -> dict:
    """``given`` as a dict whose keys are all in ``allowed``.

    ``what`` names the owner of the options in the message (``"exact solver"``);
    ``allowed`` None checks only that ``given`` is a mapping with string keys.
    """
    if given is None:
        return {}
    if not isinstance(given, dict) or not all(isinstance(k, str) for k in given):
        raise InputError(f"{what} settings = {_short(given)}: expected a mapping of setting "
                         f"names to values")
    if allowed is None:
        return dict(given)
    allowed = sorted(allowed)
    for key in given:
        if key not in allowed:
            import difflib

            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise InputError(f"{what} setting '{key}' is not known{hint} (valid: "
                             f"{', '.join(allowed)})")
    return dict(given)


def range_text(low: float, high: float, low_inclusive: bool = False,
               high_inclusive: bool = False) -> str:
    """``(0, inf)``-style text of a range."""
    lo = "[" if low_inclusive and math.isfinite(low) else "("
    hi = "]" if high_inclusive and math.isfinite(high) else ")"
    return f"{lo}{_g(low)}, {_g(high)}{hi}"


def _g(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:g}"


def flag(name: str, value) -> bool:
    """``value`` if it is a bool (or NumPy bool)."""
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name} = {_short(value)} is not True or False")
    return bool(value)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def state(name: str, value) -> np.ndarray:
    """A joint state: 4 finite numbers (z, z_r, dz/dt, dz_r/dt in m and m/s)."""
    try:
        x = None if isinstance(value, str | bytes) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        x = None
    if x is None or x.shape != (4,) or not np.all(np.isfinite(x)):
        raise InputError(f"{name} = {_short(value)}: expected 4 finite numbers (z, z_r, dz/dt, "
                         "dz_r/dt in m and m/s)")
    return x


def seed(name: str, value) -> int | None:
    """A random seed: None (a fresh design each run) or an integer >= 0 (Python or NumPy).

    Floats and booleans are refused: ``1.5`` has no seed, and ``True`` is not one.
    """
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral) \
            or int(value) < 0:
        none = "" if name.startswith("--") else " (or None: a new random design each run)"
        raise InputError(f"{name} = {_short(value)}: not a seed; allowed: an integer >= 0"
                         f"{none}")
    return int(value)

