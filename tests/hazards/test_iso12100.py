"""ISO 12100-complete assessment (issue 16): the machine's limits, and per hazard the task,
zone, hazardous event, data sources and their uncertainty — CLI, sheets, chain, replay."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from sqlalchemy import text
from typer.testing import CliRunner, Result

from hazards.errors import InvalidSheet
from hazards.hazard import HazardDraft
from hazards.machine import MachineLimits
from hazards.service import init_register
from safetycase.cli import app
from tests.hazards.conftest import raw_engine


@pytest.fixture
def cli(sqlite_url: str, monkeypatch: pytest.MonkeyPatch) -> CliRunner:
    monkeypatch.setenv("RISEGUARD_DB", sqlite_url)
    monkeypatch.setenv("RISEGUARD_USER", "admin")
    runner = CliRunner()
    assert runner.invoke(app, ["init"]).exit_code == 0
    return runner


def _run(runner: CliRunner, *args: str) -> Result:
    return runner.invoke(app, list(args))


def test_hazard_fields_are_added_edited_and_shown(cli: CliRunner) -> None:
    added = _run(
        cli, "hazards", "add", "HZ-016", "--title", "Cable across the floor",
        "--hazard", "mechanical", "--score", "severity=2,frequency=2,probability=2,avoidance=1",
        "--task", "walking round the robot", "--zone", "floor behind the tower",
        "--event", "a foot catches the cable", "--data-sources", "site visit",
        "--uncertainty", "one site seen",
    )  # fmt: skip
    assert added.exit_code == 0, added.stderr
    edited = _run(cli, "hazards", "edit", "HZ-016", "--rev", "1", "--uncertainty", "two sites")
    assert edited.exit_code == 0, edited.stderr
    shown = _run(cli, "hazards", "show", "HZ-016").stdout
    assert "  task        walking round the robot" in shown
    assert "  zone        floor behind the tower" in shown
    assert "  event       a foot catches the cable" in shown
    assert "  uncertainty two sites" in shown
    assert _run(cli, "audit", "verify").exit_code == 0


def test_the_machine_limits_are_edited_shown_and_under_the_chain(
    cli: CliRunner, sqlite_url: str
) -> None:
    shown = _run(cli, "register", "limits", "show").stdout
    assert shown.startswith("intended use: EXAMPLE: helps one seated adult stand up")
    edited = _run(cli, "register", "limits", "edit", "--space", "2 m x 2 m, level floor")
    assert edited.exit_code == 0 and edited.stdout.strip() == "limits saved"
    data = json.loads(_run(cli, "register", "limits", "show", "--format", "json").stdout)
    assert data["space"] == "2 m x 2 m, level floor"
    denied = _run(cli, "register", "limits", "edit", "--time", "10 y", "--user", "nobody")
    assert denied.exit_code == 1 and "nobody is not a user" in denied.stderr
    empty = _run(cli, "register", "limits", "edit")
    assert empty.exit_code == 2 and "nothing to change" in empty.stderr
    engine = raw_engine(sqlite_url)
    with engine.begin() as conn:  # a tester edits the row by hand
        conn.execute(text("UPDATE hz_meta SET value = '{}' WHERE key = 'limits'"))
    engine.dispose()
    caught = _run(cli, "audit", "verify")
    assert caught.exit_code == 3
    assert "hz_meta limits: the machine's limits differ from those of the audit trail" in (
        caught.stderr
    )


def test_the_medical_device_classification_is_a_recorded_decision(
    cli: CliRunner, sqlite_url: str
) -> None:
    """ISO 13482 or IEC 80601-2-78: the decision is a register item, seeded as EXAMPLE,
    edited under the chain, and blank until written in a register of one's own."""
    shown = _run(cli, "register", "limits", "show").stdout
    line = next(x for x in shown.splitlines() if x.startswith("classification decision"))
    assert "EXAMPLE" in line and "ISO 13482" in line and "IEC 80601-2-78" in line
    decided = "IEC 80601-2-78: sold to clinics for rehabilitation under medical supervision"
    edited = _run(cli, "register", "limits", "edit", "--classification", decided)
    assert edited.exit_code == 0, edited.stderr
    data = json.loads(_run(cli, "register", "limits", "show", "--format", "json").stdout)
    assert data["classification"] == decided
    assert _run(cli, "audit", "verify").exit_code == 0
    assert MachineLimits().missing()[-1].startswith("classification decision")


def test_the_fields_go_through_every_sheet_format(tmp_path: Path) -> None:
    admin = init_register(f"sqlite:///{tmp_path / 'r.db'}", "admin")
    header = next(csv.reader(io.StringIO(admin.export("csv").decode())))
    assert header[7:12] == ["task", "hazard_zone", "hazardous_event", "data_sources",
                            "uncertainty"]  # fmt: skip
    entry = json.loads(admin.export("json"))["hazards"][0]
    assert entry["hazardous_event"] == "EXAMPLE: one side lags: the seat tilts"
    rows = list(csv.DictReader(io.StringIO(admin.export("csv").decode())))
    rows[0]["hazard_zone"] = "seat, both main actuators"
    path = tmp_path / "edited.csv"
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert admin.import_file(path).edited == ("HZ-001",)
    assert admin.get("HZ-001").hazard_zone == "seat, both main actuators"
    admin.close()


def test_blank_new_fields_leave_the_stored_content_and_digest_as_before() -> None:
    draft = HazardDraft.model_validate(
        {"id": "HZ-100", "title": "Pinch", "category": "mechanical",
         "initial": {"scores": {"S": 1, "F": 1, "Ps": 1, "A": 1}}}
    )  # fmt: skip
    before = {k: v for k, v in draft.model_dump(mode="json").items() if v != ""}
    before["situation"] = before["harm"] = before["rationale"] = ""  # fields of before
    assert json.loads(draft.content_json()) == before
    filled = draft.model_copy(update={"task": "cleaning"})
    assert filled.digest() != draft.digest() and '"task": "cleaning"' in filled.content_json()


def test_a_json_export_carries_the_limits_into_another_register(tmp_path: Path) -> None:
    source = init_register(f"sqlite:///{tmp_path / 'a.db'}", "admin")
    document = json.loads(source.export("json"))
    assert document["limits"]["space"].startswith("EXAMPLE: a level floor")
    document["hazards"] = []
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(document))
    target = init_register(f"sqlite:///{tmp_path / 'b.db'}", "admin", empty=True)
    assert target.import_file(path).limits
    assert target.machine_limits() == source.machine_limits()
    assert not target.import_file(path).limits  # the same again changes nothing
    document["limits"] = {"space": 3}
    path.write_text(json.dumps(document))
    with pytest.raises(InvalidSheet) as info:
        target.import_file(path)
    assert info.value.problems[0].startswith(f"{path}: field limits.space: expected ")
    assert target.verify_audit().intact
    source.close()
    target.close()
