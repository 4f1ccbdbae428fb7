"""The state of evidence records as the audit trail holds it: a digest of each record's rows.

Every evidence event carries `state`, the SHA-256 of the record's rows after the change (its
`sc_evidence` row, its cycles, its readings). `audit verify` compares the digest of each
record as stored with the `state` of its newest event (safetycase/chain_state.py), so a direct
edit of the evidence tables (a failing result set to pass, a cycle deleted) is named like one
of the register's.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from hazards.replay import Replayed, state_digest
from safetycase.chain_state import Recorded, first_state_disagreement
from safetycase.persistence import CycleRow, EvidenceRow, TemperatureRow


def _rows(session: Session, evidence_id: str | None) -> dict[str, dict[str, Any]]:
    """Each record's rows as plain data, by id (one record, or all)."""
    query = select(*EvidenceRow.__table__.columns)
    cycles = select(CycleRow.evidence_id, CycleRow.number, CycleRow.data)
    readings = select(TemperatureRow.evidence_id, TemperatureRow.position, TemperatureRow.data)
    if evidence_id is not None:
        query = query.where(EvidenceRow.id == evidence_id)
        cycles = cycles.where(CycleRow.evidence_id == evidence_id)
        readings = readings.where(TemperatureRow.evidence_id == evidence_id)
    conn = session.connection()
    found: dict[str, dict[str, Any]] = {}
    for r in conn.execute(query):
        found[r.id] = {"row": dict(r._mapping), "cycles": [], "readings": []}
    for eid, number, data in conn.execute(cycles.order_by(CycleRow.evidence_id, CycleRow.number)):
        found[eid]["cycles"].append([number, data])
    for eid, position, data in conn.execute(
        readings.order_by(TemperatureRow.evidence_id, TemperatureRow.position)
    ):
        found[eid]["readings"].append([position, data])
    return found


def record_state(session: Session, evidence_id: str) -> str:
    """The digest of one record's rows as they are now (flushed first): an event's `state`."""
    session.flush()
    return state_digest(_rows(session, evidence_id)[evidence_id])


def first_evidence_disagreement(session: Session, replayed: Replayed) -> str | None:
    """The first evidence record whose rows differ from its newest event, as one line."""
    recorded = {
        f"evidence:{eid}": Recorded(
            replayed.last[f"evidence:{eid}"], "evidence", "", "", None, {"state": state}
        )
        for eid, state in replayed.evidence.items()
    }
    return first_state_disagreement(
        "sc_evidence", _rows(session, None), recorded, entity=lambda k: f"evidence:{k}"
    )
