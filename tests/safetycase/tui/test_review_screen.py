"""The review screen: pending changes, sign-off with meaning, refusals, a hazard's history."""

from __future__ import annotations

import pytest
from textual.widgets import Button, DataTable, Input, Select, Static, TextArea

from hazards.hazard import HazardStatus
from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from safetycase.tui.form import FormDialog
from safetycase.tui.register.editor import HazardEditor
from safetycase.tui.review.event import EventDetail
from safetycase.tui.review.sign import SignDialog
from tests.safetycase.tui.contrast import TEXT_MIN, text_below
from tests.safetycase.tui.pilot import notifications, press_each, press_settled, settle, until

pytestmark = pytest.mark.timeout(60)


def cursor_to(app: RiseguardApp, hazard_id: str) -> None:
    """Move the review table's cursor to a hazard."""
    table = app.query_one("#review-table", DataTable)
    table.move_cursor(row=table.get_row_index(hazard_id))


async def test_acceptance_of_alarp_without_rationale_is_refused_in_the_domains_words(
    admin: RegisterService, reviewer: RegisterService
) -> None:
    h = admin.get("HZ-002")
    assert admin.assess(h).final_band == "alarp"
    admin.edit("HZ-002", h.revision, {"rationale": ""})
    app = RiseguardApp(reviewer)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "2")  # the review screen
        cursor_to(app, "HZ-002")
        await pilot.press("a")
        await settle(pilot)
        assert isinstance(app.screen, SignDialog)
        assert app.screen.query_one("#sign-meaning", Select).value == "accepted"
        await pilot.press("ctrl+s")
        await settle(pilot)
        error = str(app.screen.query_one("#sign-error", Static).render())
        assert "is in the ALARP band: write an ALARP rationale before accepting it" in error
        assert reviewer.get("HZ-002").status == HazardStatus.OPEN
        assert reviewer.history("HZ-002")[-1].action == "refused"


async def test_nobody_signs_their_own_change(admin: RegisterService) -> None:
    h = admin.get("HZ-006")
    admin.edit("HZ-006", h.revision, {"harm": "burns on touching the control unit"})
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "2")  # the review screen
        cursor_to(app, "HZ-006")
        await pilot.press("v")
        await settle(pilot)
        await pilot.press("ctrl+s")
        await settle(pilot)
        error = str(app.screen.query_one("#sign-error", Static).render())
        assert "alice changed this hazard since its last acceptance and cannot sign it" in error


async def test_a_review_signature_shows_in_the_list_and_the_history(
    reviewer: RegisterService,
) -> None:
    app = RiseguardApp(reviewer)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "2")  # the review screen
        pending = [str(v) for v in app.query_one("#review-table", DataTable).get_column("id")]
        assert "HZ-001" in pending
        cursor_to(app, "HZ-001")
        await pilot.press("v")
        await settle(pilot)
        app.screen.query_one("#sign-comment", Input).value = "checked against §4.7"
        await pilot.press("ctrl+s")
        await settle(pilot)
        assert reviewer.get("HZ-001").status == HazardStatus.REVIEWED
        table = app.query_one("#review-table", DataTable)
        # Reviewed, not yet accepted: it stays awaiting sign-off, with its new status.
        await until(pilot, lambda: str(table.get_cell("HZ-001", "status")) == "reviewed")
        await pilot.press("p")  # show every hazard, then the history of HZ-001
        await settle(pilot)
        cursor_to(app, "HZ-001")
        await settle(pilot)
        history = app.query_one("#history-table", DataTable)
        rows = [[str(c) for c in history.get_row_at(i)] for i in range(history.row_count)]
        assert rows[0][2:4] == ["bob", "review"]
        assert "signed reviewed: checked against §4.7" in rows[0][5]
        assert rows[-1][3] == "add"
        history.focus()
        history.move_cursor(row=0)
        await pilot.press("enter")
        await until(pilot, lambda: isinstance(app.screen, EventDetail))
        text = "\n".join(str(w.render()) for w in app.screen.query(Static))
        assert '"meaning": "reviewed"' in text and '"status": "open"' in text


async def test_a_review_keeps_the_hazard_listed_until_accepted_and_the_cursor_in_place(
    admin: RegisterService, reviewer: RegisterService
) -> None:
    app = RiseguardApp(reviewer)
    async with app.run_test(size=(80, 24)) as pilot:
        await press_settled(pilot, "2")
        table = app.query_one("#review-table", DataTable)
        cursor_to(app, "HZ-005")
        row = table.cursor_row
        await pilot.press("v")
        await settle(pilot)
        assert isinstance(app.screen, SignDialog)
        await pilot.press("ctrl+s")
        await settle(pilot)
        await until(pilot, lambda: reviewer.get("HZ-005").status == HazardStatus.REVIEWED)
        await settle(pilot)
        # Reviewed is not accepted: it still awaits sign-off, and the cursor stays on it.
        assert "HZ-005" in table.rows
        assert table.cursor_row == row


async def test_a_reviewer_is_told_before_the_work_what_is_not_theirs(
    reviewer: RegisterService,
) -> None:
    """Issue 19: a reviewer ran a whole verification campaign, then read "may not
    import-evidence"; typed a rationale, then was refused at ctrl+s."""
    app = RiseguardApp(reviewer)
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        await until(pilot, lambda: app.permissions.role is not None)
        await press_settled(pilot, "4")
        assert app.query_one("#ev-verify", Button).disabled
        assert "may not import evidence" in str(app.query_one("#evidence-status").render())
        await press_settled(pilot, "y")  # the key: refused at once, no campaign form
        assert not isinstance(app.screen, FormDialog)
        assert any("bob (reviewer) may not import evidence" in n for n in notifications(app))
        await press_each(pilot, "1", "enter")  # the editor on HZ-001: read-only
        await until(pilot, lambda: isinstance(app.screen, HazardEditor))
        await settle(pilot)
        assert app.screen.query_one("#editor-rationale", TextArea).disabled
        assert app.screen.query_one("#editor-save", Button).disabled
        assert "may not edit" in str(app.screen.query_one("#editor-error").render())
        await press_settled(pilot, "ctrl+s")
        assert any("bob (reviewer) may not edit" in n for n in notifications(app))
        await press_each(pilot, "escape", "n")  # nor a new one
        assert not isinstance(app.screen, HazardEditor)
        assert any("may not add" in n for n in notifications(app))
        assert not text_below(app, TEXT_MIN)


async def test_an_engineer_is_told_before_signing_that_it_is_not_theirs(
    admin: RegisterService, db_url: str
) -> None:
    from hazards.roles import Role
    from hazards.service import open_register

    admin.add_user("erin", Role.ENGINEER)
    app = RiseguardApp(open_register(db_url, "erin"))
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        await until(pilot, lambda: app.permissions.role is not None)
        await press_each(pilot, "2", "a")
        assert not isinstance(app.screen, SignDialog)
        assert any("erin (engineer) may not accept" in n for n in notifications(app))
