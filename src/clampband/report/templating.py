"""The report's HTML through Jinja2 templates (``report/templates/*.html.j2``), autoescaped.

Sections give plain text and numbers; the templates escape every value, so a
parameter name or an error message cannot break the page. Only a section's
``body`` (built from :func:`table` and :func:`paragraph`, both escaping) is
inserted as HTML.
"""

from __future__ import annotations

from functools import lru_cache

from markupsafe import Markup, escape


def _last_line(text: str) -> str:
    lines = [ln for ln in str(text).strip().splitlines() if ln.strip()]
    return lines[-1] if lines else str(text)


@lru_cache(maxsize=1)
def environment():
    """The Jinja2 environment of the report templates (loaded once)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("clampband.report", "templates"),
                             autoescape=True, trim_blocks=True, lstrip_blocks=True,
                             undefined=jinja2.StrictUndefined)
    env.filters["last_line"] = _last_line
    return env


def render(name: str, **values) -> str:
    """Render the template ``name`` (e.g. ``"index.html.j2"``) with ``values``."""
    return environment().get_template(name).render(**values)


def table(rows, header, id: str | None = None) -> str:  # noqa: A002  (the HTML attribute)
    """An HTML table of ``rows`` under ``header``; every cell is escaped.

    Returns a plain ``str`` (not ``Markup``), so that sections can join it with their
    other HTML pieces without escaping those.
    """
    macro = environment().get_template("table.html.j2").module.table
    return str(macro([[str(c) for c in r] for r in rows], [str(c) for c in header], id))


def paragraph(text: str) -> str:
    """``<p>text</p>`` with ``text`` escaped (a plain ``str``, see :func:`table`)."""
    return str(Markup("<p>{}</p>").format(text))


__all__ = ["escape", "environment", "paragraph", "render", "table"]
