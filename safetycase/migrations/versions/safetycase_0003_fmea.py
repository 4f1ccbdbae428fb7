"""The safety analyses in the register: the FMEA (sheet, failure modes, signatures) and the
fault trees (MEF XML with their top gate and hazards).

Revision ID: safetycase_0003
Revises: safetycase_0002
Create Date: 2026-12-17
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "safetycase_0003"
down_revision: str | None = "safetycase_0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Create the tables (existing rows elsewhere are untouched; the example register gets its
    EXAMPLE worksheet, as chain events, when the safety case is next opened)."""
    op.create_table(
        "sc_fmea_sheets",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("revision", sa.Integer(), nullable=False),
        sa.Column("method", sa.String(64), nullable=False),
        sa.Column("updated_by", sa.String(128), nullable=False),
        sa.Column("updated_at", sa.String(40), nullable=False),
    )
    op.create_table(
        "sc_fmea_modes",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("sheet", sa.String(32), sa.ForeignKey("sc_fmea_sheets.id"), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("data", sa.Text(), nullable=False),
        sa.Column("revision", sa.Integer(), nullable=False),
        sa.Column("updated_by", sa.String(128), nullable=False),
        sa.Column("updated_at", sa.String(40), nullable=False),
    )
    op.create_index("ix_sc_fmea_modes_sheet", "sc_fmea_modes", ["sheet"])
    op.create_table(
        "sc_fmea_signatures",
        sa.Column("sheet", sa.String(32), sa.ForeignKey("sc_fmea_sheets.id"), primary_key=True),
        sa.Column("position", sa.Integer(), primary_key=True, autoincrement=False),
        sa.Column("data", sa.Text(), nullable=False),
    )
    op.create_table(
        "sc_fault_trees",
        sa.Column("name", sa.String(128), primary_key=True),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("xml", sa.Text(), nullable=False),
        sa.Column("top", sa.String(128), nullable=True),
        sa.Column("hazards", sa.Text(), nullable=False),
        sa.Column("revision", sa.Integer(), nullable=False),
        sa.Column("updated_by", sa.String(128), nullable=False),
        sa.Column("updated_at", sa.String(40), nullable=False),
    )


def downgrade() -> None:
    """Drop the tables."""
    op.drop_table("sc_fault_trees")
    op.drop_table("sc_fmea_signatures")
    op.drop_index("ix_sc_fmea_modes_sheet", "sc_fmea_modes")
    op.drop_table("sc_fmea_modes")
    op.drop_table("sc_fmea_sheets")
