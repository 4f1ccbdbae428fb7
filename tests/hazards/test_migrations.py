"""Upgrading a register from the schema before issue 15 (hazards_0001) loses nothing."""

from __future__ import annotations

import hashlib
import json

from alembic import command
from sqlalchemy import inspect

from hazards.hazard import Control, HazardDraft
from hazards.persistence import VERSION_TABLE, _alembic_config, script_heads, write_engine
from hazards.roles import Role
from hazards.service import RegisterService, init_register, open_register
from hazards.signing import verify
from tests.hazards.conftest import give_key, raw_engine


def test_upgrade_from_0001_keeps_every_row_and_the_chain(db_url: str) -> None:
    admin = init_register(db_url, "admin", empty=True)  # no keyed signatures before 0002
    admin.add(
        HazardDraft.model_validate(
            {"id": "HZ-006", "title": "Heat", "category": "thermal",
             "initial": {"scores": {"S": 2, "F": 2, "Ps": 2, "A": 1}}}
        )
    )  # fmt: skip
    admin.add_user("rita", Role.REVIEWER)
    admin.edit("HZ-006", 1, {"harm": "burn"})
    before = admin.export("json")
    events = admin.info().events
    admin.close()
    engine = raw_engine(db_url)
    with write_engine(engine).begin() as conn:  # back to the schema of before the keys
        command.downgrade(_alembic_config(conn), "hazards_0001")
    columns = {c["name"] for c in inspect(engine).get_columns("hz_users")}
    assert "public_key" not in columns
    engine.dispose()
    upgraded = open_register(db_url, "admin", create=False)  # migrates to the newest
    engine = raw_engine(db_url)
    with engine.connect() as conn:
        version = conn.exec_driver_sql(f"SELECT version_num FROM {VERSION_TABLE}").scalar()
    engine.dispose()
    assert {version} == script_heads()
    assert upgraded.export("json") == before
    assert upgraded.info().events == events
    assert [u.name for u in upgraded.users()] == ["admin", "rita"]
    report = upgraded.verify_audit()
    assert report.intact, report.message
    upgraded.close()


def _legacy_add(url: str, hazard_id: str, descriptions: list[str]) -> str:
    """Write a hazard as the register wrote it before hazards_0004 (controls without ids, in
    the table and in its `add` event); its content text (what its digest was taken over)."""
    from sqlalchemy.orm import Session

    from hazards.audit import utc_now
    from hazards.hazard import Hazard
    from hazards.method import default_method
    from hazards.persistence import HazardRow
    from hazards.repository import Repository, row_values

    data = {
        "id": hazard_id, "title": "Pinch", "category": "mechanical",
        "initial": {"scores": {"S": 2, "F": 2, "Ps": 2, "A": 1}},
        "controls": [{"step": "safeguard", "description": d} for d in descriptions],
    }  # fmt: skip
    now = utc_now()
    hazard = Hazard.model_validate(
        {**data, "revision": 1, "status": "open", "created_by": "admin", "created_at": now,
         "updated_by": "admin", "updated_at": now}
    )  # fmt: skip
    legacy = hazard.draft().stored_data()  # the content as the old model wrote it
    for control in legacy["controls"]:
        del control["id"]
    content = json.dumps(legacy, sort_keys=True, ensure_ascii=False)
    engine = raw_engine(url)
    with Session(write_engine(engine)) as session, session.begin():
        repo = Repository(session)
        repo.lock()
        values = row_values(hazard, default_method())
        session.add(HazardRow(**{**values, "content": content}))
        repo.append(now, "admin", "add", hazard_id, 1, None, legacy)
    engine.dispose()
    return content


def test_upgrade_to_0004_numbers_controls_by_position_and_keeps_signatures(db_url: str) -> None:
    admin = init_register(db_url, "admin", empty=True)
    give_key(admin)
    admin.add_user("rita", Role.REVIEWER)
    rita = RegisterService(admin.engine, admin.url, "rita")
    give_key(rita)
    admin.add(
        HazardDraft.model_validate(
            {"id": "HZ-100", "title": "Crush", "category": "mechanical",
             "initial": {"scores": {"S": 1, "F": 1, "Ps": 1, "A": 1}},
             "controls": [{"step": "design", "description": "gap 25 mm"},
                          {"step": "information", "description": "label"}]}
        )
    )  # fmt: skip
    rita.accept("HZ-100", 1)
    admin.close()
    engine = raw_engine(db_url)
    with write_engine(engine).begin() as conn:  # the schema before control ids
        command.downgrade(_alembic_config(conn), "hazards_0003")
    engine.dispose()
    legacy = _legacy_add(db_url, "HZ-200", ["cover", "interlock", "light curtain"])
    old_digest = hashlib.sha256(legacy.encode()).hexdigest()  # what the old code signed

    upgraded = open_register(db_url, "admin", create=False)  # migrates to the newest
    report = upgraded.verify_audit()
    assert report.intact, report.message
    assert [(c.id, c.description) for c in upgraded.get("HZ-200").controls] == [
        ("HZ-200/C-0001", "cover"),
        ("HZ-200/C-0002", "interlock"),
        ("HZ-200/C-0003", "light curtain"),
    ]
    assert upgraded.get("HZ-200").draft().digest() == old_digest
    accepted = upgraded.get("HZ-100")
    assert accepted.status.value == "accepted" and accepted.revision == 1
    signature = accepted.signatures[-1]
    assert signature.digest == accepted.draft().digest()
    assert verify(signature.public_key, signature.signature, signature.message("HZ-100"))
    assert [e.action for e in upgraded.history("HZ-200")] == ["add", "control-ids"]
    # a new control after the upgrade continues the numbering
    upgraded.add_control(
        "HZ-200", 1, Control.model_validate({"step": "design", "description": "guard"})
    )
    assert upgraded.get("HZ-200").controls[0].id == "HZ-200/C-0004"
    assert upgraded.verify_audit().intact
    upgraded.close()
