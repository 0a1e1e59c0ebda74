"""The errors clampband raises, in one hierarchy.

- :class:`InputError`: bad input (a parameter, a frequency, a file, a setting). The
  message is one line naming the input, its value and what is allowed; the CLI
  prints it and exits with code 2.
- :class:`SolverError`: a numerical failure (divergence, no convergence, a budget
  exhausted). The message names where it happened; the CLI exits with code 1.

Both derive from :class:`ClampbandError`. :class:`InputError` is also a
``ValueError`` and :class:`SolverError` a ``RuntimeError``, so code that catches
the built-in classes keeps working.
"""

from __future__ import annotations


class ClampbandError(Exception):
    """Base class of every error clampband raises on purpose."""


class InputError(ClampbandError, ValueError):
    """Bad input: one line naming the input, its value and the allowed range."""


class SolverError(ClampbandError, RuntimeError):
    """A numerical failure, with a one-line message naming where it happened."""
