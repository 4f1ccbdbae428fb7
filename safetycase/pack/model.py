"""What the audit pack holds, collected once and written in every format.

A `Table` is one sheet (risk sheets, trace, SF sheet, completeness matrix, FMEA, …): a title, a
note, headers, rows, and what the writers need to know about its columns (which hold ids that
must never wrap, which holds a band, which hold scores and the R computed from them). A
`Section` is a block of the front matter (document control, sign-off, scales, bands, scope,
standards): key/value lines or a small table. `Figure` is a drawing (GSN module, fault tree).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hazards.audit import AuditReport
from hazards.hazard import Hazard
from hazards.method import RiskMethod
from safetycase.gaps import Gap
from safetycase.gsn import SafetyCase

Cell = str | int | float | None


@dataclass(frozen=True)
class Table:
    """One sheet: title, note, column headers and rows, and the roles of its columns."""

    name: str
    title: str
    note: str
    headers: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    band_column: int | None = None  # the column holding a band label, coloured by its code
    band_codes: tuple[str | None, ...] = ()  # per row: the band code behind the label
    id_columns: tuple[int, ...] = ()  # columns of identifiers: never wrapped or clipped
    score_columns: tuple[int, ...] = ()  # the method's scores, in scale order
    risk_column: int | None = None  # R, computed from score_columns by the method's formula
    widths: tuple[float, ...] = ()  # relative column widths for the PDF (empty: from content)
    anchor_column: int | None = None  # its value is the row's link target (HTML id, gsn2x url)

    def column(self, header: str) -> int:
        """The index of a column by its header (ValueError if none)."""
        return self.headers.index(header)


@dataclass(frozen=True)
class Section:
    """A block of the front matter: its heading, a note, and key/value lines or a table."""

    name: str
    title: str
    note: str = ""
    lines: tuple[tuple[str, str], ...] = ()
    table: Table | None = None


@dataclass(frozen=True)
class Figure:
    """A drawing of the pack: its id (file stem), title, and Graphviz source (each writer has
    it laid out or drawn in the form it needs)."""

    name: str
    title: str
    dot: str
    caption: str = ""

    @property
    def fault_tree(self) -> bool:
        """Whether it is a fault tree (drawn with its table) rather than a GSN module."""
        return self.name.startswith("fault-tree-")


@dataclass(frozen=True)
class SignOff:
    """One line of the prepared / reviewed / approved block."""

    role: str
    names: str
    date: str
    basis: str


@dataclass(frozen=True)
class PackOptions:
    """What the person exporting sets: the document number, its revision and the sign-off
    names (empty: taken from the register's users and signatures)."""

    document_number: str = "RG-RA-001"
    revision: str = ""  # empty: "E<head seq>", the audit event the pack was made at
    prepared_by: str = ""
    reviewed_by: str = ""
    approved_by: str = ""


@dataclass(frozen=True)
class AuditPack:
    """Everything the audit export shows, collected once and written in any format."""

    generated_at: str
    generated_by: str
    software_version: str
    register_url: str
    document_number: str
    revision: str
    method: RiskMethod
    example: bool
    audit: AuditReport
    head: tuple[int, str]
    baseline: str
    hazards: tuple[Hazard, ...]
    case: SafetyCase
    gaps: tuple[Gap, ...]
    cover: tuple[tuple[str, str], ...]
    sign_off: tuple[SignOff, ...]
    front: tuple[Section, ...]
    tables: tuple[Table, ...]
    elements: Table  # the safety case element by element (the workbook's form of it)
    figures: tuple[Figure, ...] = field(default=())

    @property
    def title(self) -> str:
        """The document's title (PDF metadata, HTML title, headers)."""
        return "Risk assessment and safety case of the sit-to-stand robot — audit pack"

    @property
    def reference(self) -> str:
        """Document number and revision, as every page header shows them."""
        return f"{self.document_number} rev. {self.revision}"

    def table(self, name: str) -> Table:
        """The table with this sheet name (KeyError if none)."""
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)

    def section(self, name: str) -> Section:
        """The front-matter section with this name (KeyError if none)."""
        for s in self.front:
            if s.name == name:
                return s
        raise KeyError(name)
