"""Helpers shared by the panes' tables: the cursor (rows keyed by the item's id), and columns
that take the room there is (a title column was 24 cells wide with half the screen empty)."""

from __future__ import annotations

from dataclasses import dataclass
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


@dataclass(frozen=True)
class Col:
    """A column of a table that fits its width: a fixed width, or a share of what is left."""

    key: str
    label: str
    width: int = 0
    """Fixed width in cells (0: the column takes a share of the room left)."""
    share: int = 0
    minimum: int = 8
    maximum: int = 1000


def fit_columns(table: DataTable[Any], columns: list[Col], room: int) -> bool:
    """Lay the columns out in `room` cells (the table's width): fixed ones as given, the rest
    sharing what is left (never under their minimum). Rebuilds the columns when their widths
    change and returns True: the caller then adds its rows again (the columns' cells go)."""
    padding = 2 * table.cell_padding * len(columns) + 2  # and a vertical scrollbar
    left = room - padding - sum(c.width for c in columns if not c.share)
    widths = [c.width if not c.share else c.minimum for c in columns]
    left -= sum(w for c, w in zip(columns, widths, strict=True) if c.share)
    growing = [i for i, c in enumerate(columns) if c.share]
    while left > 0 and growing:  # share out the room left, each column up to its maximum
        shares = sum(columns[i].share for i in growing)
        given = 0
        for i in growing:
            more = min(max(1, left * columns[i].share // shares), columns[i].maximum - widths[i])
            more = min(more, left - given)
            widths[i] += more
            given += more
        left -= given
        growing = [i for i in growing if widths[i] < columns[i].maximum]
        if not given:
            break
    current = [col.width for col in table.columns.values()]
    if current == widths and [str(col.label) for col in table.columns.values()] == [
        c.label for c in columns
    ]:
        return False
    table.clear(columns=True)
    for c, w in zip(columns, widths, strict=True):
        table.add_column(c.label, key=c.key, width=w)
    return True
