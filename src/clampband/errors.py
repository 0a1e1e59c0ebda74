"""The errors clampband raises, in one hierarchy.

- :class:`ClampbandError`: the base of every error below (and of every exception
  class in the package).
- :class:`InputError`: bad input (a parameter, a frequency, a file, a setting). The
  message is one line naming the input, its value and what is allowed; the CLI
  prints it and exits with code 2.
- :class:`SolverError`: a numerical failure (divergence, no convergence, a budget
  exhausted), with the :class:`~clampband.solvers.base.Status` of the failure in
  ``status`` where one fits (else None). The message names where it happened; the
  CLI exits with code 1.

:class:`InputError` is also a ``ValueError`` and :class:`SolverError` a
``RuntimeError``, so code that catches the built-in classes keeps working. Any
other exception reaching the CLI (a ``ValueError`` of numpy, say) is an internal
error: exit code 1, not "bad input".
"""

from __future__ import annotations


class ClampbandError(Exception):
    """Base class of every error clampband raises on purpose."""


class InputError(ClampbandError, ValueError):
    """Bad input: one line naming the input, its value and the allowed range."""


class SolverError(ClampbandError, RuntimeError):
    """A numerical failure, with a one-line message naming where it happened.

    Parameters
    ----------
    message : str
        One line: where (frequency, time) and what failed.
    status : clampband.solvers.base.Status or None
        The outcome of the failed computation, where one fits. Stored as given:
        this module imports nothing of the solvers (they import it).
    """

    def __init__(self, message: str = "", status=None):
        super().__init__(message)
        self.status = status  # pickled with the instance's __dict__ (Dask studies)
