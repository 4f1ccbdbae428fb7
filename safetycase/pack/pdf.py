"""The pack as a PDF made with reportlab's platypus (A4 landscape).

Tables repeat their header row on every page, wrap long text (a row taller than a page splits
inside the row), and give identifier columns the width of their longest id so an id is never
wrapped or clipped. Every page has a header (title, document number and revision) and a footer
(software version, audit head, "page x of y"); the document carries Title, Author, Subject and
Keywords. Drawings (GSN modules, fault trees) are laid out by Graphviz and drawn as vectors
(`pack.drawing`), one per page, scaled to fit; their 10 pt text stays at 7 pt or more.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

from hazards.limits import xml_safe
from safetycase.gsn_export import render_layouts
from safetycase.pack import fonts
from safetycase.pack.drawing import XdotDrawing
from safetycase.pack.drawing import size as drawing_size
from safetycase.pack.model import AuditPack, Cell, Figure, Section, Table

PAGE_W, PAGE_H = 842.0, 595.0  # A4 landscape, points
MARGIN = 30.0
FRAME_W = PAGE_W - 2 * MARGIN
FRAME_H = PAGE_H - 2 * MARGIN - 30.0  # header and footer bands
FIGURE_H = FRAME_H - 48.0  # a figure's page less its heading and note
DRAWING_FONT_PT = 10.0  # the font size the Graphviz drawings are laid out with
MIN_FONT_PT = 7.0
TABLE_FONT_PT = 7.0
BAND_COLOUR = {"low": "#C6EFCE", "alarp": "#FFEB9C", "intolerable": "#FFC7CE"}
HEADER_COLOUR = "#DDEBF7"


PAGES = {"a4": (PAGE_W, PAGE_H), "a3": (1191.0, 842.0)}  # landscape; A3 for large drawings


def figure_scale(width: float, height: float, page: str = "a4") -> float:
    """The scale of a drawing on a page: fit the frame, never enlarge."""
    w, h = PAGES[page]
    return min(1.0, (w - 2 * MARGIN) / width, (h - (PAGE_H - FIGURE_H)) / height)


def figure_page(width: float, height: float) -> tuple[str, float]:
    """The page a drawing goes on and its scale: A4 when its text stays at MIN_FONT_PT or more
    there, else the A3 fold-out (drawings are printed on A3 as a matter of course)."""
    scale = figure_scale(width, height)
    if DRAWING_FONT_PT * scale >= MIN_FONT_PT:
        return "a4", scale
    return "a3", figure_scale(width, height, "a3")


def _styles() -> dict[str, Any]:
    from reportlab.lib.styles import ParagraphStyle

    regular, bold = fonts.register()
    base = ParagraphStyle("cell", fontName=regular, fontSize=TABLE_FONT_PT, leading=8.6)
    return {
        "cell": base,
        "cell-any": ParagraphStyle("cell-any", parent=base, wordWrap="CJK"),
        "head": ParagraphStyle("head", parent=base, fontName=bold),
        "body": ParagraphStyle("body", fontName=regular, fontSize=9, leading=11.5),
        "note": ParagraphStyle(
            "note", fontName=regular, fontSize=8, leading=10, textColor="#555555", spaceAfter=4
        ),
        "h1": ParagraphStyle("h1", fontName=bold, fontSize=18, leading=22, spaceAfter=8),
        "h2": ParagraphStyle(
            "h2", fontName=bold, fontSize=12.5, leading=15, spaceBefore=6, spaceAfter=3
        ),
    }


def _text(value: Cell) -> str:
    return "" if value is None else xml_safe(str(value))


class _Layout:
    """Column widths of one table on the frame: ids get their longest id's width, the rest
    share what is left by the table's relative widths."""

    def __init__(self, table: Table, styles: dict[str, Any], width: float = FRAME_W) -> None:
        from reportlab.pdfbase.pdfmetrics import stringWidth

        self.table, self.styles = table, styles
        n = len(table.headers)
        rel = list(table.widths) if len(table.widths) == n else [1.0] * n
        pad = 6.0
        fixed: dict[int, float] = {}
        for col in table.id_columns:
            values = [_text(r[col]) for r in table.rows]
            longest = max((stringWidth(v, fonts.REGULAR, TABLE_FONT_PT) for v in values), default=0)
            head = max(
                stringWidth(w, fonts.BOLD, TABLE_FONT_PT) for w in table.headers[col].split()
            )
            fixed[col] = max(longest, head) + pad
        rest = width - sum(fixed.values())
        share = sum(rel[i] for i in range(n) if i not in fixed) or 1.0
        self.widths = [fixed.get(i, max(rest, 0) * rel[i] / share) for i in range(n)]

    def cell(self, value: Cell, col: int) -> Any:
        """A cell: ids, and text that fits on one line, as plain strings (never wrapped); longer
        text as a wrapping paragraph (broken anywhere when a word is wider than the column)."""
        from reportlab.pdfbase.pdfmetrics import stringWidth
        from reportlab.platypus import Paragraph

        text = _text(value)
        if col in self.table.id_columns:
            return text
        if "\n" not in text and stringWidth(text, fonts.REGULAR, TABLE_FONT_PT) <= (
            self.widths[col] - 6
        ):
            return text
        words = text.split()
        widest = max((stringWidth(w, fonts.REGULAR, TABLE_FONT_PT) for w in words), default=0)
        style = "cell-any" if widest > self.widths[col] - 6 else "cell"
        return Paragraph(escape(text), self.styles[style])

    def flowable(self) -> Any:
        """The table, header row repeated on each page, band cells in their band's colour."""
        from reportlab.lib import colors
        from reportlab.platypus import LongTable, Paragraph, TableStyle

        t = self.table
        head = [Paragraph(escape(h), self.styles["head"]) for h in t.headers]
        body = [[self.cell(v, c) for c, v in enumerate(row)] for row in t.rows]
        data = [head, *body] if body else [head, ["(none)", *([""] * (len(head) - 1))]]
        commands: list[tuple[Any, ...]] = [
            ("FONT", (0, 0), (-1, -1), fonts.REGULAR, TABLE_FONT_PT),
            ("GRID", (0, 0), (-1, -1), 0.4, colors.HexColor("#999999")),
            ("BACKGROUND", (0, 0), (-1, 0), colors.HexColor(HEADER_COLOUR)),
            ("VALIGN", (0, 0), (-1, -1), "TOP"),
            ("LEFTPADDING", (0, 0), (-1, -1), 3),
            ("RIGHTPADDING", (0, 0), (-1, -1), 3),
            ("TOPPADDING", (0, 0), (-1, -1), 2),
            ("BOTTOMPADDING", (0, 0), (-1, -1), 2),
        ]
        if t.band_column is not None:
            for r, code in enumerate(t.band_codes, start=1):
                if code in BAND_COLOUR:
                    cell = (t.band_column, r)
                    commands.append(("BACKGROUND", cell, cell, colors.HexColor(BAND_COLOUR[code])))
        return LongTable(
            data,
            colWidths=self.widths,
            repeatRows=1,
            splitInRow=1,
            style=TableStyle(commands),
            hAlign="LEFT",
        )


