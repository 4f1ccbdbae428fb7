"""Risk sheets: export of the register to CSV, XLSX or JSON, and validated all-or-nothing import.

Exports hold every field and are deterministic (hazards by id, fixed key order, fixed XLSX
timestamps), so export → import into an empty register → export gives the same bytes. An
import reads the whole file, reports every bad cell (file, row, column, what was expected)
and hands the service a plan only when every row is valid.
"""

from __future__ import annotations

import csv
import io
import json
import re
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, Literal

from openpyxl import Workbook, load_workbook
from openpyxl.cell import WriteOnlyCell
from pydantic import BaseModel, ConfigDict, ValidationError

from hazards.errors import InvalidSheet
from hazards.hazard import (
    HAZARD_ID_PATTERN,
    Control,
    Hazard,
    HazardCategory,
    HazardDraft,
    LifecyclePhase,
    Person,
    Signature,
    assess,
)
from hazards.method import RiskMethod
from hazards.repository import Repository
from hazards.rules import status_of

FORMAT = "riseguard-register/1"
SHEET = "register"
AUTHOR_COLUMNS = ("created_by", "created_at", "updated_by", "updated_at")
RECORD_COLUMNS = ("status", "revision", *AUTHOR_COLUMNS, "signatures")
XLSX_EPOCH = "2000-01-01T00:00:00Z"


def columns(method: RiskMethod) -> list[str]:
    """The flat sheet columns for a method, in order (CSV header and XLSX first row)."""
    scales = list(method.columns)
    return [
        "id",
        "title",
        "hazard",
        "situation",
        "harm",
        "persons",
        "phase",
        *scales,
        "initial_risk",
        "initial_band",
        "controls",
        *(f"residual_{c}" for c in scales),
        "residual_risk",
        "residual_band",
        "rationale",
        *RECORD_COLUMNS,
    ]


REQUIRED = ("id", "title", "hazard")
_CATEGORIES = tuple(c.value for c in HazardCategory)
_PHASES = tuple(p.value for p in LifecyclePhase)
_PERSONS = tuple(p.value for p in Person)


def _compact(data: Any) -> str:
    return json.dumps(data, ensure_ascii=False, separators=(",", ":"))


def _dumped(models: Iterable[BaseModel]) -> list[dict[str, Any]]:
    """Controls or signatures as JSON data, keys in field order (as the sheets write them)."""
    return [m.model_dump(mode="json") for m in models]


def _flat(hazard: Hazard, method: RiskMethod) -> dict[str, Any]:
    """One hazard as flat cells (scores and numbers as int, everything else text)."""
    assessment = assess(hazard, method)
    cells: dict[str, Any] = {
        "id": hazard.id,
        "title": hazard.title,
        "hazard": hazard.category.value,
        "situation": hazard.situation,
        "harm": hazard.harm,
        "persons": "; ".join(p.value for p in hazard.persons),
        "phase": hazard.phase.value,
    }
    for scale in method.scales:
        cells[scale.column] = hazard.initial.scores[scale.key]
    cells["initial_risk"] = assessment.initial.risk
    cells["initial_band"] = assessment.initial.band
    cells["controls"] = _compact(_dumped(hazard.controls))
    for scale in method.scales:
        cells[f"residual_{scale.column}"] = (
            hazard.residual.scores[scale.key] if hazard.residual else ""
        )
    cells["residual_risk"] = assessment.residual.risk if assessment.residual else ""
    cells["residual_band"] = assessment.residual.band if assessment.residual else ""
    cells["rationale"] = hazard.rationale
    cells["status"] = hazard.status.value
    cells["revision"] = hazard.revision
    cells["created_by"] = hazard.created_by
    cells["created_at"] = hazard.created_at
    cells["updated_by"] = hazard.updated_by
    cells["updated_at"] = hazard.updated_at
    cells["signatures"] = _compact(_dumped(hazard.signatures))
    return cells


