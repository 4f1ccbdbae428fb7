"""Sheets: byte-identical export round trips, and imports that validate everything first."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Literal

import pytest
from openpyxl import Workbook

from hazards.errors import InvalidSheet
from hazards.roles import Role
from hazards.service import RegisterService, init_register
from tests.hazards.conftest import give_key

Team = dict[str, RegisterService]
Fmt = Literal["csv", "xlsx", "json"]


@pytest.fixture
def worked(team: Team) -> RegisterService:
    """A seeded register with an edit, an acceptance and a request for changes."""
    team["erik"].edit("HZ-006", 1, {"harm": 'burn, "hot" tower;\nsecond line'})
    team["rita"].accept("HZ-006", 2, "ok")
    team["rita"].review("HZ-002", 1, "changes-requested", "add a brake study")
    return team["admin"]


def know_the_signers(source: RegisterService, target: RegisterService) -> None:
    """Give the target register the source's users and public keys (a restore checks them)."""
    for user in source.users():
        if target.user != user.name:
            target.add_user(user.name, user.role)
        if user.public_key:
            give_key(RegisterService(target.engine, target.url, user.name))


@pytest.mark.parametrize("fmt", ["csv", "xlsx", "json"])
def test_export_import_into_an_empty_register_export_is_byte_identical(
    worked: RegisterService, tmp_path: Path, fmt: Fmt
) -> None:
    first = worked.export(fmt)
    path = tmp_path / f"register.{fmt}"
    path.write_bytes(first)
    empty = init_register(f"sqlite:///{tmp_path / 'copy.db'}", "admin2", empty=True)
    know_the_signers(worked, empty)
    result = empty.import_file(path)
    assert len(result.restored) == 15
    assert empty.export(fmt) == first
    copy = empty.get("HZ-006")
    assert (copy.revision, copy.status, copy.updated_by) == (2, "accepted", "erik")
    assert copy.harm == worked.get("HZ-006").harm
    assert empty.verify_audit().intact
    empty.close()


def test_a_register_moves_between_engines_unchanged(
    worked: RegisterService, other_pg_url: str, tmp_path: Path
) -> None:
    path = tmp_path / "register.json"
    path.write_bytes(worked.export("json"))
    other = init_register(other_pg_url, "admin2", empty=True)
    know_the_signers(worked, other)
    other.import_file(path)
    assert other.export("json") == path.read_bytes()
    other.close()


def test_json_entries_carry_risk_and_band_of_both_estimates(worked: RegisterService) -> None:
    document = json.loads(worked.export("json"))
    entry = next(e for e in document["hazards"] if e["id"] == "HZ-001")
    assert entry["initial"] == {
        "severity": 3,
        "frequency": 3,
        "probability": 3,
        "avoidance": 3,
        "risk": 27,
        "band": "intolerable",
    }
    assert (entry["residual"]["risk"], entry["residual"]["band"]) == (8, "alarp")
    assert entry["controls"][1]["safety_function"] == "SF-SYNC"


def write_csv(path: Path, rows: list[dict[str, str]]) -> Path:
    header = list(rows[0])
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, header)
        writer.writeheader()
        writer.writerows(rows)
    return path


def row(hazard_id: str, **values: str) -> dict[str, str]:
    base = {
        "id": hazard_id,
        "title": "Cable trips the caregiver",
        "hazard": "mechanical",
        "situation": "cable across the floor",
        "harm": "fall",
        "severity": "2",
        "frequency": "2",
        "probability": "2",
        "avoidance": "1",
    }
    return base | values


def test_an_engineer_imports_new_hazards_from_a_minimal_csv(team: Team, tmp_path: Path) -> None:
    path = write_csv(tmp_path / "new.csv", [row("HZ-101"), row("HZ-102", severity="1")])
    result = team["erik"].import_file(path)
    assert result.created == ("HZ-101", "HZ-102")
    h = team["erik"].get("HZ-102")
    assert (h.revision, h.created_by, h.status, h.initial.scores["S"]) == (1, "erik", "open", 1)
    assert [e.action for e in team["erik"].history("HZ-101")] == ["import"]


