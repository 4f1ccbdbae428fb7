"""The audit pack as an auditor opens it: the PDF's text, pages and metadata, the workbook's
print setup and formulas, the HTML's ids, the front matter, and nothing half-written."""

from __future__ import annotations

import re
import shutil
import sqlite3
import subprocess
from pathlib import Path

import pytest
from openpyxl import load_workbook
from openpyxl.worksheet.worksheet import Worksheet
from pypdf import PdfReader

from hazards.hazard import assess
from safetycase.analyses import example_analyses
from safetycase.audit_pack import export_audit
from safetycase.evidence_service import EvidenceService, open_evidence
from safetycase.gsn_export import dot_available, render_layouts
from safetycase.pack.collect import collect
from safetycase.pack.drawing import size
from safetycase.pack.pdf import DRAWING_FONT_PT, MIN_FONT_PT, figure_page

needs_dot = pytest.mark.skipif(not dot_available(), reason="graphviz `dot` is not on PATH")


@pytest.fixture(scope="module")
def pack(tmp_path_factory: pytest.TempPathFactory) -> tuple[EvidenceService, Path]:
    """The example register with a little evidence, exported once in all three formats."""
    root = tmp_path_factory.mktemp("pack")
    service = open_evidence(f"sqlite:///{root / 'register.db'}", "alice")
    service.add_document(
        "fixings inspection", document_type="inspection", controls=["HZ-011/C-0001"]
    )
    export_audit(service, root / "out", ["xlsx", "html", "pdf"])
    return service, root / "out"


def _pages(out: Path) -> list[str]:
    return [page.extract_text() for page in PdfReader(out / "audit-pack.pdf").pages]


# --- PDF ------------------------------------------------------------------------------------


@needs_dot
def test_pdf_metadata_names_the_document(pack: tuple[EvidenceService, Path]) -> None:
    _, out = pack
    meta = PdfReader(out / "audit-pack.pdf").metadata
    assert meta is not None
    assert meta.title == "Risk assessment and safety case of the sit-to-stand robot — audit pack"
    assert meta.author == "alice"  # prepared by the exporting user
    assert meta.subject is not None and meta.subject.startswith("RG-RA-001 rev. E")
    outline = [item.title for item in PdfReader(out / "audit-pack.pdf").outline]  # type: ignore[union-attr]
    assert "Risk assessment sheet — initial analysis (before measures)" in outline
    assert "Safety case — module G-HZ-001 (under S1)" in outline


@needs_dot
def test_every_pdf_page_has_its_header_and_page_x_of_y(
    pack: tuple[EvidenceService, Path],
) -> None:
    _, out = pack
    pages = _pages(out)
    assert len(pages) > 20
    for number, text in enumerate(pages, start=1):
        assert f"page {number} of {len(pages)}" in text, number
        assert "RG-RA-001 rev. E" in text, number


@needs_dot
def test_pdf_sheets_hold_every_id_whole(pack: tuple[EvidenceService, Path]) -> None:
    service, out = pack
    text = "\n".join(_pages(out))
    start = text.index("Risk assessment sheet — initial analysis")
    sheet = text[start : text.index("Risk assessment sheet — re-analysis")]
    for hazard in service.register.hazards():
        assert re.search(rf"(^|\s){hazard.id}(\s|$)", sheet), hazard.id
    assert not re.search(r"HZ-\d{0,2}(\s|$)", sheet)  # no id clipped to `HZ-00`
    for header in ("Safety functions (ISO 13849-1)", "Completeness matrix", "FMEA of the drive"):
        assert header in text
    assert "page 1 of" in text and "Prepared / reviewed / approved" in text


@needs_dot
def test_pdf_repeats_the_header_row_of_a_long_table(pack: tuple[EvidenceService, Path]) -> None:
    _, out = pack
    fmea = [t for t in _pages(out) if "FMEA of the drive chain" in t or "Failure mode" in t]
    pages_with_header = [t for t in fmea if "Local effect" in t and "Detected by" in t]
    assert len(pages_with_header) >= 2  # the worksheet runs over pages, each with its header


