"""Safety-function records and fault trees under the chain: a direct edit is named (17, 15)."""

from __future__ import annotations

import json
from pathlib import Path

from sqlalchemy import create_engine
from typer.testing import CliRunner

from hazards.audit import utc_now
from hazards.repository import canonical
from safetycase.cli import app
from safetycase.evidence_service import open_evidence
from safetycase.functional_safety.records import example_records
from safetycase.sf_service import SafetyFunctionService

runner = CliRunner()


def _sql(url: str, statement: str) -> None:
    engine = create_engine(url)
    with engine.begin() as conn:
        conn.exec_driver_sql(statement)
    engine.dispose()


def test_a_safety_function_record_changed_by_hand_is_named(db_url: str) -> None:
    evidence = open_evidence(db_url, "alice")
    records = SafetyFunctionService(evidence)
    stored = records.get("SF-THERMAL")
    records.edit("SF-THERMAL", stored.revision, {"response_source": "checked at 40 °C"})
    assert evidence.verify().intact, evidence.verify().message
    _sql(db_url, "UPDATE sc_safety_functions SET data = REPLACE(data, 'checked at 40', "
                 "'checked at 60') WHERE id = 'SF-THERMAL'")  # fmt: skip
    report = evidence.verify()
    assert not report.intact
    assert report.message.startswith("sc_safety_functions SF-THERMAL: its rows differ")
    _sql(db_url, "UPDATE sc_safety_functions SET data = REPLACE(data, 'checked at 60', "
                 "'checked at 40') WHERE id = 'SF-THERMAL'")  # fmt: skip
    assert evidence.verify().intact
    _sql(db_url, "UPDATE sc_safety_functions SET revision = 5 WHERE id = 'SF-SYNC'")
    assert evidence.verify().message.startswith("sc_safety_functions SF-SYNC: its rows differ")
    _sql(db_url, "UPDATE sc_safety_functions SET revision = 1 WHERE id = 'SF-SYNC'")
    _sql(db_url, "DELETE FROM sc_safety_functions WHERE id = 'SF-WATCHDOG'")
    assert evidence.verify().message.startswith("sc_safety_functions SF-WATCHDOG: missing")
    evidence.register.close()


def test_records_seeded_before_seeding_was_an_event_still_verify(sqlite_url: str) -> None:
    evidence = open_evidence(sqlite_url, "alice")  # rows as the code before issue 17 seeded them
    now = utc_now()
    for record in example_records():
        data = canonical(record.model_dump(mode="json")).replace("'", "''")
        _sql(sqlite_url, "INSERT INTO sc_safety_functions VALUES "
                         f"('{record.id}', 1, '{data}', '(seed)', '{now}')")  # fmt: skip
    assert evidence.verify().intact, evidence.verify().message
    _sql(sqlite_url, "UPDATE sc_safety_functions SET revision = 2 WHERE id = 'SF-STROKE'")
    assert evidence.verify().message.startswith(
        "sc_safety_functions SF-STROKE: a row no event made"
    )
    evidence.register.close()


def test_fault_trees_in_the_register_import_export_and_tampering(
    db_url: str, tmp_path: Path
) -> None:
    evidence = open_evidence(db_url, "alice")
    evidence.register.close()
    base = ["--db", db_url, "--user", "alice"]
    listed = runner.invoke(app, ["fta", "list", *base], terminal_width=200)
    assert listed.exit_code == 0, listed.output
    assert listed.output.splitlines()[0].startswith("SeatDrops")
    assert listed.output.splitlines()[-1] == "3 fault trees in the register"
    out = tmp_path / "drops.xml"
    assert (
        runner.invoke(app, ["fta", "export", "SeatDrops", "--out", str(out), *base]).exit_code == 0
    )
    analysed = runner.invoke(app, ["fta", "analyse", str(out), "--json"])
    assert json.loads(analysed.output)["top_event"] == "SeatDrops"
    out.write_text(out.read_text().replace("Rod end", "Rod-end"))
    stored = runner.invoke(app, ["fta", "import", str(out), "--hazards", "HZ-002,HZ-004", *base])
    assert stored.output.strip() == "stored fault tree SeatDrops revision 2 for HZ-002 HZ-004"
    bad = runner.invoke(app, ["fta", "import", str(out), "--hazards", "drop", *base])
    assert bad.exit_code == 2 and "hazards: expected a list of hazard ids" in bad.output
    verified = runner.invoke(app, ["audit", "verify", *base])
    assert verified.exit_code == 0, verified.output
    _sql(db_url, "UPDATE sc_fault_trees SET hazards = '[\"HZ-002\"]' WHERE name = 'SeatDrops'")
    verified = runner.invoke(app, ["audit", "verify", *base])
    assert verified.exit_code == 3
    assert "sc_fault_trees SeatDrops: its rows differ from its last event" in verified.output


def test_a_tree_name_too_long_for_the_column_is_one_line(sqlite_url: str, tmp_path: Path) -> None:
    open_evidence(sqlite_url, "alice").register.close()
    name = "T" + "x" * 140
    tree = tmp_path / "long.xml"
    tree.write_text(
        f'<opsa-mef><define-fault-tree name="{name}"><define-gate name="top"><or>'
        '<basic-event name="a"/><basic-event name="b"/></or></define-gate>'
        '<define-basic-event name="a"><float value="0.1"/></define-basic-event>'
        '<define-basic-event name="b"><float value="0.1"/></define-basic-event>'
        "</define-fault-tree></opsa-mef>"
    )
    args = [
        "fta",
        "import",
        str(tree),
        "--hazards",
        "HZ-001",
        "--db",
        sqlite_url,
        "--user",
        "alice",
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert "fault tree name Txxx" in result.output and "at most 128 characters" in result.output
