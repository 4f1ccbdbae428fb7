"""The pack as one self-contained HTML file: cover and front matter, every table, the
safety-case diagram and the fault trees embedded as SVG data.

Identifiers sit in cells that never wrap (`HZ-001` stays whole); the row of each hazard,
evidence record, safety function and failure mode carries its id as anchor, so gsn2x's `url`
links (`audit-pack.html#EV-0003`) land on it. Printing uses CSS paged media: A4 landscape,
header rows repeated, each table from a new page.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Sequence
from pathlib import Path

from hazards.limits import xml_safe
from safetycase.gsn_export import render_svgs
from safetycase.pack.model import AuditPack, Figure, Section, Table

_CSS = """
body { font-family: Helvetica, Arial, sans-serif; margin: 2em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { margin-top: 2em; border-bottom: 2px solid #ccd; }
table { border-collapse: collapse; width: 100%; font-size: 12px; }
th, td { border: 1px solid #bbb; padding: 3px 5px; vertical-align: top; text-align: left; }
th { background: #ddebf7; }
td.id, span.nw { white-space: nowrap; }
table.cover td:first-child { font-weight: bold; width: 14em; }
td.low { background: #c6efce; } td.alarp { background: #ffeb9c; }
td.intolerable { background: #ffc7ce; }
.intact { background: #c6efce; } .broken { background: #ffc7ce; }
.note { color: #555; font-size: 12px; }
.diagram img { max-width: 100%; border: 1px solid #ccc; }
header.doc { display: flex; justify-content: space-between; color: #555; font-size: 12px; }
@page { size: A4 landscape; margin: 12mm; }
@media print {
  body { margin: 0; } h2 { page-break-before: always; } thead { display: table-header-group; }
  tr { page-break-inside: avoid; }
}
"""


def _anchor(name: str) -> str:
    return name.lower().replace(" ", "-")


_ID_IN_TEXT = re.compile(r"\b[A-Z]{2,}-[0-9]{3,}(?:/C-[0-9]{4,})?\b|\bSF-[A-Z]+\b")


def _text(text: str) -> str:
    """Escaped text whose ids (`HZ-001`, `HZ-001:C2`, `EV-0003`, `SF-SYNC`) never break at
    their hyphen: each sits in a span that does not wrap (the text itself is unchanged)."""
    return _ID_IN_TEXT.sub(
        lambda m: f'<span class="nw">{m.group()}</span>', html.escape(xml_safe(text))
    )


def _cell(text: str, classes: list[str], anchor: str | None = None) -> str:
    cls = f' class="{" ".join(classes)}"' if classes else ""
    ident = f' id="{html.escape(anchor)}"' if anchor else ""
    body = html.escape(xml_safe(text)) if "id" in classes else _text(text)
    return f"<td{cls}{ident}>{body}</td>"


def _grid(table: Table, anchors: set[str] | None = None) -> str:
    """The table's rows: ids in cells that never wrap, bands coloured, first ids anchored."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.headers)
    body = []
    for r, row in enumerate(table.rows):
        code = table.band_codes[r] if table.band_codes else None
        cells = []
        for i, value in enumerate(row):
            text = "" if value is None else str(value)
            classes = ["id"] if i in table.id_columns else []
            if i == table.band_column and code:
                classes.append(code)
            anchor = None
            if i == table.anchor_column and anchors is not None and text and text not in anchors:
                anchors.add(text)
                anchor = text
            cells.append(_cell(text, classes, anchor))
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _table(table: Table, anchors: set[str]) -> str:
    note = f'<p class="note">{html.escape(xml_safe(table.note))}</p>' if table.note else ""
    return f'<h2 id="{_anchor(table.name)}">{html.escape(table.title)}</h2>{note}' + _grid(
        table, anchors
    )


def _section(section: Section) -> str:
    parts = [f'<h3 id="{_anchor(section.name)}">{html.escape(section.title)}</h3>']
    if section.note:
        parts.append(f'<p class="note">{html.escape(xml_safe(section.note))}</p>')
    if section.lines:
        rows = "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(xml_safe(v))}</td></tr>"
            for k, v in section.lines
        )
        parts.append(f'<table class="cover">{rows}</table>')
    if section.table is not None:
        parts.append(_grid(section.table))
    return "".join(parts)


def _svg_img(svg: str, alt: str) -> str:
    data = base64.b64encode(svg.encode("utf-8")).decode()
    source = f"data:image/svg+xml;base64,{data}"
    return f'<div class="diagram"><img alt="{html.escape(alt)}" src="{source}"></div>'


def write_html(
    pack: AuditPack, path: Path, case_svg: Path, tree_svgs: Sequence[str] | None = None
) -> None:
    """Write the HTML file into `path` (the caller makes the write atomic); `tree_svgs` are the
    fault trees drawn when already made (else drawn here)."""
    rows = []
    for key, value in pack.cover:
        cls = ""
        if key == "Audit chain":
            cls = ' class="intact"' if pack.audit.intact else ' class="broken"'
        cell = html.escape(xml_safe(value))
        rows.append(f"<tr><td>{html.escape(key)}</td><td{cls}>{cell}</td></tr>")
    toc = " · ".join(f'<a href="#{_anchor(t.name)}">{html.escape(t.name)}</a>' for t in pack.tables)
    anchors: set[str] = set()
    trees: list[Figure] = [f for f in pack.figures if f.fault_tree]
    tree_html = "".join(
        f"<h3>{html.escape(f.title)}</h3>{_svg_img(svg, f.title)}"
        for f, svg in zip(
            trees,
            render_svgs([f.dot for f in trees]) if tree_svgs is None else tree_svgs,
            strict=True,
        )
    )
    tables = "".join(
        _table(t, anchors) + (tree_html if t.name == "Fault trees" else "") for t in pack.tables
    )
    case = case_svg.read_text(encoding="utf-8")
    doc = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(pack.title)} — {html.escape(pack.reference)}</title>"
        f'<meta name="author" content="{html.escape(pack.sign_off[0].names)}">'
        f'<meta name="description" content="{html.escape(pack.reference)}">'
        f"<style>{_CSS}</style></head><body>"
        f'<header class="doc"><span>riseguard audit pack — {html.escape(pack.document_number)}'
        f"</span><span>{html.escape(pack.reference)}</span></header>"
        f"<h1>{html.escape(pack.title)}</h1>"
        f'<section id="cover"><table class="cover">{"".join(rows)}</table>'
        + "".join(_section(s) for s in pack.front)
        + "</section>"
        f'<p class="note">{toc} · <a href="#safety-case">Safety case</a></p>'
        + tables
        + '<h2 id="safety-case">Safety case (GSN)</h2>'
        + _svg_img(case, "safety case diagram")
        + "</body></html>\n"
    )
    path.write_text(doc, encoding="utf-8")