@needs_dot
def test_gsn_modules_are_legible_and_their_text_is_text(
    pack: tuple[EvidenceService, Path],
) -> None:
    service, out = pack
    figures = collect(service).figures
    names = [f.name for f in figures]
    assert names[0] == "gsn-top" and "gsn-G-HZ-001" in names and "gsn-safety-functions" in names
    assert sum(n.startswith("fault-tree-") for n in names) == len(example_analyses().trees)
    for figure, graph in zip(figures, render_layouts([f.dot for f in figures]), strict=True):
        page, scale = figure_page(*size(graph))
        assert DRAWING_FONT_PT * scale >= MIN_FONT_PT, (figure.name, page, scale)
        # only a large tree, or a hazard's module that cites its trees, needs the A3 fold-out
        assert page == "a4" or figure.fault_tree or "Sn-FTA" in figure.dot, figure.name
    text = "\n".join(_pages(out))
    assert "Safety case — module G-HZ-001" in text
    assert "G-HZ-001-C-0001" in text  # the drawing's text is searchable, not pixels


# --- XLSX -----------------------------------------------------------------------------------


def _rows(ws: object) -> list[dict[str, object]]:
    assert isinstance(ws, Worksheet)
    headers = [str(c.value) for c in ws[4]]
    return [dict(zip(headers, (c.value for c in row), strict=True)) for row in ws.iter_rows(5)]


def _evaluate(formula: str, ws: Worksheet) -> int:
    """A formula of + and × over cell references, evaluated on the sheet's values."""
    assert formula.startswith("=")
    expression = re.sub(r"[A-Z]+[0-9]+", lambda m: str(ws[m.group()].value), formula[1:])
    assert re.fullmatch(r"[0-9+*() ]+", expression), expression
    return int(eval(expression))


def test_xlsx_r_is_a_formula_of_the_scores_and_bands_are_labels(
    pack: tuple[EvidenceService, Path],
) -> None:
    service, out = pack
    wb = load_workbook(out / "audit-pack.xlsx")
    method = service.register.method
    hazards = {h.id: h for h in service.register.hazards()}
    for sheet, which in (("Initial analysis", "initial"), ("Re-analysis", "residual")):
        ws = wb[sheet]
        assert isinstance(ws, Worksheet)
        column = [c.value for c in ws[4]].index("R") + 1
        rows = _rows(ws)
        assert [r["ID"] for r in rows] == sorted(hazards)
        for offset, row in enumerate(rows):
            score = getattr(assess(hazards[str(row["ID"])], method), which)
            formula = ws.cell(row=5 + offset, column=column).value
            assert isinstance(formula, str) and formula.startswith("=")
            assert _evaluate(formula, ws) == score.risk
            assert row["Band"] == method.band(score.band).label
    assert "alarp" not in {r["Band"] for r in _rows(wb["Initial analysis"])}


def test_xlsx_sheets_print_with_titles_headers_and_footers(
    pack: tuple[EvidenceService, Path],
) -> None:
    service, out = pack
    wb = load_workbook(out / "audit-pack.xlsx")
    assert wb.sheetnames[:3] == ["Cover", "Initial analysis", "Re-analysis"]
    for name in ("Safety functions", "Completeness", "FMEA", "Fault trees", "Safety case"):
        assert name in wb.sheetnames
    for name in wb.sheetnames[1:]:
        ws = wb[name]
        assert isinstance(ws, Worksheet)
        assert ws.print_title_rows == "$4:$4", name  # the header row repeats on each page
        footer, header = ws.oddFooter, ws.oddHeader
        assert footer is not None and header is not None
        assert footer.right.text == "Page &P of &N", name
        assert header.left.text is not None and "RG-RA-001 rev. E" in header.left.text
    cover = {r[0].value: r[1].value for r in wb["Cover"].iter_rows(3) if r[0].value}
    assert cover["Software version"] == service.running
    assert str(cover["Audit chain"]).startswith("INTACT")
    assert cover["Register"] == "SQLite file register.db"
    assert str(out.parent) not in " ".join(str(v) for v in cover.values())  # no local path
    evidence = [r[0].value for r in wb["Evidence"].iter_rows(5)]
    assert evidence == [e.id for e in service.list_evidence()]