def _entry(hazard: Hazard, method: RiskMethod) -> dict[str, Any]:
    """One hazard as a JSON entry: estimates carry their scores, `risk` and `band`."""
    assessment = assess(hazard, method)

    def estimate(scores: Mapping[str, int], risk: int, band: str) -> dict[str, Any]:
        return {
            **{scale.column: scores[scale.key] for scale in method.scales},
            "risk": risk,
            "band": band,
        }

    return {
        "id": hazard.id,
        "title": hazard.title,
        "hazard": hazard.category.value,
        "situation": hazard.situation,
        "harm": hazard.harm,
        "persons": [p.value for p in hazard.persons],
        "phase": hazard.phase.value,
        "initial": estimate(
            hazard.initial.scores, assessment.initial.risk, assessment.initial.band
        ),
        "controls": _dumped(hazard.controls),
        "residual": estimate(
            hazard.residual.scores, assessment.residual.risk, assessment.residual.band
        )
        if hazard.residual is not None and assessment.residual is not None
        else None,
        "rationale": hazard.rationale,
        "status": hazard.status.value,
        "revision": hazard.revision,
        "created_by": hazard.created_by,
        "created_at": hazard.created_at,
        "updated_by": hazard.updated_by,
        "updated_at": hazard.updated_at,
        "signatures": _dumped(hazard.signatures),
    }


def _fixed_xlsx(data: bytes, stamp: str) -> bytes:
    """Re-pack an XLSX with fixed zip timestamps and document dates, so equal data → equal bytes."""
    source = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as target:
        for info in sorted(source.infolist(), key=lambda i: i.filename):
            content = source.read(info.filename)
            if info.filename == "docProps/core.xml":
                text = content.decode()
                for tag in ("created", "modified"):
                    text = re.sub(
                        rf"(<dcterms:{tag}[^>]*>)[^<]*(</dcterms:{tag}>)",
                        rf"\g<1>{stamp}\g<2>",
                        text,
                    )
                content = text.encode()
            fixed = zipfile.ZipInfo(info.filename, date_time=(2000, 1, 1, 0, 0, 0))
            fixed.compress_type = zipfile.ZIP_DEFLATED
            fixed.external_attr = 0o644 << 16
            target.writestr(fixed, content)
    return out.getvalue()


def _xlsx_cell(sheet: Any, value: Any) -> Any:
    """A value for a write-only sheet: blanks empty, text starting with "=" kept as text."""
    if value == "":
        return None
    if isinstance(value, str) and value.startswith("="):
        cell = WriteOnlyCell(sheet, value=value)
        cell.data_type = "s"  # text, never a formula
        return cell
    return value


def export_sheet(
    hazards: Iterable[Hazard], method: RiskMethod, fmt: Literal["csv", "xlsx", "json"]
) -> bytes:
    """The hazards (by id) as CSV, XLSX or JSON bytes: every field, deterministic."""
    ordered = sorted(hazards, key=lambda h: h.id)
    header = columns(method)
    if fmt == "json":
        document = {
            "format": FORMAT,
            "method": method.id,
            "hazards": [_entry(h, method) for h in ordered],
        }
        return (json.dumps(document, ensure_ascii=False, indent=2) + "\n").encode()
    if fmt == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\r\n")  # RFC 4180; quotes any \r or \n
        writer.writerow(header)
        for h in ordered:
            cells = _flat(h, method)
            writer.writerow([cells[c] for c in header])
        return buffer.getvalue().encode()
    if fmt == "xlsx":
        book = Workbook(write_only=True)
        sheet = book.create_sheet(SHEET)
        sheet.append(header)
        for h in ordered:
            cells = _flat(h, method)
            sheet.append([_xlsx_cell(sheet, cells[c]) for c in header])
        book.properties.creator = "riseguard"
        raw = io.BytesIO()
        book.save(raw)
        stamp = max((h.updated_at for h in ordered), default=XLSX_EPOCH)
        stamp = stamp[:19] + "Z"
        return _fixed_xlsx(raw.getvalue(), stamp)
    raise ValueError(f"unknown export format {fmt!r}: expected csv, xlsx or json")


# --- import ------------------------------------------------------------------------------


class SheetRow(BaseModel):
    """A valid row of an import file: the draft, and the record fields if the file has them."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    label: str
    draft: HazardDraft
    revision: int | None
    record: Hazard | None


class PlanItem(BaseModel):
    """What to do with one valid row: create, edit `current`, or restore `record`."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    draft: HazardDraft
    current: Hazard | None
    record: Hazard | None


Where = Callable[[str], str]


def _text(value: Any) -> str:
    return "" if value is None else str(value)


