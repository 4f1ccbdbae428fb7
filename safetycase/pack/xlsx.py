"""The pack as a workbook (openpyxl): the cover with the front matter, one sheet per table, and
the safety case element by element (the drawings are in the PDF and safety-case.svg).

Each sheet prints landscape one page wide, repeats its header row (print titles), and has a
header (document number, revision, sheet) and a footer (software version, "Page x of y"). R is
a formula of the row's score cells built from the method's formula, so a reviewer who changes
a score sees R follow; bands are written by their labels.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from hazards.limits import xml_safe
from hazards.method import RiskMethod
from safetycase.pack.model import AuditPack, Cell, Section, Table

BAND_FILL = {"low": "C6EFCE", "alarp": "FFEB9C", "intolerable": "FFC7CE"}
HEADER_ROW = 4
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def risk_formula(method: RiskMethod, cells: dict[str, str]) -> str:
    """The method's formula over cell references: `S * (F + Ps + A)` → `=I5*(J5+K5+L5)`."""
    expression = _NAME.sub(lambda m: cells[m.group()], method.formula)
    return "=" + expression.replace(" ", "")


def _xml_cell(item: Cell) -> Cell:
    """A cell value XML can hold (text from legacy rows may carry U+FFFF and the like)."""
    return xml_safe(item) if isinstance(item, str) else item


def _print_setup(ws: Any, pack: AuditPack, title_rows: str | None) -> None:
    """Landscape A4 one page wide, repeated header row, header and footer on every page."""
    ws.page_setup.orientation = "landscape"
    ws.page_setup.paperSize = ws.PAPERSIZE_A4
    ws.sheet_properties.pageSetUpPr.fitToPage = True
    ws.page_setup.fitToWidth = 1
    ws.page_setup.fitToHeight = 0
    if title_rows:
        ws.print_title_rows = title_rows
    ws.oddHeader.left.text = f"riseguard audit pack — {pack.reference}"
    ws.oddHeader.right.text = "&A"
    ws.oddFooter.left.text = f"software {pack.software_version}"
    ws.oddFooter.right.text = "Page &P of &N"


def _named_styles(wb: Any) -> None:
    """The cell styles of the pack, registered once (a named style per cell is fast to set,
    a fresh Alignment per cell is not)."""
    from openpyxl.styles import Alignment, Font, NamedStyle, PatternFill

    wb.add_named_style(NamedStyle("pack-text", alignment=Alignment(wrap_text=True, vertical="top")))
    wb.add_named_style(NamedStyle("pack-id", alignment=Alignment(wrap_text=False, vertical="top")))
    wb.add_named_style(
        NamedStyle(
            "pack-head",
            font=Font(bold=True),
            fill=PatternFill("solid", fgColor="DDEBF7"),
            alignment=Alignment(wrap_text=True, vertical="top"),
        )
    )
    for code, colour in BAND_FILL.items():
        wb.add_named_style(
            NamedStyle(
                f"pack-band-{code}",
                fill=PatternFill("solid", fgColor=colour),
                alignment=Alignment(wrap_text=True, vertical="top"),
            )
        )


def _write_table(ws: Any, table: Table, top: int, method: RiskMethod | None) -> int:
    """Write a table from row `top` (its header row); the next free row."""
    from openpyxl.utils import get_column_letter

    for col, header in enumerate(table.headers, start=1):
        ws.cell(row=top, column=col, value=header).style = "pack-head"
    keys = [s.key for s in method.scales] if method else []
    letters = [get_column_letter(c + 1) for c in range(len(table.headers))]
    for r, row in enumerate(table.rows, start=top + 1):
        code = table.band_codes[r - top - 1] if table.band_codes else None
        for c, item in enumerate(row):
            value = _xml_cell(item)
            if c == table.risk_column and method is not None and item is not None:
                refs = {
                    k: f"{letters[sc]}{r}" for k, sc in zip(keys, table.score_columns, strict=True)
                }
                value = risk_formula(method, refs)
            cell = ws.cell(row=r, column=c + 1, value=value)
            if c == table.band_column and code in BAND_FILL:
                cell.style = f"pack-band-{code}"
            else:
                cell.style = "pack-id" if c in table.id_columns else "pack-text"
    return top + len(table.rows) + 1


def _widths(ws: Any, table: Table) -> None:
    from openpyxl.utils import get_column_letter

    for col, header in enumerate(table.headers, start=1):
        longest = max(
            [len(header), *(len(str(row[col - 1] or "")) for row in table.rows)], default=8
        )
        ws.column_dimensions[get_column_letter(col)].width = min(max(6, longest + 2), 60)


def _section(ws: Any, section: Section, row: int) -> int:
    from openpyxl.styles import Alignment, Font

    ws.cell(row=row, column=1, value=section.title).font = Font(bold=True, size=12)
    row += 1
    if section.note:
        ws.cell(row=row, column=1, value=xml_safe(section.note)).alignment = Alignment(
            wrap_text=True, vertical="top"
        )
        ws.merge_cells(start_row=row, start_column=1, end_row=row, end_column=5)
        row += 1
    for key, value in section.lines:
        ws.cell(row=row, column=1, value=key).font = Font(bold=True)
        ws.cell(row=row, column=2, value=xml_safe(value)).alignment = Alignment(wrap_text=True)
        row += 1
    if section.table is not None:
        row = _write_table(ws, section.table, row, None)
    return row + 1


def _cover(wb: Any, pack: AuditPack) -> None:
    from openpyxl.styles import Alignment, Font, PatternFill

    cover = wb.active
    cover.title = "Cover"
    cover["A1"] = pack.title
    cover["A1"].font = Font(bold=True, size=16)
    row = 3
    for key, value in pack.cover:
        cover.cell(row=row, column=1, value=key).font = Font(bold=True)
        cell = cover.cell(row=row, column=2, value=xml_safe(value))
        cell.alignment = Alignment(wrap_text=True, vertical="top")
        if key == "Audit chain":
            cell.fill = PatternFill("solid", fgColor="C6EFCE" if pack.audit.intact else "FFC7CE")
        row += 1
    row += 1
    for section in pack.front:
        row = _section(cover, section, row)
    cover.column_dimensions["A"].width = 28
    cover.column_dimensions["B"].width = 60
    for letter in "CDE":
        cover.column_dimensions[letter].width = 30
    _print_setup(cover, pack, None)


def write_xlsx(pack: AuditPack, path: Path) -> None:
    """Write the workbook into `path` (the caller makes the write atomic)."""
    from openpyxl import Workbook
    from openpyxl.styles import Font
    from openpyxl.utils import get_column_letter

    wb = Workbook()
    _named_styles(wb)
    _cover(wb, pack)
    for table in (*pack.tables, pack.elements):
        ws = wb.create_sheet(table.name)
        ws["A1"] = table.title
        ws["A1"].font = Font(bold=True, size=13)
        ws["A2"] = xml_safe(table.note)
        method = pack.method if table.risk_column is not None else None
        _write_table(ws, table, HEADER_ROW, method)
        _widths(ws, table)
        ws.freeze_panes = f"A{HEADER_ROW + 1}"
        _print_setup(ws, pack, f"{HEADER_ROW}:{HEADER_ROW}")
        if table.rows:
            last = get_column_letter(len(table.headers))
            ws.auto_filter.ref = f"A{HEADER_ROW}:{last}{len(table.rows) + HEADER_ROW}"
    wb.save(path)