def _table_story(table: Table, styles: dict[str, Any]) -> list[Any]:
    from reportlab.platypus import Paragraph

    return [
        Paragraph(escape(table.title), styles["h2"]),
        Paragraph(escape(xml_safe(table.note)), styles["note"]),
        _Layout(table, styles).flowable(),
    ]


def _section_story(section: Section, styles: dict[str, Any]) -> list[Any]:
    from reportlab.platypus import Paragraph

    story: list[Any] = [Paragraph(escape(section.title), styles["h2"])]
    if section.note:
        story.append(Paragraph(escape(xml_safe(section.note)), styles["note"]))
    if section.lines:
        story.append(_key_values(section.lines, styles))
    if section.table is not None:
        story.append(_Layout(section.table, styles).flowable())
    return story


def _key_values(lines: Sequence[tuple[str, str]], styles: dict[str, Any]) -> Any:
    """Key/value lines as a two-column table without header, values wrapping."""
    from reportlab.lib import colors
    from reportlab.platypus import LongTable, Paragraph, TableStyle

    data = [
        [Paragraph(escape(k), styles["head"]), Paragraph(escape(_text(v)), styles["cell"])]
        for k, v in lines
    ]
    return LongTable(
        data,
        colWidths=[150.0, FRAME_W - 150.0],
        splitInRow=1,
        hAlign="LEFT",
        style=TableStyle(
            [
                ("GRID", (0, 0), (-1, -1), 0.4, colors.HexColor("#BBBBBB")),
                ("VALIGN", (0, 0), (-1, -1), "TOP"),
                ("BACKGROUND", (0, 0), (0, -1), colors.HexColor("#F2F2F2")),
            ]
        ),
    )


def _figure_story(figure: Figure, graph: dict[str, Any], styles: dict[str, Any]) -> list[Any]:
    from reportlab.platypus import NextPageTemplate, PageBreak, Paragraph

    page, scale = figure_page(*drawing_size(graph))
    note = f"Drawn at {scale:.0%} ({DRAWING_FONT_PT * scale:.1f} pt text) on {page.upper()}." + (
        f" {figure.caption}" if figure.caption else ""
    )
    return [
        NextPageTemplate(page),
        PageBreak(),
        Paragraph(escape(figure.title), styles["h2"]),
        Paragraph(escape(note), styles["note"]),
        XdotDrawing(graph, scale),
        NextPageTemplate("a4"),
    ]


