"""A self-contained HTML report: one page to look at rather than files to read.

:func:`render` turns a list of sections (headings, paragraphs, tables,
figures, links) into one HTML page with its style sheet inline and every
figure embedded as a base64 PNG (``data:`` URLs), so it opens offline, from
a mail attachment or a CI artefact, with nothing fetched from the network. It
has no JavaScript. Links point only at files beside the page (the
animation).

Sections are plain data, so the studies that fill them
(:func:`drake_ff.output.paper_report.report_sections`) stay free of HTML::

    {"heading": "The paper's claims"}
    {"text": "One paragraph."}
    {"table": {"columns": [...], "rows": [[...], ...], "verdicts": [True, ...]}}
    {"figure": {"png": b"...", "caption": "Fig. 2: ..."}}
    {"link": {"href": "animation.html", "text": "the animation"}}
"""

from __future__ import annotations

import base64
import html
import io
import math

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222;
       line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ddd; }
p.meta { color: #666; font-size: 0.9em; margin-top: 0; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; }
td:first-child, th:first-child { text-align: left; }
td.verdict { font-weight: 600; }
span.holds { color: #0a6b1f; }
span.fails { color: #b00020; }
div.figures { display: grid; grid-template-columns: 1fr 1fr; gap: 1em; }
figure { margin: 0.6em 0; }
figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9em; }
a.animation { font-size: 1.1em; font-weight: 600; }
"""


def png_of(fig, dpi: int = 110) -> bytes:
    """A matplotlib figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def number(value, digits: int = 3) -> str:
    """A number with ``digits`` significant digits ("-" for None, NaN kept)."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}"
    if isinstance(value, list | tuple):
        return ", ".join(number(v, digits) for v in value)
    return str(value)


def _table(spec: dict) -> str:
    cols = "".join(f"<th>{html.escape(str(c))}</th>" for c in spec["columns"])
    verdicts = spec.get("verdicts")
    rows = []
    for k, row in enumerate(spec["rows"]):
        cls = ""
        if verdicts is not None and verdicts[k] is not None:
            cls = ' class="holds"' if verdicts[k] else ' class="fails"'
        cells = []
        for c, value in enumerate(row):
            text = html.escape(value if isinstance(value, str) else number(value))
            last = verdicts is not None and c == len(row) - 1
            cells.append(
                f'<td class="verdict">{_verdict(text)}</td>'
                if last
                else f"<td>{text}</td>"
            )
        rows.append(f"<tr{cls}>{''.join(cells)}</tr>")
    return (
        f"<table><thead><tr>{cols}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
    )


def _verdict(text: str) -> str:
    """Each part of "holds / does not hold" in its own colour."""
    parts = []
    for part in text.split(" / "):
        cls = {"holds": "holds", "does not hold": "fails"}.get(part)
        parts.append(f'<span class="{cls}">{part}</span>' if cls else part)
    return " / ".join(parts)


def _figure(spec: dict) -> str:
    data = base64.b64encode(spec["png"]).decode("ascii")
    caption = html.escape(spec["caption"])
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{caption}">'
        f"<figcaption>{caption}</figcaption></figure>"
    )


def _link(spec: dict) -> str:
    href = spec["href"]
    if "://" in href or href.startswith("//"):
        raise ValueError(f"report links must be local files, not {href!r}")
    return (
        f'<p><a class="animation" href="{html.escape(href)}">'
        f"{html.escape(spec['text'])}</a></p>"
    )


def render(title: str, sections: list[dict], meta: str = "") -> str:
    """The page: ``title``, an optional line of ``meta`` data, the sections."""
    body = []
    in_grid = False
    for s in sections:
        # Consecutive figures share a two-column grid.
        if ("figure" in s) != in_grid:
            body.append('<div class="figures">' if not in_grid else "</div>")
            in_grid = not in_grid
        if "heading" in s:
            body.append(f"<h2>{html.escape(s['heading'])}</h2>")
        elif "text" in s:
            body.append(f"<p>{html.escape(s['text'])}</p>")
        elif "table" in s:
            body.append(_table(s["table"]))
        elif "figure" in s:
            body.append(_figure(s["figure"]))
        elif "link" in s:
            body.append(_link(s["link"]))
        else:
            raise ValueError(f"unknown report section {sorted(s)}")
    if in_grid:
        body.append("</div>")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        + (f'<p class="meta">{html.escape(meta)}</p>' if meta else "")
        + "\n".join(body)
        + "</body></html>\n"
    )
