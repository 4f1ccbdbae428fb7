"""The review pane: hazards awaiting review, sign-off, and the audit history of the selected one."""

from __future__ import annotations

import json
from typing import Any, ClassVar

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.widgets import DataTable, Static

from hazards.audit import AuditEvent
from hazards.errors import RegisterError
from hazards.hazard import Hazard, HazardStatus, HazardSummary, SignatureMeaning
from hazards.roles import Action
from hazards.service import RegisterService
from safetycase.tui.bands import band_text
from safetycase.tui.review.event import EventDetail
from safetycase.tui.review.sign import SignDialog
from safetycase.tui.roles import EVERYTHING
from safetycase.tui.tables import Col, cursor_key, fit_columns, move_cursor_to


def change_summary(event: AuditEvent) -> str:
    """What an audit event changed, in a few words (changed fields, a signature, a refusal)."""
    if event.note and event.action == "refused":
        return event.note
    try:
        after: Any = json.loads(event.after) if event.after else {}
        before: Any = json.loads(event.before) if event.before else {}
    except json.JSONDecodeError:
        return event.note
    if isinstance(after, dict) and "signature" in after:
        sig = after["signature"]
        comment = f": {sig.get('comment')}" if sig.get("comment") else ""
        return f"signed {sig.get('meaning')}{comment}"
    if event.action in ("add", "import", "restore"):
        return event.note or "created"
    if isinstance(after, dict):
        fields = sorted(set(after) | set(before if isinstance(before, dict) else {}))
        return "changed " + ", ".join(fields) if fields else event.note
    return event.note


COLUMNS = [
    Col("id", "ID", 6),
    Col("title", "Title", share=4, minimum=12),
    Col("rev", "Rev", 3),
    Col("status", "Status", share=1, minimum=9, maximum=17),
    Col("final", "After controls", 14),
    Col("by", "By", share=1, minimum=6, maximum=16),
]
"""The title takes the room left (`changes-requested`, the longest status, fits whole)."""


HISTORY_COLUMNS = [
    Col("seq", "#", 4),
    Col("when", "When (UTC)", 19),
    Col("who", "Who", share=1, minimum=5, maximum=12),
    Col("action", "Action", share=1, minimum=6, maximum=10),
    Col("rev", "Rev", 3),
    Col("what", "What", share=4, minimum=10),
]


