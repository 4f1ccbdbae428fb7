"""The audit pack: the risk sheets in the care-robot project's form, with their proof.

One `AuditPack` is collected from the register and the evidence (cover with software version
and audit-chain check, the initial analysis sheet and the re-analysis sheet after measures,
the control and verification trace, signatures, evidence, gaps, the safety-case diagram) and
written as XLSX (openpyxl), a self-contained HTML file, or PDF. The PDF pages and the diagram
without Graphviz are drawn by engines the UI layer passes in (`safetycase.figures.audit_pdf`,
`safetycase.figures.gsn_tree`, both matplotlib): this headless core never imports matplotlib.
Every file is written into a staging folder beside the pack's and moved in only when all of
them were written, so a failed export leaves nothing, never a partial pack.
"""

from __future__ import annotations

import base64
import html
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from sqlalchemy.engine import make_url

from device.files.atomic_write import write_atomically, write_text_atomically
from device.software_identity import running_identity
from hazards.anchor import HEAD_FILE, format_head, head_document
from hazards.audit import AuditReport, utc_now
from hazards.hazard import Hazard, assess
from hazards.limits import xml_safe
from hazards.method import RiskMethod
from hazards.seed import EXAMPLE_NOTE
from hazards.service import RegisterService
from safetycase.errors import RenderError
from safetycase.evidence import Evidence
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import Gap, find_gaps
from safetycase.gsn import (
    SafetyCase,
    Support,
    build_safety_case,
    control_goal_id,
    evidence_for_control,
    evidence_for_hazard,
)
from safetycase.gsn_export import DiagramDrawer, DiagramFormat, render_diagram

AuditFormat = Literal["xlsx", "html", "pdf"]
BAND_FILL = {"low": "C6EFCE", "alarp": "FFEB9C", "intolerable": "FFC7CE"}


@dataclass(frozen=True)
class Table:
    """One sheet of the pack: a title, a note, column headers and rows of text or numbers."""

    name: str
    title: str
    note: str
    headers: tuple[str, ...]
    rows: tuple[tuple[str | int | float | None, ...], ...]
    band_column: int | None = None  # index of the column holding a band code, for colouring


@dataclass(frozen=True)
class AuditPack:
    """Everything the audit export shows, collected once and written in any format."""

    generated_at: str
    generated_by: str
    software_version: str
    register_url: str
    method: RiskMethod
    example: bool
    audit: AuditReport
    head: tuple[int, str]
    hazards: tuple[Hazard, ...]
    case: SafetyCase
    gaps: tuple[Gap, ...]
    cover: tuple[tuple[str, str], ...]
    tables: tuple[Table, ...]

    def table(self, name: str) -> Table:
        """The table with this sheet name (KeyError if none)."""
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)


PdfDrawer = Callable[[AuditPack, Path, Path], None]
"""Draws the pack as PDF pages into a file, given the diagram PNG: the engine is passed in
(today `figures.audit_pdf.draw_pdf` on matplotlib; issue 19 replaces it)."""


def _safe_url(url: str) -> str:
    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # a URL we cannot parse is shown as given
        return url


def _sheet_rows(
    hazards: Sequence[Hazard], method: RiskMethod, residual: bool
) -> tuple[tuple[str | int | float | None, ...], ...]:
    rows: list[tuple[str | int | float | None, ...]] = []
    for number, hazard in enumerate(hazards, start=1):
        assessment = assess(hazard, method)
        persons = ", ".join(p.value for p in hazard.persons)
        if not residual:
            scores = hazard.initial.scores
            rows.append(
                (
                    number,
                    hazard.id,
                    hazard.title,
                    hazard.category.value,
                    hazard.phase.value,
                    hazard.situation,
                    hazard.harm,
                    persons,
                    *(scores.get(s.key) for s in method.scales),
                    assessment.initial.risk,
                    assessment.initial.band,
                )
            )
            continue
        measures = "; ".join(
            f"{c.id} [{c.step.value}] {c.description}"
            + (f" ({c.safety_function})" if c.safety_function else "")
            for c in hazard.controls
        )
        estimate = hazard.residual
        score = assessment.residual
        rows.append(
            (
                number,
                hazard.id,
                hazard.title,
                measures,
                *(estimate.scores.get(s.key) if estimate else None for s in method.scales),
                score.risk if score else None,
                score.band if score else None,
                hazard.rationale,
                hazard.status.value,
                hazard.revision,
            )
        )
    return tuple(rows)


