"""The hazard editor: content, S/F/Ps/A choices that recompute R as you pick, controls, ALARP.

Saving calls the register service in a worker; a refusal is shown exactly as the domain words it.
"""

from __future__ import annotations

import re
from enum import StrEnum
from typing import Any, ClassVar

from pydantic import ValidationError
from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, VerticalScroll
from textual.content import Content
from textual.screen import ModalScreen
from textual.widgets import Button, DataTable, Input, Label, Select, Static, TextArea

from hazards.errors import RegisterError
from hazards.hazard import (
    Control,
    ControlStep,
    Hazard,
    HazardCategory,
    HazardDraft,
    LifecyclePhase,
    Person,
)
from hazards.method import MethodError, RiskMethod
from hazards.roles import Action
from hazards.service import RegisterService
from safetycase.tui.bands import score_text
from safetycase.tui.roles import EVERYTHING, Permissions
from safetycase.tui.tables import Col, fit_columns
from safetycase.tui.theme import MUTED, WARN

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def formula_text(method: RiskMethod, scores: dict[str, int]) -> str:
    """The method's formula with the chosen scores put in, e.g. `3 × (3 + 3 + 3)`."""
    filled = NAME.sub(lambda m: str(scores.get(m.group(0), "?")), method.formula)
    return filled.replace("*", "×")


def estimate_line(method: RiskMethod, scores: dict[str, int], what: str) -> Text:
    """`R = 3 × (3 + 3 + 3) = 27 intolerable`, or the method's reason it cannot be scored."""
    if not scores:
        return Text(f"{what}: no estimate", style=MUTED)
    try:
        score = method.score(scores, what)
    except MethodError as exc:
        return Text(str(exc), style=WARN)
    line = Text(f"{what}: R = {formula_text(method, scores)} = ")
    line.append_text(score_text(method, score))
    band = method.band(score.band)
    if band.requirement:
        line.append(f" — {band.requirement}", style=MUTED)
    return line


def validation_message(hazard_id: str, exc: ValidationError) -> str:
    """The first problem of a draft, one line naming the field."""
    first = exc.errors()[0]
    where = ".".join(str(p) for p in first["loc"])
    return f"{hazard_id or '?'}: {where}: {first['msg']}"


def next_free_id(taken: list[str], prefix: str = "HZ") -> str:
    """The id after the highest `PREFIX-NNN` in use (`HZ-016` after `HZ-015`), never reused."""
    numbers = [int(t.split("-", 1)[1]) for t in taken if re.fullmatch(rf"{prefix}-[0-9]+", t)]
    width = max([3, *(len(t.split("-", 1)[1]) for t in taken if t.startswith(prefix + "-"))])
    return f"{prefix}-{max(numbers, default=0) + 1:0{width}d}"


def enum_select(chosen: StrEnum, widget_id: str) -> Select[str]:
    """A compact choice among the values of `chosen`'s enum, `chosen` selected."""
    options = [(member.value, member.value) for member in type(chosen)]
    return Select(options, value=chosen.value, allow_blank=False, id=widget_id, compact=True)


CONTROL_COLUMNS = [
    Col("step", "Step", 11),
    Col("measure", "Measure", share=3, minimum=16),
    Col("sf", "Safety function", 15),
    Col("verification", "Verification", share=2, minimum=12),
]
"""Every header whole and the verification on screen (it was pushed off by a long measure)."""


