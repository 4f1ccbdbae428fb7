"""Issue 19: text at 4.5:1 and a focus that shows at 3:1, measured on what the app renders.

Every screen (and the editor, the sign-off, a form and the help) is drawn at 120 × 36; every
character cell's foreground and background are read from Textual's compositor and their WCAG
contrast computed. Focus is WCAG 2.4.13's test: the cells of the focused widget compared with the
same cells when it has no focus. The old theme failed both (the `intolerable` cell 2.4:1, tabs
4.3:1, greyed buttons 3.1:1; a focused input or choice one background shade, 1.1:1).
"""

from __future__ import annotations

from collections.abc import AsyncIterator

import pytest
from textual.geometry import Region
from textual.pilot import Pilot

from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from tests.safetycase.tui.contrast import TEXT_MIN, check_focus, text_below
from tests.safetycase.tui.pilot import press_each, press_settled, settle, until

pytestmark = pytest.mark.timeout(240)

SCREENS = ("1", "2", "4", "5", "6", "7", "8")
"""The tabs drawn without the robot (the device screen has its own test: it starts one)."""


@pytest.fixture
async def running(admin: RegisterService) -> AsyncIterator[tuple[RiseguardApp, Pilot[None]]]:
    """The app on the example register at 120 × 36."""
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        yield app, pilot


def in_pane(app: RiseguardApp, tab: str) -> bool:
    """Whether the focus is inside a screen's pane (its keys then answer)."""
    pane = app.query_one(f"TabPane#{tab}")
    return app.focused is not None and pane in app.focused.ancestors


def dialog(app: RiseguardApp) -> Region:
    """Where the open dialog is drawn."""
    return app.screen.query_one(".dialog").region


async def test_every_text_reads_at_4_5_to_1(running: tuple[RiseguardApp, Pilot[None]]) -> None:
    app, pilot = running
    problems: list[str] = []
    for key in SCREENS:
        await press_settled(pilot, key)
        problems += [f"screen {key}: {p}" for p in text_below(app, TEXT_MIN)]
    await press_each(pilot, "1", "enter")  # the editor on HZ-001
    await until(pilot, lambda: type(app.screen).__name__ == "HazardEditor")
    await settle(pilot)
    problems += [f"editor: {p}" for p in text_below(app, TEXT_MIN)]
    # A dialog's own cells: the screen behind it is dimmed on purpose.
    await press_each(pilot, "escape", "f1")
    problems += [f"help: {p}" for p in text_below(app, TEXT_MIN, dialog(app))]
    await press_each(pilot, "escape", "2", "v")  # the sign-off dialog
    await until(pilot, lambda: type(app.screen).__name__ == "SignDialog")
    problems += [f"sign-off: {p}" for p in text_below(app, TEXT_MIN, dialog(app))]
    await press_each(pilot, "escape", "4")
    if not in_pane(app, "evidence"):  # a switch does not always leave the focus there
        app.query_one("#evidence-table").focus()
        await settle(pilot)
    await press_each(pilot, "l")  # the log-a-cycle form
    await until(pilot, lambda: type(app.screen).__name__ == "FormDialog")
    problems += [f"form: {p}" for p in text_below(app, TEXT_MIN, dialog(app))]
    assert not problems, "\n".join(problems)


async def test_focus_shows_at_3_to_1_on_every_focusable_widget(
    running: tuple[RiseguardApp, Pilot[None]],
) -> None:
    app, pilot = running
    problems: list[str] = []
    for key in SCREENS:
        await press_settled(pilot, key)
        for widget in list(app.screen.focus_chain):
            if widget.region.area and widget.is_on_screen:
                problem = await check_focus(app, pilot, widget)
                if problem:
                    problems.append(f"screen {key}: {problem}")
    await press_each(pilot, "1", "enter")
    await until(pilot, lambda: type(app.screen).__name__ == "HazardEditor")
    await settle(pilot)
    for widget in list(app.screen.focus_chain):
        if widget.region.area and widget.is_on_screen:
            problem = await check_focus(app, pilot, widget)
            if problem:
                problems.append(f"editor: {problem}")
    assert not problems, "\n".join(problems)
