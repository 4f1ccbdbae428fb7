"""The register pane: every hazard with its initial and residual R, sorted, filtered, searched."""

from __future__ import annotations

from typing import Any, ClassVar

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.timer import Timer
from textual.widgets import DataTable, Input, Select, Static

from hazards.errors import RegisterError
from hazards.hazard import Hazard, HazardStatus, HazardSummary
from hazards.repository import HazardFilter
from hazards.service import RegisterService
from safetycase.tui.bands import band_text
from safetycase.tui.tables import Col, cursor_key, fit_columns, move_cursor_to

SORTS: dict[str, str] = {
    "id": "ID",
    "initial": "initial R",
    "residual": "residual R",
    "status": "status",
    "title": "title",
}
SEARCH_DEBOUNCE_S = 0.2
"""Typing in the search box reloads once it pauses this long (10,000 rows take ~0.4 s to show)."""
BAND_FILTERS = [
    ("any band", ""),
    ("low", "low"),
    ("ALARP", "alarp"),
    ("intolerable", "intolerable"),
]
STATUS_FILTERS = [("any status", ""), *[(s.value, s.value) for s in HazardStatus]]
COLUMNS = [
    Col("id", "ID", 6),
    Col("title", "Title", share=4, minimum=12),
    Col("initial", "Initial", 14),
    Col("residual", "Residual", 14),
    Col("status", "Status", share=1, minimum=9, maximum=17),
    Col("sf", "SF", share=1, minimum=7, maximum=30),
]
"""The title takes most of the room left (it stayed 24 cells wide on a wide screen)."""


def sort_key(column: str) -> Any:
    """The sort key of a summary for a sort column (missing residuals sort first)."""
    keys: dict[str, Any] = {
        "id": lambda h: h.id,
        "initial": lambda h: (h.initial_risk, h.id),
        "residual": lambda h: (-1 if h.residual_risk is None else h.residual_risk, h.id),
        "status": lambda h: (h.status.value, h.id),
        "title": lambda h: (h.title.lower(), h.id),
    }
    return keys[column]


