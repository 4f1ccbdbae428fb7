"""`riseguard evidence|case|export audit`: outputs, exit codes, nothing half-written."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner, Result

from safetycase.cli import app
from supervisor.faults import SafetyFunction
from supervisor.verify_recovery import RECOVERY_KINDS
from tests.safetycase.conftest import sf_record, verify_json

Invoke = Callable[..., Result]


@pytest.fixture
def cli(tmp_path: Path) -> Invoke:
    """Run the CLI against a register in the test's folder, as alice (its creator, admin)."""
    runner = CliRunner()
    db = f"sqlite:///{tmp_path / 'register.db'}"

    def invoke(*args: str, user: str = "alice") -> Result:
        return runner.invoke(
            app, [*args], env={"RISEGUARD_DB": db, "RISEGUARD_USER": user}, catch_exceptions=False
        )

    assert invoke("init").exit_code == 0  # only init creates a register
    return invoke


def _json(result: Result) -> list[dict[str, object]]:
    data = json.loads(result.stdout)
    assert isinstance(data, list)
    return data


def test_hand_entered_cycles_and_temperatures(cli: Invoke) -> None:
    first = cli("evidence", "add-cycle", "--duration", "8.3", "--cycles-required", "2")
    assert first.exit_code == 0, first.output
    assert "started campaign EV-0001" in first.stdout and "open" in first.stdout
    second = cli("evidence", "add-cycle", "--campaign", "EV-0001", "--duration", "8.2")
    assert second.exit_code == 0 and "2/2 cycles" in second.stdout and "pass" in second.stdout
    temp = cli(
        "evidence",
        "add-temperature",
        "--campaign",
        "EV-0001",
        "--control-unit",
        "29.5",
        "--driver",
        "30",
        "--driver",
        "31",
        "--cycle",
        "1",
    )
    assert temp.exit_code == 0 and "started temperature log EV-0002" in temp.stdout
    records = _json(cli("evidence", "list", "--json"))
    assert [r["id"] for r in records] == ["EV-0001", "EV-0002"]
    assert records[1]["details"]["readings"][0]["drivers_c"] == [30.0, 31.0]  # type: ignore[index]


def test_bad_input_exits_2_with_one_line_and_writes_nothing(cli: Invoke, tmp_path: Path) -> None:
    cli("evidence", "add-cycle", "--duration", "8.3")
    bad = cli("evidence", "add-cycle", "--campaign", "EV-0001", "--duration", "-1")
    assert bad.exit_code == 2
    assert bad.stderr.strip().splitlines() == [
        "error: EV-0001 cycle 2: duration_s: Input should be greater than 0"
    ]
    path = verify_json(tmp_path, [sf_record("SF-SYNC"), {"safety_function": "SF-STROKE"}])
    imported = cli("evidence", "import-verification", str(path))
    assert imported.exit_code == 2
    assert f"{path}: records[2]: field runs" in imported.stderr
    kind = cli("evidence", "add-document", "minutes", "--type", "memo")
    assert kind.exit_code == 2 and "--type memo" in kind.stderr
    assert [r["id"] for r in _json(cli("evidence", "list", "--json"))] == ["EV-0001"]


def test_refusals_exit_1(cli: Invoke, tmp_path: Path) -> None:
    missing = cli("evidence", "add-cycle", "--campaign", "EV-0042", "--duration", "8")
    assert missing.exit_code == 1 and "no evidence EV-0042" in missing.stderr
    assert cli("users", "add", "olga", "--role", "operator").exit_code == 0
    path = verify_json(tmp_path, [sf_record("SF-SYNC")])
    refused = cli("evidence", "import-verification", str(path), user="olga")
    assert refused.exit_code == 1 and "olga (operator) may not import-evidence" in refused.stderr
    assert cli("evidence", "add-cycle", "--duration", "8", user="olga").exit_code == 0


def test_import_verification_twice_and_list_stale(cli: Invoke, tmp_path: Path) -> None:
    path = verify_json(tmp_path, [sf_record("SF-SYNC")], software_version="0.0.1")
    assert "1 created (EV-0001)" in cli("evidence", "import-verification", str(path)).stdout
    assert "1 unchanged (EV-0001)" in cli("evidence", "import-verification", str(path)).stdout
    listing = cli("evidence", "list", "--stale")
    assert "EV-0001" in listing.stdout and "STALE" in listing.stdout
    assert "no evidence records" in cli("evidence", "list", "--current").stdout