def test_every_bad_row_is_reported_and_nothing_is_applied(team: Team, tmp_path: Path) -> None:
    erik = team["erik"]
    before = erik.export("json")
    path = write_csv(
        tmp_path / "bad.csv",
        [
            row("HZ-101"),
            row("HZ-102", avoidance="2"),
            row("HZ-103", hazard="gravity", severity="three"),
            row("HZ-104"),
            row("hz-5"),
            row("HZ-101"),
        ],
    )
    with pytest.raises(InvalidSheet) as info:
        erik.import_file(path)
    problems = info.value.problems
    assert problems == [
        f"{path}: row 3, column avoidance: expected a possibility to avoid or limit harm score, "
        "one of (1, 3), got '2'",
        f"{path}: row 4, column hazard: expected one of "
        + ", ".join(
            [
                "mechanical",
                "electrical",
                "thermal",
                "noise",
                "vibration",
                "radiation",
                "material",
                "ergonomic",
                "environment",
                "combination",
                "energy-storage",
                "start-restart",
                "robot-motion",
                "durability",
                "contact",
                "control-failure",
            ]
        )
        + ", got 'gravity'",
        f"{path}: row 4, column severity: expected an integer score, one of (1, 2, 3, 4), "
        "got 'three'",
        f"{path}: row 6, column id: expected an id like HZ-001 (capitals, a dash, three or more "
        "digits), got 'hz-5'",
        f"{path}: row 7, column id: expected a unique id, HZ-101 is also at {path}: row 2, "
        "column id",
    ]
    assert erik.export("json") == before
    assert erik.events()[-1].action == "refused"


def test_computed_risk_that_disagrees_with_the_scores_is_reported(
    team: Team, tmp_path: Path
) -> None:
    path = write_csv(tmp_path / "r.csv", [row("HZ-101", initial_risk="9", initial_band="low")])
    with pytest.raises(InvalidSheet) as info:
        team["erik"].import_file(path)
    assert info.value.problems == [
        f"{path}: row 2, column initial_risk: expected 10 (computed from the scores) or blank, "
        "got '9'",
        f"{path}: row 2, column initial_band: expected alarp (computed from the scores) or "
        "blank, got 'low'",
    ]


def test_unknown_and_missing_columns_are_reported(team: Team, tmp_path: Path) -> None:
    path = tmp_path / "cols.csv"
    path.write_text("id,title,hazard,severity,sevrity\nHZ-101,t,thermal,1,1\n")
    with pytest.raises(InvalidSheet) as info:
        team["erik"].import_file(path)
    assert info.value.problems[0].startswith(f"{path}: row 1, column 5: unknown column 'sevrity'")
    assert info.value.problems[1] == (
        f"{path}: row 1: missing column(s) frequency, probability, avoidance"
    )


def test_bad_xlsx_cells_name_row_and_column(team: Team, tmp_path: Path) -> None:
    book = Workbook()
    sheet = book.active
    assert sheet is not None
    values = row("HZ-101")
    sheet.append(list(values))
    sheet.append([*list(values.values())[:-1], 7])
    path = tmp_path / "bad.xlsx"
    book.save(path)
    with pytest.raises(InvalidSheet) as info:
        team["erik"].import_file(path)
    assert info.value.problems == [
        f"{path}: row 2, column avoidance: expected a possibility to avoid or limit harm score, "
        "one of (1, 3), got '7'"
    ]


def test_bad_json_entries_name_entry_and_field(worked: RegisterService, tmp_path: Path) -> None:
    document = json.loads(worked.export("json"))
    document["hazards"][2]["residual"]["severity"] = 9
    document["hazards"][4]["phase"] = "flight"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InvalidSheet) as info:
        worked.import_file(path)
    assert info.value.problems == [
        f"{path}: entry 3, field residual.severity: expected a severity of harm score, "
        "one of (1, 2, 3, 4), got '9'",
        f"{path}: entry 5, field phase: expected one of transport, installation, commissioning, "
        "setup, use, cleaning, fault-finding, maintenance, decommissioning, got 'flight'",
    ]


