"""The audit pack: XLSX reloads with the register's R and bands, HTML cover, PDF pages."""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
from pathlib import Path

import pytest
from openpyxl import load_workbook
from openpyxl.worksheet.worksheet import Worksheet

from hazards.hazard import assess
from safetycase.audit_pack import export_audit
from safetycase.evidence_service import EvidenceService, open_evidence
from safetycase.figures.audit_pdf import draw_pdf


@pytest.fixture(scope="module")
def pack(tmp_path_factory: pytest.TempPathFactory) -> tuple[EvidenceService, Path]:
    """One register with a little evidence, exported once in all three formats."""
    root = tmp_path_factory.mktemp("pack")
    service = open_evidence(f"sqlite:///{root / 'register.db'}", "alice")
    service.add_document(
        "fixings inspection", document_type="inspection", controls=["HZ-011/C-0001"]
    )
    export_audit(service, root / "out", ["xlsx", "html", "pdf"], pdf=draw_pdf)
    return service, root / "out"


def test_xlsx_reloads_with_the_register_scores(pack: tuple[EvidenceService, Path]) -> None:
    service, out = pack
    wb = load_workbook(out / "audit-pack.xlsx")
    assert wb.sheetnames[:3] == ["Cover", "Initial analysis", "Re-analysis"]
    case_sheet = wb["Safety case"]
    assert isinstance(case_sheet, Worksheet) and vars(case_sheet)["_images"]  # the diagram
    method = service.register.method
    hazards = {h.id: h for h in service.register.hazards()}
    for sheet, which in (("Initial analysis", "initial"), ("Re-analysis", "residual")):
        ws = wb[sheet]
        headers = [c.value for c in ws[4]]
        rows = [dict(zip(headers, (c.value for c in row), strict=True)) for row in ws.iter_rows(5)]
        assert [r["ID"] for r in rows] == sorted(hazards)
        for row in rows:
            score = getattr(assess(hazards[str(row["ID"])], method), which)
            assert (row["R"], row["Band"]) == (score.risk, score.band)
            estimate = getattr(hazards[str(row["ID"])], which)
            assert [row[s.key] for s in method.scales] == [
                estimate.scores[s.key] for s in method.scales
            ]
    cover = {r[0].value: r[1].value for r in wb["Cover"].iter_rows(3) if r[0].value}
    assert cover["Software version"] == service.running
    assert str(cover["Audit chain"]).startswith("INTACT")
    evidence = [r[0].value for r in wb["Evidence"].iter_rows(5)]
    assert evidence == [e.id for e in service.list_evidence()]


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


def test_html_is_one_file_with_the_cover(pack: tuple[EvidenceService, Path]) -> None:
    service, out = pack
    body = (out / "audit-pack.html").read_text(encoding="utf-8")
    assert f"<td>Software version</td><td>{service.running}</td>" in body
    assert "INTACT — audit trail intact:" in body
    assert "data:image/svg+xml;base64," in body
    assert 'src="http' not in body and "<link " not in body
    assert body.count("<h2 ") == 7  # six tables and the safety case


def test_pdf_has_cover_tables_and_diagram_pages(pack: tuple[EvidenceService, Path]) -> None:
    _, out = pack
    data = (out / "audit-pack.pdf").read_bytes()
    assert data.startswith(b"%PDF")
    pages = data.count(b"/Type /Page\n") + data.count(b"/Type /Page ") + data.count(b"/Type /Page>")
    assert pages >= 8  # cover, ≥ 6 tables, diagram


def test_a_tampered_audit_trail_shows_broken_on_the_cover(tmp_path: Path) -> None:
    db = tmp_path / "register.db"
    service = open_evidence(f"sqlite:///{db}", "alice")
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE hz_audit SET actor = 'eve' WHERE seq = 2")
    export_audit(service, tmp_path / "out", ["html"])
    body = (tmp_path / "out" / "audit-pack.html").read_text(encoding="utf-8")
    assert 'class="broken">BROKEN — audit record #2' in body


def test_a_failing_format_leaves_no_partial_pack(tmp_path: Path) -> None:
    from safetycase.figures.gsn_tree import draw_tree

    service = open_evidence(f"sqlite:///{tmp_path / 'r.db'}", "alice")
    out = tmp_path / "pack"

    def broken_pdf(*_args: object) -> None:
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        export_audit(service, out, ["xlsx", "pdf"], pdf=broken_pdf, diagram=draw_tree)
    assert list(out.iterdir()) == []  # neither the diagram nor the workbook
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pack", "r.db", "r.db-shm", "r.db-wal"]
    written = export_audit(service, out, ["xlsx"], diagram=draw_tree)
    assert sorted(p.name for p in written) == sorted(
        ["safety-case.png", "head.json", "signatures.json", "audit-pack.xlsx"]
    )
    assert all(p.parent == out and p.is_file() for p in written)