def _int(value: Any) -> int | None:
    """An integer cell (int, integral float from a spreadsheet, or digits), or None if blank."""
    if value is None or value == "":
        return None
    if isinstance(value, bool):
        raise ValueError
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    text = str(value).strip()
    if re.fullmatch(r"-?[0-9]+", text):
        return int(text)
    raise ValueError


def _json_list(value: Any) -> list[Any]:
    if isinstance(value, list):
        return value
    text = _text(value).strip()
    if not text:
        return []
    parsed = json.loads(text)
    if not isinstance(parsed, list):
        raise ValueError
    return parsed


def _parse(cells: Mapping[str, Any], method: RiskMethod, where: Where) -> SheetRow | str | None:
    """Validate one row; returns the row, or problems joined by newlines, or None if blank."""
    if not any(v if isinstance(v, list) else _text(v).strip() for v in cells.values()):
        return None
    problems: list[str] = []

    def bad(column: str, expected: str, value: Any) -> None:
        problems.append(f"{where(column)}: expected {expected}, got {_text(value)!r}")

    def choice(column: str, values: tuple[str, ...]) -> str:
        """The cell if it is one of `values`, else "" (a value outside them is reported)."""
        value = _text(cells.get(column)).strip()
        if value and value not in values:
            bad(column, f"one of {', '.join(values)}", value)
            return ""
        return value

    for column in REQUIRED:
        if not _text(cells.get(column)).strip():
            bad(column, "a value", cells.get(column))
    data: dict[str, Any] = {
        "id": _text(cells.get("id")).strip(),
        "title": _text(cells.get("title")),
        "situation": _text(cells.get("situation")),
        "harm": _text(cells.get("harm")),
        "rationale": _text(cells.get("rationale")),
    }
    if data["id"] and not re.fullmatch(HAZARD_ID_PATTERN, data["id"]):
        bad("id", "an id like HZ-001 (capitals, a dash, three or more digits)", data["id"])
    if category := choice("hazard", _CATEGORIES):
        data["category"] = category
    persons_raw = cells.get("persons")
    persons = (
        [str(p) for p in persons_raw]
        if isinstance(persons_raw, list)
        else [p.strip() for p in _text(persons_raw).split(";") if p.strip()]
    )
    if persons:
        if any(p not in _PERSONS for p in persons):
            bad("persons", f"'; '-separated {', '.join(_PERSONS)}", persons_raw)
        else:
            data["persons"] = persons
    if phase := choice("phase", _PHASES):
        data["phase"] = phase

    def estimate(prefix: str) -> dict[str, int] | None:
        scores: dict[str, int] = {}
        blank = 0
        for scale in method.scales:
            column = f"{prefix}{scale.column}"
            try:
                value = _int(cells.get(column))
            except ValueError:
                bad(column, f"an integer score, one of {scale.scores}", cells.get(column))
                continue
            if value is None:
                blank += 1
            elif value not in scale.scores:
                bad(column, f"a {scale.name} score, one of {scale.scores}", value)
            else:
                scores[scale.key] = value
        if prefix and blank == len(method.scales):
            return None
        if blank:
            for scale in method.scales:
                if _text(cells.get(f"{prefix}{scale.column}")).strip() == "":
                    bad(f"{prefix}{scale.column}", f"a score, one of {scale.scores}", "")
        return scores if len(scores) == len(method.scales) else None

    initial = estimate("")
    residual = estimate("residual_")
    for name, scores in (("initial", initial), ("residual", residual)):
        if scores is None:
            continue
        computed = method.score(scores)
        for suffix, want in (("risk", str(computed.risk)), ("band", computed.band)):
            column = f"{name}_{suffix}"
            given = _text(cells.get(column)).strip()
            if given.endswith(".0"):
                given = given[:-2]
            if given and given != want:
                bad(column, f"{want} (computed from the scores) or blank", cells.get(column))
    if initial is not None:
        data["initial"] = {"scores": initial}
    if residual is not None:
        data["residual"] = {"scores": residual}
    try:
        controls = _json_list(cells.get("controls"))
        data["controls"] = [Control.model_validate(c) for c in controls]
    except (ValueError, ValidationError, TypeError):
        bad(
            "controls",
            'a JSON list of {"step": design|safeguard|information, "description", '
            '"safety_function": "SF-…" or null, "verification"}',
            cells.get("controls"),
        )
    draft: HazardDraft | None = None
    if not problems:
        try:
            draft = HazardDraft.model_validate(data)
        except ValidationError as exc:
            for error in exc.errors():
                bad(".".join(str(p) for p in error["loc"]), error["msg"], error.get("input"))
    revision: int | None = None
    try:
        revision = _int(cells.get("revision"))
        if revision is not None and revision < 1:
            raise ValueError
    except ValueError:
        bad("revision", "a revision number ≥ 1 or blank", cells.get("revision"))
    record = None
    record_given = any(_text(cells.get(c)).strip() for c in AUTHOR_COLUMNS)
    if draft is not None and revision is not None and record_given and not problems:
        record = _record(draft, revision, cells, bad)
    if problems:
        return "\n".join(problems)
    assert draft is not None
    return SheetRow(label=where("id"), draft=draft, revision=revision, record=record)


