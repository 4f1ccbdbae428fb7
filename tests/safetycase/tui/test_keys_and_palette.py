"""Remappable keys from a keymap file, the help screen, and the command palette."""

from __future__ import annotations

from pathlib import Path

import pytest
from textual.command import CommandPalette
from textual.containers import VerticalScroll
from textual.widgets import Input, Static

from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from safetycase.tui.help import HelpScreen
from safetycase.tui.keymap import load_keymap
from safetycase.tui.register.editor import HazardEditor
from tests.safetycase.tui.contrast import cells, contrast, region_colours
from tests.safetycase.tui.pilot import notifications, press_settled, settle, until

pytestmark = pytest.mark.timeout(60)


def test_keymap_file_problems_are_reported_not_fatal(tmp_path: Path) -> None:
    path = tmp_path / "keymap.toml"
    path.write_text('emergency_stop = "f9"\nno_such_binding = "x"\n"register.edit" = 3\n')
    loaded = load_keymap(path, RiseguardApp.binding_ids())
    assert loaded.keys == {"emergency_stop": "f9"}
    assert any("'no_such_binding' is not a binding id" in p for p in loaded.problems)
    assert any("register.edit: expected a key" in p for p in loaded.problems)
    path.write_text("this is [not toml")
    assert "default keys used" in load_keymap(path, ["help"]).problems[0]


async def test_a_remapped_key_opens_the_editor_and_the_old_one_does_not(
    admin: RegisterService, tmp_path: Path
) -> None:
    keymap = tmp_path / "keymap.toml"
    keymap.write_text('"register.edit" = "o"\nbogus = "z"\n')
    app = RiseguardApp(admin, keymap_file=keymap)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(pilot)
        assert any("'bogus' is not a binding id" in n for n in notifications(app))
        await pilot.press("e")
        await settle(pilot)
        assert not isinstance(app.screen, HazardEditor)
        await pilot.press("o")
        await settle(pilot)
        assert isinstance(app.screen, HazardEditor)


async def test_help_lists_the_keys_after_remapping(admin: RegisterService, tmp_path: Path) -> None:
    keymap = tmp_path / "keymap.toml"
    keymap.write_text('emergency_stop = "f9"\n')
    app = RiseguardApp(admin, keymap_file=keymap)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(pilot)
        await pilot.press("f1")
        await settle(pilot)
        assert isinstance(app.screen, HelpScreen)
        text = "\n".join(str(s.render()) for s in app.screen.query(Static))
        assert "f9" in text and "emergency_stop" in text and str(keymap) in text
        # the key table's own row, not the remapping example above it (which names f9 too)
        assert ["f9", "E-STOP", "emergency_stop"] in [line.split() for line in text.splitlines()]
        await pilot.press("escape")
        assert not isinstance(app.screen, HelpScreen)


async def test_palette_goes_to_a_screen(admin: RegisterService) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(pilot)
        await pilot.press("ctrl+p")
        await until(pilot, lambda: isinstance(app.screen, CommandPalette))
        app.screen.query_one(Input).value = "go to safety case"
        await pilot.pause(0.5)
        await pilot.press("enter")
        await until(pilot, lambda: app.query_one("#tabs").active == "case")  # type: ignore[attr-defined]


async def test_the_help_has_a_scrollbar_that_can_be_seen(admin: RegisterService) -> None:
    """Issue 19: the F1 help's list ran off the dialog with no visible scrollbar."""
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "f1")
        scroll = app.screen.query_one("#help", VerticalScroll)
        assert scroll.max_scroll_y > 0 and scroll.show_vertical_scrollbar
        bar = scroll.vertical_scrollbar.region
        dialog_bg = app.screen.query_one("#help").styles.background
        drawn = {bg for _, bg in region_colours(app, bar)}
        assert len(drawn) >= 2  # a track and a thumb
        assert all(contrast(bg, dialog_bg) >= 1.5 for bg in drawn), drawn  # the track shows
        assert max(contrast(a, b) for a in drawn for b in drawn) >= 3.0  # the thumb on it
        await pilot.press("pagedown")
        await settle(pilot)
        assert scroll.scroll_y > 0


async def test_the_evidence_footer_keeps_its_keys_after_tab(admin: RegisterService) -> None:
    """Issue 19: Tab moved the focus to the screen tabs, and the footer lost the screen's keys."""
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "4")
        for _ in range(8):
            await press_settled(pilot, "tab")
            footer = "".join(c.char for c in cells(app)[-1])
            assert "l Log cycle" in footer and "y Verify" in footer, (app.focused, footer)
