"""The analyses screen: the FMEA by priority, the trees, edits that re-rate and re-analyse."""

from __future__ import annotations

from pathlib import Path

import pytest
from textual.widgets import DataTable, Input, Static
from typer.testing import CliRunner

from hazards.service import RegisterService
from safetycase.analyses import load_analyses, load_register_analyses
from safetycase.cli import app as cli
from safetycase.fmea.store import FmeaService
from safetycase.tui.analyses.pane import ENV_ANALYSES, AnalysesPane
from safetycase.tui.app import RiseguardApp
from safetycase.tui.form import FormDialog
from tests.safetycase.tui.pilot import notifications, press_settled, settle, until

pytestmark = pytest.mark.timeout(90)


def _cell(table: DataTable[str], row: str, column: str) -> str:
    return str(table.get_cell(row, column))


async def test_the_registers_analyses_are_shown_and_an_edit_is_written_to_the_register(
    admin: RegisterService, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(ENV_ANALYSES, raising=False)
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "7")
        pane = app.query_one(AnalysesPane)
        await until(pilot, lambda: pane.analyses is not None)
        summary = str(app.query_one("#analyses-summary", Static).render())
        assert "the register (FMEA revision 1, EXAMPLE data)" in summary
        assert "2 uncovered single points" in summary
        fmea = app.query_one("#fmea-table", DataTable)
        assert fmea.get_row_at(0)[:2] == ["H", "FM-006"]
        trees = app.query_one("#trees-table", DataTable)
        assert "RodEndFails (uncovered)" in _cell(trees, "0", "single points")
        fmea.focus()
        await pilot.press("e")
        await settle(pilot)
        assert isinstance(app.screen, FormDialog)
        app.screen.query_one("#form-s", Input).value = "4"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert _cell(fmea, "FM-006", "ap") == "L" and _cell(fmea, "FM-006", "rpn") == "56"
        assert "edited, not written" in str(app.query_one("#analyses-summary", Static).render())
        await pilot.press("w")
        await until(pilot, lambda: any("to the register" in n for n in notifications(app)))
        assert "wrote FMEA revision 2 to the register" in notifications(app)
        await until(pilot, lambda: pane.analyses is not None and pane.analyses.fmea_revision == 2)
    evidence = app.evidence
    sheet = FmeaService(evidence).sheet()
    assert next(m for m in sheet.worksheet.modes if m.id == "FM-006").severity == 4
    assert [e.actor for e in FmeaService(evidence).history("FM-006")][-1] == "alice"
    assert evidence.verify().intact


async def test_a_tree_edit_is_written_to_the_register(
    admin: RegisterService, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(ENV_ANALYSES, raising=False)
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "7")
        pane = app.query_one(AnalysesPane)
        await until(pilot, lambda: pane.analyses is not None)
        events = app.query_one("#events-table", DataTable)
        events.focus()
        events.move_cursor(row=events.get_row_index("RodEndFails"))
        await pilot.press("enter")
        await settle(pilot)
        app.screen.query_one("#form-p", Input).value = "0.2"
        await pilot.press("ctrl+s")
        await settle(pilot)
        await pilot.press("w")
        await until(pilot, lambda: any("to the register" in n for n in notifications(app)))
        assert "wrote tree SeatDrops revision 2 to the register" in notifications(app)
    with app.evidence._read() as store:
        analyses = load_register_analyses(store.session)
    drops = {e.name: e for e in analyses.trees[0].tree.basic_events}
    assert drops["RodEndFails"].p == 0.2 and analyses.tree_revisions[0] == 2
    assert app.evidence.verify().intact


async def test_a_write_over_a_worksheet_changed_meanwhile_is_refused(
    admin: RegisterService, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(ENV_ANALYSES, raising=False)
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "7")
        pane = app.query_one(AnalysesPane)
        await until(pilot, lambda: pane.analyses is not None)
        fmea = app.query_one("#fmea-table", DataTable)
        fmea.focus()
        await pilot.press("e")
        await settle(pilot)
        app.screen.query_one("#form-d", Input).value = "2"
        await pilot.press("ctrl+s")
        await settle(pilot)
        FmeaService(app.evidence).edit("FM-001", 1, {"occurrence": 6})  # someone else, meanwhile
        await pilot.press("w")
        await until(pilot, lambda: any(n.startswith("not written") for n in notifications(app)))
        assert any("revision 1" in n and "revision 2" in n for n in notifications(app))
    sheet = FmeaService(app.evidence).sheet()
    assert sheet.revision == 2
    assert next(m for m in sheet.worksheet.modes if m.id == "FM-006").detection == 7


async def test_a_probability_edit_re_analyses_and_is_written_back(
    admin: RegisterService, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    out = tmp_path / "analyses"
    assert CliRunner().invoke(cli, ["fta", "example", "--out", str(out)]).exit_code == 0
    monkeypatch.setenv(ENV_ANALYSES, str(out / "analyses.toml"))
    app = RiseguardApp(admin)
    async with app.run_test(size=(120, 36)) as pilot:
        await press_settled(pilot, "7")
        pane = app.query_one(AnalysesPane)
        await until(pilot, lambda: pane.analyses is not None)
        trees = app.query_one("#trees-table", DataTable)
        assert _cell(trees, "0", "p(top) exact") == "1.210e-04"
        events = app.query_one("#events-table", DataTable)
        events.focus()
        events.move_cursor(row=events.get_row_index("RodEndFails"))
        await pilot.press("enter")
        await settle(pilot)
        assert isinstance(app.screen, FormDialog)
        app.screen.query_one("#form-p", Input).value = "0.2"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert _cell(trees, "0", "p(top) exact").startswith("2.00")
        await pilot.press("w")
        await settle(pilot)
        await until(pilot, lambda: any(n.startswith("wrote ") for n in notifications(app)))
    again = load_analyses(out / "analyses.toml")
    drops = {e.name: e for e in again.trees[0].tree.basic_events}
    assert drops["RodEndFails"].p == 0.2 and drops["RodEndFails"].fmea_ref == "FM-006"
