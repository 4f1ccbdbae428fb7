"""The FMEA in the register (issue 17): seeded, every change an event, tampering named, signed."""

from __future__ import annotations

from pathlib import Path

import pytest
from alembic import command
from sqlalchemy import create_engine, inspect, text

from hazards.errors import PermissionDenied, RuleViolation, StaleRevision
from hazards.hazard import signed_message
from hazards.persistence import write_engine
from hazards.roles import Role
from hazards.service import RegisterService, init_register
from hazards.signing import verify
from safetycase.analyses import load_register_analyses
from safetycase.evidence_service import EvidenceService, open_evidence
from safetycase.fmea.sheets import worksheet_csv
from safetycase.fmea.store import SHEET, FmeaService
from safetycase.persistence import VERSION_TABLE, _alembic_config
from tests.hazards.conftest import give_key


def _sql(url: str, statement: str) -> None:
    engine = create_engine(url)
    with engine.begin() as conn:
        conn.exec_driver_sql(statement)
    engine.dispose()


def _as(evidence: EvidenceService, name: str) -> FmeaService:
    register = evidence.register
    return FmeaService(EvidenceService(RegisterService(register.engine, register.url, name)))


def test_the_example_register_carries_the_example_fmea_under_the_chain(db_url: str) -> None:
    evidence = open_evidence(db_url, "alice")
    sheet = FmeaService(evidence).sheet()
    assert sheet.revision == 1 and sheet.status.value == "open"
    assert len(sheet.worksheet.modes) == 17 and all(m.example for m in sheet.worksheet.modes)
    events = FmeaService(evidence).history("FM-006")
    assert [(e.actor, e.action) for e in events] == [("example-seed", "fmea-import")]
    assert "EXAMPLE" in events[0].note
    assert evidence.verify().intact, evidence.verify().message
    open_evidence(db_url, "alice")  # a second open seeds nothing again
    assert len(FmeaService(evidence).sheet().worksheet.modes) == 17
    evidence.register.close()


def test_every_change_is_an_event_and_a_direct_table_edit_is_named(db_url: str) -> None:
    evidence = open_evidence(db_url, "alice")
    fmea = FmeaService(evidence)
    sheet = fmea.edit("FM-003", 1, {"occurrence": 2})
    assert sheet.revision == 2
    sheet = fmea.delete("FM-017", 2)
    assert [m.id for m in sheet.worksheet.modes][-1] == "FM-016"
    with pytest.raises(StaleRevision):
        fmea.edit("FM-003", 2, {"occurrence": 3})
    actions = [e.action for e in fmea.history("FM-003")]
    assert actions == ["fmea-import", "fmea-edit"]
    assert evidence.verify().intact, evidence.verify().message

    _sql(db_url, "UPDATE sc_fmea_modes SET data = REPLACE(data, '\"severity\":10', "
                 "'\"severity\":3') WHERE id = 'FM-006'")  # fmt: skip
    report = evidence.verify()
    assert not report.intact
    assert report.message.startswith("sc_fmea_modes FM-006: its rows differ from its last event")
    _sql(db_url, "UPDATE sc_fmea_modes SET data = REPLACE(data, '\"severity\":3', "
                 "'\"severity\":10') WHERE id = 'FM-006'")  # fmt: skip
    assert evidence.verify().intact

    _sql(db_url, "DELETE FROM sc_fmea_modes WHERE id = 'FM-010'")
    assert evidence.verify().message.startswith("sc_fmea_modes FM-010: missing, but the audit")
    _sql(db_url, "INSERT INTO sc_fmea_modes (id, sheet, position, data, revision, updated_by, "
                 "updated_at) SELECT 'FM-010', sheet, 10, data, revision, updated_by, updated_at "
                 "FROM sc_fmea_modes WHERE id = 'FM-011'")  # fmt: skip
    assert evidence.verify().message.startswith("sc_fmea_modes FM-010: its rows differ")
    _sql(db_url, "DELETE FROM sc_fmea_modes WHERE id = 'FM-010'")
    evidence.register.close()


def test_an_import_is_one_revision_and_the_sheet_revision_is_guarded(
    db_url: str, tmp_path: Path
) -> None:
    evidence = open_evidence(db_url, "alice")
    fmea = FmeaService(evidence)
    sheet = fmea.sheet().worksheet
    path = tmp_path / "fmea.csv"
    path.write_bytes(worksheet_csv(sheet).replace(b"Rod end cracks", b"Rod end breaks"))
    result = fmea.import_file(path)
    assert (result.revision, result.edited, len(result.unchanged)) == (2, ("FM-006",), 16)
    assert fmea.import_file(path).describe() == "FMEA revision 2: 17 unchanged"
    _sql(db_url, "UPDATE sc_fmea_sheets SET revision = 1")
    report = evidence.verify()
    assert report.message.startswith("sc_fmea_sheets FMEA: its revision or signatures")
    evidence.register.close()


