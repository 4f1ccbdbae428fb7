"""The key footer, on two rows when a screen has more keys than one row of 80 columns holds.

Textual's `Footer` lays its keys out as a grid of one row (it sets the column count to the
number of keys on each recompose); with the `-two-rows` class this one spreads them over two.
"""

from __future__ import annotations

import math

from textual.app import ComposeResult
from textual.widgets import Footer


class KeyFooter(Footer):
    """A compact footer; with the `-two-rows` class its keys fill two rows."""

    def compose(self) -> ComposeResult:
        yield from super().compose()
        if self.has_class("-two-rows"):
            shown = sum(1 for _ in self.screen.active_bindings.values() if _[1].show)
            self.styles.grid_size_columns = max(1, math.ceil(shown / 2))