def test_editing_an_export_and_importing_it_makes_new_revisions(team: Team, tmp_path: Path) -> None:
    erik = team["erik"]
    text = erik.export("csv").decode()
    rows = list(csv.DictReader(io.StringIO(text)))
    rows[0]["title"] = "Seat tilts when the sides desynchronise"
    rows[3]["residual_frequency"] = "2"
    rows[3]["residual_risk"] = rows[3]["residual_band"] = ""  # computed columns may be blank
    path = write_csv(tmp_path / "edited.csv", rows)
    result = erik.import_file(path)
    assert result.edited == ("HZ-001", "HZ-004") and len(result.unchanged) == 13
    assert erik.get("HZ-001").title == "Seat tilts when the sides desynchronise"
    assert erik.get("HZ-004").revision == 2
    # the same file again is now stale: someone (here: the import) changed those hazards
    with pytest.raises(InvalidSheet) as info:
        erik.import_file(path)
    assert len(info.value.problems) == 2
    assert "HZ-001 is at revision 2, the file was edited from revision 1" in info.value.problems[0]


def test_restoring_signed_records_needs_the_admin_role(
    worked: RegisterService, tmp_path: Path
) -> None:
    path = tmp_path / "full.csv"
    path.write_bytes(worked.export("csv"))
    url = f"sqlite:///{tmp_path / 'other.db'}"
    owner = init_register(url, "owner", empty=True)
    owner.add_user("erik", Role.ENGINEER)
    engineer = RegisterService(owner.engine, owner.url, "erik")
    with pytest.raises(InvalidSheet) as info:
        engineer.import_file(path)
    assert len(info.value.problems) == 15
    assert "needs the admin role" in info.value.problems[0]
    assert owner.list_hazards() == []
    owner.close()


@pytest.mark.parametrize(
    ("name", "content", "problem"),
    [
        ("x.txt", "id\n", "expected a .csv, .xlsx or .json file"),
        ("x.json", "{nope", "expected a JSON document"),
        ("x.xlsx", "not a zip", "expected an .xlsx workbook"),
        ("x.csv", "", "row 1: expected a header row"),
    ],
)
def test_unreadable_files_get_one_line(
    team: Team, tmp_path: Path, name: str, content: str, problem: str
) -> None:
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(InvalidSheet) as info:
        team["erik"].import_file(path)
    assert len(info.value.problems) == 1 and problem in info.value.problems[0]
    assert info.value.problems[0].startswith(str(path))


def test_controls_out_of_iso_12100_order_are_refused_naming_the_row(
    team: Team, tmp_path: Path
) -> None:
    controls = json.dumps(
        [{"step": "information", "description": "label"},
         {"step": "design", "description": "rounded edges"}]
    )  # fmt: skip
    rows = [row("HZ-101", controls="[]"), row("HZ-102", controls=controls)]
    path = write_csv(tmp_path / "order.csv", rows)
    with pytest.raises(InvalidSheet) as info:
        team["erik"].import_file(path)
    assert info.value.problems == [
        f"{path}: row 3, column controls: expected the controls in ISO 12100 order (design, "
        f"then safeguard, then information), but control 2 (design) follows one of step "
        f"information"
    ]
    assert team["erik"].list_hazards()[-1].id == "HZ-015"  # nothing imported


def test_a_sheet_without_control_ids_cannot_edit_numbered_controls(
    team: Team, tmp_path: Path
) -> None:
    erik = team["erik"]
    rows = list(csv.DictReader(io.StringIO(erik.export("csv").decode())))
    old = json.loads(rows[0]["controls"])
    for control in old:
        del control["id"]  # as exported before stable control ids
    rows[0]["controls"] = json.dumps(old)
    path = write_csv(tmp_path / "old.csv", rows[:1])
    with pytest.raises(InvalidSheet) as info:
        erik.import_file(path)
    assert info.value.problems == [
        f"{path}: row 2, column id: HZ-001: its controls carry no ids (a sheet from before "
        f"stable control ids): export again and re-apply your change"
    ]