def test_xlsx_carries_the_analyses_results(pack: tuple[EvidenceService, Path]) -> None:
    from safetycase.completeness import build_matrix, example_rationales

    service, out = pack
    wb = load_workbook(out / "audit-pack.xlsx")
    trees = {str(r["Tree"]): r for r in _rows(wb["Fault trees"])}
    for linked in example_analyses().trees:
        row = trees[linked.tree.name]
        assert row["P exact"] == f"{linked.analysis.probability_exact:.4g}"
        assert row["Cut sets"] == len(linked.analysis.minimal_cut_sets)
    fmea = _rows(wb["FMEA"])
    sheet = example_analyses().fmea
    assert sheet is not None
    assert [r["FM"] for r in fmea] == [r.mode.id for r in sheet.rated()]
    sf = _rows(wb["Safety functions"])
    assert {r["Verdict"] for r in sf} <= {"PL ≥ PLr", "PL < PLr", "no verdict"}
    assert all(str(r["SF"]).startswith("SF-") for r in sf)
    matrix = build_matrix(service.register.hazards(), example_rationales())
    rows = {str(r["Hazard type"]): r for r in _rows(wb["Completeness"])}
    for cell in matrix.cells:
        shown = rows[cell.category.value][cell.phase.value]
        if cell.gap:
            assert shown == "GAP"
        elif cell.hazards:
            assert str(shown).startswith(", ".join(cell.hazards))
        else:
            assert shown == "n/a"


@pytest.mark.skipif(shutil.which("libreoffice") is None, reason="libreoffice is not installed")
def test_xlsx_converts_with_libreoffice(pack: tuple[EvidenceService, Path], tmp_path: Path) -> None:
    _, out = pack
    done = subprocess.run(
        [
            "libreoffice",
            "--headless",
            "--convert-to",
            "pdf",
            "--outdir",
            str(tmp_path),
            str(out / "audit-pack.xlsx"),
        ],
        capture_output=True,
        timeout=120,
    )
    assert done.returncode == 0 and (tmp_path / "audit-pack.pdf").exists()


# --- HTML and the front matter --------------------------------------------------------------


def test_html_is_one_file_with_ids_that_never_wrap(pack: tuple[EvidenceService, Path]) -> None:
    service, out = pack
    body = (out / "audit-pack.html").read_text(encoding="utf-8")
    assert f"<td>Software version</td><td>{service.running}</td>" in body
    assert "INTACT — audit trail intact:" in body
    assert "data:image/svg+xml;base64," in body
    assert 'src="http' not in body and "<link " not in body
    assert "td.id, span.nw { white-space: nowrap; }" in body
    assert '<span class="nw">HZ-011/C-0001</span> [design]' in body  # ids inside running text too
    assert '<td class="id" id="HZ-001">HZ-001</td>' in body  # the gsn2x url target
    assert re.search(r'<td class="id" id="EV-0001">EV-0001</td>', body)
    assert body.count('id="HZ-001"') == 1
    assert str(out.parent) not in body  # the register's local path is not shown


def test_front_matter_comes_from_the_method_and_signatures(
    pack: tuple[EvidenceService, Path],
) -> None:
    service, out = pack
    body = (out / "audit-pack.html").read_text(encoding="utf-8")
    method = service.register.method
    for scale in method.scales:
        for level in scale.levels:
            assert f"<td>{level.label}</td>" in body or level.label.replace("/", "/") in body
    assert "<td>7 ≤ R ≤ 14</td>" in body  # ALARP's range from the method's thresholds
    reviewers = {
        s.signer
        for h in service.register.hazards()
        for s in h.signatures
        if s.meaning == "reviewed" and s.revision == h.revision
    }
    assert reviewers and all(name in body for name in reviewers)
    for heading in ("Scope and limits of use", "Standards referenced", "ISO 13849-1:2023"):
        assert heading in body
    # the register's limits and classification decision, as `register limits show` has them
    limits = service.register.machine_limits()
    assert limits.intended_use.split(",")[0] in body
    assert limits.classification.split(",")[0] in body


