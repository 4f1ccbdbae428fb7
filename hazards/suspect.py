"""What relied on a control that changed since: the audit trail replayed for control changes.

A review or acceptance signs what the hazard's controls said; a record of evidence linked to a
control showed that control as it was. When a control's step, description, safety function or
verification changes, or it is removed, both are suspect until the hazard is signed again (a
review or acceptance after the change) or the evidence has a newer event (re-run, new cycles,
or linked again). The trail says when each happened, so this is computed from the events.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from hazards.audit import Row
from hazards.hazard import control_id
from hazards.replay import HAZARD_SIGN, Replayed

CONTROL_FIELDS = ("step", "description", "safety_function", "verification")


@dataclass(frozen=True, slots=True)
class ControlChange:
    """The newest change of one control: which hazard revision, by which event, what changed."""

    control: str
    hazard: str
    seq: int
    revision: int | None
    what: str  # "description", "step, verification", … or "removed"


@dataclass(frozen=True, slots=True)
class SignedAt:
    """A hazard's newest review or acceptance and the controls its revision held."""

    seq: int
    signer: str
    meaning: str
    revision: int | None
    controls: frozenset[str]


@dataclass
class Reliance:
    """Control changes, the newest signature per hazard, and each entity's newest event."""

    changes: dict[str, ControlChange] = field(default_factory=dict)
    signed: dict[str, SignedAt] = field(default_factory=dict)
    last_event: dict[str, int] = field(default_factory=dict)

    def suspect_signatures(self) -> list[tuple[SignedAt, ControlChange]]:
        """Each hazard's newest signature with each control it covered that changed after it."""
        found = []
        for hazard_id, signed in sorted(self.signed.items()):
            for ref in sorted(signed.controls):
                change = self.changes.get(ref)
                if change is not None and change.hazard == hazard_id and change.seq > signed.seq:
                    found.append((signed, change))
        return found

    def suspect_link(self, evidence_id: str, ref: str) -> ControlChange | None:
        """The change of `ref` made after the record's newest event, or None."""
        change = self.changes.get(ref)
        if change is None or change.seq <= self.last_event.get(f"evidence:{evidence_id}", 0):
            return None
        return change


def _keyed(hazard_id: str, controls: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Controls by id (a control of before stable ids by the id its position gave it)."""
    return {c.get("id") or control_id(hazard_id, i): c for i, c in enumerate(controls, start=1)}


def _controls(replayed: Replayed, entity: str) -> dict[str, dict[str, Any]] | None:
    hazard = replayed.hazards.get(entity)
    if hazard is None:
        return None
    return _keyed(entity, list(hazard.get("controls") or []))


def reliance(rows: Iterable[Row]) -> Reliance:
    """Replay the trail's rows (in chain order) for control changes and signatures."""
    replayed = Replayed()
    found = Reliance()
    for row in rows:
        seq, _at, actor, action, entity, revision = row[:6]
        before = _controls(replayed, entity)
        replayed.apply(row)
        if action == "refused":
            continue
        found.last_event[entity] = seq
        after = _controls(replayed, entity)
        if action in HAZARD_SIGN and after is not None:
            meaning = "acceptance" if action == "accept" else "review"
            found.signed[entity] = SignedAt(seq, actor, meaning, revision, frozenset(after))
            continue
        if before is None or after is None:
            continue
        for ref, old in before.items():
            new = after.get(ref)
            what = (
                "removed"
                if new is None
                else ", ".join(f for f in CONTROL_FIELDS if old.get(f) != new.get(f))
            )
            if what:
                found.changes[ref] = ControlChange(ref, entity, seq, revision, what)
    return found
