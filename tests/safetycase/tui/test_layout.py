"""Issue 19: columns and labels take the room there is, at 80 × 24 and at 120 × 36.

The register's title column stayed 24 cells wide with half the screen empty; the controls
table's header read `Safety f` with the verification off-screen; gap kinds and choice labels
were cut. What is checked is the text on the rendered screen.
"""

from __future__ import annotations

import pytest

from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from safetycase.tui.register.editor import HazardEditor
from tests.safetycase.tui.contrast import cells
from tests.safetycase.tui.pilot import press_each, press_settled, settle, until

pytestmark = pytest.mark.timeout(120)

SIZES = [(80, 24), (120, 36)]


def screen_text(app: RiseguardApp) -> str:
    """The characters on the screen, row by row."""
    return "\n".join("".join(c.char for c in row) for row in cells(app))


@pytest.mark.parametrize("size", SIZES, ids=["80x24", "120x36"])
async def test_the_tables_use_the_width_and_keep_their_headers(
    admin: RegisterService, size: tuple[int, int]
) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=size) as pilot:
        await settle(pilot)
        text = screen_text(app)
        header = next(line for line in text.splitlines() if " ID " in line and "Title" in line)
        assert "Status" in header and header.rstrip().endswith("SF"), header
        title = app.query_one("#register-table").columns  # type: ignore[attr-defined]
        width = next(c.width for c in title.values() if c.key.value == "title")
        if size[0] >= 120:
            assert width >= 40, width  # was 24 whatever the screen
            assert "Left/right main actuator desynchronisation" in text
        await press_settled(pilot, "enter")  # the editor on HZ-001
        await until(pilot, lambda: isinstance(app.screen, HazardEditor))
        await settle(pilot)
        text = screen_text(app)
        assert "Safety function" in text and "Verification" in text, text
        assert "F=3 frequent / long" in text and "A=3 difficult" in text
        await press_each(pilot, "escape", "5")
        await until(pilot, lambda: bool(app.query_one("#gaps-table").row_count))  # type: ignore[attr-defined]
        await settle(pilot)
        assert "control-without-evidence" in screen_text(app)
        await press_settled(pilot, "6")
        assert "XLSX workbook (risk sheets, trace, signatures)" in screen_text(app)
