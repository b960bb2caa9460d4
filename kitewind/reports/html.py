"""Self-contained HTML report: one file, figures embedded as base64 PNG, jinja2 autoescape."""

from __future__ import annotations

from pathlib import Path

import jinja2

from .content import ReportContent

TEMPLATE = "report.html.j2"


def environment() -> jinja2.Environment:
    """The jinja2 environment of the report templates (autoescape on for every template)."""
    return jinja2.Environment(
        loader=jinja2.PackageLoader("kitewind.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=False,
        lstrip_blocks=False,
    )


def render_html(content: ReportContent) -> str:
    """HTML text of a report; every string from a file or the user is escaped."""
    return environment().get_template(TEMPLATE).render(**content.template_context())


def write_html(content: ReportContent, path: str | Path) -> Path:
    """Write the report to ``path`` (UTF-8) and return the path."""
    path = Path(path)
    path.write_text(render_html(content), encoding="utf-8")
    return path
