"""Risk sheets: export of the register to CSV, XLSX or JSON, and validated all-or-nothing import.

Exports hold every field and are deterministic (hazards by id, fixed key order, fixed XLSX
timestamps), so export → import into an empty register → export gives the same bytes. An
import reads the whole file, reports every bad cell (file, row, column, what was expected)
and hands the service a plan only when every row is valid.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import re
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, Literal

from openpyxl import Workbook, load_workbook
from openpyxl.cell import WriteOnlyCell
from pydantic import BaseModel, ConfigDict, ValidationError

from hazards.errors import InvalidSheet, RuleViolation
from hazards.hazard import (
    HAZARD_ID_PATTERN,
    ISO_12100_FIELDS,
    Control,
    Hazard,
    HazardCategory,
    HazardDraft,
    LifecyclePhase,
    Person,
    Signature,
    assess,
)
from hazards.limits import INT_MAX, JSON_DEPTH_MAX, json_depth, xml_safe
from hazards.machine import LIMIT_FIELDS, MachineLimits
from hazards.method import RiskMethod, Scale
from hazards.repository import Repository
from hazards.roles import Action, User, allowed
from hazards.rules import check_acceptable, status_of
from hazards.signing import verify

FORMAT = "riseguard-register/1"
SHEET = "register"
AUTHOR_COLUMNS = ("created_by", "created_at", "updated_by", "updated_at")
RECORD_COLUMNS = ("status", "revision", *AUTHOR_COLUMNS, "signatures")
XLSX_EPOCH = "2000-01-01T00:00:00Z"
CSV_CELL_MAX = 1 << 26  # what the CSV reader holds; the fields' own limits then name the cell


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
        *ISO_12100_FIELDS,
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
        **{name: getattr(hazard, name) for name in ISO_12100_FIELDS},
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
        **{name: getattr(hazard, name) for name in ISO_12100_FIELDS},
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


FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def _formula_like(text: str) -> bool:
    """Whether a spreadsheet would read the text as a formula (or it is a quoted such text)."""
    if text.startswith(FORMULA_STARTS):
        return True
    return text.startswith("'") and _formula_like(text[1:])


def neutralise(text: str) -> str:
    """A CSV cell a spreadsheet shows as text: a leading ' before = + - @ tab CR (OWASP).

    Text already starting with ' and such a character gets one more, so `restore` is exact.
    """
    return "'" + text if _formula_like(text) else text


def restore(text: str) -> str:
    """The text `neutralise` was given (one leading ' removed where it added one)."""
    return text[1:] if text.startswith("'") and _formula_like(text[1:]) else text


def _csv_cell(value: Any) -> Any:
    return neutralise(value) if isinstance(value, str) else value


def _xlsx_cell(sheet: Any, value: Any) -> Any:
    """A value for a write-only sheet: blanks empty, text starting with "=" kept as text,
    characters XML cannot hold (legacy rows) replaced by U+FFFD."""
    if value == "":
        return None
    if isinstance(value, str):
        value = xml_safe(value)
    if isinstance(value, str) and value.startswith("="):
        cell = WriteOnlyCell(sheet, value=value)
        cell.data_type = "s"  # text, never a formula
        return cell
    return value


def export_sheet(
    hazards: Iterable[Hazard],
    method: RiskMethod,
    fmt: Literal["csv", "xlsx", "json"],
    limits: MachineLimits | None = None,
) -> bytes:
    """The hazards (by id) as CSV, XLSX or JSON bytes: every field, deterministic; the JSON
    document also holds the machine's limits when the register has them."""
    ordered = sorted(hazards, key=lambda h: h.id)
    header = columns(method)
    if fmt == "json":
        document: dict[str, Any] = {"format": FORMAT, "method": method.id}
        if limits is not None:
            document["limits"] = limits.model_dump(mode="json")
        document["hazards"] = [_entry(h, method) for h in ordered]
        return (json.dumps(document, ensure_ascii=False, indent=2) + "\n").encode()
    if fmt == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\r\n")  # RFC 4180; quotes any \r or \n
        writer.writerow(header)
        for h in ordered:
            cells = _flat(h, method)
            writer.writerow([_csv_cell(cells[c]) for c in header])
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
    if _is_blank(value):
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
    try:
        parsed = json.loads(text)
    except RecursionError:
        raise ValueError from None
    if not isinstance(parsed, list) or json_depth(parsed) > JSON_DEPTH_MAX:
        raise ValueError
    return parsed


def _is_blank(value: Any) -> bool:
    """An empty cell: missing, or the empty string."""
    return value is None or value == ""


def _blank_row(cells: Mapping[str, Any]) -> bool:
    """A row with nothing in it (skipped, not reported)."""
    return not any(v if isinstance(v, list) else _text(v).strip() for v in cells.values())


def _parse(cells: Mapping[str, Any], method: RiskMethod, where: Where) -> SheetRow | str | None:
    """Validate one row; returns the row, or problems joined by newlines, or None if blank."""
    if _blank_row(cells):
        return None
    return _RowCheck(cells, method, where).parse()


class _RowCheck:
    """One row being validated: its cells, where they are, and every problem found, in order."""

    def __init__(self, cells: Mapping[str, Any], method: RiskMethod, where: Where) -> None:
        self.cells = cells
        self.method = method
        self.where = where
        self.problems: list[str] = []

    def bad(self, column: str, expected: str, value: Any) -> None:
        """Report a cell: where it is, what was expected, what it holds."""
        self.problems.append(f"{self.where(column)}: expected {expected}, got {_text(value)!r}")

    def text(self, column: str) -> str:
        """The cell as text, stripped ("" when blank or missing)."""
        return _text(self.cells.get(column)).strip()

    def parse(self) -> SheetRow | str:
        """The row, or its problems joined by newlines."""
        data = self._fields()
        estimates = {"initial": self._estimate(""), "residual": self._estimate("residual_")}
        for name, scores in estimates.items():
            if scores is not None:
                self._check_computed(name, scores)
                data[name] = {"scores": scores}
        controls = self._controls()
        if controls is not None:
            data["controls"] = controls
        draft = None if self.problems else self._draft(data)
        revision = self._revision()
        record = None
        if draft is not None and revision is not None and not self.problems:
            record = self._record(draft, revision)
        if self.problems:
            return "\n".join(self.problems)
        assert draft is not None
        return SheetRow(label=self.where("id"), draft=draft, revision=revision, record=record)

    def _fields(self) -> dict[str, Any]:
        """The required cells, the text fields, the id's form and the choice columns."""
        for column in REQUIRED:
            if not self.text(column):
                self.bad(column, "a value", self.cells.get(column))
        data: dict[str, Any] = {
            "id": self.text("id"),
            "title": _text(self.cells.get("title")),
            "situation": _text(self.cells.get("situation")),
            "harm": _text(self.cells.get("harm")),
            "rationale": _text(self.cells.get("rationale")),
            **{name: _text(self.cells.get(name)) for name in ISO_12100_FIELDS},
        }
        if data["id"] and not re.fullmatch(HAZARD_ID_PATTERN, data["id"]):
            self.bad("id", "an id like HZ-001 (capitals, a dash, three or more digits)", data["id"])
        if category := self._choice("hazard", _CATEGORIES):
            data["category"] = category
        if persons := self._persons():
            data["persons"] = persons
        if phase := self._choice("phase", _PHASES):
            data["phase"] = phase
        return data

    def _choice(self, column: str, values: tuple[str, ...]) -> str:
        """The cell if it is one of `values`, else "" (a value outside them is reported)."""
        value = self.text(column)
        if value and value not in values:
            self.bad(column, f"one of {', '.join(values)}", value)
            return ""
        return value

    def _persons(self) -> list[str]:
        """The persons ("; "-separated, or a JSON list); [] when blank or bad (reported)."""
        raw = self.cells.get("persons")
        persons = (
            [str(p) for p in raw]
            if isinstance(raw, list)
            else [p.strip() for p in _text(raw).split(";") if p.strip()]
        )
        if any(p not in _PERSONS for p in persons):
            self.bad("persons", f"'; '-separated {', '.join(_PERSONS)}", raw)
            return []
        return persons

    def _estimate(self, prefix: str) -> dict[str, int] | None:
        """The scores of the initial ("") or residual ("residual_") estimate by scale key.

        None when a score is bad or missing (reported), or for a residual left wholly blank.
        """
        scales = self.method.scales
        scores: dict[str, int] = {}
        for scale in scales:
            value = self._score(scale, f"{prefix}{scale.column}")
            if value is not None:
                scores[scale.key] = value
        blank = sum(1 for s in scales if _is_blank(self.cells.get(f"{prefix}{s.column}")))
        if prefix and blank == len(scales):
            return None
        if blank:
            for scale in scales:
                if not self.text(f"{prefix}{scale.column}"):
                    self.bad(f"{prefix}{scale.column}", f"a score, one of {scale.scores}", "")
        return scores if len(scores) == len(scales) else None

    def _score(self, scale: Scale, column: str) -> int | None:
        """The cell's score on `scale`, or None when blank or bad (a bad one is reported)."""
        try:
            value = _int(self.cells.get(column))
        except ValueError:
            self.bad(column, f"an integer score, one of {scale.scores}", self.cells.get(column))
            return None
        if value is not None and value not in scale.scores:
            self.bad(column, f"a {scale.name} score, one of {scale.scores}", value)
            return None
        return value

    def _check_computed(self, name: str, scores: dict[str, int]) -> None:
        """The file's R and band of an estimate, when given, must be what the scores give."""
        computed = self.method.score(scores)
        for suffix, want in (("risk", str(computed.risk)), ("band", computed.band)):
            column = f"{name}_{suffix}"
            given = self.text(column).removesuffix(".0")
            if given and given != want:
                bad_value = self.cells.get(column)
                self.bad(column, f"{want} (computed from the scores) or blank", bad_value)

    def _controls(self) -> list[Control] | None:
        """The controls (a JSON list) in ISO 12100 order, or None when bad (reported)."""
        try:
            controls = [Control.model_validate(c) for c in _json_list(self.cells.get("controls"))]
        except (ValueError, ValidationError, TypeError):
            self.bad(
                "controls",
                'a JSON list of {"id": "HZ-001/C-0001" or "" for a new one, "step": '
                'design|safeguard|information, "description", "safety_function": "SF-…" or '
                'null, "verification"}',
                self.cells.get("controls"),
            )
            return None
        for number, (first, then) in enumerate(itertools.pairwise(controls), 2):
            if then.step.order < first.step.order:
                self.problems.append(
                    f"{self.where('controls')}: expected the controls in ISO 12100 order "
                    f"(design, then safeguard, then information), but control {number} "
                    f"({then.step.value}) follows one of step {first.step.value}"
                )
                return None
        return controls

    def _draft(self, data: dict[str, Any]) -> HazardDraft | None:
        """The draft the fields make, or None with every field the model refuses reported."""
        try:
            return HazardDraft.model_validate(data)
        except ValidationError as exc:
            for error in exc.errors():
                self.bad(".".join(str(p) for p in error["loc"]), error["msg"], error.get("input"))
            return None

    def _revision(self) -> int | None:
        """The revision the row was edited from (≥ 1), or None when blank or bad (reported)."""
        try:
            revision = _int(self.cells.get("revision"))
            if revision is not None and not 1 <= revision <= INT_MAX:
                raise ValueError
        except ValueError:
            self.bad(
                "revision", f"a revision number 1 to {INT_MAX} or blank", self.cells.get("revision")
            )
            return None
        return revision

    def _record(self, draft: HazardDraft, revision: int) -> Hazard | None:
        """The stored record, when the row gives its authors (for a restore)."""
        if not any(self.text(c) for c in AUTHOR_COLUMNS):
            return None
        return _record(draft, revision, self.cells, self.bad)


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


def read_limits(path: Path) -> tuple[MachineLimits | None, list[str]]:
    """The machine's limits a JSON export holds (None: none, or not a JSON file), and the
    problems of a bad `limits` object (file, field, what was expected)."""
    if path.suffix.lower() != ".json" or not path.is_file():
        return None, []
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (RecursionError, ValueError):
        return None, []  # reported by read_sheet
    if not isinstance(document, dict) or "limits" not in document:
        return None, []
    try:
        return MachineLimits.model_validate(document["limits"]), []
    except ValidationError as exc:
        return None, [
            f"{path}: field limits.{'.'.join(str(p) for p in e['loc'])}: expected "
            f"{', '.join(LIMIT_FIELDS)} as text ({e['msg']})"
            for e in exc.errors()
        ]


Raw = list[tuple[Where, dict[str, Any]]]
"""Rows read from a file, not yet validated: where each is, and its cells by column."""


def read_sheet(path: Path, method: RiskMethod) -> tuple[list[SheetRow], list[str]]:
    """Read and validate every row of a CSV, XLSX or JSON file: (valid rows, problems)."""
    name = str(path)
    if not path.is_file():
        return [], [f"{name}: no such file"]
    reader = _READERS.get(path.suffix.lower())
    if reader is None:
        return [], [f"{name}: expected a .csv, .xlsx or .json file"]
    raw, problems = reader(path, name, method)
    rows, row_problems = _valid_rows(raw, method)
    return rows, problems + row_problems


def _csv_rows(path: Path, name: str, method: RiskMethod) -> tuple[Raw, list[str]]:
    """The rows of a CSV file (UTF-8, with or without a BOM)."""
    try:  # decoded without newline translation: a "\r" inside a cell is kept
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        return [], [f"{name}: expected UTF-8 text ({exc.reason} at byte {exc.start})"]
    reader = csv.reader(io.StringIO(text, newline=""))
    table: list[list[Any]] = []
    limit = csv.field_size_limit()
    csv.field_size_limit(max(limit, CSV_CELL_MAX))  # a too-long cell is one error line
    try:
        for values in reader:
            table.append([restore(v) for v in values])
    except csv.Error as exc:
        return [], [f"{name}: row {reader.line_num}: expected CSV cells ({exc})"]
    finally:
        csv.field_size_limit(limit)
    return _table_rows(name, table, method)


def _xlsx_rows(path: Path, name: str, method: RiskMethod) -> tuple[Raw, list[str]]:
    """The rows of an XLSX workbook's `register` sheet (else its first sheet)."""
    try:
        book = load_workbook(path, read_only=True, data_only=True)
    except (zipfile.BadZipFile, OSError, KeyError, ValueError) as exc:
        return [], [f"{name}: expected an .xlsx workbook ({exc})"]
    sheet = book[SHEET] if SHEET in book.sheetnames else book.worksheets[0]
    table = [list(r) for r in sheet.iter_rows(values_only=True)]
    book.close()
    return _table_rows(name, table, method)


def _table_rows(name: str, table: list[list[Any]], method: RiskMethod) -> tuple[Raw, list[str]]:
    """A table's rows as cells by header column; nothing when the header is wrong."""
    if not table:
        return [], [f"{name}: row 1: expected a header row with {', '.join(REQUIRED)}"]
    header = [_text(h).strip() for h in table[0]]
    problems = _header_problems(name, header, method)
    if problems:
        return [], problems
    raw: Raw = []
    for number, values in enumerate(table[1:], start=2):
        cells = {h: values[i] if i < len(values) else None for i, h in enumerate(header) if h}
        if len(values) > len(header) and any(_text(v) for v in values[len(header) :]):
            problems.append(f"{name}: row {number}: more cells than header columns")
            continue
        raw.append((_row_at(name, number), cells))
    return raw, problems


def _header_problems(name: str, header: list[str], method: RiskMethod) -> list[str]:
    """Unknown columns, then the missing required and score columns."""
    expected = columns(method)
    problems = [
        f"{name}: row 1, column {index}: unknown column {column!r} "
        f"(expected some of: {', '.join(expected)})"
        for index, column in enumerate(header, start=1)
        if column and column not in expected
    ]
    missing = [c for c in (*REQUIRED, *method.columns) if c not in header]
    if missing:
        problems.append(f"{name}: row 1: missing column(s) {', '.join(missing)}")
    return problems


_JSON_FIELDS = frozenset(
    {"id", "title", "hazard", "situation", "harm", "persons", "phase", *ISO_12100_FIELDS}
    | {"initial", "controls", "residual", "rationale", *RECORD_COLUMNS}
)


def _json_rows(path: Path, name: str, method: RiskMethod) -> tuple[Raw, list[str]]:
    """The entries of a JSON export (of this register's method), flattened to cells."""
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except RecursionError:
        return [], [f"{name}: expected a JSON document nested at most {JSON_DEPTH_MAX} deep"]
    except ValueError as exc:  # bad JSON, bad UTF-8, an integer of over 4,300 digits
        return [], [f"{name}: expected a JSON document ({str(exc).splitlines()[0]})"]
    if json_depth(document) > JSON_DEPTH_MAX:
        return [], [f"{name}: expected a JSON document nested at most {JSON_DEPTH_MAX} deep"]
    if not isinstance(document, dict) or not isinstance(document.get("hazards"), list):
        return [], [f'{name}: expected an object with a "hazards" list']
    if document.get("method", method.id) != method.id:
        return [], [
            f"{name}: method: expected {method.id} (this register's method), "
            f"got {document['method']!r}"
        ]
    raw: Raw = []
    problems: list[str] = []
    for number, entry in enumerate(document["hazards"], start=1):
        if not isinstance(entry, dict):
            problems.append(f"{name}: entry {number}: expected an object")
            continue
        extra = sorted(set(entry) - _JSON_FIELDS)
        if extra:
            problems.append(f"{name}: entry {number}: unknown field(s) {', '.join(extra)}")
            continue
        raw.append((_entry_at(name, number, method), _flat_entry(entry, method)))
    return raw, problems


_READERS: dict[str, Callable[[Path, str, RiskMethod], tuple[Raw, list[str]]]] = {
    ".csv": _csv_rows,
    ".xlsx": _xlsx_rows,
    ".json": _json_rows,
}


def _valid_rows(raw: Raw, method: RiskMethod) -> tuple[list[SheetRow], list[str]]:
    """Validate each row read (blank rows skipped); an id may appear once in a file."""
    rows: list[SheetRow] = []
    problems: list[str] = []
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


def _signature_problem(
    record: Hazard,
    signature: Signature,
    users: Mapping[str, User],
    importer: str,
    confirmed: set[str] | None = None,
) -> str | None:
    """Why a restored signature cannot be taken as it is, or None if it verifies."""
    user = users.get(signature.signer)
    if user is None:
        return f"{signature.signer} is not a user of this register"
    if confirmed is not None and user.public_key and user.name not in confirmed:
        return f"the key registered for {user.name} carries no proof that they hold it"
    if signature.signer == importer:
        return f"it is by {importer}, who imports it: sign it in this register instead"
    if user.public_key is None or not signature.signature:
        return "it is not signed with a key (Ed25519 signature missing)"
    if signature.public_key != user.public_key:
        return f"it is signed with another key than the one registered for {signature.signer}"
    if not verify(signature.public_key, signature.signature, signature.message(record.id)):
        return "its Ed25519 signature does not verify (the record or the signature was altered)"
    action = Action.ACCEPT if signature.meaning == "accepted" else Action.REVIEW
    if not allowed(user.role, action):
        return f"{signature.signer} ({user.role.value}) may not {action.value}"
    if signature.meaning == "accepted" and signature.signer == record.updated_by:
        return f"{signature.signer} authored revision {record.revision} and cannot accept it"
    return None


def _record_problems(
    row: SheetRow,
    users: Mapping[str, User],
    importer: str,
    method: RiskMethod,
    confirmed: set[str] | None = None,
) -> list[str]:
    """Every reason a restored record is refused: its signatures and the acceptance rules."""
    record = row.record
    assert record is not None
    problems = []
    for number, signature in enumerate(record.signatures, start=1):
        reason = _signature_problem(record, signature, users, importer, confirmed)
        if reason is not None:
            problems.append(
                f"{row.label}: {record.id}: signature {number} ({signature.meaning} by "
                f"{signature.signer}): {reason}"
            )
    if record.status.value == "accepted":
        try:
            check_acceptable(record, method)
        except RuleViolation as exc:
            problems.append(f"{row.label}: {record.id} is restored as accepted, but {exc}")
    return problems


def plan_import(
    rows: list[SheetRow],
    problems: list[str],
    repo: Repository,
    may_restore: bool,
    method: RiskMethod | None = None,
    importer: str = "",
) -> list[PlanItem]:
    """Match valid rows against the register; raise InvalidSheet listing every problem.

    A restored record's signatures must verify against their signers' registered keys and
    obey the rules (role, nobody accepts their own change or imports their own signature, an
    accepted residual is acceptable): a record that fails is refused with its reason.
    """
    problems = list(problems)
    plan: list[PlanItem] = []
    existing = repo.hazards_by_id(row.draft.id for row in rows)
    users = {u.name: u for u in repo.users()}
    confirmed = {u.name for u in users.values() if repo.key_confirmed(u)}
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
            if row.record is not None and method is not None:
                refused = _record_problems(row, users, importer, method, confirmed)
                if refused:
                    problems.extend(refused)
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
        elif current.controls and row.draft.controls and not any(c.id for c in row.draft.controls):
            problems.append(
                f"{row.label}: {row.draft.id}: its controls carry no ids (a sheet from before "
                f"stable control ids): export again and re-apply your change"
            )
        else:
            plan.append(PlanItem(draft=row.draft, current=current, record=None))
    if problems:
        raise InvalidSheet(problems)
    return plan
