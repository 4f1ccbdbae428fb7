"""The Safety case screen cites the register's fault trees without a manifest (issue 17)."""

from __future__ import annotations

import pytest
from textual.widgets import DataTable

from hazards.service import RegisterService
from safetycase.analyses import ENV_ANALYSES
from safetycase.tui.app import RiseguardApp
from safetycase.tui.case.pane import CasePane
from tests.safetycase.tui.pilot import press_settled, until

pytestmark = pytest.mark.timeout(90)


async def test_the_case_screen_lists_the_uncovered_single_points_of_the_registers_trees(
    admin: RegisterService, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv(ENV_ANALYSES, raising=False)
    app = RiseguardApp(admin)
    async with app.run_test(size=(140, 40)) as pilot:
        await press_settled(pilot, "5")
        pane = app.query_one(CasePane)
        await until(pilot, lambda: pane.case is not None)
        kinds = [(g.kind.value, g.item) for g in pane.gaps]
        assert ("single-point-uncovered", "HZ-002") in kinds
        assert ("single-point-uncovered", "HZ-014") not in kinds  # SeatTilts has none
        assert pane.case is not None
        assert "Sn-FTA-SeatDrops" in {n.id for n in pane.case.nodes}
        table = app.query_one("#gaps-table", DataTable)
        assert any(
            str(table.get_row_at(i)[0]) == "single-point-uncovered" for i in range(table.row_count)
        )
