"""Replay of the audit trail: the register the events describe, compared with its tables.

The hash chain proves the events were not altered; it says nothing of the tables beside it. A
direct `UPDATE hz_users SET role = 'admin'` or `UPDATE hz_hazards SET status = 'accepted'`
left the chain intact. So `audit verify` also replays every event — hazards created, edited,
imported, restored and signed; users added, re-roled and removed; the method chosen at
`init` — into the state they describe, and compares that state with every row of the
tables, naming the first row that disagrees. Evidence events carry a digest of the record's
rows after the change (`state`), compared with the rows as stored (`safetycase`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from hazards.audit import Row
from hazards.hazard import STORED, Hazard
from hazards.machine import LIMITS_ENTITY
from hazards.method import RiskMethod
from hazards.repository import Repository, row_values
from hazards.signing import key_event_problem

HAZARD_CREATE = frozenset({"add", "import"})
HAZARD_REVISE = frozenset({"edit", "import"})
HAZARD_SIGN = frozenset({"review", "accept"})
CONTROL_IDS = "control-ids"  # hazards_0004 numbered the stored controls (content unchanged)


def state_digest(data: Any) -> str:
    """SHA-256 of canonical JSON: what an event records of an entity's rows after a change."""
    text = json.dumps(data, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class Replayed:
    """The register as its events describe it, up to the newest event replayed."""

    hazards: dict[str, dict[str, Any]] = field(default_factory=dict)
    users: dict[str, dict[str, str]] = field(default_factory=dict)
    method: str | None = None
    method_digest: str | None = None
    # evidence id -> the `state` digest of its newest event (None: an event before digests)
    evidence: dict[str, str | None] = field(default_factory=dict)
    last: dict[str, int] = field(default_factory=dict)  # entity -> seq of its newest event
    baselines: dict[str, str] = field(default_factory=dict)  # name -> content hash
    key_problems: list[str] = field(default_factory=list)  # key events without their proofs
    limits: dict[str, Any] | None = None  # the machine's limits (ISO 12100 §5.3)

    def apply(self, row: Row) -> None:
        """Replay one event (rows in chain order; refusals and reads change nothing)."""
        seq, at, actor, action, entity, revision, _before, after_text, _note, _p, _h = row
        if action == "refused":
            return
        after = json.loads(after_text) if after_text else None
        self.last[entity] = seq
        if entity.startswith("user:"):
            self._user(entity[5:], action, actor, seq, after)
        elif entity.startswith("baseline:") and isinstance(after, dict):
            self.baselines[entity[9:]] = str(after.get("content_hash"))
        elif entity == LIMITS_ENTITY:
            self.limits = after if isinstance(after, dict) else None
        elif entity.startswith("evidence:"):
            self.evidence[entity[9:]] = after.get("state") if isinstance(after, dict) else None
        elif action == "init" and isinstance(after, dict):
            self.method = after.get("method")
            self.method_digest = after.get("method_digest")
        elif isinstance(after, dict):
            self._hazard(entity, action, revision, actor, at, after)

    def _user(self, name: str, action: str, actor: str, seq: int, after: Any) -> None:
        if action == "user-removed":
            self.users.pop(name, None)
            return
        old = self.users.get(name)
        if action in ("user-key", "user-key-revoked") and old is not None:
            if action == "user-key" and "proof" in after:  # events before proofs: unconfirmed
                problem = key_event_problem(name, old["public_key"], after)
                if problem is not None:
                    self.key_problems.append(f"hz_audit #{seq} user-key: {problem}")
            old["public_key"] = after.get("public_key")
            return
        self.users[name] = {
            "role": str(after["role"]),
            "created_by": old["created_by"] if old else actor,
            "public_key": old["public_key"] if old else after.get("public_key"),
        }

    def _hazard(
        self,
        hazard_id: str,
        action: str,
        revision: int | None,
        actor: str,
        at: str,
        after: dict[str, Any],
    ) -> None:
        current = self.hazards.get(hazard_id)
        if action == "restore":
            self.hazards[hazard_id] = dict(after)
        elif action in HAZARD_CREATE and current is None:
            self.hazards[hazard_id] = {
                **after,
                "revision": 1,
                "status": "open",
                "created_by": actor,
                "created_at": at,
                "updated_by": actor,
                "updated_at": at,
                "signatures": [],
            }
        elif action in HAZARD_REVISE and current is not None and revision is not None:
            current.update(after)
            current.update(revision=revision, updated_by=actor, updated_at=at)
            current["status"] = _status(revision, current["signatures"])
        elif action == CONTROL_IDS and current is not None:
            current["controls"] = after.get("controls", current["controls"])
        elif action in HAZARD_SIGN and current is not None and "signature" in after:
            current["signatures"] = [*current["signatures"], after["signature"]]
            current["status"] = after.get("status", current["status"])

    def hazard(self, hazard_id: str) -> Hazard:
        """The replayed record of one hazard (as the register would store it)."""
        return Hazard.model_validate(self.hazards[hazard_id], context=STORED)


def _status(revision: int, signatures: list[dict[str, Any]]) -> str:
    current = [s for s in signatures if s.get("revision") == revision]
    return str(current[-1]["meaning"]) if current else "open"


def differences(expected: dict[str, Any], stored: dict[str, Any]) -> Iterator[tuple[str, Any, Any]]:
    """(column, stored value, value by the trail) of every column that disagrees, in order.

    The JSON `content` column is compared field by field (`content.harm`), so the message
    names the field that was changed.
    """
    for column, want in expected.items():
        have = stored.get(column)
        if have == want:
            continue
        if column == "content":
            yield from _content_differences(str(want), have)
        else:
            yield column, have, want


def _content_differences(want: str, have: Any) -> Iterator[tuple[str, Any, Any]]:
    try:
        stored = json.loads(have)
    except (TypeError, ValueError):
        stored = None
    if not isinstance(stored, dict):
        yield "content", have, want
        return
    expected = json.loads(want)
    for key in sorted(set(expected) | set(stored)):
        if expected.get(key) != stored.get(key):
            yield f"content.{key}", stored.get(key), expected.get(key)
            return
    yield "content", have, want  # the same data in other text


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def first_disagreement(repo: Repository, replayed: Replayed, method: RiskMethod) -> str | None:
    """The first table row that differs from the replayed events, as one line (None if none)."""
    return (
        (replayed.key_problems[0] if replayed.key_problems else None)
        or _method_problem(repo, replayed)
        or _limits_problem(repo, replayed)
        or _user_problem(repo, replayed)
        or _hazard_problem(repo, replayed, method)
        or _baseline_problem(repo, replayed)
    )


def _baseline_problem(repo: Repository, replayed: Replayed) -> str | None:
    stored = repo.baseline_rows()
    for name in sorted(set(stored) | set(replayed.baselines)):
        outside = _outside(f"baseline:{name}", replayed)
        row = stored.get(name)
        if row is None:
            return f"hz_baselines {name}: missing, but the audit trail has it; {outside}"
        want = replayed.baselines.get(name)
        if want is None:
            return f"hz_baselines {name}: a baseline no event created; {outside}"
        actual = hashlib.sha256(row.content.encode()).hexdigest()
        if row.content_hash != want or actual != want:
            return (
                f"hz_baselines {name}: its content does not match its hash in the chain; {outside}"
            )
    return None


def _outside(entity: str, replayed: Replayed) -> str:
    seq = replayed.last.get(entity)
    where = f"its last event is #{seq}" if seq is not None else "no event made it"
    return f"{where}: the table was changed outside the register"


def _method_problem(repo: Repository, replayed: Replayed) -> str | None:
    text = repo.meta("method")
    if text is None or replayed.method is None:
        return None
    stored = json.loads(text)
    if stored.get("id") != replayed.method:
        return (
            f"hz_meta method: the table holds {stored.get('id')!r} but the audit trail "
            f"chose {replayed.method!r} at init: the table was changed outside the register"
        )
    if replayed.method_digest is not None and state_digest(stored) != replayed.method_digest:
        return (
            f"hz_meta method {replayed.method}: its scales or bands differ from those chosen "
            f"at init: the table was changed outside the register"
        )
    return None


def _limits_problem(repo: Repository, replayed: Replayed) -> str | None:
    text = repo.meta("limits")
    stored = json.loads(text) if text else None
    if stored != replayed.limits:
        return (
            f"hz_meta limits: the machine's limits differ from those of the audit trail; "
            f"{_outside(LIMITS_ENTITY, replayed)}"
        )
    return None


def _user_problem(repo: Repository, replayed: Replayed) -> str | None:
    stored = {u.name: u for u in repo.users()}
    for name in sorted(set(stored) | set(replayed.users)):
        want = replayed.users.get(name)
        have = stored.get(name)
        outside = _outside(f"user:{name}", replayed)
        if have is None:
            return f"hz_users {name}: missing, but the audit trail has them; {outside}"
        if want is None:
            return f"hz_users {name}: a user the audit trail never added; {outside}"
        values = {
            "role": have.role.value,
            "created_by": have.created_by,
            "public_key": have.public_key,
        }
        for column, got, expected in differences(want, values):
            return (
                f"hz_users {name}: {column} is {_shown(got)} but the audit trail says "
                f"{_shown(expected)}; {outside}"
            )
    return None


def _hazard_problem(repo: Repository, replayed: Replayed, method: RiskMethod) -> str | None:
    rows = repo.hazard_rows()
    signatures = repo.signature_rows()
    for hazard_id in sorted(set(rows) | set(replayed.hazards)):
        have = rows.get(hazard_id)
        if have is None:
            return (
                f"hz_hazards {hazard_id}: missing, but the audit trail has it; "
                f"{_outside(hazard_id, replayed)}"
            )
        if hazard_id not in replayed.hazards:
            return (
                f"hz_hazards {hazard_id}: a hazard the audit trail never created; "
                f"{_outside(hazard_id, replayed)}"
            )
        hazard = replayed.hazard(hazard_id)
        for column, got, want in differences(row_values(hazard, method), have):
            return (
                f"hz_hazards {hazard_id}: {column} is {_shown(got)} but the audit trail says "
                f"{_shown(want)}; {_outside(hazard_id, replayed)}"
            )
        want_sigs = [s.model_dump(mode="json") for s in hazard.signatures]
        have_sigs = signatures.get(hazard_id, [])
        if want_sigs != have_sigs:
            return (
                f"hz_signatures of {hazard_id}: {len(have_sigs)} stored, the audit trail has "
                f"{len(want_sigs)} (or they differ); {_outside(hazard_id, replayed)}"
            )
    return None
