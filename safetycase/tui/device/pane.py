"""The device pane: live state from the supervisor, its allowed commands, fault injection (sim).

Commands the current state does not allow are disabled (their buttons greyed); their keys still
answer, with the reason they are refused. Sending runs in a worker. `Recover` is hold-to-run:
each press (a held key repeats) keeps the recovery motion going for 200 ms, so it stops
when the key is let go.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Button, Checkbox, Select, Static

from safetycase.tui.device.link import DeviceLink, DeviceLinkError
from safetycase.tui.device.readout import (
    DescentWatch,
    axes_table,
    blackbox_text,
    conditions_text,
    faults_text,
    link_text,
    state_text,
)
from safetycase.tui.theme import BAD

COMMANDS: tuple[tuple[str, str], ...] = (
    ("configure", "Configure (c)"),
    ("energise", "Energise (g)"),
    ("stand", "Stand (s)"),
    ("return", "Return (b)"),
    ("stop", "Stop (x)"),
    ("recover", "Recover (hold v)"),
    ("reset", "Reset (r)"),
    ("acknowledge", "Acknowledge (k)"),
    ("de_energise", "De-energise (d)"),
)
FOCUSABLE_COMMANDS = frozenset({"stop"})
"""Command buttons Tab and Enter may reach: only those that stop (E-STOP is always reachable)."""
STALE_AFTER_S = 1.5
"""A snapshot older than this is flagged: the supervisor has stopped publishing."""
INJECTIONS: tuple[str, ...] = (
    "sync_loss",
    "overload",
    "power_loss",
    "power_return",
    "estop",
    "comm_loss",
    "comm_return",
    "overtemp",
    "seat_overload",
    "following_error",
)


class DevicePane(Horizontal):
    """State, axes, conditions, faults and black box on the left; commands on the right."""

    BINDINGS: ClassVar[list[BindingType]] = [
        # Every key in the footer (configure first: the first thing an operator needs); the
        # short words keep all of them on one line at 80 columns.
        Binding("c", "command('configure')", "Config", id="device.configure"),
        Binding("g", "command('energise')", "Energise", id="device.energise"),
        Binding("s", "command('stand')", "Stand", id="device.stand"),
        Binding("b", "command('return')", "Return", id="device.return"),
        Binding("x", "command('stop')", "Stop", id="device.stop"),
        Binding("v", "command('recover')", "Recover", id="device.recover"),
        Binding("r", "command('reset')", "Reset", id="device.reset"),
        Binding("k", "command('acknowledge')", "Ack", id="device.acknowledge"),
        Binding("d", "command('de_energise')", "De-energ", id="device.de_energise"),
        Binding("i", "inject", "Inject", id="device.inject"),
        Binding("l", "release_estop", "Release", id="device.release_estop"),
    ]

    def __init__(self, link: DeviceLink, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.link = link
        self.allowed: list[str] = []
        self.shown_seq: int | None = None
        self.shown_at = 0.0
        self.starting = False
        self.descent = DescentWatch()

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="device-readout"):
            yield Static("not connected", id="device-link", classes="dim")
            yield Static("", id="device-state")
            yield Static("", id="device-warning")
            yield Static("", id="device-allowed", classes="dim")
            yield Static("", id="device-axes")
            yield Static("", id="device-conditions")
            yield Static("Active faults", classes="section")
            yield Static("", id="device-faults")
            yield Static("Black box of the last fault", classes="section")
            yield Static("", id="device-blackbox")
        with Vertical(id="device-commands"):
            yield Button("E-STOP (ctrl+e)", variant="error", id="cmd-estop", compact=True)
            for name, label in COMMANDS:
                button = Button(label, id=f"cmd-{name}", disabled=True, compact=True)
                # Outside the focus chain (but Stop): a motion starts only by its named key or a
                # deliberate click, never by an Enter meant for whatever had the focus.
                button.can_focus = name in FOCUSABLE_COMMANDS
                yield button
            yield Checkbox("cause inspected", id="device-inspected", compact=True)
            yield Static("Simulated plant", classes="section", id="sim-heading")
            yield Select(
                [(k, k) for k in INJECTIONS],
                value=INJECTIONS[0],
                allow_blank=False,
                id="device-inject-kind",
                compact=True,
            )
            yield Button("Inject fault (i)", id="device-inject", compact=True)
            yield Button("Release e-stop (l)", id="device-release", compact=True)

    def on_mount(self) -> None:
        # Scrolled by the mouse, never focused: the focus stays on what shows it.
        self.query_one("#device-readout", VerticalScroll).can_focus = False
        self.set_interval(0.1, self.refresh_snapshot)

    # --- connection --------------------------------------------------------------------

    def start(self) -> None:
        """Connect (starting the simulated supervisor when no socket was given), in a worker."""
        if self.link.connected or self.starting:
            return
        self.starting = True
        what = "starting a simulated supervisor…" if self.link.simulated else "connecting…"
        self.query_one("#device-link", Static).update(what)
        self._open()

    @work(thread=True, exclusive=True, group="device-open")
    def _open(self) -> None:
        try:
            self.link.open()
        except DeviceLinkError as exc:
            self.app.call_from_thread(self._open_failed, str(exc))
            return
        self.app.call_from_thread(self._opened)

    def _open_failed(self, message: str) -> None:
        self.starting = False
        self.query_one("#device-link", Static).update(f"not connected: {message}")
        self.app.notify(message, title="Supervisor", severity="error", timeout=10)

    def _opened(self) -> None:
        self.starting = False
        self.app.notify(f"Connected to the {self.link.describe()}")
        self.refresh_snapshot()

    # --- the readout -------------------------------------------------------------------

    def refresh_snapshot(self) -> None:
        """Show the newest snapshot if it is new (called ten times a second)."""
        snap = self.link.latest
        if not self.link.connected:
            if snap is not None and self.shown_seq is not None:
                self.query_one("#device-link", Static).update("connection lost")
                self.shown_seq = None
                self._set_allowed([])
            return
        now = time.monotonic()
        if snap is None:
            return
        if snap.seq == self.shown_seq:
            if now - self.shown_at > STALE_AFTER_S:
                self.query_one("#device-link", Static).update(
                    Text(
                        f"{self.link.describe()} · no new snapshot for {now - self.shown_at:.0f} s "
                        f"(snapshot {self.shown_seq}): the state shown may be out of date",
                        style=f"bold {BAD}",
                    )
                )
            return
        self.shown_seq = snap.seq
        self.shown_at = now
        hello = None if self.link.client is None else self.link.client.hello
        watch = "" if hello is None or hello.may_command else " · watch only (stop, estop)"
        journal = f" · {snap.journal_warning}" if snap.journal_warning else ""
        self.query_one("#device-link", Static).update(
            f"{link_text(self.link.describe(), snap)}{watch}{journal}"
        )
        self.query_one("#device-state", Static).update(state_text(snap))
        self.query_one("#device-warning", Static).update(self.descent.update(snap))
        allowed: list[str] = list(snap.allowed)
        self._set_allowed(allowed)
        self.query_one("#device-axes", Static).update(axes_table(snap))
        self.query_one("#device-conditions", Static).update(conditions_text(snap))
        self.query_one("#device-faults", Static).update(faults_text(snap))
        self.query_one("#device-blackbox", Static).update(blackbox_text(snap))

    def _set_allowed(self, allowed: list[str]) -> None:
        if allowed == self.allowed:
            return
        self.allowed = allowed
        self.query_one("#device-allowed", Static).update(
            "allowed: " + (", ".join(allowed) if allowed else "none")
        )
        for name, _ in COMMANDS:
            self.query_one(f"#cmd-{name}", Button).disabled = name not in allowed
        for widget_id in ("#device-inject", "#device-release", "#device-inject-kind"):
            self.query_one(widget_id).disabled = not self.link.connected

    # --- commands ----------------------------------------------------------------------

    def action_command(self, command: str) -> None:
        """Send an operator command (refusals come back with the supervisor's reason)."""
        if not self.link.connected:
            self.app.notify("Not connected to a supervisor", severity="error")
            return
        snap = self.link.latest
        allowed: list[str] = [] if snap is None else list(snap.allowed)
        if command not in allowed:
            state = "?" if snap is None else snap.state
            self.app.notify(
                f"'{command}' is not allowed in state {state} "
                f"(allowed: {', '.join(allowed) or 'none'})",
                severity="warning",
            )
            return
        args: dict[str, Any] = {}
        if command in ("reset", "acknowledge", "recover"):
            args["inspected"] = self.query_one("#device-inspected", Checkbox).value
        self.send(command, **args)

    @work(thread=True, group="device-send")
    def send(self, command: str, **args: Any) -> None:
        """Send a command in a worker and report the supervisor's answer."""
        try:
            answer = self.link.send(command, **args)
        except DeviceLinkError as exc:
            self.app.call_from_thread(
                self.app.notify, f"{command}: {exc}", title="Supervisor", severity="error"
            )
            return
        if answer["ok"]:
            if command != "recover":  # hold-to-run repeats: the state line shows it moving
                self.app.call_from_thread(self.app.notify, f"{command}: done", timeout=3)
        else:
            self.app.call_from_thread(
                self.app.notify,
                f"{command} refused: {answer['reason']}",
                title="Supervisor",
                severity="error",
                timeout=10,
            )

    @on(Button.Pressed)
    def _button(self, event: Button.Pressed) -> None:
        button_id = event.button.id or ""
        if button_id == "cmd-estop":
            self.emergency_stop()
        elif button_id == "device-inject":
            self.action_inject()
        elif button_id == "device-release":
            self.action_release_estop()
        elif button_id.startswith("cmd-"):
            self.action_command(button_id.removeprefix("cmd-"))

    def action_inject(self) -> None:
        """Inject the chosen fault into the simulated plant, now (a real drive refuses it)."""
        if not self.link.connected:
            self.app.notify("Not connected to a supervisor", severity="error")
            return
        kind = str(self.query_one("#device-inject-kind", Select).value)
        self.send("inject", kind=kind)

    def action_release_estop(self) -> None:
        """Release the simulated plant's e-stop button (a real button is released by hand)."""
        if not self.link.connected:
            self.app.notify("Not connected to a supervisor", severity="error")
            return
        self.send("release_estop")

    def emergency_stop(self) -> None:
        """Send the emergency stop (whatever the state: it is always allowed)."""
        if not self.link.connected:
            self.app.notify("E-STOP not sent: no supervisor connected", severity="error")
            return
        self.send("estop")
