"""Linear algebra on one BLAS thread, where the matrices are small and the calls many."""

from __future__ import annotations

import threading


class OneBlasThread:
    """Context: scipy's OpenBLAS (the BLAS and LAPACK of the compiled kernels) on one thread.

    The exact kernels' products, the multipliers' LAPACK call and Hill's eigenproblem
    (N ~ 100) are just above OpenBLAS's threading thresholds; its threads then spin
    between calls and, with the sweep threads (or any other process) on the same cores,
    the 50-DOF exact benchmark took 41 s instead of 11 s, and Hill's ``dgeev`` at
    N = 164 took 1.3 s instead of 14 ms on this 2-core machine under load.
    The thread count is set to 1 while any solve of this path runs (a count of the
    active ones, under a lock) and restored after the last; a no-op where the library
    does not export ``scipy_openblas_set_num_threads`` (another BLAS).
    """

    _lock = threading.Lock()
    _active = 0
    _saved = None
    _api = None

    @classmethod
    def _functions(cls):
        """``[(get, set)]`` of scipy's OpenBLAS and of NumPy's (the flip search's eig)."""
        if cls._api is None:
            import ctypes
            import importlib

            cls._api = []
            for module, suffix in (("scipy.linalg.cython_blas", ""),
                                   ("numpy.linalg._umath_linalg", "64_")):
                try:
                    lib = ctypes.CDLL(importlib.import_module(module).__file__)
                    cls._api.append((getattr(lib, f"scipy_openblas_get_num_threads{suffix}"),
                                     getattr(lib, f"scipy_openblas_set_num_threads{suffix}")))
                except (ImportError, OSError, AttributeError):
                    pass
        return cls._api

    def __enter__(self):
        api = self._functions()
        with self._lock:
            if OneBlasThread._active == 0:
                OneBlasThread._saved = [int(get()) for get, _ in api]
                for _, set_ in api:
                    set_(1)
            OneBlasThread._active += 1
        return self

    def __exit__(self, *exc):
        api = self._functions()
        with self._lock:
            OneBlasThread._active -= 1
            if OneBlasThread._active == 0:
                for (_, set_), n in zip(api, OneBlasThread._saved or ()):
                    set_(max(n, 1))
        return False
