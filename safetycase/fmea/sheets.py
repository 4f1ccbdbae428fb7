"""FMEA worksheets in CSV and XLSX: read whole or refused with the row and column, written safe.

Columns (the header row names them; order is free on reading): id, item, function,
failure_mode, local_effect, end_effect, cause, S, O, D, safety_function, diagnostic_coverage
(0-1 or a percentage like 90%), hazards (ids separated by spaces or commas), actions (one per
line: `text | owner | status`), example (yes/no). Written sheets add RPN and AP, computed from
S, O and D by the method; on reading they are ignored (a priority is never typed in).

A CSV cell that a spreadsheet would run as a formula (starting `=`, `+`, `-`, `@`, tab or CR) is
written with a leading `'`, which reading removes again, so a worksheet round-trips and opening
its CSV never runs anything.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from hazards.sheets import neutralise, restore
from safetycase.fmea.errors import FmeaError
from safetycase.fmea.method import FmeaMethod
from safetycase.fmea.worksheet import Action, FailureMode, Worksheet, check_unique

COLUMNS = (
    "id",
    "item",
    "function",
    "failure_mode",
    "local_effect",
    "end_effect",
    "cause",
    "S",
    "O",
    "D",
    "safety_function",
    "diagnostic_coverage",
    "hazards",
    "actions",
    "example",
)
COMPUTED = ("RPN", "AP")  # written, ignored on reading
_FIELD_OF = {"S": "severity", "O": "occurrence", "D": "detection"}
_COLUMN_OF = {v: k for k, v in _FIELD_OF.items()}
MAX_ROWS = 10_000


def _actions_cell(actions: Iterable[Action]) -> str:
    return "\n".join(f"{a.text} | {a.owner} | {a.status.value}" for a in actions)


def _parse_actions(text: str, where: str) -> list[dict[str, str]]:
    out = []
    for n, line in enumerate(x for x in text.splitlines() if x.strip()):
        parts = [p.strip() for p in line.split("|")]
        if len(parts) not in (2, 3):
            raise FmeaError(
                f"{where}, action {n + 1}: expected `text | owner | status`, got {line!r}"
            )
        entry = {"text": parts[0], "owner": parts[1]}
        if len(parts) == 3 and parts[2]:
            entry["status"] = parts[2]
        out.append(entry)
    return out


def _coverage(text: str, where: str) -> float | None:
    text = text.strip()
    if not text:
        return None
    try:
        return float(text[:-1]) / 100.0 if text.endswith("%") else float(text)
    except ValueError:
        raise FmeaError(f"{where}: expected a fraction 0-1 or a percentage like 90%") from None


def _rating(text: str, where: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise FmeaError(f"{where}: expected a whole number 1-10, got {text!r}") from None


def _row_data(cells: dict[str, str], where: str) -> dict[str, Any]:
    """The model's fields from one row's cells (text already un-neutralised)."""
    data: dict[str, Any] = {c: cells.get(c, "").strip() for c in COLUMNS[:7]}
    for col, field in _FIELD_OF.items():
        data[field] = _rating(cells.get(col, ""), f"{where}, column {col}")
    sf = cells.get("safety_function", "").strip()
    data["safety_function"] = sf or None
    data["diagnostic_coverage"] = _coverage(
        cells.get("diagnostic_coverage", ""), f"{where}, column diagnostic_coverage"
    )
    hazards = cells.get("hazards", "").replace(",", " ").split()
    data["hazards"] = tuple(hazards)
    data["actions"] = _parse_actions(cells.get("actions", ""), f"{where}, column actions")
    example = cells.get("example", "").strip().lower()
    if example not in ("", "yes", "no", "true", "false"):
        raise FmeaError(f"{where}, column example: expected yes or no, got {example!r}")
    data["example"] = example in ("yes", "true")
    return data


def _column_of(loc: tuple[int | str, ...]) -> str:
    field = str(loc[0]) if loc else "?"
    return _COLUMN_OF.get(field, field)


def _mode(cells: dict[str, str], where: str) -> FailureMode:
    data = _row_data(cells, where)
    try:
        return FailureMode.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise FmeaError(f"{where}, column {_column_of(err['loc'])}: {err['msg']}") from None


def parse_mode(cells: dict[str, str], where: str) -> FailureMode:
    """One failure mode from its cells by column (FmeaError naming `where` and the column)."""
    return _mode(cells, where)


def mode_cells(m: FailureMode) -> dict[str, str]:
    """The cells of one failure mode by column, as a sheet writes them (no RPN, no AP)."""
    values = _row_cells(m)
    return {c: str(v) for c, v in zip(COLUMNS, values, strict=False)}


def parse_rows(rows: list[list[str]], source: str, method: FmeaMethod) -> Worksheet:
    """A worksheet from a header row and data rows (FmeaError naming row and column)."""
    if not rows:
        raise FmeaError(f"{source}: expected a header row naming the columns, got an empty sheet")
    header = [h.strip() for h in rows[0]]
    unknown = [h for h in header if h and h not in COLUMNS and h not in COMPUTED]
    if unknown:
        raise FmeaError(f"{source}: row 1: unknown column {unknown[0]!r} (expected {COLUMNS})")
    missing = [c for c in COLUMNS[:10] if c not in header]
    if missing:
        raise FmeaError(f"{source}: row 1: missing column {missing[0]!r}")
    if len(rows) - 1 > MAX_ROWS:
        raise FmeaError(f"{source}: expected at most {MAX_ROWS} failure modes")
    modes = []
    for number, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) > len(header):
            raise FmeaError(f"{source}: row {number}: more cells than the header has columns")
        cells = {h: restore(v) for h, v in zip(header, row, strict=False) if h}
        modes.append(_mode(cells, f"{source}: row {number}"))
    check_unique(modes, source)
    return Worksheet(tuple(modes), method)


def read_worksheet(path: Path, method: FmeaMethod) -> Worksheet:
    """A worksheet from a .csv or .xlsx file."""
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            text = path.read_text(encoding="utf-8-sig")
            return parse_rows(list(csv.reader(io.StringIO(text, newline=""))), str(path), method)
        if suffix == ".xlsx":
            return parse_rows(_xlsx_rows(path), str(path), method)
    except OSError as exc:
        raise FmeaError(f"{path}: cannot be read: {exc.strerror}") from exc
    except UnicodeDecodeError:
        raise FmeaError(f"{path}: expected UTF-8 text") from None
    except csv.Error as exc:
        raise FmeaError(f"{path}: expected CSV: {exc}") from None
    raise FmeaError(f"{path}: expected a .csv or .xlsx file")


def _xlsx_rows(path: Path) -> list[list[str]]:
    from zipfile import BadZipFile

    from openpyxl import load_workbook

    try:
        book = load_workbook(path, read_only=True, data_only=True)
    except (BadZipFile, KeyError, ValueError) as exc:
        raise FmeaError(f"{path}: expected an XLSX workbook: {exc}") from None
    sheet = book.active
    if sheet is None:
        raise FmeaError(f"{path}: expected a worksheet")
    rows = [["" if v is None else str(v) for v in row] for row in sheet.iter_rows(values_only=True)]
    book.close()
    # Ratings stored as numbers come back as "9"; coverage as 0.9: both parse as written.
    return [[c[:-2] if c.endswith(".0") else c for c in row] for row in rows]


def _cells(sheet: Worksheet) -> list[list[str | int | float]]:
    rows: list[list[str | int | float]] = [[*COLUMNS, *COMPUTED]]
    by_id = {r.mode.id: r for r in sheet.rated()}
    for m in sheet.modes:
        rated = by_id[m.id]
        rows.append([*_row_cells(m), rated.rpn, rated.priority.value])
    return rows


def _row_cells(m: FailureMode) -> list[str | int | float]:
    return [
        m.id,
        m.item,
        m.function,
        m.failure_mode,
        m.local_effect,
        m.end_effect,
        m.cause,
        m.severity,
        m.occurrence,
        m.detection,
        m.safety_function.value if m.safety_function else "",
        "" if m.diagnostic_coverage is None else m.diagnostic_coverage,
        " ".join(m.hazards),
        _actions_cell(m.actions),
        "yes" if m.example else "no",
    ]


def worksheet_csv(sheet: Worksheet) -> bytes:
    """The worksheet as CSV bytes (UTF-8), formula-like cells neutralised."""
    out = io.StringIO(newline="")
    writer = csv.writer(out, lineterminator="\r\n")
    for row in _cells(sheet):
        writer.writerow([neutralise(v) if isinstance(v, str) else v for v in row])
    return out.getvalue().encode("utf-8")


def worksheet_xlsx(sheet: Worksheet) -> bytes:
    """The worksheet as an XLSX workbook: text stays text, header frozen and repeated on print."""
    from openpyxl import Workbook

    book = Workbook()
    ws = book.active
    assert ws is not None
    ws.title = "FMEA"
    for r, row in enumerate(_cells(sheet), start=1):
        for c, value in enumerate(row, start=1):
            cell = ws.cell(row=r, column=c, value=value)
            if isinstance(value, str) and value.startswith("="):
                cell.data_type = "s"  # text, never a formula
    ws.freeze_panes = "B2"
    ws.print_title_rows = "1:1"
    footer = ws.oddFooter
    if footer is not None and footer.center is not None:
        footer.center.text = "FMEA — page &P of &N"
    out = io.BytesIO()
    book.save(out)
    return out.getvalue()
