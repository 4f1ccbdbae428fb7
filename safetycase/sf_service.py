"""The safety-function records of a register: read, edited with a revision check, audited.

The records live in `sc_safety_functions` next to the evidence. A register that has none gets
the seeded EXAMPLE records on first read (one per safety function, each an event). An edit
names the revision it was made on (a stale one is refused, as for hazards), is allowed to
engineers and admins, and appends an event with the record before and after to the register's
audit chain. Every event carries `state`, the digest of the stored row after it, which
`audit verify` compares with the row (`first_sf_disagreement`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from hazards.audit import utc_now
from hazards.errors import NotFound, PermissionDenied, StaleRevision
from hazards.replay import Replayed, state_digest
from hazards.repository import canonical
from hazards.roles import Role
from safetycase.chain_state import Recorded, first_state_disagreement, newest_events
from safetycase.evidence import Evidence, RecoveryDetails, VerificationDetails
from safetycase.evidence_service import EvidenceService
from safetycase.functional_safety.records import (
    SafetyFunctionRecord,
    SfVerdict,
    example_records,
    record_from_data,
    verdict,
)
from safetycase.persistence import SafetyFunctionRow
from supervisor.faults import SafetyFunction

EDIT_ROLES = frozenset({Role.ENGINEER, Role.ADMIN})
EDIT_ACTION = "edit-safety-function"
SEED_ACTION = "seed-safety-function"
SEEDER = "(seed)"


def _row_data(session: Session, sf_id: str | None = None) -> dict[str, dict[str, Any]]:
    """Each stored row as plain data (what a `state` digest covers), by id."""
    query = select(*SafetyFunctionRow.__table__.columns)
    if sf_id is not None:
        query = query.where(SafetyFunctionRow.id == sf_id)
    return {r.id: dict(r._mapping) for r in session.connection().execute(query)}


def _state(session: Session, sf_id: str) -> str:
    session.flush()
    return state_digest(_row_data(session, sf_id)[sf_id])


def _seeded_before_events(sf_id: str, row: dict[str, Any]) -> bool:
    """A row seeded before seeding was an event: revision 1 by the seed, the example record."""
    seeds = {r.id: canonical(r.model_dump(mode="json")) for r in example_records()}
    return bool(
        row["revision"] == 1 and row["updated_by"] == SEEDER and seeds.get(sf_id) == row["data"]
    )


def _expected(sf_id: str, event: Recorded) -> str | None:
    """The row an edit event without `state` describes (its `after` is the whole record)."""
    if event.action != EDIT_ACTION or not isinstance(event.after, dict):
        return None
    row = {
        "id": sf_id,
        "revision": event.revision,
        "data": canonical(event.after),
        "updated_by": event.actor,
        "updated_at": event.at,
    }
    return state_digest(row)


def first_sf_disagreement(session: Session, replayed: Replayed) -> str | None:
    """The first safety-function record whose row differs from its newest event, as one line."""
    rows = _row_data(session)
    ids = set(rows) | {e for e in replayed.last if e in _SF_IDS}
    recorded = {
        e: r for e, r in newest_events(session, replayed, ids).items() if r.action in _SF_ACTIONS
    }
    return first_state_disagreement(
        "sc_safety_functions",
        rows,
        recorded,
        expected=_expected,
        unrecorded_ok=_seeded_before_events,
    )


_SF_IDS = frozenset(str(sf) for sf in SafetyFunction)
_SF_ACTIONS = frozenset({EDIT_ACTION, SEED_ACTION})


class StoredRecord:
    """A record with its revision and who changed it last."""

    def __init__(self, record: SafetyFunctionRecord, revision: int, by: str, at: str) -> None:
        self.record, self.revision, self.updated_by, self.updated_at = record, revision, by, at


def _against_evidence(v: SfVerdict, evidence: Sequence[Evidence], running: str) -> SfVerdict:
    """The verdict with a problem when the function's verification (or recovery) evidence is
    all on another software version; none at all is the controls' gap, not a PL problem."""
    runs = [
        e
        for e in evidence
        if v.id in e.safety_functions
        and isinstance(e.details, VerificationDetails | RecoveryDetails)
    ]
    if not runs or any(not e.stale for e in runs):
        return v
    versions = ", ".join(f"{e.id} ({e.software_version})" for e in runs[:5])
    problem = (
        f"verification evidence only on another software version: {versions}; this code is "
        f"{running}: run `riseguard evidence run-verification` again"
    )
    return v.model_copy(update={"problems": (*v.problems, problem)})