def collect(service: EvidenceService) -> AuditPack:
    """Read the register, the evidence and the audit trail once, and compute the case and gaps."""
    register = service.register
    hazards = register.hazards()
    method = register.method
    evidence = service.list_evidence()
    info = register.info()
    audit = service.verify()
    head = register.head()
    baseline = _baseline_line(register)
    case = build_safety_case(hazards, method, evidence, service.running)
    gaps = tuple(find_gaps(hazards, method, evidence))
    keys = tuple(s.key for s in method.scales)
    initial = Table(
        name="Initial analysis",
        title="Risk assessment sheet — initial analysis (before measures)",
        note=f"R = {method.formula} ({method.name})",
        headers=(
            "No.",
            "ID",
            "Risk item",
            "Hazard type",
            "Phase",
            "Hazardous situation",
            "Harm",
            "Persons",
            *keys,
            "R",
            "Band",
        ),
        rows=_sheet_rows(hazards, method, residual=False),
        band_column=9 + len(keys),
    )
    reanalysis = Table(
        name="Re-analysis",
        title="Risk assessment sheet — re-analysis after measures (residual risk)",
        note="Measures in ISO 12100 three-step order; ALARP items carry a written rationale",
        headers=(
            "No.",
            "ID",
            "Risk item",
            "Measures",
            *keys,
            "R",
            "Band",
            "ALARP rationale",
            "Status",
            "Rev.",
        ),
        rows=_sheet_rows(hazards, method, residual=True),
        band_column=5 + len(keys),
    )
    trace_rows: list[tuple[str | int | float | None, ...]] = []
    for hazard in hazards:
        for index, control in enumerate(hazard.controls, start=1):
            ref = control.id
            records = evidence_for_control(hazard, index, control, evidence)
            goal = case.node(control_goal_id(control))
            trace_rows.append(
                (
                    ref,
                    control.step.value,
                    control.description,
                    control.safety_function or "",
                    control.verification,
                    ", ".join(
                        f"{r.id} ({'stale' if r.stale else r.result.value})" for r in records
                    ),
                    goal.support.value,
                )
            )
        for record in evidence_for_hazard(hazard, evidence):
            trace_rows.append(
                (
                    hazard.id,
                    "hazard",
                    "(evidence linked to the hazard as a whole)",
                    "",
                    "",
                    f"{record.id} ({'stale' if record.stale else record.result.value})",
                    Support.SUPPORTED.value if record.supports else Support.UNSUPPORTED.value,
                )
            )
    trace = Table(
        name="Control trace",
        title="Control and verification trace: hazard → control → safety function → evidence",
        note="A control is supported by passing evidence on the running version",
        headers=(
            "Control",
            "Step",
            "Measure",
            "Safety function",
            "Verification (register)",
            "Evidence",
            "Support",
        ),
        rows=tuple(trace_rows),
    )
    signature_rows = tuple(
        (
            hazard.id,
            sig.signer,
            sig.at,
            sig.meaning,
            sig.revision,
            "current"
            if sig.revision == hazard.revision
            else f"superseded (now r{hazard.revision})",
            sig.comment,
            sig.digest[:12],
        )
        for hazard in hazards
        for sig in hazard.signatures
    )
    signatures = Table(
        name="Signatures",
        title="Signatures: who signed which revision, with what meaning",
        note="A signature binds to the revision's content digest; nobody signs their own change",
        headers=(
            "Hazard",
            "Signer",
            "At (UTC)",
            "Meaning",
            "Revision",
            "Current?",
            "Comment",
            "Digest",
        ),
        rows=signature_rows,
    )
    evidence_table = Table(
        name="Evidence",
        title="Evidence list",
        note=f"Stale = recorded on another software version than {service.running}",
        headers=(
            "ID",
            "Kind",
            "Title",
            "Result",
            "Stale",
            "Version",
            "Config",
            "Supports",
            "Summary",
            "Recorded by",
            "Recorded at",
        ),
        rows=tuple(_evidence_row(e) for e in evidence),
    )
    gap_table = Table(
        name="Gaps",
        title="Completeness check: gaps in the safety case",
        note=f"{len(gaps)} gap(s)",
        headers=("Kind", "Item", "Hazard", "Message"),
        rows=tuple((g.kind.value, g.item, g.hazard or "", g.message) for g in gaps),
    )
    counts = case.counts()
    now = utc_now()
    url = _safe_url(register.url)
    cover = (
        ("Document", "Audit pack: risk assessment sheets and safety case"),
        ("Device", "Non-wearable sit-to-stand assistance robot (four-bar seat robot)"),
        ("Software version", service.running),
        ("Software identity", _identity_line(service.running)),
        ("Generated", f"{now[:19]}Z by {service.user}"),
        ("Register", url),
        ("Risk method", f"{method.name} — R = {method.formula}"),
        ("Hazards", str(info.hazards)),
        ("Baseline", baseline),
        ("Audit chain", ("INTACT — " if audit.intact else "BROKEN — ") + audit.message),
        (
            "Audit head",
            f"{format_head(*head)} — keep it outside the register: "
            f"`riseguard audit verify --head SEQ:HASH`, or `--against` this pack ({HEAD_FILE})",
        ),
        (
            "Safety case",
            ("top goal SUPPORTED" if case.supported else "top goal NOT supported")
            + f" ({counts.get('supported', 0)} supported, {counts.get('unsupported', 0)} "
            f"unsupported, {counts.get('undeveloped', 0)} undeveloped elements)",
        ),
        ("Gaps", str(len(gaps))),
        ("Evidence records", str(len(evidence))),
    ) + ((("Note", EXAMPLE_NOTE),) if info.example else ())
    return AuditPack(
        generated_at=now,
        generated_by=service.user,
        software_version=service.running,
        register_url=url,
        method=method,
        example=info.example,
        audit=audit,
        head=head,
        hazards=tuple(hazards),
        case=case,
        gaps=gaps,
        cover=cover,
        tables=(initial, reanalysis, trace, signatures, evidence_table, gap_table),
    )


