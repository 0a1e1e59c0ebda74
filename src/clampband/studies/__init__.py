"""Parameter studies, calibration, uncertainty quantification and their execution.

- :mod:`.features`: the analyses (``sweep``, ``static``, ``steady``) and their features
- :mod:`.runner`: :class:`~.runner.Study`, :func:`~.runner.run_study` -> one Dataset;
  :func:`~.runner.with_structures` puts a payload / adapter structure on every case
- :mod:`.cache`: the per-case disk cache; :mod:`.backends`: serial / Dask execution
- :mod:`.paper_studies`: Figs. 15 and 16; :mod:`.calibration`; :mod:`.uq`

Dask and SALib are optional and imported only where used. See ``docs/studies.md``.
"""
