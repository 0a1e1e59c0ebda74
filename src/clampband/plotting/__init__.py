"""Figures of clampband's results: a leaf package.

It imports matplotlib and numpy only, never clampband's model, analysis, report or
CLI modules (``tests/test_import_graph.py`` checks it): each function draws the result
object it is given, read through its attributes, and every result's
``plot(ax=None, path=None)`` calls one of them and ends in :func:`common.finish`.
matplotlib is imported inside the functions, so importing this package is cheap.

Modules, named after what they draw: ``common`` (finish, new axes), ``static``
(Fig. 11), ``frf`` (Fig. 13), ``response`` (Figs. 12 and 14), ``branches``
(continued branches), ``attractors`` (bifurcation diagram, basins), ``sine``
(sine-vibration results), ``studies`` (Figs. 15, 16, UQ, grids), ``fe``
(Figs. 7 and 8 analogues).
"""