def _record(
    draft: HazardDraft, revision: int, cells: Mapping[str, Any], bad: Callable[..., None]
) -> Hazard | None:
    """The stored record a row describes (for restoring into a register that lacks it)."""
    try:
        signatures = [Signature.model_validate(s) for s in _json_list(cells.get("signatures"))]
    except (ValueError, ValidationError, TypeError):
        bad("signatures", "a JSON list of signatures", cells.get("signatures"))
        return None
    for column in AUTHOR_COLUMNS:
        if not _text(cells.get(column)).strip():
            bad(column, "a value (the record being restored)", cells.get(column))
            return None
    status = status_of(revision, signatures)
    given = _text(cells.get("status")).strip()
    if given and given != status.value:
        bad("status", f"{status.value} (follows from the signatures)", given)
        return None
    for s in signatures:
        if s.revision == revision and s.digest != draft.digest():
            bad("signatures", f"signatures of revision {revision} to match its content", "")
            return None
    return Hazard.model_validate(
        {
            **draft.model_dump(),
            "revision": revision,
            "status": status,
            "created_by": _text(cells["created_by"]),
            "created_at": _text(cells["created_at"]),
            "updated_by": _text(cells["updated_by"]),
            "updated_at": _text(cells["updated_at"]),
            "signatures": signatures,
        }
    )


def _flat_entry(entry: Mapping[str, Any], method: RiskMethod) -> dict[str, Any]:
    """A JSON entry flattened to sheet cells (estimates spread into score columns)."""
    cells: dict[str, Any] = {k: v for k, v in entry.items() if k not in ("initial", "residual")}
    for name, prefix in (("initial", ""), ("residual", "residual_")):
        block = entry.get(name)
        if isinstance(block, dict):
            for scale in method.scales:
                cells[f"{prefix}{scale.column}"] = block.get(scale.column)
            cells[f"{name}_risk"] = block.get("risk")
            cells[f"{name}_band"] = block.get("band")
    return cells


def _json_column(column: str, method: RiskMethod) -> str:
    """The JSON field a flat column came from (for messages)."""
    for scale in method.scales:
        if column == scale.column:
            return f"initial.{column}"
        if column == f"residual_{scale.column}":
            return f"residual.{scale.column}"
    if column.startswith(("initial_", "residual_")):
        return column.replace("_", ".", 1)
    return column


def _row_at(name: str, number: int) -> Where:
    """Where a CSV/XLSX cell is: file, row (header is row 1), column."""
    return lambda column: f"{name}: row {number}, column {column}"


def _entry_at(name: str, number: int, method: RiskMethod) -> Where:
    """Where a JSON field is: file, entry (from 1), field path."""
    return lambda column: f"{name}: entry {number}, field {_json_column(column, method)}"