def test_case_show_gaps_and_export(cli: Invoke, tmp_path: Path) -> None:
    shown = cli("case", "show")
    assert shown.exit_code == 0 and shown.stdout.startswith("✘ G1 [unsupported]")
    gaps = cli("case", "gaps", "--json")
    rows = _json(gaps)
    assert {"kind", "item", "hazard", "message"} == set(rows[0])
    assert cli("case", "gaps", "--strict").exit_code == 1
    yaml_out = tmp_path / "case.yaml"
    assert cli("case", "export", "--format", "yaml", "--out", str(yaml_out)).exit_code == 0
    assert "G1" in yaml.safe_load(yaml_out.read_text(encoding="utf-8"))
    mermaid = cli("case", "export", "--format", "mermaid")
    assert mermaid.stdout.startswith("flowchart TB")
    png = tmp_path / "case.png"
    made = cli("case", "export", "--format", "png", "--out", str(png), "--engine", "matplotlib")
    assert made.exit_code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    assert "drawn by matplotlib" in made.stdout
    no_out = cli("case", "export", "--format", "svg")
    assert no_out.exit_code == 2 and "give --out FILE" in no_out.stderr


def test_export_audit_formats(cli: Invoke, tmp_path: Path) -> None:
    out = tmp_path / "pack"
    done = cli("export", "audit", "--out", str(out), "--format", "html")
    assert done.exit_code == 0, done.output
    assert (out / "audit-pack.html").is_file() and "audit trail intact" in done.stdout
    assert "audit pack: written" in done.stderr and "elapsed" in done.stderr  # issue 19
    assert "audit pack" not in done.stdout  # the progress is not in what a script reads
    wrong = cli("export", "audit", "--out", str(tmp_path / "other"), "--format", "docx")
    assert wrong.exit_code == 2 and "--format docx" in wrong.stderr
    assert not (tmp_path / "other").exists()


def test_export_audit_document_control_options(cli: Invoke, tmp_path: Path) -> None:
    out = tmp_path / "pack"
    done = cli(
        "export",
        "audit",
        "--out",
        str(out),
        "--format",
        "html",
        "--document-number",
        "RG-RA-042",
        "--revision",
        "B",
        "--approved-by",
        "Dr. Quality",
    )
    assert done.exit_code == 0, done.output
    body = (out / "audit-pack.html").read_text(encoding="utf-8")
    assert "RG-RA-042 rev. B" in body and "<td>Dr. Quality</td>" in body
    assert json.loads((out / "head.json").read_text())["revision"] == "B"
    for option, name in (("--analyses", "missing.toml"), ("--rationales", "missing.toml")):
        refused = cli("export", "audit", "--out", str(tmp_path / "x"), option, name)
        assert refused.exit_code == 2 and "missing.toml: cannot be read" in refused.stderr
        assert len(refused.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "x").exists()  # nothing half-written


def test_run_verification_shows_its_progress_on_stderr(cli: Invoke) -> None:
    """Issue 19: a whole campaign ran with nothing on the screen until it ended."""
    done = cli("evidence", "run-verification", "--runs", "1")
    assert done.exit_code == 0, done.output
    assert "SF-SYNC" in done.stdout and "verification" not in done.stdout
    final = [line for line in done.stderr.splitlines() if "verification" in line][-1]
    assert "12/12" in final and "elapsed" in final and "left" in final


def test_plot_writes_the_evidence_figures(cli: Invoke, tmp_path: Path) -> None:
    cli("evidence", "add-cycle", "--duration", "8.3")
    cli("evidence", "add-cycle", "--campaign", "EV-0001", "--duration", "8.4")
    cli(
        "evidence",
        "add-temperature",
        "--campaign",
        "EV-0001",
        "--control-unit",
        "29",
        "--cycle",
        "1",
    )
    done = cli("evidence", "plot", "--out", str(tmp_path / "fig"))
    assert done.exit_code == 0, done.output
    names = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert names == ["coverage.png", "durations.png", "temperatures-EV-0002.png"]


def test_run_verification_imports_one_record_per_safety_function(cli: Invoke) -> None:
    done = cli("evidence", "run-verification", "--runs", "1")
    assert done.exit_code == 0, done.output
    every = len(SafetyFunction)  # one record per safety function (eleven with SF-FEEDBACK)
    kinds = len(RECOVERY_KINDS)  # and one per fault kind of the recovery campaign
    assert "SF-SYNC" in done.stdout and f"{every + kinds} created" in done.stdout
    records = _json(cli("evidence", "list", "--kind", "verification", "--json"))
    assert len(records) == every
    recoveries = _json(cli("evidence", "list", "--kind", "recovery", "--json"))
    assert len(recoveries) == kinds
    assert all(r["software_version"] == records[0]["software_version"] for r in records)
    bad = cli("evidence", "run-verification", "--runs", "0")
    assert bad.exit_code == 2
