"""Issue 19: an SVG picture of every screen at 80 × 24 and 120 × 36, and nothing cut off.

Each screen (the seven tabs, the hazard editor, the sign-off, a form, the help) is drawn and
saved as SVG (Textual's `save_screenshot`). `RISEGUARD_SCREEN_IMAGES=docs/images/tui` writes
them there (docs/tui.md shows them); otherwise into the test's temporary folder. On each screen:
no table wider than its place (a column pushed off-screen), no button label, choice or footer
key cut.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from textual.pilot import Pilot
from textual.widgets import Button, DataTable, Footer, Select

from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from safetycase.tui.form import FormDialog
from safetycase.tui.help import HelpScreen
from safetycase.tui.register.editor import HazardEditor
from safetycase.tui.review.sign import SignDialog
from tests.safetycase.tui.pilot import press_each, press_settled, settle, until
from tests.safetycase.tui.test_contrast import in_pane

pytestmark = pytest.mark.timeout(600)

SIZES = [(80, 24), (120, 36)]
NOT_OURS = frozenset({"fmea-table", "trees-table", "events-table"})
"""The Analyses pane's tables (another helper's pane): reported in the issue, not checked."""


def clipped(app: RiseguardApp) -> list[str]:
    """What the screen shows cut off: tables wider than their place, labels longer than their
    widget, footer keys past the footer's end."""
    found: list[str] = []
    screen = app.screen
    for table in screen.query(DataTable):
        if table.id in NOT_OURS or not (table.display and table.region.width):
            continue
        if table.virtual_size.width > table.size.width:
            found.append(
                f"table #{table.id}: {table.virtual_size.width} cells wide in {table.size.width}"
            )
    for button in screen.query(Button):
        label = str(button.label)
        if button.display and button.region.width and len(label) > button.content_size.width:
            found.append(f"button #{button.id}: {label!r} in {button.content_size.width} cells")
    for select in screen.query(Select):
        shown = select.query_one("SelectCurrent")
        text = str(shown.query_one("#label").render())
        room = shown.query_one("#label").content_size.width
        if select.display and select.region.width and len(text.rstrip()) > room:
            found.append(f"choice #{select.id}: {text!r} in {room} cells")
    for footer in screen.query(Footer):
        if footer.virtual_size.width > footer.size.width:
            found.append(f"footer: {footer.virtual_size.width} cells wide in {footer.size.width}")
    return found


async def shoot(app: RiseguardApp, pilot: Pilot[None], folder: Path, name: str) -> list[str]:
    """Save the screen as `name-WxH.svg` and say what is cut off on it."""
    await settle(pilot)
    width, height = app.size
    app.save_screenshot(f"{name}-{width}x{height}.svg", str(folder))
    return [f"{name}: {problem}" for problem in clipped(app)]


@pytest.mark.parametrize("size", SIZES, ids=["80x24", "120x36"])
async def test_every_screen_is_drawn_whole(
    admin: RegisterService, tmp_path: Path, size: tuple[int, int], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("RISEGUARD_KEYMAP", "~/.config/riseguard/keymap.toml")  # shown by the help
    monkeypatch.setenv("HOME", "/home/operator")  # a path that reads well, and nobody's file
    folder = Path(os.environ.get("RISEGUARD_SCREEN_IMAGES", str(tmp_path)))
    folder.mkdir(parents=True, exist_ok=True)
    app = RiseguardApp(admin)
    problems: list[str] = []
    async with app.run_test(size=size) as pilot:
        app.sub_title = "alice · register.db"  # the temporary path differs on every run
        await settle(pilot)
        problems += await shoot(app, pilot, folder, "register")
        await press_settled(pilot, "2")
        problems += await shoot(app, pilot, folder, "review")
        await press_settled(pilot, "3")
        await until(pilot, lambda: app.device.connected, 240)  # a child process: slow if loaded
        await until(pilot, lambda: "unconfigured" in str(app.query_one("#device-state").render()))
        await press_settled(pilot, "c")
        await until(pilot, lambda: "configured" in str(app.query_one("#device-state").render()))
        problems += await shoot(app, pilot, folder, "device")
        await press_settled(pilot, "4")
        problems += await shoot(app, pilot, folder, "evidence")
        await press_settled(pilot, "5")
        await until(pilot, lambda: bool(app.query_one("#gaps-table", DataTable).row_count))
        problems += await shoot(app, pilot, folder, "safety-case")
        await press_settled(pilot, "6")
        problems += await shoot(app, pilot, folder, "export")
        await press_settled(pilot, "7")
        await until(pilot, lambda: bool(app.query_one("#fmea-table", DataTable).row_count))
        problems += await shoot(app, pilot, folder, "analyses")
        await press_settled(pilot, "8")
        await until(pilot, lambda: bool(app.query_one("#functions-table", DataTable).row_count))
        problems += await shoot(app, pilot, folder, "functions")
        await press_each(pilot, "1", "enter")
        await until(pilot, lambda: isinstance(app.screen, HazardEditor))
        problems += await shoot(app, pilot, folder, "hazard-editor")
        await press_each(pilot, "escape", "2", "v")
        await until(pilot, lambda: isinstance(app.screen, SignDialog))
        problems += await shoot(app, pilot, folder, "sign-off")
        await press_each(pilot, "escape", "4")
        if not in_pane(app, "evidence"):  # a switch does not always leave the focus there
            app.query_one("#evidence-table").focus()
            await settle(pilot)
        await press_each(pilot, "l")
        await until(pilot, lambda: isinstance(app.screen, FormDialog))
        problems += await shoot(app, pilot, folder, "log-cycle-form")
        await press_each(pilot, "escape", "f1")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen))
        problems += await shoot(app, pilot, folder, "help")
    assert not problems, "\n".join(problems)
    assert len(list(folder.glob(f"*-{size[0]}x{size[1]}.svg"))) == 12
