"""The evidence pane: the records, hand entry of cycles and readings, simulated runs, plots."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, ClassVar, Protocol

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.content import Content
from textual.widgets import Button, DataTable, ProgressBar, Static
from textual.worker import get_current_worker

from hazards.errors import RegisterError
from safetycase.campaigns import (
    CampaignOutcome,
    Progress,
    run_durability,
    run_verification_by_function,
)
from safetycase.errors import SafetyCaseError
from safetycase.evidence import DurabilityDetails, Evidence, TemperatureDetails
from safetycase.evidence_service import IMPORT, LOG, RECORD, EvidenceService
from safetycase.tui.evidence.plots import evidence_plot
from safetycase.tui.form import FormDialog, FormField
from safetycase.tui.roles import EVERYTHING, Permissions
from safetycase.tui.tables import cursor_key, move_cursor_to
from safetycase.tui.theme import BAD, MUTED, OK, WARN

RESULT_STYLES = {"pass": f"bold {OK}", "fail": f"bold {BAD}", "open": WARN}
# What a write or a campaign may refuse with: shown as a notification, never a crash.
REFUSALS = (RegisterError, SafetyCaseError, ValueError)


class Campaign(Protocol):
    """A runner of `safetycase.campaigns` with its settings bound, left to run with progress."""

    def __call__(self, *, progress: Progress, cancelled: Callable[[], bool]) -> CampaignOutcome: ...


def _float(values: dict[str, str], key: str, label: str) -> float | None:
    text = values.get(key, "")
    if not text:
        return None
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{label}: expected a number, got {text!r}") from None


class EvidencePane(Vertical):
    """Evidence records above, the selected one's plot below; actions on the top row."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("l", "log_cycle", "Log cycle", id="evidence.cycle"),
        Binding("t", "log_reading", "Log temp", show=False, id="evidence.reading"),
        Binding("u", "run_durability", "Run durability", id="evidence.durability"),
        Binding("y", "run_verification", "Verify", id="evidence.verify"),
        Binding("k", "link", "Link", show=False, id="evidence.link"),
        Binding("r", "reload", "Reload", show=False, id="evidence.reload"),
    ]

    def __init__(self, evidence: EvidenceService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evidence = evidence
        self.records: list[Evidence] = []
        self.running = False
        self.focus_on: str | None = None
        self.permissions = EVERYTHING

    def compose(self) -> ComposeResult:
        with Horizontal(classes="buttons", id="evidence-actions"):
            yield Button("Log cycle (l)", id="ev-cycle", compact=True)
            yield Button("Log temp (t)", id="ev-reading", compact=True)
            yield Button("Durability (u)", id="ev-durability", compact=True)
            yield Button("Verify (y)", id="ev-verify", compact=True)
        table: DataTable[Text | str] = DataTable(id="evidence-table", cursor_type="row")
        table.add_column("ID", key="id", width=7)
        table.add_column("Kind", key="kind", width=11)
        table.add_column("Result", key="result", width=6)
        table.add_column("Title", key="title")
        yield table
        with Horizontal(id="evidence-progress-row"):
            yield ProgressBar(total=100, show_eta=False, id="evidence-progress")
            yield Static("", id="evidence-status", classes="dim")
        yield Static("", id="evidence-plot")

    def on_mount(self) -> None:
        self.reload()

    # --- who may do what ---------------------------------------------------------------

    BUTTON_NEEDS: ClassVar[dict[str, str]] = {
        "ev-cycle": LOG,
        "ev-reading": LOG,
        "ev-durability": LOG,
        "ev-verify": IMPORT,
    }
    """The evidence write each button leads to (a verification campaign imports its records)."""

    def apply_permissions(self, permissions: Permissions) -> None:
        """Grey what the user may not do, with the reason on the status line and as a tooltip."""
        self.permissions = permissions
        reasons: list[str] = []
        for button_id, needs in self.BUTTON_NEEDS.items():
            button = self.query_one(f"#{button_id}", Button)
            refused = not permissions.may_evidence(needs)
            button.disabled = refused
            button.tooltip = permissions.why_not_evidence(needs) if refused else None
            if refused and permissions.why_not_evidence(needs) not in reasons:
                reasons.append(permissions.why_not_evidence(needs))
        if reasons and not self.running:
            self.query_one("#evidence-status", Static).update(Content("; ".join(reasons)))

    def _refused(self, needs: str) -> bool:
        """Say at once when the user may not do what they asked (True: do nothing more)."""
        if self.permissions.may_evidence(needs):
            return False
        self.app.notify(
            self.permissions.why_not_evidence(needs), title="Not allowed", severity="warning"
        )
        return True

    def on_resize(self) -> None:
        self.call_after_refresh(self._plot)

    # --- list and plot -----------------------------------------------------------------

    def reload(self) -> None:
        """Read the evidence again (in a worker)."""
        self._load()

    @work(thread=True, exclusive=True, group="evidence-load")
    def _load(self) -> None:
        try:
            records = self.evidence.list_evidence()
        except RegisterError as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._show, records)

    def _show(self, records: list[Evidence]) -> None:
        table = self.query_one("#evidence-table", DataTable)
        keep = self.selected()
        self.records = records
        table.clear()
        for r in records:
            result = Text(r.result.value, style=RESULT_STYLES.get(r.result.value, ""))
            if r.stale:
                result = Text("stale", style=MUTED)
            table.add_row(r.id, r.kind.value, result, r.title, key=r.id)
        move_cursor_to(table, self.focus_on or (keep.id if keep is not None else None))
        self.focus_on = None
        self._plot()

    def selected(self) -> Evidence | None:
        """The record under the cursor."""
        key = cursor_key(self.query_one("#evidence-table", DataTable))
        return next((r for r in self.records if r.id == key), None)

    @on(DataTable.RowHighlighted, "#evidence-table")
    def _plot(self) -> None:
        record = self.selected()
        plot = self.query_one("#evidence-plot", Static)
        if record is None:
            plot.update(Text("no evidence yet: log a cycle or run a campaign", style=MUTED))
            return
        width = plot.size.width or max(40, self.size.width - 2)
        height = plot.size.height or 10
        width, height = max(30, width), max(6, height)
        plot.update(evidence_plot(record, width, height))

    def _of(self, kind: type) -> list[Evidence]:
        return [r for r in self.records if isinstance(r.details, kind)]

    # --- hand entry --------------------------------------------------------------------

    def action_log_cycle(self) -> None:
        """Log one durability cycle by hand (into a campaign, or a new one)."""
        if self._refused(LOG):
            return
        campaigns = self._of(DurabilityDetails)
        choices = (
            ("new", "a new campaign"),
            *((c.id, f"{c.id} {c.title[:40]}") for c in campaigns),
        )
        current = self.selected()
        default = current.id if current and isinstance(current.details, DurabilityDetails) else ""
        fields = [
            FormField("campaign", "Campaign", default or choices[-1][0], choices),
            FormField("duration", "Duration s", placeholder="e.g. 19.6"),
            FormField("completed", "Completed", "yes", (("yes", "yes"), ("no", "no"))),
            FormField("peak", "Peak load %", placeholder="optional"),
            FormField("temp", "Max temp °C", placeholder="optional"),
            FormField("load", "Load kg", "10", placeholder="for a new campaign"),
            FormField("speed", "Speed 1–10", "5", placeholder="for a new campaign"),
        ]
        self.app.push_screen(FormDialog("Log a durability cycle", fields), self._cycle_entered)

    def _cycle_entered(self, values: dict[str, str] | None) -> None:
        if values is not None:
            self._write_cycle(values)

    @work(thread=True, group="evidence-write")
    def _write_cycle(self, values: dict[str, str]) -> None:
        try:
            duration = _float(values, "duration", "duration")
            if duration is None:
                raise ValueError("duration: enter the cycle's duration in seconds")
            campaign = values["campaign"]
            if campaign == "new":
                load = _float(values, "load", "load") or 0.0
                speed = int(_float(values, "speed", "speed") or 5)
                campaign = self.evidence.start_campaign(
                    f"Durability campaign at {load:g} kg, speed {speed} (logged by hand)",
                    load_kg=load,
                    speed=speed,
                ).id
            record = self.evidence.add_cycle(
                campaign,
                duration,
                completed=values["completed"] == "yes",
                peak_load_pct=_float(values, "peak", "peak load"),
                max_temperature_c=_float(values, "temp", "max temperature"),
            )
        except REFUSALS as exc:
            self.app.call_from_thread(
                self.app.notify, str(exc), title="Not logged", severity="error", timeout=10
            )
            return
        self.app.call_from_thread(self._written, f"{record.id}: {record.summary()}")

    def action_log_reading(self) -> None:
        """Log one temperature reading by hand (into a log, or a new one)."""
        if self._refused(LOG):
            return
        logs = self._of(TemperatureDetails)
        choices = (("new", "a new log"), *((g.id, f"{g.id} {g.title[:40]}") for g in logs))
        current = self.selected()
        default = current.id if current and isinstance(current.details, TemperatureDetails) else ""
        fields = [
            FormField("log", "Log", default or choices[-1][0], choices),
            FormField("unit", "Control unit °C", placeholder="e.g. 31.5"),
            FormField("drivers", "Drivers °C", placeholder="left, right, sub (optional)"),
            FormField("cycle", "After cycle", placeholder="optional"),
        ]
        self.app.push_screen(FormDialog("Log a temperature reading", fields), self._reading_entered)

    def _reading_entered(self, values: dict[str, str] | None) -> None:
        if values is not None:
            self._write_reading(values)

    @work(thread=True, group="evidence-write")
    def _write_reading(self, values: dict[str, str]) -> None:
        try:
            drivers = [
                float(v)
                for v in values.get("drivers", "").replace(";", ",").split(",")
                if v.strip()
            ]
            cycle = _float(values, "cycle", "cycle")
            log = values["log"]
            if log == "new":
                log = self.evidence.start_temperature_log("Temperature log (logged by hand)").id
            record = self.evidence.add_temperature(
                log,
                control_unit_c=_float(values, "unit", "control unit"),
                drivers_c=drivers,
                cycle=None if cycle is None else int(cycle),
            )
        except REFUSALS as exc:
            self.app.call_from_thread(
                self.app.notify, str(exc), title="Not logged", severity="error", timeout=10
            )
            return
        self.app.call_from_thread(self._written, f"{record.id}: {record.summary()}")

    def _written(self, message: str) -> None:
        self.app.notify(message, title="Evidence")
        self.reload()

    def action_link(self) -> None:
        """Say what the record under the cursor supports: hazards, controls, safety functions."""
        if self._refused(RECORD):
            return
        record = self.selected()
        if record is None:
            self.app.notify("No evidence selected", severity="warning")
            return
        fields = [
            FormField("hazards", "Hazards", placeholder="HZ-011, HZ-006"),
            FormField("controls", "Controls", placeholder="HZ-011/C-0001 (the control's id)"),
            FormField("sfs", "Safety functions", placeholder="SF-THERMAL"),
        ]
        supports = [*record.hazards, *record.controls, *record.safety_functions]
        note = f"{record.id} supports {', '.join(supports) or 'nothing yet'}; add to that:"

        def entered(values: dict[str, str] | None) -> None:
            if values is not None:
                self._link(record.id, values)

        self.app.push_screen(FormDialog(f"Link {record.id}", fields, note), entered)

    @work(thread=True, group="evidence-write")
    def _link(self, evidence_id: str, values: dict[str, str]) -> None:
        def items(key: str) -> list[str]:
            return [v.strip() for v in values.get(key, "").split(",") if v.strip()]

        try:
            record = self.evidence.link(
                evidence_id,
                hazards=items("hazards"),
                controls=items("controls"),
                safety_functions=items("sfs"),
            )
        except REFUSALS as exc:
            self.app.call_from_thread(
                self.app.notify, str(exc), title="Not linked", severity="error", timeout=10
            )
            return
        supports = ", ".join([*record.hazards, *record.controls, *record.safety_functions])
        self.app.call_from_thread(self._written, f"{record.id} supports {supports}")

    # --- simulated runs ----------------------------------------------------------------

    def action_run_durability(self) -> None:
        """Run a durability campaign on the simulated robot (asks for cycles, load, speed)."""
        if self._refused(LOG):
            return
        fields = [
            FormField("cycles", "Cycles", "10"),
            FormField("load", "Load kg", "10"),
            FormField("speed", "Speed 1–10", "5"),
        ]
        note = "Runs the supervisor's sequence on the simulated plant, faster than real time."
        self.app.push_screen(
            FormDialog("Durability campaign on the simulated robot", fields, note),
            self._durability_entered,
        )

    def _durability_entered(self, values: dict[str, str] | None) -> None:
        if values is None:
            return
        try:
            cycles = int(values["cycles"])
            load = float(values["load"])
            speed = int(values["speed"])
        except ValueError:
            self.app.notify("cycles, load and speed must be numbers", severity="error")
            return
        if not (1 <= cycles <= 1000 and 1 <= speed <= 10 and load >= 0):
            self.app.notify("cycles 1–1000, speed 1–10 and a load ≥ 0 kg, please", severity="error")
            return
        self.start_durability(cycles, load, speed)

    def start_durability(self, cycles: int, load_kg: float, speed: int) -> None:
        """Run the durability campaign in a worker, with the progress bar."""
        self._start(
            partial(run_durability, self.evidence, cycles=cycles, load_kg=load_kg, speed=speed)
        )

    def action_run_verification(self) -> None:
        """Run the supervisor's verification on the simulated plant (asks for runs per function).

        It ends by importing the records: a user who may not import is told before it starts."""
        if self._refused(IMPORT):
            return
        fields = [FormField("runs", "Runs per function", "3")]
        note = (
            "Fault injection at random times and states for every safety function, against the "
            "simulated plant; the records are imported keyed by safety function and version."
        )
        self.app.push_screen(
            FormDialog("Verification on the simulated robot", fields, note),
            self._verification_entered,
        )

    def _verification_entered(self, values: dict[str, str] | None) -> None:
        if values is None:
            return
        try:
            runs = int(values["runs"])
        except ValueError:
            self.app.notify("runs must be a whole number", severity="error")
            return
        if not 1 <= runs <= 200:
            self.app.notify("runs per function: 1–200, please", severity="error")
            return
        self.start_verification(runs)

    def start_verification(self, runs: int) -> None:
        """Run the verification campaign in a worker, with the progress bar."""
        self._start(partial(run_verification_by_function, self.evidence, runs=runs))

    def _start(self, campaign: Campaign) -> None:
        """Run one campaign at a time: a second one is refused while the first runs."""
        if self.running:
            self.app.notify("A campaign is already running", severity="warning")
            return
        self.running = True
        self._run(campaign)

    @work(thread=True, exclusive=True, group="evidence-run")
    def _run(self, campaign: Campaign) -> None:
        worker = get_current_worker()
        try:
            outcome = campaign(
                progress=self._progress_from_thread, cancelled=lambda: worker.is_cancelled
            )
        except REFUSALS as exc:
            self.app.call_from_thread(self._finished, None, str(exc))
            return
        self.app.call_from_thread(self._finished, outcome, "")

    def _progress_from_thread(self, done: int, total: int, what: str) -> None:
        self.app.call_from_thread(self._progress, done, total, what)

    def _progress(self, done: int, total: int, what: str) -> None:
        self.query_one("#evidence-progress", ProgressBar).update(total=total, progress=done)
        self.query_one("#evidence-status", Static).update(what)
        if done and done % 5 == 0:
            self.reload()

    def _finished(self, outcome: CampaignOutcome | None, error: str) -> None:
        self.running = False
        if outcome is None:
            self.query_one("#evidence-status", Static).update(f"refused: {error}")
            self.app.notify(error, title="Refused", severity="error", timeout=10)
        else:
            self.query_one("#evidence-status", Static).update(outcome.message)
            self.app.notify(outcome.message, title="Campaign", timeout=10)
        self.reload()

    @on(Button.Pressed)
    def _button(self, event: Button.Pressed) -> None:
        actions = {
            "ev-cycle": self.action_log_cycle,
            "ev-reading": self.action_log_reading,
            "ev-durability": self.action_run_durability,
            "ev-verify": self.action_run_verification,
        }
        action = actions.get(event.button.id or "")
        if action is not None:
            action()

    def action_reload(self) -> None:
        """Read the evidence again."""
        self.reload()