class ReviewPane(Vertical):
    """Pending changes (or every hazard) above, the audit history of the selected one below."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("v", "sign('reviewed')", "Review", id="review.review"),
        Binding("a", "sign('accepted')", "Accept", id="review.accept"),
        Binding("c", "sign('changes-requested')", "Changes", id="review.changes"),
        Binding("p", "toggle_pending", "All", id="review.pending"),
        Binding("r", "reload", "Reload", show=False, id="review.reload"),
    ]

    def __init__(self, service: RegisterService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.service = service
        self.only_pending = True
        self.shown_history: str | None = None
        self.events: list[AuditEvent] = []
        self.permissions = EVERYTHING
        self.rows: list[HazardSummary] = []

    def compose(self) -> ComposeResult:
        yield Static("", id="review-heading", classes="summary")
        pending: DataTable[Text | str] = DataTable(id="review-table", cursor_type="row")
        fit_columns(pending, COLUMNS, 80)
        yield pending
        yield Static("History", id="history-heading", classes="section")
        history: DataTable[str] = DataTable(id="history-table", cursor_type="row")
        fit_columns(history, HISTORY_COLUMNS, 80)
        yield history

    def reload(self) -> None:
        """Read the pending list again (in a worker)."""
        self._load(self.only_pending)

    @work(thread=True, exclusive=True, group="review-load")
    def _load(self, only_pending: bool) -> None:
        try:
            rows = self.service.list_hazards()
            if only_pending:  # awaiting sign-off: reviewed is not yet accepted
                rows = [h for h in rows if h.status is not HazardStatus.ACCEPTED]
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._show, rows)

    def on_resize(self) -> None:
        table = self.query_one("#review-table", DataTable)
        keep = self.selected_id()
        if fit_columns(table, COLUMNS, self.size.width) and self.rows:
            self._show(self.rows)
            move_cursor_to(table, keep)  # the same hazard under the cursor after a resize
        history = self.query_one("#history-table", DataTable)
        if fit_columns(history, HISTORY_COLUMNS, self.size.width) and self.shown_history:
            self._show_history(self.shown_history, self.events)

    def _show(self, rows: list[HazardSummary]) -> None:
        self.rows = rows
        method = self.service.method
        table = self.query_one("#review-table", DataTable)
        keep, at = self.selected_id(), table.cursor_row
        table.clear()
        for h in rows:
            final_risk = h.residual_risk if h.residual_risk is not None else h.initial_risk
            table.add_row(
                h.id,
                h.title,
                str(h.revision),
                h.status.value,
                band_text(method, h.final_band, final_risk),
                h.updated_by,
                key=h.id,
            )
        if keep in table.rows:
            move_cursor_to(table, keep)
        elif table.row_count:  # the signed hazard left the list: stay where it was
            table.move_cursor(row=min(max(at, 0), table.row_count - 1))
        which = "awaiting review or acceptance" if self.only_pending else "in the register"
        self.query_one("#review-heading", Static).update(
            f"{len(rows)} hazards {which} · you sign as {self.service.user}"
        )
        self._history_for_cursor()

    def selected_id(self) -> str | None:
        """The id of the hazard under the cursor."""
        return cursor_key(self.query_one("#review-table", DataTable))

    @on(DataTable.RowHighlighted, "#review-table")
    def _history_for_cursor(self) -> None:
        hazard_id = self.selected_id()
        if hazard_id is None:
            self.query_one("#history-table", DataTable).clear()
            self.query_one("#history-heading", Static).update("History")
            self.shown_history = None
        elif hazard_id != self.shown_history:
            self._history(hazard_id)

    @work(thread=True, exclusive=True, group="review-history")
    def _history(self, hazard_id: str) -> None:
        try:
            events = self.service.history(hazard_id)
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._show_history, hazard_id, events)

    def _show_history(self, hazard_id: str, events: list[AuditEvent]) -> None:
        table = self.query_one("#history-table", DataTable)
        table.clear()
        self.events = events
        for event in reversed(events):
            table.add_row(
                str(event.seq),
                event.at[:19].replace("T", " "),
                event.actor,
                event.action,
                "" if event.revision is None else str(event.revision),
                change_summary(event),
                key=str(event.seq),
            )
        self.shown_history = hazard_id
        self.query_one("#history-heading", Static).update(
            f"History of {hazard_id} from the audit trail ({len(events)} events, newest first)"
        )

    @on(DataTable.RowSelected, "#history-table")
    def _event_selected(self, event: DataTable.RowSelected) -> None:
        seq = int(str(event.row_key.value))
        chosen = next((e for e in self.events if e.seq == seq), None)
        if chosen is not None:
            self.app.push_screen(EventDetail(chosen))

    def action_toggle_pending(self) -> None:
        """Show only pending changes, or every hazard."""
        self.only_pending = not self.only_pending
        self.reload()

    def action_reload(self) -> None:
        """Read the list again."""
        self.shown_history = None
        self.reload()

    def action_sign(self, meaning: SignatureMeaning) -> None:
        """Open the sign-off dialog on the selected hazard's current revision."""
        action = Action.ACCEPT if meaning == "accepted" else Action.REVIEW
        if not self.permissions.may(action):  # said before the dialog, not after the comment
            self.app.notify(
                self.permissions.why_not(action), title="Not allowed", severity="warning"
            )
            return
        hazard_id = self.selected_id()
        if hazard_id is None:
            self.app.notify("No hazard selected", severity="warning")
            return
        self._open_sign(hazard_id, meaning)

    @work(thread=True, exclusive=True, group="review-fetch")
    def _open_sign(self, hazard_id: str, meaning: SignatureMeaning) -> None:
        try:
            hazard = self.service.get(hazard_id)
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._push_sign, hazard, meaning)

    def _push_sign(self, hazard: Hazard, meaning: SignatureMeaning) -> None:
        def done(result: Hazard | None) -> None:
            if result is not None:
                self.action_reload()

        self.app.push_screen(SignDialog(self.service, hazard, meaning), done)