def _baseline_line(register: RegisterService) -> str:
    """The newest baseline the pack is measured against, and how far the register moved."""
    baselines = register.baselines()
    if not baselines:
        return "none (freeze one with `riseguard baseline create NAME`)"
    newest = baselines[-1]
    moved = len(register.diff_baselines(newest.name))
    return (
        f"{newest.name} (event #{newest.seq}, sha256 {newest.content_hash}, "
        f"{newest.hazards} hazards); {moved} hazard(s) changed since"
    )


def _identity_line(running: str) -> str:
    """The running code's version and its full source digest (the stamp shows 8 characters)."""
    identity = running_identity()
    if running != identity.stamp:  # a service told to judge against another version
        return running
    return f"{identity.version}, sources SHA-256 {identity.sources}"


SIGNATURES_FILE = "signatures.json"


def signatures_document(hazards: Sequence[Hazard]) -> list[dict[str, object]]:
    """signatures.json: every signature, checkable with any Ed25519 tool without the database.

    Each signs the UTF-8 bytes of `riseguard-signature/1\n{hazard}\n{revision}\n{digest}\n
    {meaning}\n{signed_at}`; a signature made before keys existed has null key and signature.
    """
    return [
        {
            "hazard": hazard.id,
            "revision": sig.revision,
            "digest": sig.digest,
            "signer": sig.signer,
            "meaning": sig.meaning,
            "signed_at": sig.at,
            "public_key": sig.public_key or None,
            "signature": sig.signature or None,
        }
        for hazard in hazards
        for sig in hazard.signatures
    ]


def _head_document(pack: AuditPack) -> dict[str, object]:
    """head.json: the chain head of the pack, machine-readable, with what it was taken from."""
    return head_document(
        *pack.head,
        register=pack.register_url,
        generated_at=pack.generated_at,
        software=pack.software_version,
        audit=pack.audit.message,
        intact=pack.audit.intact,
        baseline=dict(pack.cover).get("Baseline"),
    )


def _evidence_row(e: Evidence) -> tuple[str | int | float | None, ...]:
    return (
        e.id,
        e.kind.value,
        e.title,
        e.result.value,
        "stale" if e.stale else "",
        e.software_version,
        e.config_hash,
        ", ".join((*e.safety_functions, *e.hazards, *e.controls)),
        e.summary(),
        e.recorded_by,
        e.recorded_at[:19],
    )


# --- XLSX --------------------------------------------------------------------------------


def _fit_to_width(ws: Any) -> None:
    """Print landscape, one page wide (a spreadsheet's PDF export keeps each row whole)."""
    ws.page_setup.orientation = "landscape"
    ws.page_setup.paperSize = ws.PAPERSIZE_A4
    ws.sheet_properties.pageSetUpPr.fitToPage = True
    ws.page_setup.fitToWidth = 1
    ws.page_setup.fitToHeight = 0