def test_another_method_fills_the_scales_and_bands(tmp_path: Path) -> None:
    from hazards.method import BUILTIN_METHODS
    from hazards.service import open_register
    from safetycase.evidence_service import EvidenceService

    method = BUILTIN_METHODS["iso14971-5x5"]
    url = f"sqlite:///{tmp_path / 'r.db'}"
    open_register(url, "alice", method=method).close()
    service = open_evidence(url, "alice")
    assert isinstance(service, EvidenceService)
    pack = collect(service, drawings=False)
    scales = pack.section("Scales").table
    assert scales is not None
    assert [row[2] for row in scales.rows] == [
        level.label for s in method.scales for level in s.levels
    ]
    bands = pack.section("Bands").table
    assert bands is not None
    assert [row[0] for row in bands.rows][: len(method.bands)] == [b.label for b in method.bands]


# --- writing ---------------------------------------------------------------------------------


def test_a_tampered_audit_trail_shows_broken_on_the_cover(tmp_path: Path) -> None:
    db = tmp_path / "register.db"
    service = open_evidence(f"sqlite:///{db}", "alice")
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE hz_audit SET actor = 'eve' WHERE seq = 2")
    export_audit(service, tmp_path / "out", ["html"])
    body = (tmp_path / "out" / "audit-pack.html").read_text(encoding="utf-8")
    assert 'class="broken">BROKEN — audit record #2' in body


def test_a_failing_format_leaves_no_partial_pack(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from safetycase.figures.gsn_tree import draw_tree
    from safetycase.pack import pdf

    service = open_evidence(f"sqlite:///{tmp_path / 'r.db'}", "alice")
    out = tmp_path / "pack"

    def broken_pdf(*_args: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(pdf, "write_pdf", broken_pdf)
    with pytest.raises(OSError, match="disk full"):
        export_audit(service, out, ["xlsx", "pdf"], diagram=draw_tree)
    assert list(out.iterdir()) == []  # neither the diagram nor the workbook
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pack", "r.db", "r.db-shm", "r.db-wal"]
    written = export_audit(service, out, ["xlsx"], diagram=draw_tree)
    assert sorted(p.name for p in written) == sorted(
        ["safety-case.svg", "head.json", "signatures.json", "safety-case.yaml", "audit-pack.xlsx"]
    )
    assert all(p.parent == out and p.is_file() for p in written)


def test_without_graphviz_the_pdf_shows_the_fallback_drawing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from safetycase import gsn_export
    from safetycase.figures.gsn_tree import draw_tree
    from safetycase.pack import export

    monkeypatch.setattr(gsn_export, "dot_available", lambda: False)
    monkeypatch.setattr(export, "dot_available", lambda: False)
    service = open_evidence(f"sqlite:///{tmp_path / 'r.db'}", "alice")
    written = export_audit(service, tmp_path / "out", ["pdf", "html"], diagram=draw_tree)
    assert "safety-case.png" in {p.name for p in written}
    reader = PdfReader(tmp_path / "out" / "audit-pack.pdf")
    pages = [p.extract_text() for p in reader.pages]
    assert f"page {len(pages)} of {len(pages)}" in pages[-1]
    assert len(reader.pages[-1].images) == 1  # the fallback's drawing of the whole case
    assert not any("Safety case — module" in text for text in pages)  # no Graphviz modules


def test_scope_lines_come_from_the_register_limits_where_it_has_them() -> None:
    from safetycase.pack.front import NOT_RECORDED, scope_section

    class Limits:
        def model_dump(self) -> dict[str, str]:
            return {"intended_use": "sit-to-stand transfers", "space": "", "time": "10 years"}

    class Register:
        def machine_limits(self) -> Limits:
            return Limits()

    lines = dict(scope_section(Register(), "C1").lines)
    assert lines["Intended use"] == "sit-to-stand transfers"
    assert lines["Time limits (§5.3.4)"] == "10 years"
    assert lines["Space limits (§5.3.3)"] == NOT_RECORDED  # blank: said plainly
    assert set(dict(scope_section(object(), "C1").lines).values()) == {NOT_RECORDED}
