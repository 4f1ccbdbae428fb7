"""Tables beside the audit chain, checked against the `state` digests their events carry.

An event that changes a row of the safety case's tables records `state`, the SHA-256
(`hazards.replay.state_digest`) of the row's data after the change, or None when the change
deleted it. `audit verify` replays the chain and then, in the same snapshot, compares each
row's digest as stored with the `state` of its entity's newest event, so a direct edit of a
table (a rating lowered, a record deleted, one inserted) is named by table and row. Used for
the evidence, the safety-function records and the FMEA.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from hazards.persistence import AuditRow
from hazards.replay import Replayed, state_digest

__all__ = ["Recorded", "first_state_disagreement", "newest_events", "state_digest"]


@dataclass(frozen=True)
class Recorded:
    """The newest event of one entity: its seq, action, actor, time, revision and `after`."""

    seq: int
    action: str
    actor: str
    at: str
    revision: int | None
    after: Any

    @property
    def state(self) -> str | None:
        """The `state` digest the event carries (None: deleted, or an event without one)."""
        return self.after.get("state") if isinstance(self.after, dict) else None


def newest_events(
    session: Session, replayed: Replayed, entities: Iterable[str]
) -> dict[str, Recorded]:
    """The newest (verified, non-refused) event of each entity, read by its seq."""
    wanted = {replayed.last[e]: e for e in set(entities) if e in replayed.last}
    out: dict[str, Recorded] = {}
    seqs = sorted(wanted)
    for start in range(0, len(seqs), 500):
        query = select(
            AuditRow.seq,
            AuditRow.action,
            AuditRow.actor,
            AuditRow.at,
            AuditRow.revision,
            AuditRow.after,
        ).where(AuditRow.seq.in_(seqs[start : start + 500]))
        for seq, action, actor, at, revision, after in session.execute(query):
            data = json.loads(after) if after else None
            out[wanted[seq]] = Recorded(seq, action, actor, at, revision, data)
    return out


def first_state_disagreement(
    table: str,
    stored: Mapping[str, Any],
    recorded: Mapping[str, Recorded],
    *,
    entity: Callable[[str], str] = str,
    expected: Callable[[str, Recorded], str | None] | None = None,
    unrecorded_ok: Callable[[str, Any], bool] | None = None,
) -> str | None:
    """The first row of `table` (by key) whose data differs from its newest event, as one line.

    `stored` maps a row key to its data as stored; `recorded` maps an entity (`entity(key)`)
    to its newest event. `expected` gives the digest an event stands for when it carries no
    `state` (events written before digests; None skips the row); `unrecorded_ok` accepts a
    row no event made (rows seeded before their seeding was an event).
    """
    keys = set(stored) | {k for k in _keys(recorded, entity, stored)}
    for key in sorted(keys):
        event = recorded.get(entity(key))
        where = f"{table} {key}"
        if event is None:
            if key in stored and not (unrecorded_ok and unrecorded_ok(key, stored[key])):
                return f"{where}: a row no event made: the table was changed outside the register"
            continue
        deleted = isinstance(event.after, dict) and event.after.get("deleted") is True
        if key not in stored:
            if deleted:
                continue
            return (
                f"{where}: missing, but the audit trail has it (last event #{event.seq}): "
                f"the table was changed outside the register"
            )
        if deleted:
            return (
                f"{where}: deleted by event #{event.seq}, but the table holds it: the table "
                f"was changed outside the register"
            )
        want = event.state
        if want is None and expected is not None:
            want = expected(key, event)
        if want is not None and state_digest(stored[key]) != want:
            return (
                f"{where}: its rows differ from its last event #{event.seq}: the table was "
                f"changed outside the register"
            )
    return None


def _keys(
    recorded: Mapping[str, Recorded], entity: Callable[[str], str], stored: Mapping[str, Any]
) -> Iterable[str]:
    """The row keys of the recorded entities (inverting `entity` over the known prefixes)."""
    known = {entity(k): k for k in stored}
    for name in recorded:
        yield known.get(name, _strip(name, entity))


def _strip(name: str, entity: Callable[[str], str]) -> str:
    prefix = entity("")
    return name[len(prefix) :] if prefix and name.startswith(prefix) else name
