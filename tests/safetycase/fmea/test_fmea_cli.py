"""`riseguard fmea`: show, check, coverage, export and example, as a reviewer runs them."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from safetycase.cli import app

runner = CliRunner()


def _example(tmp_path: Path) -> Path:
    path = tmp_path / "fmea.csv"
    result = runner.invoke(app, ["fmea", "example", "--out", str(path)])
    assert result.exit_code == 0, result.output
    return path


def test_show_lists_by_priority_with_the_method(tmp_path: Path) -> None:
    path = _example(tmp_path)
    result = runner.invoke(app, ["fmea", "show", str(path)], terminal_width=200)
    assert result.exit_code == 0
    lines = result.output.splitlines()
    assert lines[0].startswith("method: AIAG-VDA DFMEA action priority")
    assert lines[2].startswith("H  FM-006")
    assert lines[-1] == "17 failure modes: H 1, M 2, L 14"


def test_show_json_and_the_rpn_method(tmp_path: Path) -> None:
    path = _example(tmp_path)
    doc = json.loads(runner.invoke(app, ["fmea", "show", str(path), "--rpn", "--json"]).output)
    rows = {r["id"]: r for r in doc["failure_modes"]}
    assert rows["FM-001"]["rpn"] == 81 and rows["FM-001"]["priority"] == "H"  # S 9: always high
    assert rows["FM-013"]["priority"] == "L"
    assert doc["method"].startswith("S × O × D")


def test_check_exits_3_with_findings_and_0_without(tmp_path: Path) -> None:
    path = _example(tmp_path)
    assert runner.invoke(app, ["fmea", "check", str(path)]).exit_code == 0
    path.write_text(path.read_text().replace("SF-SYNC,0.99", "SF-SYNC,"))
    result = runner.invoke(app, ["fmea", "check", str(path)])
    assert result.exit_code == 3
    assert "FM-001: detected by SF-SYNC with no diagnostic coverage given" in result.output


def test_coverage_json_per_safety_function(tmp_path: Path) -> None:
    path = _example(tmp_path)
    doc = json.loads(runner.invoke(app, ["fmea", "coverage", str(path), "--json"]).output)
    assert doc["SF-SYNC"] == [
        {"mode": "FM-001", "item": "AZD driver (left main)", "diagnostic_coverage": 0.99}
    ]


def test_export_writes_xlsx_and_bad_input_writes_nothing(tmp_path: Path) -> None:
    path = _example(tmp_path)
    out = tmp_path / "fmea.xlsx"
    result = runner.invoke(app, ["fmea", "export", str(path), "--out", str(out)])
    assert result.exit_code == 0 and out.stat().st_size > 0
    path.write_text(path.read_text().replace("FM-003,Stepping motor (main)", "FM-3,Stepping"))
    bad_out = tmp_path / "bad.xlsx"
    result = runner.invoke(app, ["fmea", "export", str(path), "--out", str(bad_out)])
    assert result.exit_code == 2 and not bad_out.exists()
    assert result.output.strip().splitlines() == [
        f"riseguard fmea export: error: {path}: row 4, column id: String should match pattern "
        "'^FM-[0-9]{3,}$'"
    ]


def _register(tmp_path: Path) -> list[str]:
    db = f"sqlite:///{tmp_path / 'register.db'}"
    assert runner.invoke(app, ["init", "--db", db, "--user", "alice"]).exit_code == 0
    return ["--db", db, "--user", "alice"]


def test_the_registers_fmea_shown_edited_exported_and_imported(tmp_path: Path) -> None:
    base = _register(tmp_path)
    shown = runner.invoke(app, ["fmea", "show", *base], terminal_width=200)
    assert shown.exit_code == 0, shown.output
    assert shown.output.startswith("FMEA of the register: revision 1, open, last changed by ")
    assert shown.output.splitlines()[-1] == "17 failure modes: H 1, M 2, L 14"
    edited = runner.invoke(app, ["fmea", "edit", "FM-006", "S=6", "O=1", "--revision", "1", *base])
    assert edited.output.strip() == "FM-006: occurrence, severity; FMEA revision 2"
    stale = runner.invoke(app, ["fmea", "edit", "FM-006", "S=7", "--revision", "1", *base])
    assert stale.exit_code == 1 and "revision 2" in stale.output
    bad = runner.invoke(app, ["fmea", "edit", "FM-006", "S=eleven", "--revision", "2", *base])
    assert bad.exit_code == 2 and "column S: expected a whole number 1-10" in bad.output
    out = tmp_path / "fmea.xlsx"
    assert runner.invoke(app, ["fmea", "export", "--out", str(out), *base]).exit_code == 0
    assert runner.invoke(app, ["fmea", "show", str(out)]).exit_code == 0  # files still work
    imported = runner.invoke(app, ["fmea", "import", str(out), *base])
    assert imported.output.strip() == "FMEA revision 2: 17 unchanged"
    doc = json.loads(runner.invoke(app, ["fmea", "show", "--json", *base]).output)
    assert doc["revision"] == 2 and doc["status"] == "open"
    rows = {r["id"]: r for r in doc["failure_modes"]}
    assert (rows["FM-006"]["severity"], rows["FM-006"]["priority"]) == (6, "L")
    coverage = json.loads(runner.invoke(app, ["fmea", "coverage", "--json", *base]).output)
    assert coverage["SF-SYNC"][0]["mode"] == "FM-001"  # the register's coverage feeds DCavg
    assert runner.invoke(app, ["audit", "verify", *base]).exit_code == 0


def test_review_and_accept_the_registers_fmea_need_a_key(tmp_path: Path) -> None:
    base = _register(tmp_path)
    refused = runner.invoke(app, ["fmea", "accept", "--revision", "1", *base])
    assert refused.exit_code == 1
    assert "alice has no public key in this register" in refused.output


def test_case_gaps_cite_the_registers_trees_without_a_manifest(tmp_path: Path) -> None:
    base = _register(tmp_path)
    gaps = runner.invoke(app, ["case", "gaps", "--json", *base])
    assert gaps.exit_code == 0, gaps.output
    rows = [g for g in json.loads(gaps.output) if g["kind"] == "single-point-uncovered"]
    assert {g["item"] for g in rows} == {"HZ-002", "HZ-004", "HZ-011"}
    assert any("RodEndFails alone causes 'SeatDrops'" in g["message"] for g in rows)
    shown = runner.invoke(app, ["case", "show", *base], terminal_width=200)
    assert "Sn-FTA-SeatDrops [unsupported] fault tree SeatDrops" in shown.output
