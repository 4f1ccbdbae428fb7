"""The Safety functions screen: PLr against PL per function, the record edited and audited."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from textual.widgets import DataTable, Input, Static

from hazards.service import RegisterService
from safetycase.sf_service import SafetyFunctionService
from safetycase.tui.app import RiseguardApp
from safetycase.tui.form import FormDialog
from safetycase.tui.functions.pane import SafetyFunctionsPane
from tests.safetycase.conftest import ONE_CHANNEL_CAT3
from tests.safetycase.tui.pilot import notifications, press_settled, settle, until

pytestmark = pytest.mark.timeout(90)


def _cell(table: DataTable[str], row: str, column: str) -> str:
    return str(table.get_cell(row, column))


async def test_plr_against_pl_is_shown_and_the_record_is_edited_from_the_screen(
    admin: RegisterService, tmp_path: Path
) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "8")
        pane = app.query_one(SafetyFunctionsPane)
        await until(pilot, lambda: pane.loaded)
        table = app.query_one("#functions-table", DataTable)
        assert table.row_count == 11
        assert (_cell(table, "SF-SYNC", "plr"), _cell(table, "SF-SYNC", "pl")) == ("e", "a")
        assert _cell(table, "SF-SYNC", "verdict") == "gap"
        assert _cell(table, "SF-SYNC", "problem") == "PL a < PLr e"
        summary = str(app.query_one("#functions-summary", Static).render())
        assert summary.startswith("11 safety functions: PL ≥ PLr shown for 0")
        # the subsystems of SF-STROKE from a file: its PL then meets its PLr
        table.focus()
        table.move_cursor(row=table.get_row_index("SF-STROKE"))
        await settle(pilot)
        assert "SF-STROKE" in str(app.query_one("#functions-detail", Static).render())
        path = tmp_path / "subsystems.json"
        path.write_text(json.dumps(ONE_CHANNEL_CAT3), encoding="utf-8")
        await pilot.press("s")
        await settle(pilot)
        assert isinstance(app.screen, FormDialog)
        app.screen.query_one("#form-path", Input).value = str(path)
        await pilot.press("ctrl+s")
        await until(pilot, lambda: "SF-STROKE saved at revision 2" in notifications(app))
        await until(pilot, lambda: _cell(table, "SF-STROKE", "verdict") == "PL ≥ PLr")
        # a requirement field, then a stale edit is refused with the reason
        await pilot.press("e")
        await settle(pilot)
        assert isinstance(app.screen, FormDialog)
        app.screen.query_one("#form-response_time_ms", Input).value = "35"
        await pilot.press("ctrl+s")
        await until(pilot, lambda: "SF-STROKE saved at revision 3" in notifications(app))
        await pilot.press("e")
        await settle(pilot)
        app.screen.query_one("#form-response_time_ms", Input).value = "soon"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert any("expected a number of ms, got 'soon'" in n for n in notifications(app))
    service = SafetyFunctionService(app.evidence)
    stroke = service.get("SF-STROKE")
    assert stroke.revision == 3 and stroke.record.response_time_ms == 35.0
    assert stroke.updated_by == "alice" and not stroke.record.example
    assert app.evidence.verify().intact


async def test_a_reviewer_sees_the_edit_keys_disabled_with_the_reason(
    reviewer: RegisterService,
) -> None:
    app = RiseguardApp(reviewer)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "8")
        pane = app.query_one(SafetyFunctionsPane)
        await until(pilot, lambda: pane.loaded)
        summary = str(app.query_one("#functions-summary", Static).render())
        assert "Editing disabled: bob is reviewer: only an engineer or admin edits" in summary
        assert pane.check_action("edit", ()) is None  # shown disabled in the footer
        app.query_one("#functions-table", DataTable).focus()
        await pilot.press("e")
        await settle(pilot)
        assert not isinstance(app.screen, FormDialog)
    assert SafetyFunctionService(app.evidence).get("SF-SYNC").revision == 1