def read_sheet(path: Path, method: RiskMethod) -> tuple[list[SheetRow], list[str]]:
    """Read and validate every row of a CSV, XLSX or JSON file: (valid rows, problems)."""
    name = str(path)
    if not path.is_file():
        return [], [f"{name}: no such file"]
    suffix = path.suffix.lower()
    expected = columns(method)
    raw: list[tuple[Where, dict[str, Any]]] = []
    problems: list[str] = []
    if suffix in (".csv", ".xlsx"):
        if suffix == ".csv":
            try:  # decoded without newline translation: a "\r" inside a cell is kept
                text = path.read_bytes().decode("utf-8-sig")
            except UnicodeDecodeError as exc:
                return [], [f"{name}: expected UTF-8 text ({exc.reason} at byte {exc.start})"]
            table: list[list[Any]] = list(csv.reader(io.StringIO(text, newline="")))
        else:
            try:
                book = load_workbook(path, read_only=True, data_only=True)
            except (zipfile.BadZipFile, OSError, KeyError, ValueError) as exc:
                return [], [f"{name}: expected an .xlsx workbook ({exc})"]
            sheet = book[SHEET] if SHEET in book.sheetnames else book.worksheets[0]
            table = [list(r) for r in sheet.iter_rows(values_only=True)]
            book.close()
        if not table:
            return [], [f"{name}: row 1: expected a header row with {', '.join(REQUIRED)}"]
        header = [_text(h).strip() for h in table[0]]
        for index, column in enumerate(header, start=1):
            if column and column not in expected:
                problems.append(
                    f"{name}: row 1, column {index}: unknown column {column!r} "
                    f"(expected some of: {', '.join(expected)})"
                )
        missing = [c for c in (*REQUIRED, *method.columns) if c not in header]
        if missing:
            problems.append(f"{name}: row 1: missing column(s) {', '.join(missing)}")
        if problems:
            return [], problems
        for number, values in enumerate(table[1:], start=2):
            cells = {h: values[i] if i < len(values) else None for i, h in enumerate(header) if h}
            if len(values) > len(header) and any(_text(v) for v in values[len(header) :]):
                problems.append(f"{name}: row {number}: more cells than header columns")
                continue
            raw.append((_row_at(name, number), cells))
    elif suffix == ".json":
        try:
            document = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            return [], [f"{name}: expected a JSON document ({exc})"]
        if not isinstance(document, dict) or not isinstance(document.get("hazards"), list):
            return [], [f'{name}: expected an object with a "hazards" list']
        if document.get("method", method.id) != method.id:
            return [], [
                f"{name}: method: expected {method.id} (this register's method), "
                f"got {document['method']!r}"
            ]
        allowed = {"id", "title", "hazard", "situation", "harm", "persons", "phase"}
        allowed |= {"initial", "controls", "residual", "rationale", *RECORD_COLUMNS}
        for number, entry in enumerate(document["hazards"], start=1):
            if not isinstance(entry, dict):
                problems.append(f"{name}: entry {number}: expected an object")
                continue
            extra = sorted(set(entry) - allowed)
            if extra:
                problems.append(f"{name}: entry {number}: unknown field(s) {', '.join(extra)}")
                continue
            raw.append((_entry_at(name, number, method), _flat_entry(entry, method)))
    else:
        return [], [f"{name}: expected a .csv, .xlsx or .json file"]
    rows: list[SheetRow] = []
    seen: dict[str, str] = {}
    for where, cells in raw:
        parsed = _parse(cells, method, where)
        if parsed is None:
            continue
        if isinstance(parsed, str):
            problems.extend(parsed.split("\n"))
            continue
        if parsed.draft.id in seen:
            problems.append(
                f"{where('id')}: expected a unique id, {parsed.draft.id} is also at "
                f"{seen[parsed.draft.id]}"
            )
            continue
        seen[parsed.draft.id] = where("id")
        rows.append(parsed)
    return rows, problems


def plan_import(
    rows: list[SheetRow],
    problems: list[str],
    repo: Repository,
    may_restore: bool,
) -> list[PlanItem]:
    """Match valid rows against the register; raise InvalidSheet listing every problem."""
    problems = list(problems)
    plan: list[PlanItem] = []
    existing = repo.hazards_by_id(row.draft.id for row in rows)
    for row in rows:
        current = existing.get(row.draft.id)
        if current is None:
            if row.record is not None and not may_restore:
                problems.append(
                    f"{row.label}: {row.draft.id} would be restored with its authors and "
                    f"signatures, which needs the admin role (or clear the record columns "
                    f"{', '.join(RECORD_COLUMNS)})"
                )
                continue
            plan.append(PlanItem(draft=row.draft, current=None, record=row.record))
            continue
        if row.revision is None:
            problems.append(
                f"{row.label}: {row.draft.id} exists at revision {current.revision}: "
                f"expected the revision you edited in column revision"
            )
        elif row.revision != current.revision:
            problems.append(
                f"{row.label}: {row.draft.id} is at revision {current.revision}, the file was "
                f"edited from revision {row.revision}: export again and re-apply your change"
            )
        else:
            plan.append(PlanItem(draft=row.draft, current=current, record=None))
    if problems:
        raise InvalidSheet(problems)
    return plan
