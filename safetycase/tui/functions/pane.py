"""The Safety functions screen: each SF's PLr against its PL achieved, and its record edited.

The table lists every safety function of the register (`SafetyFunctionService.verdicts`): PLr
(from the hazards whose controls name it, or entered), PL achieved (from its subsystems), the
verdict and the first problem. Below it, the selected record in full: its requirements, which
hazards set the PLr, the PL of each subsystem, and every problem. `e` edits the requirement
fields, `p` enters a PLr with its rationale, `s` reads the subsystems from a JSON file (the
form `riseguard pl compute` and `sf edit --subsystems` take). Each edit names the revision it
was made on and is audited; only engineers and admins may edit, and for anyone else the keys
are disabled with the reason before they start.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.widgets import DataTable, Static

from hazards.errors import RegisterError
from safetycase.errors import SafetyCaseError
from safetycase.evidence_service import EvidenceService
from safetycase.functional_safety.errors import FunctionalSafetyError
from safetycase.functional_safety.levels import PerformanceLevel
from safetycase.functional_safety.records import SfVerdict
from safetycase.sf_service import EDIT_ROLES, SafetyFunctionService, StoredRecord
from safetycase.tui.form import FormDialog, FormField
from safetycase.tui.tables import Col, cursor_key, fit_columns, move_cursor_to

__all__ = ["SafetyFunctionsPane", "describe"]

COLUMNS = [
    Col("id", "Safety function", 15),
    Col("rev", "Rev", 3),
    Col("plr", "PLr", 3),
    Col("pl", "PL", 3),
    Col("verdict", "Verdict", 8),
    Col("problem", "First problem", share=1, minimum=20),
]

TEXT_FIELDS: tuple[tuple[str, str], ...] = (
    ("name", "Name"),
    ("triggering_event", "Triggering event"),
    ("reaction", "Reaction"),
    ("safe_state", "Safe state"),
    ("power_loss", "On power loss"),
    ("response_time_ms", "Response time, ms"),
    ("response_source", "Response time from"),
)


def describe(stored: StoredRecord, v: SfVerdict) -> str:
    """The record in full, as plain text: requirements, how PLr and PL were found, problems."""
    r = stored.record
    lines = [f"{r.id} {r.name}: revision {stored.revision}, by {stored.updated_by}"]
    if r.example:
        lines.append("EXAMPLE record: to be reviewed")
    for key, label in TEXT_FIELDS[1:5]:
        lines.append(f"{label}: {getattr(r, key)}")
    response = f"{r.response_time_ms:g} ms" if r.response_time_ms else "not recorded"
    lines.append(f"Response time: {response} {r.response_source}".rstrip())
    lines.append(f"Modes: {', '.join(r.modes)}; demand: {r.demand.value}")
    if v.plr is not None:
        lines.append(f"PLr {v.plr.plr.value}, set by {', '.join(v.plr.governed_by)}")
        for h in v.plr.hazards:
            how = f"{h.s.value}/{h.f.value}/{h.p.value}" if h.s and h.f and h.p else h.rationale
            lines.append(f"  {h.hazard_id}: {h.plr.value} ({how})")
    if v.result is not None:
        pl = v.result.pl.value if v.result.pl else "-"
        lines.append(f"PL achieved {pl} (subsystems in series)")
        for sub in v.result.subsystems:
            a = sub.assessment
            lines.append(
                f"  {sub.name}: Category {a.category.value}, PL {a.pl.value if a.pl else '-'}"
            )
    lines.extend(f"Problem: {p}" for p in v.problems)
    if v.meets:
        lines.append("PL ≥ PLr shown")
    return "\n".join(lines)


class SafetyFunctionsPane(Vertical):
    """PLr vs PL per safety function, the selected record, and its edits."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("e", "edit", "Edit", id="functions.edit"),
        Binding("p", "enter_plr", "PLr", id="functions.plr"),
        Binding("s", "subsystems", "Subsystems", id="functions.subsystems"),
        Binding("r", "reload", "Reload", id="functions.reload"),
    ]

    def __init__(self, evidence: EvidenceService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evidence = evidence
        self.rows: dict[str, tuple[StoredRecord, SfVerdict]] = {}
        self.loaded = False
        self.refused: str | None = None
        """Why this user may not edit (read with the records; None: an engineer or admin)."""

    def compose(self) -> ComposeResult:
        yield Static("", id="functions-summary")
        table: DataTable[str] = DataTable(id="functions-table", cursor_type="row")
        fit_columns(table, COLUMNS, 80)
        yield table
        yield Static("", id="functions-detail", markup=False)

    # --- data ------------------------------------------------------------------------------

    def reload(self) -> None:
        """Read the records and their verdicts again (in a worker)."""
        self._load()

    @work(thread=True, exclusive=True, group="functions-load")
    def _load(self) -> None:
        try:
            rows = SafetyFunctionService(self.evidence).verdicts()
            refused = self._refusal()
        except (RegisterError, SafetyCaseError) as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error", markup=False)
            return
        self.app.call_from_thread(self._show, rows, refused)

    def on_resize(self) -> None:
        table = self.query_one("#functions-table", DataTable)
        if fit_columns(table, COLUMNS, self.size.width) and self.rows:
            keep = cursor_key(table)
            self._fill(table)
            move_cursor_to(table, keep)

    def _show(self, rows: list[tuple[StoredRecord, SfVerdict]], refused: str | None) -> None:
        self.refused = refused
        table = self.query_one("#functions-table", DataTable)
        keep = cursor_key(table)
        self.rows = {s.record.id: (s, v) for s, v in rows}
        self._fill(table)
        shown = sum(v.meets for _, v in rows)
        self.query_one("#functions-summary", Static).update(
            f"{len(rows)} safety functions: PL ≥ PLr shown for {shown}. " + self._editing_note()
        )
        self.refresh_bindings()
        if keep is not None:
            move_cursor_to(table, keep)
        self.loaded = True
        self._detail()

    def _fill(self, table: DataTable[str]) -> None:
        table.clear()
        for s, v in self.rows.values():
            plr = v.plr.plr.value if v.plr else "-"
            pl = v.result.pl.value if v.result and v.result.pl else "-"
            verdict = "PL ≥ PLr" if v.meets else "gap"
            table.add_row(
                s.record.id,
                str(s.revision),
                plr,
                pl,
                verdict,
                v.problems[0] if v.problems else "",
                key=s.record.id,
            )

    def _editing_note(self) -> str:
        reason = self.refused
        return f"Editing disabled: {reason}" if reason else "e edit · p PLr · s subsystems"

    def _refusal(self) -> str | None:
        """Why this user may not edit the records (None: an engineer or admin may)."""
        try:
            me = self.evidence.register.whoami()
        except RegisterError as exc:
            return str(exc)
        if me.role in EDIT_ROLES:
            return None
        return f"{me.name} is {me.role.value}: only an engineer or admin edits safety functions"

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """The edit keys are shown disabled for a user who may not edit (before the work)."""
        if action in ("edit", "enter_plr", "subsystems"):
            return None if (not self.loaded or self.refused) else True
        return True

    @on(DataTable.RowHighlighted, "#functions-table")
    def _highlighted(self) -> None:
        self._detail()

    def _detail(self) -> None:
        chosen = self.selected()
        text = describe(*chosen) if chosen else ""
        self.query_one("#functions-detail", Static).update(text)

    def selected(self) -> tuple[StoredRecord, SfVerdict] | None:
        """The record under the cursor, with its verdict."""
        key = cursor_key(self.query_one("#functions-table", DataTable))
        return self.rows.get(key) if key is not None else None

    # --- edits -----------------------------------------------------------------------------

    def _save(self, sf_id: str, revision: int, changes: dict[str, Any]) -> None:
        try:
            stored = SafetyFunctionService(self.evidence).edit(
                sf_id, revision, {**changes, "example": False}
            )
        except (RegisterError, SafetyCaseError, FunctionalSafetyError) as exc:
            self.app.notify(str(exc), title=sf_id, severity="error", markup=False, timeout=10)
            return
        self.app.notify(f"{sf_id} saved at revision {stored.revision}", title="Saved")
        self.reload()

    def _allowed(self) -> tuple[StoredRecord, SfVerdict] | None:
        reason = self.refused if self.loaded else "the records are still being read"
        if reason is not None:
            self.app.notify(reason, severity="warning", markup=False)
            return None
        return self.selected()

    def action_edit(self) -> None:
        """Edit the requirement fields of the selected record."""
        chosen = self._allowed()
        if chosen is None:
            return
        stored, _ = chosen
        r = stored.record
        fields = [
            FormField(key, label, "" if getattr(r, key) is None else f"{getattr(r, key):g}")
            if key == "response_time_ms"
            else FormField(key, label, str(getattr(r, key)))
            for key, label in TEXT_FIELDS
        ]

        def entered(values: dict[str, str] | None) -> None:
            if values is None:
                return
            changes: dict[str, Any] = {}
            for key, _label in TEXT_FIELDS:
                new = values[key]
                old = getattr(r, key)
                if key == "response_time_ms":
                    value: Any = None if not new else _number(new)
                    if value is _BAD:
                        self.app.notify(
                            f"Response time: expected a number of ms, got {new!r}",
                            severity="error",
                            markup=False,
                        )
                        return
                else:
                    value = new
                if value != old:
                    changes[key] = value
            if changes:
                self._save(r.id, stored.revision, changes)

        self.app.push_screen(FormDialog(f"{r.id}: requirements", fields), entered)

    def action_enter_plr(self) -> None:
        """Enter a PLr with its rationale (it stands beside the hazards' PLr; highest wins)."""
        chosen = self._allowed()
        if chosen is None:
            return
        stored, _ = chosen
        r = stored.record
        levels = tuple((p.value, p.value) for p in PerformanceLevel)
        current = r.entered_plr
        fields = [
            FormField("plr", "PLr", current.plr.value if current else "c", choices=levels),
            FormField("rationale", "Rationale", current.rationale if current else ""),
        ]

        def entered(values: dict[str, str] | None) -> None:
            if values is None:
                return
            if not values["rationale"]:
                self.app.notify("An entered PLr needs its rationale", severity="error")
                return
            plr = {"plr": values["plr"], "rationale": values["rationale"]}
            self._save(r.id, stored.revision, {"entered_plr": plr})

        self.app.push_screen(FormDialog(f"{r.id}: entered PLr", fields), entered)

    def action_subsystems(self) -> None:
        """Read the record's subsystems from a JSON file (as `sf edit --subsystems` does)."""
        chosen = self._allowed()
        if chosen is None:
            return
        stored, _ = chosen
        fields = [FormField("path", "JSON file", placeholder="subsystems.json")]

        def entered(values: dict[str, str] | None) -> None:
            if values is None or not values["path"]:
                return
            path = Path(values["path"]).expanduser()
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
                self.app.notify(
                    f"{path}: expected a JSON list of subsystems: {exc}",
                    severity="error",
                    markup=False,
                )
                return
            self._save(stored.record.id, stored.revision, {"subsystems": data})

        self.app.push_screen(FormDialog(f"{stored.record.id}: subsystems", fields), entered)

    def action_reload(self) -> None:
        """Read the records again."""
        self.reload()


_BAD = object()


def _number(text: str) -> object:
    try:
        return float(text)
    except ValueError:
        return _BAD
