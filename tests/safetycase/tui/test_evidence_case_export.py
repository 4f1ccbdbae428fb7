"""Evidence, safety case and export screens: hand entry, a simulated campaign, gaps, audit pack."""

from __future__ import annotations

from pathlib import Path

import pytest
from textual.widgets import DataTable, Input, ProgressBar, Select, Static

from hazards.service import RegisterService
from safetycase.evidence import DurabilityDetails, TemperatureDetails
from safetycase.tui.app import RiseguardApp
from safetycase.tui.form import FormDialog
from safetycase.tui.register.editor import HazardEditor
from tests.safetycase.tui.pilot import notifications, press_settled, settle, until

pytestmark = pytest.mark.timeout(90)


async def test_log_a_cycle_and_a_reading_by_hand(admin: RegisterService) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "4")
        await pilot.press("l")
        await settle(pilot)
        assert isinstance(app.screen, FormDialog)
        app.screen.query_one("#form-duration", Input).value = "not a number"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert any("duration: expected a number" in n for n in notifications(app))
        assert app.evidence.list_evidence() == []
        await pilot.press("l")
        await settle(pilot)
        app.screen.query_one("#form-duration", Input).value = "19.6"
        app.screen.query_one("#form-temp", Input).value = "29.5"
        await pilot.press("ctrl+s")
        await settle(pilot)
        [campaign] = app.evidence.list_evidence()
        assert isinstance(campaign.details, DurabilityDetails)
        assert campaign.details.durations_s == (19.6,)
        await pilot.press("t")
        await settle(pilot)
        app.screen.query_one("#form-unit", Input).value = "31.5"
        app.screen.query_one("#form-drivers", Input).value = "30.1, 30.4, 29.9"
        await pilot.press("ctrl+s")
        await settle(pilot)
        logs = [
            e for e in app.evidence.list_evidence() if isinstance(e.details, TemperatureDetails)
        ]
        assert [r.control_unit_c for r in logs[0].details.readings] == [31.5]  # type: ignore[union-attr]
        table = app.query_one("#evidence-table", DataTable)
        await until(pilot, lambda: table.row_count == 2)
        table.focus()
        table.move_cursor(row=table.get_row_index(campaign.id))
        await pilot.press("k")
        await settle(pilot)
        app.screen.query_one("#form-controls", Input).value = "HZ-011/C-0001"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert app.evidence.get(campaign.id).controls == ("HZ-011/C-0001",)


async def test_durability_campaign_on_the_simulated_robot_with_progress(
    admin: RegisterService,
) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "4")
        await pilot.press("u")
        await settle(pilot)
        app.screen.query_one("#form-cycles", Input).value = "3"
        await pilot.press("ctrl+s")
        await settle(pilot, timeout_s=60)
        bar = app.query_one("#evidence-progress", ProgressBar)
        assert bar.total == 3 and bar.progress == 3
        campaign = next(
            e for e in app.evidence.list_evidence() if isinstance(e.details, DurabilityDetails)
        )
        assert campaign.result.value == "pass"
        assert campaign.details.cycles_completed == 3  # type: ignore[union-attr]
        assert "3/3 cycles at 10 kg" in str(app.query_one("#evidence-status", Static).render())
        await until(
            pilot,
            lambda: "cycle durations" in str(app.query_one("#evidence-plot", Static).render()),
        )


async def test_a_gap_jumps_to_its_hazard_in_the_register(admin: RegisterService) -> None:
    h = admin.get("HZ-003")
    admin.edit("HZ-003", h.revision, {"controls": []})
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "5")
        summary = str(app.query_one("#case-summary", Static).render())
        assert "top goal NOT supported" in summary
        gaps = app.query_one("#gaps-table", DataTable)
        kinds = [str(v) for v in gaps.get_column("kind")]
        row = kinds.index("hazard-without-controls")
        assert [str(v) for v in gaps.get_column("item")][row] == "HZ-003"
        gaps.focus()
        gaps.move_cursor(row=row)
        await pilot.press("enter")
        await settle(pilot)
        await until(pilot, lambda: isinstance(app.screen, HazardEditor))
        assert app.screen.hazard is not None and app.screen.hazard.id == "HZ-003"  # type: ignore[attr-defined]
        assert app.query_one("#tabs").active == "register"  # type: ignore[attr-defined]


async def test_export_the_audit_pack(admin: RegisterService, tmp_path: Path) -> None:
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "6")
        app.query_one("#export-format", Select).value = "html"
        app.query_one("#export-dir", Input).value = str(tmp_path / "pack")
        await pilot.press("ctrl+s")
        await settle(pilot, timeout_s=60)
        result = str(app.query_one("#export-result", Static).render())
        assert "audit-pack.html" in result
        html = (tmp_path / "pack" / "audit-pack.html").read_text(encoding="utf-8")
        assert "HZ-001" in html


async def test_verification_on_the_simulated_robot_imports_one_record_per_safety_function(
    admin: RegisterService,
) -> None:
    from supervisor.faults import SafetyFunction

    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "4")
        await pilot.press("y")
        await settle(pilot)
        app.screen.query_one("#form-runs", Input).value = "1"
        await pilot.press("ctrl+s")
        await settle(pilot, timeout_s=80)
        bar = app.query_one("#evidence-progress", ProgressBar)
        assert bar.total == len(SafetyFunction) and bar.progress == bar.total
        records = app.evidence.list_evidence()
        assert {sf for r in records for sf in r.safety_functions} == {
            sf.value for sf in SafetyFunction
        }
        status = str(app.query_one("#evidence-status", Static).render())
        assert status.startswith("verification ") and f"{len(SafetyFunction)} created" in status