def _xml_cell(item: str | int | float | None) -> str | int | float | None:
    """A cell value XML can hold (text from legacy rows may carry U+FFFF and the like)."""
    return xml_safe(item) if isinstance(item, str) else item


def write_xlsx(pack: AuditPack, path: Path, diagram_png: Path) -> None:
    """The pack as a workbook: Cover, the two risk sheets, trace, signatures, evidence, gaps,
    and the safety-case diagram."""
    from openpyxl import Workbook
    from openpyxl.drawing.image import Image
    from openpyxl.styles import Alignment, Font, PatternFill
    from openpyxl.utils import get_column_letter

    wb = Workbook()
    cover = wb.active
    assert cover is not None
    cover.title = "Cover"
    cover["A1"] = "riseguard audit pack"
    cover["A1"].font = Font(bold=True, size=16)
    for i, (key, value) in enumerate(pack.cover, start=3):
        cover.cell(row=i, column=1, value=key).font = Font(bold=True)
        cell = cover.cell(row=i, column=2, value=xml_safe(value))
        cell.alignment = Alignment(wrap_text=True, vertical="top")
        if key == "Audit chain":
            cell.fill = PatternFill("solid", fgColor="C6EFCE" if pack.audit.intact else "FFC7CE")
    cover.column_dimensions["A"].width = 20
    cover.column_dimensions["B"].width = 110
    _fit_to_width(cover)
    header_fill = PatternFill("solid", fgColor="DDEBF7")
    for table in pack.tables:
        ws = wb.create_sheet(table.name)
        ws["A1"] = table.title
        ws["A1"].font = Font(bold=True, size=13)
        ws["A2"] = table.note
        for col, header in enumerate(table.headers, start=1):
            cell = ws.cell(row=4, column=col, value=header)
            cell.font = Font(bold=True)
            cell.fill = header_fill
            cell.alignment = Alignment(wrap_text=True, vertical="top")
        for r, row in enumerate(table.rows, start=5):
            for c, item in enumerate(row, start=1):
                cell = ws.cell(row=r, column=c, value=_xml_cell(item))
                cell.alignment = Alignment(wrap_text=True, vertical="top")
                if table.band_column is not None and c - 1 == table.band_column and item:
                    cell.fill = PatternFill("solid", fgColor=BAND_FILL.get(str(item), "FFFFFF"))
        for col, header in enumerate(table.headers, start=1):
            longest = max(
                [len(header), *(len(str(row[col - 1] or "")) for row in table.rows)], default=8
            )
            ws.column_dimensions[get_column_letter(col)].width = min(max(6, longest + 2), 60)
        ws.freeze_panes = "A5"
        _fit_to_width(ws)
        if table.rows:
            ws.auto_filter.ref = f"A4:{get_column_letter(len(table.headers))}{len(table.rows) + 4}"
    ws = wb.create_sheet("Safety case")
    ws["A1"] = f"Safety case (GSN) — riseguard {pack.software_version}"
    ws["A1"].font = Font(bold=True, size=13)
    image = Image(str(diagram_png))
    scale = min(1.0, 1400 / max(image.width, 1))
    image.width, image.height = int(image.width * scale), int(image.height * scale)
    ws.add_image(image, "A3")
    write_atomically(path, wb.save)


# --- HTML --------------------------------------------------------------------------------

_CSS = """
body { font-family: Helvetica, Arial, sans-serif; margin: 2em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { margin-top: 2em; border-bottom: 2px solid #ccd; }
table { border-collapse: collapse; width: 100%; font-size: 12px; }
th, td { border: 1px solid #bbb; padding: 3px 5px; vertical-align: top; text-align: left; }
th { background: #ddebf7; }
table.cover td:first-child { font-weight: bold; width: 14em; }
td.low { background: #c6efce; } td.alarp { background: #ffeb9c; }
td.intolerable { background: #ffc7ce; }
.intact { background: #c6efce; } .broken { background: #ffc7ce; }
.note { color: #555; font-size: 12px; }
.diagram img { max-width: 100%; border: 1px solid #ccc; }
@media print { h2 { page-break-before: always; } }
"""