def test_reviews_and_acceptances_sign_the_revision_with_the_users_keys(sqlite_url: str) -> None:
    evidence = open_evidence(sqlite_url, "alice")
    admin = evidence.register
    for name, role in (("erik", Role.ENGINEER), ("rita", Role.REVIEWER), ("olga", Role.OPERATOR)):
        admin.add_user(name, role)
    give_key(admin)
    rita = _as(evidence, "rita")
    give_key(rita.register)
    erik = _as(evidence, "erik")
    with pytest.raises(PermissionDenied):
        _as(evidence, "olga").edit("FM-001", 1, {"severity": 8})
    with pytest.raises(PermissionDenied):
        erik.accept(1)  # engineers do not sign: refused and logged
    assert admin.events(limit=1)[0].action == "refused"

    erik.edit("FM-006", 1, {"actions": []})  # priority H without an action
    with pytest.raises(RuleViolation, match="FM-006 have priority H and no action"):
        rita.accept(2)
    erik.edit("FM-006", 2, {"actions": [{"text": "weekly torque check", "owner": "service"}]})
    with pytest.raises(RuleViolation, match="current revision is 3"):
        rita.review(2)
    with pytest.raises(RuleViolation, match="say what should change"):
        rita.review(3, "changes-requested")
    rita.review(3)
    sheet = rita.accept(3, "checked against the drive chain drawings")
    assert sheet.status.value == "accepted"
    signature = sheet.signatures[-1]
    message = signed_message(SHEET, 3, sheet.digest(), "accepted", signature.at)
    assert signature.message(SHEET) == message
    assert verify(signature.public_key, signature.signature, message)
    assert evidence.verify().intact, evidence.verify().message

    alice = FmeaService(evidence)
    assert alice.edit("FM-002", 3, {"detection": 4}).revision == 4
    assert rita.sheet().status.value == "open"  # a new revision is open again
    with pytest.raises(RuleViolation, match="changed the worksheet since its last acceptance"):
        alice.review(4)  # nobody signs their own change, admins neither
    assert rita.review(4).status.value == "reviewed"
    _sql(sqlite_url, "DELETE FROM sc_fmea_signatures WHERE position = 2")
    assert evidence.verify().message.startswith("sc_fmea_sheets FMEA: its revision or signatures")
    admin.close()


def test_load_register_analyses_gives_the_pack_the_worksheet_and_trees(sqlite_url: str) -> None:
    evidence = open_evidence(sqlite_url, "alice")
    with evidence._read() as store:
        analyses = load_register_analyses(store.session)
    assert analyses.fmea is not None and len(analyses.fmea.modes) == 17
    assert analyses.fmea_revision == 1
    names = [t.tree.name for t in analyses.trees]
    assert names == ["SeatDrops", "SeatTilts", "UnexpectedMotion"]
    assert analyses.trees[0].hazards == ("HZ-002", "HZ-004", "HZ-011")
    assert {p.event.name for p in analyses.single_points() if not p.covered} == {
        "RodEndFails",
        "SeatWeldCracks",
    }
    evidence.register.close()


def test_an_empty_register_has_no_fmea_and_no_trees(sqlite_url: str) -> None:
    init_register(sqlite_url, "alice", empty=True).close()
    evidence = open_evidence(sqlite_url, "alice", create=False)
    sheet = FmeaService(evidence).sheet()
    assert (sheet.revision, sheet.worksheet.modes) == (0, ())
    with evidence._read() as store:
        analyses = load_register_analyses(store.session)
    assert analyses.fmea is None and analyses.trees == ()
    evidence.register.close()


def test_upgrading_from_safetycase_0002_loses_nothing(db_url: str) -> None:
    register = init_register(db_url, "alice")  # the safety case's tables as before issue 17
    with write_engine(register.engine).begin() as conn:
        command.upgrade(_alembic_config(conn), "safetycase_0002")
    old = EvidenceService(register)
    old.add_document("inspection", document_type="inspection")
    before = [e.model_dump() for e in old.list_evidence()]
    assert not inspect(register.engine).has_table("sc_fmea_modes")
    register.close()
    upgraded = open_evidence(db_url, "alice", create=False)  # migrates, then seeds the EXAMPLE
    engine = create_engine(db_url)
    with engine.connect() as conn:
        version = conn.execute(text(f"SELECT version_num FROM {VERSION_TABLE}")).scalar()
    engine.dispose()
    assert version == "safetycase_0003"
    assert [e.model_dump() for e in upgraded.list_evidence()] == before
    assert len(FmeaService(upgraded).sheet().worksheet.modes) == 17
    report = upgraded.verify()
    assert report.intact, report.message
    upgraded.register.close()