def _cover_story(pack: AuditPack, styles: dict[str, Any]) -> list[Any]:
    from reportlab.platypus import Paragraph

    story: list[Any] = [
        Paragraph(escape(pack.title), styles["h1"]),
        _key_values(pack.cover, styles),
    ]
    for section in pack.front:
        story += _section_story(section, styles)
    return story


def _page_furniture(pack: AuditPack) -> Any:
    """The canvas class that draws header and footer, with "page x of y" once y is known."""
    from reportlab.pdfgen.canvas import Canvas

    header_left = f"riseguard audit pack — {pack.document_number}"
    header_right = f"{pack.reference} · generated {pack.generated_at[:10]}"
    footer_left = (
        f"software {pack.software_version} · audit head #{pack.head[0]} {pack.head[1][:12]}"
    )

    class PackCanvas(Canvas):  # type: ignore[misc]
        """Keeps each page until the end, then draws the furniture with the page count."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self._pages: list[dict[str, Any]] = []

        def showPage(self) -> None:  # noqa: N802 (reportlab's name)
            self._pages.append(dict(self.__dict__))
            self._startPage()

        def save(self) -> None:
            total = len(self._pages)
            for state in self._pages:
                self.__dict__.update(state)
                self._furniture(total)
                super().showPage()
            super().save()

        def _furniture(self, total: int) -> None:
            self.saveState()
            self.setFont(fonts.REGULAR, 8)
            self.setFillColorRGB(0.33, 0.33, 0.33)
            width, height = self._pagesize
            top, bottom = height - MARGIN + 8, MARGIN - 14
            self.drawString(MARGIN, top, header_left)
            self.drawRightString(width - MARGIN, top, header_right)
            self.line(MARGIN, top - 4, width - MARGIN, top - 4)
            self.line(MARGIN, bottom + 10, width - MARGIN, bottom + 10)
            self.drawString(MARGIN, bottom, footer_left)
            self.drawRightString(width - MARGIN, bottom, f"page {self._pageNumber} of {total}")
            self.restoreState()

    return PackCanvas


def write_pdf(
    pack: AuditPack,
    path: Path,
    fallback_png: Path | None = None,
    layouts: Sequence[dict[str, Any]] | None = None,
) -> None:
    """Write the pack as a PDF into `path` (the caller makes the write atomic); `layouts` are
    the figures' Graphviz layouts when already made (else laid out here)."""
    from reportlab.platypus import Frame, Image, PageBreak, PageTemplate
    from reportlab.platypus.doctemplate import BaseDocTemplate

    class PackDocument(BaseDocTemplate):  # type: ignore[misc]
        """Each section heading becomes an entry of the PDF's outline (bookmarks)."""

        def afterFlowable(self, flowable: Any) -> None:  # noqa: N802 (reportlab's name)
            if getattr(flowable, "style", None) is not None and flowable.style.name == "h2":
                key = f"s{id(flowable)}"
                self.canv.bookmarkPage(key)
                self.canv.addOutlineEntry(flowable.getPlainText(), key, level=0)

    styles = _styles()
    doc = PackDocument(
        str(path),
        pagesize=(PAGE_W, PAGE_H),
        leftMargin=MARGIN,
        rightMargin=MARGIN,
        topMargin=MARGIN + 15,
        bottomMargin=MARGIN + 15,
        title=pack.title,
        author=", ".join(dict.fromkeys(s.names for s in pack.sign_off[:1])) or pack.generated_by,
        subject=f"{pack.reference}: ISO 12100 / ISO 13482 risk assessment, ISO 13849-1 safety "
        f"functions and GSN safety case, software {pack.software_version}",
        creator="riseguard (reportlab)",
        keywords=f"{pack.document_number}, revision {pack.revision}, risk assessment, safety case",
    )
    doc.addPageTemplates(
        [
            PageTemplate(
                id=name,
                pagesize=(w, h),
                frames=[Frame(MARGIN, MARGIN + 15, w - 2 * MARGIN, h - 2 * MARGIN - 30)],
            )
            for name, (w, h) in PAGES.items()
        ]
    )
    story = _cover_story(pack, styles)
    if layouts is None:
        layouts = render_layouts([f.dot for f in pack.figures])
    graphs = dict(zip(pack.figures, layouts, strict=True))
    for table in pack.tables:
        story += [PageBreak(), *_table_story(table, styles)]
        if table.name == "Fault trees":
            for figure in (f for f in pack.figures if f.fault_tree):
                story += _figure_story(figure, graphs[figure], styles)
    for figure in (f for f in pack.figures if not f.fault_tree):
        story += _figure_story(figure, graphs[figure], styles)
    if not pack.figures and fallback_png is not None:
        image = Image(str(fallback_png))
        scale = min(FRAME_W / image.drawWidth, FIGURE_H / image.drawHeight, 1.0)
        image.drawWidth, image.drawHeight = image.drawWidth * scale, image.drawHeight * scale
        story += [PageBreak(), image]
    doc.build(story, canvasmaker=_page_furniture(pack))