class HazardEditor(ModalScreen[Hazard | None]):
    """Edit one hazard (or write a new one); returns the stored hazard, or None when cancelled."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("ctrl+s", "save", "Save", id="editor.save", priority=True),
        Binding("escape", "cancel", "Cancel", id="editor.cancel"),
    ]

    def __init__(
        self,
        service: RegisterService,
        hazard: Hazard | None,
        permissions: Permissions = EVERYTHING,
    ) -> None:
        super().__init__()
        self.service = service
        self.method = service.method
        self.hazard = hazard
        action = Action.ADD if hazard is None else Action.EDIT
        self.refusal = "" if permissions.may(action) else permissions.why_not(action)
        """Why this user may not save (empty when they may): the editor is then read-only."""
        self.controls: list[Control] = list(hazard.controls) if hazard else []

    # --- layout ------------------------------------------------------------------------

    def _scale_selects(
        self, prefix: str, scores: dict[str, int] | None, blank: bool
    ) -> ComposeResult:
        yield Static(
            " · ".join(f"{scale.key} {scale.name}" for scale in self.method.scales),
            classes="scale-label",
        )
        with Horizontal(classes="scales"):
            for scale in self.method.scales:
                options = [(f"{scale.key}={lv.score} {lv.label}", lv.score) for lv in scale.levels]
                value: Any = scores.get(scale.key, Select.NULL) if scores else Select.NULL
                if value is Select.NULL and not blank:
                    value = scale.scores[0]
                yield Select(
                    options,
                    value=value,
                    allow_blank=blank,
                    prompt=f"{scale.key}=—",
                    id=f"{prefix}-{scale.key}",
                    classes="scale",
                    compact=True,
                )

    def _field(
        self, label: str, value: str, widget_id: str, placeholder: str = ""
    ) -> ComposeResult:
        with Horizontal(classes="field"):
            yield Label(label, classes="field-label")
            yield Input(
                value, id=widget_id, placeholder=placeholder, compact=True, select_on_focus=False
            )

    def heading(self) -> str:
        """The editor's first line: which hazard, at which revision and status."""
        h = self.hazard
        return f"Edit {h.id} (revision {h.revision}, {h.status.value})" if h else "New hazard"

    def compose(self) -> ComposeResult:
        h = self.hazard
        with VerticalScroll(id="editor"):
            yield Static(self.heading(), id="editor-title", classes="title")
            if h is None:
                yield from self._field("ID", "", "editor-id", "HZ-016")
            yield from self._field("Title", h.title if h else "", "editor-title-input")
            with Horizontal(classes="field"):
                yield Label("Category", classes="field-label")
                yield enum_select(h.category if h else HazardCategory.MECHANICAL, "editor-category")
                yield Label(" Phase ", classes="field-label-short")
                yield enum_select(h.phase if h else LifecyclePhase.USE, "editor-phase")
            persons = ", ".join(p.value for p in h.persons) if h else "user"
            yield from self._field(
                "Persons", persons, "editor-persons", ", ".join(p.value for p in Person)
            )
            yield from self._field("Situation", h.situation if h else "", "editor-situation")
            yield from self._field("Harm", h.harm if h else "", "editor-harm")
            yield Static("Initial estimate (before controls)", classes="section")
            yield from self._scale_selects("initial", dict(h.initial.scores) if h else None, False)
            yield Static("", id="initial-risk", classes="risk")
            yield Static(
                "Controls (ISO 12100 order: design, safeguard, information)", classes="section"
            )
            controls: DataTable[str] = DataTable(id="editor-controls", cursor_type="row")
            fit_columns(controls, CONTROL_COLUMNS, 80)
            yield controls
            with Horizontal(classes="field"):
                yield enum_select(ControlStep.SAFEGUARD, "control-step")
                yield Input(placeholder="SF-… (optional)", id="control-sf", compact=True)
            yield from self._field("New measure", "", "control-description", "control measure")
            yield from self._field(
                "Verified by", "", "control-verification", "how it is verified (optional)"
            )
            with Horizontal(classes="buttons"):
                yield Button("Add control", id="control-add", compact=True)
                yield Button("Remove selected control", id="control-remove", compact=True)
            yield Static("Residual estimate (after controls)", classes="section")
            residual = dict(h.residual.scores) if h and h.residual else None
            yield from self._scale_selects("residual", residual, True)
            yield Static("", id="residual-risk", classes="risk")
            yield Label("ALARP rationale")
            yield TextArea(h.rationale if h else "", id="editor-rationale", compact=True)
            yield Static("", id="editor-error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Save (ctrl+s)", variant="primary", id="editor-save", compact=True)
                yield Button("Cancel (esc)", id="editor-cancel", compact=True)

    def on_mount(self) -> None:
        # Scrolled by moving between fields (each scrolls into view), never focused itself:
        # focus lands only on something that shows it.
        self.query_one("#editor", VerticalScroll).can_focus = False
        self._show_controls()
        self.recompute()
        # The title first: a new hazard's ID is offered (the next free one) and can be changed.
        self.query_one("#editor-title-input").focus()
        if self.hazard is None:
            self._offer_id()
        if self.refusal:
            self._read_only()

    def _read_only(self) -> None:
        """Show the hazard without letting the user type what they could not save."""
        for widget in self.query("Input, Select, TextArea, DataTable, Button"):
            if widget.id != "editor-cancel":
                widget.disabled = True
        self.query_one("#editor-title", Static).update(Content(f"{self.heading()} — read-only"))
        self._error(f"Read-only: {self.refusal}")
        self.query_one("#editor-cancel", Button).focus()

    @work(thread=True, exclusive=True, group="editor-next-id")
    def _offer_id(self) -> None:
        try:
            taken = [h.id for h in self.service.hazards()]
        except RegisterError:
            return
        offer = next_free_id(taken)
        self.app.call_from_thread(self._set_offer, offer)

    def _set_offer(self, offer: str) -> None:
        field = self.query_one("#editor-id", Input)
        if not field.value:
            field.value = offer

    # --- live scoring ------------------------------------------------------------------

    def scores(self, prefix: str) -> dict[str, int]:
        """The scores picked in one estimate's selects (blank ones left out)."""
        chosen: dict[str, int] = {}
        for scale in self.method.scales:
            value = self.query_one(f"#{prefix}-{scale.key}", Select).value
            if isinstance(value, int):
                chosen[scale.key] = value
        return chosen

    def recompute(self) -> None:
        """Show R and band of both estimates for the current choices."""
        self.query_one("#initial-risk", Static).update(
            estimate_line(self.method, self.scores("initial"), "initial")
        )
        self.query_one("#residual-risk", Static).update(
            estimate_line(self.method, self.scores("residual"), "residual")
        )

    @on(Select.Changed, ".scale")
    def _scale_changed(self) -> None:
        self.recompute()

    # --- controls ----------------------------------------------------------------------

    def on_resize(self) -> None:
        table = self.query_one("#editor-controls", DataTable)
        at = table.cursor_row
        if fit_columns(table, CONTROL_COLUMNS, self.size.width - 2):
            self._show_controls()
            if 0 <= at < table.row_count:
                table.move_cursor(row=at)

    def _show_controls(self) -> None:
        table = self.query_one("#editor-controls", DataTable)
        table.clear()
        self.controls.sort(key=lambda c: c.step.order)
        for control in self.controls:
            table.add_row(
                control.step.value,
                control.description,
                control.safety_function or "—",
                control.verification or "—",
            )

    @on(Button.Pressed, "#control-add")
    def add_control(self) -> None:
        """Add the control described in the control fields (checked by the domain model)."""
        step = self.query_one("#control-step", Select).value
        description = self.query_one("#control-description", Input)
        sf = self.query_one("#control-sf", Input)
        verification = self.query_one("#control-verification", Input)
        try:
            control = Control.model_validate(
                {
                    "step": step,
                    "description": description.value.strip(),
                    "safety_function": sf.value.strip() or None,
                    "verification": verification.value.strip(),
                }
            )
        except ValidationError as exc:
            self._error(validation_message("control", exc))
            return
        self.controls.append(control)
        description.value = sf.value = verification.value = ""
        self._error("")
        self._show_controls()

    @on(Button.Pressed, "#control-remove")
    def remove_control(self) -> None:
        """Remove the control under the cursor of the controls table."""
        table = self.query_one("#editor-controls", DataTable)
        if not self.controls or not 0 <= table.cursor_row < len(self.controls):
            self.app.notify("No control selected", severity="warning")
            return
        del self.controls[table.cursor_row]
        self._show_controls()

    # --- saving ------------------------------------------------------------------------

    def content(self) -> dict[str, Any]:
        """The edited content as the domain's draft fields."""
        residual = self.scores("residual")
        data: dict[str, Any] = {
            "title": self.query_one("#editor-title-input", Input).value.strip(),
            "category": self.query_one("#editor-category", Select).value,
            "phase": self.query_one("#editor-phase", Select).value,
            "situation": self.query_one("#editor-situation", Input).value.strip(),
            "harm": self.query_one("#editor-harm", Input).value.strip(),
            "persons": [
                p.strip()
                for p in self.query_one("#editor-persons", Input).value.split(",")
                if p.strip()
            ],
            "initial": {"scores": self.scores("initial")},
            "controls": [c.model_dump() for c in self.controls],
            "residual": {"scores": residual} if residual else None,
            "rationale": self.query_one("#editor-rationale", TextArea).text.strip(),
        }
        return data

    def _error(self, message: str) -> None:
        # Plain text, never markup: a pattern's `[A-Z]` must show as written.
        self.query_one("#editor-error", Static).update(Content(message))

    def action_save(self) -> None:
        """Store the hazard (edit of this revision, or add)."""
        if self.refusal:
            self.app.notify(self.refusal, title="Not allowed", severity="warning", markup=False)
            return
        data = self.content()
        if self.hazard is None:
            hazard_id = self.query_one("#editor-id", Input).value.strip()
            try:
                draft = HazardDraft.model_validate({"id": hazard_id, **data})
            except ValidationError as exc:
                message = validation_message(hazard_id, exc)
                self._error(message)
                self.app.notify(message, title="Not saved", severity="error", markup=False)
                return
            self._add(draft)
        else:
            self._edit(self.hazard.id, self.hazard.revision, data)

    @on(Button.Pressed, "#editor-save")
    def _save_pressed(self) -> None:
        self.action_save()

    @on(Button.Pressed, "#editor-cancel")
    def action_cancel(self) -> None:
        """Close without saving."""
        self.dismiss(None)

    @work(thread=True, exclusive=True, group="editor-save")
    def _edit(self, hazard_id: str, revision: int, changes: dict[str, Any]) -> None:
        try:
            saved = self.service.edit(hazard_id, revision, changes)
        except RegisterError as exc:
            self.app.call_from_thread(self._refused, str(exc))
            return
        self.app.call_from_thread(self._saved, saved)

    @work(thread=True, exclusive=True, group="editor-save")
    def _add(self, draft: HazardDraft) -> None:
        try:
            saved = self.service.add(draft)
        except RegisterError as exc:
            self.app.call_from_thread(self._refused, str(exc))
            return
        self.app.call_from_thread(self._saved, saved)

    def _refused(self, message: str) -> None:
        self._error(message)
        self.app.notify(message, title="Refused", severity="error", timeout=10, markup=False)

    def _saved(self, hazard: Hazard) -> None:
        same = self.hazard is not None and hazard.revision == self.hazard.revision
        self.app.notify(
            f"{hazard.id}: nothing changed"
            if same
            else f"{hazard.id} saved at revision {hazard.revision}"
        )
        self.dismiss(hazard)