class RegisterPane(Vertical):
    """The hazards table with its filters; Enter or `e` opens the editor, `n` a new hazard."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("e", "edit", "Edit", id="register.edit"),
        Binding("n", "new", "New", id="register.new"),
        Binding("slash", "search", "Search", id="register.search"),
        Binding("s", "sort", "Sort", id="register.sort"),
        Binding("r", "reload", "Reload", show=False, id="register.reload"),
    ]

    class OpenHazard(Message):
        """Ask the app to open the editor on a hazard (or on a new one when None)."""

        def __init__(self, hazard: Hazard | None) -> None:
            super().__init__()
            self.hazard = hazard

    def __init__(self, service: RegisterService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.service = service
        self.rows: list[HazardSummary] = []
        self.sort_column = "id"
        self.sort_reverse = False
        self._debounce: Timer | None = None

    def compose(self) -> ComposeResult:
        with Horizontal(id="register-filters", classes="filters"):
            yield Input(placeholder="search id, title, situation, harm…", id="register-search")
            yield Select(BAND_FILTERS, value="", allow_blank=False, id="register-band")
            yield Select(STATUS_FILTERS, value="", allow_blank=False, id="register-status")
        table: DataTable[Text | str] = DataTable(id="register-table", cursor_type="row")
        fit_columns(table, COLUMNS, 80)
        yield table
        yield Static("", id="register-summary", classes="summary")

    def current_filter(self) -> HazardFilter:
        """The filter the widgets describe."""
        text = self.query_one("#register-search", Input).value.strip()
        band = self.query_one("#register-band", Select).value
        status = self.query_one("#register-status", Select).value
        return HazardFilter.model_validate(
            {
                "text": text or None,
                "band": band or None,
                "status": status or None,
            }
        )

    def reload(self) -> None:
        """Read the register again with the current filter (in a worker)."""
        self._load(self.current_filter())

    @work(thread=True, exclusive=True, group="register-load")
    def _load(self, where: HazardFilter) -> None:
        try:
            rows = self.service.list_hazards(where)
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._show, rows)

    def on_resize(self) -> None:
        table = self.query_one("#register-table", DataTable)
        keep = self.selected_id()
        if fit_columns(table, COLUMNS, self.size.width):
            self._show(self.rows, keep)

    def _show(self, rows: list[HazardSummary], keep: str | None = None) -> None:
        method = self.service.method
        self.rows = sorted(rows, key=sort_key(self.sort_column), reverse=self.sort_reverse)
        table = self.query_one("#register-table", DataTable)
        keep = keep or self.selected_id()
        table.clear()
        for h in self.rows:
            table.add_row(
                h.id,
                h.title,
                band_text(method, h.initial_band, h.initial_risk),
                band_text(method, h.residual_band, h.residual_risk),
                h.status.value,
                " ".join(h.safety_functions),
                key=h.id,
            )
        move_cursor_to(table, keep)
        counts = {
            b: sum(1 for h in self.rows if h.final_band == b)
            for b in ("low", "alarp", "intolerable")
        }
        direction = "↓" if self.sort_reverse else "↑"
        self.query_one("#register-summary", Static).update(
            f"{len(self.rows)} hazards · after controls: {counts['low']} low, "
            f"{counts['alarp']} ALARP, {counts['intolerable']} intolerable · "
            f"sorted by {SORTS[self.sort_column]} {direction}"
        )

    def selected_id(self) -> str | None:
        """The id of the hazard under the cursor."""
        return cursor_key(self.query_one("#register-table", DataTable))

    @on(Input.Changed, "#register-search")
    def _search_changed(self) -> None:
        if self._debounce is not None:
            self._debounce.stop()
        self._debounce = self.set_timer(SEARCH_DEBOUNCE_S, self.reload)

    @on(Select.Changed, "#register-band")
    @on(Select.Changed, "#register-status")
    def _filter_changed(self) -> None:
        self.reload()

    @on(Input.Submitted, "#register-search")
    def _search_done(self) -> None:
        self.query_one("#register-table", DataTable).focus()

    @on(DataTable.HeaderSelected, "#register-table")
    def _header(self, event: DataTable.HeaderSelected) -> None:
        column = str(event.column_key.value)
        if column in SORTS:
            self.sort_by(column)

    @on(DataTable.RowSelected, "#register-table")
    def _row_selected(self) -> None:
        self.action_edit()

    def sort_by(self, column: str) -> None:
        """Sort by a column; the same column again reverses the order."""
        if column == self.sort_column:
            self.sort_reverse = not self.sort_reverse
        else:
            self.sort_column, self.sort_reverse = column, False
        self.reload()

    def action_sort(self) -> None:
        """Cycle the sort column: id, initial R, residual R, status, title."""
        order = list(SORTS)
        self.sort_column = order[(order.index(self.sort_column) + 1) % len(order)]
        self.sort_reverse = self.sort_column in ("initial", "residual")
        self.reload()

    def action_search(self) -> None:
        """Focus the search box."""
        self.query_one("#register-search", Input).focus()

    def action_reload(self) -> None:
        """Read the register again."""
        self.reload()

    def action_new(self) -> None:
        """Open the editor on a new hazard."""
        self.post_message(self.OpenHazard(None))

    def action_edit(self) -> None:
        """Open the editor on the hazard under the cursor."""
        hazard_id = self.selected_id()
        if hazard_id is None:
            self.app.notify("No hazard selected", severity="warning")
            return
        self.edit(hazard_id)

    @work(thread=True, exclusive=True, group="register-fetch")
    def edit(self, hazard_id: str) -> None:
        """Read a hazard (in a worker) and ask the app to open the editor on it."""
        try:
            hazard = self.service.get(hazard_id)
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.post_message(self.OpenHazard(hazard))