def _html_table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.headers)
    body = []
    for row in table.rows:
        cells = []
        for i, value in enumerate(row):
            text = "" if value is None else str(value)
            cls = f' class="{text}"' if table.band_column == i and text else ""
            cells.append(f"<td{cls}>{html.escape(xml_safe(text))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    anchor = table.name.lower().replace(" ", "-")
    return (
        f'<h2 id="{anchor}">{html.escape(table.title)}</h2>'
        f'<p class="note">{html.escape(table.note)}</p>'
        f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
    )


def write_html(pack: AuditPack, path: Path, diagram_svg: Path) -> None:
    """The pack as one self-contained HTML file (the diagram embedded as SVG data)."""
    rows = []
    for key, value in pack.cover:
        cls = ""
        if key == "Audit chain":
            cls = ' class="intact"' if pack.audit.intact else ' class="broken"'
        cell = html.escape(xml_safe(value))
        rows.append(f"<tr><td>{html.escape(key)}</td><td{cls}>{cell}</td></tr>")
    svg = base64.b64encode(diagram_svg.read_bytes()).decode()
    toc = " · ".join(
        f'<a href="#{t.name.lower().replace(" ", "-")}">{html.escape(t.name)}</a>'
        for t in pack.tables
    )
    doc = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>riseguard audit pack {html.escape(pack.software_version)}</title>"
        f"<style>{_CSS}</style></head><body>"
        "<h1>riseguard audit pack</h1>"
        f'<section id="cover"><table class="cover">{"".join(rows)}</table></section>'
        f'<p class="note">{toc} · <a href="#safety-case">Safety case</a></p>'
        + "".join(_html_table(t) for t in pack.tables)
        + '<h2 id="safety-case">Safety case (GSN)</h2><div class="diagram">'
        f'<img alt="safety case diagram" src="data:image/svg+xml;base64,{svg}"></div>'
        "</body></html>\n"
    )
    write_text_atomically(path, doc)


# --- PDF ---------------------------------------------------------------------------------


def write_pdf(pack: AuditPack, path: Path, diagram_png: Path, draw: PdfDrawer) -> None:
    """The pack as a PDF drawn by `draw` (the UI layer's engine), whole or not at all."""
    write_atomically(path, lambda tmp: draw(pack, tmp, diagram_png))


# --- the export --------------------------------------------------------------------------


def _write_diagram(
    case: SafetyCase, path: Path, fmt: DiagramFormat, fallback: DiagramDrawer | None
) -> None:
    """Draw the safety-case diagram into `path`, whole or not at all."""

    def draw(tmp: Path) -> None:
        render_diagram(case, tmp, fmt, fallback=fallback)

    write_atomically(path, draw)


def export_audit(
    service: EvidenceService,
    out_dir: Path,
    formats: Sequence[AuditFormat] = ("xlsx",),
    *,
    pdf: PdfDrawer | None = None,
    diagram: DiagramDrawer | None = None,
) -> list[Path]:
    """Write the audit pack into `out_dir` (audit-pack.xlsx|html|pdf and the diagram files).

    `pdf` draws the PDF pages (needed for "pdf"), `diagram` the diagram when Graphviz `dot` is
    missing: the CLI and the TUI pass `figures.audit_pdf.draw_pdf` and `figures.gsn_tree.draw_tree`.
    """
    if "pdf" in formats and pdf is None:
        raise RenderError("--format pdf: no PDF engine was given")
    pack = collect(service)
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        names = _write_pack(pack, staging, formats, pdf, diagram)
        for name in names:  # only a whole pack reaches out_dir
            os.replace(staging / name, out_dir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out_dir / name for name in names]


def _write_pack(
    pack: AuditPack,
    folder: Path,
    formats: Sequence[AuditFormat],
    pdf: PdfDrawer | None,
    diagram: DiagramDrawer | None,
) -> list[str]:
    """Every file of the pack into `folder`; their names, in the order written."""
    png = folder / "safety-case.png"
    svg = folder / "safety-case.svg"
    _write_diagram(pack.case, png, "png", diagram)
    written = [png]
    if "html" in formats:
        _write_diagram(pack.case, svg, "svg", diagram)
        written.append(svg)
    head_file = folder / HEAD_FILE
    write_text_atomically(head_file, json.dumps(_head_document(pack), indent=2) + "\n")
    signatures_file = folder / SIGNATURES_FILE
    document = json.dumps(signatures_document(pack.hazards), indent=2, ensure_ascii=False)
    write_text_atomically(signatures_file, document + "\n")
    written += [head_file, signatures_file]
    for fmt in dict.fromkeys(formats):
        target = folder / f"audit-pack.{fmt}"
        if fmt == "xlsx":
            write_xlsx(pack, target, png)
        elif fmt == "html":
            write_html(pack, target, svg)
        else:
            assert pdf is not None
            write_pdf(pack, target, png, pdf)
        written.append(target)
    return [p.name for p in written]
