"""Stable control ids: every stored control gets `HZ-001/C-0001`, `C-0002`, … by its position.

Revision ID: hazards_0004
Revises: hazards_0003
Create Date: 2026-12-17

Before this, a control was named by its position (`HZ-001:C2`, the second control in ISO 12100
order). Numbering the stored controls by that same position makes every existing link keep
its meaning: `HZ-001:C2` is the control now called `HZ-001/C-0002` (the safety case reads its
stored positional links that way). The ids are appended to the audit chain as one
`control-ids` event per hazard (so `audit verify` replays them) and they are not part of a
revision's digest, so every existing signature still verifies; revisions and status stay.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

from hazards.audit import chain_event, utc_now

revision: str = "hazards_0004"
down_revision: str | None = "hazards_0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ACTOR = "riseguard-migration"
NOTE = "hazards_0004: stable control ids, numbered by their position (HZ-001:C2 = HZ-001/C-0002)"

hazards = sa.table(
    "hz_hazards", sa.column("id", sa.String), sa.column("revision"), sa.column("content")
)
audit = sa.table(
    "hz_audit",
    *(sa.column(c) for c in ("seq", "at", "actor", "action", "entity", "revision")),
    *(sa.column(c) for c in ("before", "after", "note", "prev_hash", "hash")),
)
head = sa.table("hz_audit_head", sa.column("id"), sa.column("seq"), sa.column("hash"))


def _content(data: dict[str, Any]) -> str:
    """The content column's canonical JSON (as HazardDraft.content_json writes it)."""
    return json.dumps(data, sort_keys=True, ensure_ascii=False)


def _canonical(data: Any) -> str:
    """The audit trail's canonical JSON (as Repository.append writes it)."""
    return json.dumps(data, sort_keys=True, ensure_ascii=False, separators=(",", ":"))


def upgrade() -> None:
    """Number each hazard's id-less controls by position and log the ids in the chain."""
    bind = op.get_bind()
    rows = bind.execute(
        sa.select(hazards.c.id, hazards.c.revision, hazards.c.content).order_by(hazards.c.id)
    ).all()
    top = bind.execute(sa.select(head.c.seq, head.c.hash).where(head.c.id == 1)).first()
    seq, last = (top[0], top[1]) if top is not None else (0, "")
    for hazard_id, rev, text in rows:
        data = json.loads(text)
        controls = data.get("controls") or []
        if not controls or all(c.get("id") for c in controls):
            continue
        for position, control in enumerate(controls, start=1):
            control["id"] = f"{hazard_id}/C-{position:04d}"
        bind.execute(
            sa.update(hazards).where(hazards.c.id == hazard_id).values(content=_content(data))
        )
        if top is None:
            continue  # no chain (cannot happen in a register that was initialised)
        event = chain_event(
            last,
            seq + 1,
            utc_now(),
            ACTOR,
            "control-ids",
            hazard_id,
            rev,
            "",
            _canonical({"controls": controls}),
            NOTE,
        )
        bind.execute(sa.insert(audit).values(**event.model_dump()))
        seq, last = event.seq, event.hash
    if top is not None:
        bind.execute(sa.update(head).where(head.c.id == 1).values(seq=seq, hash=last))


def downgrade() -> None:
    """Drop the ids from the stored content (the chain keeps its `control-ids` events)."""
    bind = op.get_bind()
    for hazard_id, text in bind.execute(sa.select(hazards.c.id, hazards.c.content)).all():
        data = json.loads(text)
        for control in data.get("controls") or []:
            control.pop("id", None)
        bind.execute(
            sa.update(hazards).where(hazards.c.id == hazard_id).values(content=_content(data))
        )
