"""ISO 12100 fields: per hazard task, hazard zone, hazardous event, data sources, uncertainty;
per register the limits of the machine (intended use, foreseeable misuse, use, space, time).

Revision ID: hazards_0005
Revises: hazards_0004
Create Date: 2026-12-17

No table changes: the hazard fields live in the JSON `content` (left out while blank, so no
stored text and no digest changes and every signature still verifies) and the limits in
hz_meta (`limits`, set by a `limits` event in the chain). The revision marks the schema that
holds them, so that older code, which would refuse the new fields, refuses the register at
open instead of failing on the first hazard that has them.
"""

from __future__ import annotations

from collections.abc import Sequence

revision: str = "hazards_0005"
down_revision: str | None = "hazards_0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Nothing to change in the tables (see the module docstring)."""


def downgrade() -> None:
    """Nothing to undo; hazards with the new fields filled cannot be read by older code."""