def _stored(row: SafetyFunctionRow) -> StoredRecord:
    record = record_from_data(json.loads(row.data), f"safety function {row.id}")
    return StoredRecord(record, row.revision, row.updated_by, row.updated_at)


class SafetyFunctionService:
    """The records of one register as one user sees them."""

    def __init__(self, evidence: EvidenceService) -> None:
        self.evidence = evidence

    def _seed_if_empty(self) -> None:
        with self.evidence._write() as (repo, _store):
            session = repo.session
            if session.execute(select(SafetyFunctionRow.id).limit(1)).first() is not None:
                return
            now = utc_now()
            for record in example_records():
                data = record.model_dump(mode="json")
                session.add(
                    SafetyFunctionRow(
                        id=record.id,
                        revision=1,
                        data=canonical(data),
                        updated_by=SEEDER,
                        updated_at=now,
                    )
                )
                after = {"record": data, "state": _state(session, record.id)}
                repo.append(now, SEEDER, SEED_ACTION, str(record.id), 1, None, after)

    def records(self) -> list[StoredRecord]:
        """Every record, by id (seeded on first read)."""
        self._seed_if_empty()
        with self.evidence._read() as store:
            rows = store.session.execute(select(SafetyFunctionRow).order_by(SafetyFunctionRow.id))
            return [_stored(r) for r in rows.scalars()]

    def get(self, sf_id: str) -> StoredRecord:
        """One record (NotFound if there is none)."""
        for stored in self.records():
            if stored.record.id == sf_id:
                return stored
        raise NotFound(f"no safety function {sf_id} in this register (see `riseguard sf list`)")

    def verdicts(self) -> list[tuple[StoredRecord, SfVerdict]]:
        """Every record with its PLr, PL and problems against the register's hazards now, and
        against its verification evidence: a campaign only on another software version is a
        problem (the DC of the logic is the monitors' measured detection, on this code)."""
        hazards = self.evidence.register.hazards()
        evidence = self.evidence.list_evidence()
        running = self.evidence.running
        return [
            (s, _against_evidence(verdict(s.record, hazards), evidence, running))
            for s in self.records()
        ]

    def edit(self, sf_id: str, revision: int, changes: dict[str, Any]) -> StoredRecord:
        """Apply `changes` (field → JSON-ready value) to the record read at `revision`."""
        self._seed_if_empty()
        user_name = self.evidence.user
        with self.evidence._write() as (repo, _store):
            user = repo.user(user_name)
            if user is None or user.role not in EDIT_ROLES:
                role = user.role.value if user else "not a user"
                reason = f"{user_name} ({role}) may not edit safety functions: admin/engineer may"
                repo.append(utc_now(), user_name, "refused", sf_id, note=f"{EDIT_ACTION}: {reason}")
                refused = PermissionDenied(reason)
            else:
                refused = None
        if refused is not None:
            raise refused
        with self.evidence._write() as (repo, _store):
            row = repo.session.get(SafetyFunctionRow, sf_id)
            if row is None:
                raise NotFound(f"no safety function {sf_id} in this register")
            if row.revision != revision:
                raise StaleRevision(sf_id, revision, row.revision)
            before = json.loads(row.data)
            after = {**before, **changes, "id": sf_id}
            record = record_from_data(after, f"safety function {sf_id}")
            data = record.model_dump(mode="json")
            now = utc_now()
            row.data, row.revision = canonical(data), row.revision + 1
            row.updated_by, row.updated_at = user_name, now
            after = {**data, "state": _state(repo.session, sf_id)}
            repo.append(now, user_name, EDIT_ACTION, sf_id, row.revision, before, after)
            return StoredRecord(record, row.revision, user_name, now)
