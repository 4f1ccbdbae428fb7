"""Cursor helpers shared by the panes' tables, whose rows are keyed by the item's id."""

from __future__ import annotations

from typing import Any

from textual.widgets import DataTable


def cursor_key(table: DataTable[Any]) -> str | None:
    """The key of the row under the cursor (None when the table is empty)."""
    if not 0 <= table.cursor_row < table.row_count:
        return None
    return table.coordinate_to_cell_key(table.cursor_coordinate).row_key.value


def move_cursor_to(table: DataTable[Any], key: str | None) -> None:
    """Put the cursor back on the row with this key, when the table still has it."""
    if key is not None and key in table.rows:
        table.move_cursor(row=table.get_row_index(key))
