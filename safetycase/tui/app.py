"""`RiseguardApp`: the tabs of the terminal UI around one register service and one robot link.

The app holds the headless services (the register, the supervisor connection) and hands them to
the panes; every call that touches a database or a socket runs in a worker thread.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from textual import on, work
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.widgets import Header, TabbedContent, TabPane, Tabs

from hazards.errors import RegisterError
from hazards.hazard import Hazard
from hazards.roles import Action
from hazards.service import RegisterService
from safetycase.evidence_service import EvidenceService
from safetycase.tui.analyses.pane import AnalysesPane
from safetycase.tui.case.pane import CasePane
from safetycase.tui.commands import RiseguardCommands
from safetycase.tui.device.link import DeviceLink
from safetycase.tui.device.pane import DevicePane
from safetycase.tui.evidence.pane import EvidencePane
from safetycase.tui.export.pane import ExportPane
from safetycase.tui.footer import KeyFooter
from safetycase.tui.form import FormDialog
from safetycase.tui.functions.pane import SafetyFunctionsPane
from safetycase.tui.help import HelpScreen, bindings_of
from safetycase.tui.keymap import LoadedKeymap, keymap_path, load_keymap
from safetycase.tui.register.editor import HazardEditor
from safetycase.tui.register.table import RegisterPane
from safetycase.tui.review.event import EventDetail
from safetycase.tui.review.pane import ReviewPane
from safetycase.tui.review.sign import SignDialog
from safetycase.tui.roles import EVERYTHING, Permissions
from safetycase.tui.theme import RISEGUARD_THEME


def open_evidence_of(service: RegisterService) -> EvidenceService:
    """The evidence next to an open register (its tables created or migrated first)."""
    from safetycase.persistence import migrate

    migrate(service.engine)
    return EvidenceService(service)


class RiseguardApp(App[None]):
    """The operators' and safety reviewers' terminal UI."""

    TITLE = "riseguard"
    CSS_PATH = "riseguard.tcss"
    COMMANDS = App.COMMANDS | {RiseguardCommands}
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (110, "-wide")]  # noqa: RUF012 (App declares it)
    """Screens narrower than 110 columns lay some rows out on two (the editor's scales)."""
    TABS: ClassVar[list[tuple[str, str]]] = [
        ("register", "Register"),
        ("review", "Review"),
        ("device", "Device"),
        ("evidence", "Evidence"),
        ("case", "Safety case"),
        ("export", "Export"),
        ("analyses", "Analyses"),
    ]
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("ctrl+e", "emergency_stop", "E-STOP", priority=True, id="emergency_stop"),
        Binding("f1,question_mark", "help", "Help", id="help"),
        Binding("1", "show_tab('register')", "Register", show=False, id="screen.register"),
        Binding("2", "show_tab('review')", "Review", show=False, id="screen.review"),
        Binding("3", "show_tab('device')", "Device", show=False, id="screen.device"),
        Binding("4", "show_tab('evidence')", "Evidence", show=False, id="screen.evidence"),
        Binding("5", "show_tab('case')", "Safety case", show=False, id="screen.case"),
        Binding("6", "show_tab('export')", "Export", show=False, id="screen.export"),
        Binding("7", "show_tab('analyses')", "Analyses", show=False, id="screen.analyses"),
        Binding(
            "8", "show_tab('functions')", "Safety functions", show=False, id="screen.functions"
        ),
        Binding("ctrl+q", "quit", "Quit", show=False, id="quit"),
    ]

    def __init__(
        self,
        service: RegisterService,
        *,
        evidence: EvidenceService | None = None,
        socket: str | None = None,
        device_autostart: bool = False,
        keymap_file: Path | None = None,
    ) -> None:
        super().__init__()
        self.register_theme(RISEGUARD_THEME)
        self.theme = RISEGUARD_THEME.name
        self.service = service
        self.evidence = evidence or open_evidence_of(service)
        self.device = DeviceLink(socket)
        self.device_autostart = device_autostart
        self.keymap = load_keymap(keymap_file or keymap_path(), self.binding_ids())
        self.permissions = EVERYTHING
        self.sub_title = f"{service.user} · {service.url}"

    @classmethod
    def binding_classes(cls) -> list[tuple[str, type]]:
        """Every class whose key bindings the help screen lists and the keymap may change."""
        return [
            ("Everywhere", cls),
            ("Register", RegisterPane),
            ("Hazard editor", HazardEditor),
            ("Review", ReviewPane),
            ("Sign-off", SignDialog),
            ("Audit record", EventDetail),
            ("Device", DevicePane),
            ("Evidence", EvidencePane),
            ("Safety case", CasePane),
            ("Export", ExportPane),
            ("Analyses", AnalysesPane),
            ("Safety functions", SafetyFunctionsPane),
            ("Forms", FormDialog),
            ("Help", HelpScreen),
        ]

    @classmethod
    def binding_ids(cls) -> list[str]:
        """Every remappable binding id."""
        return [b.id for _, b in bindings_of(cls.binding_classes()) if b.id]

    def compose(self) -> ComposeResult:
        yield Header()
        with TabbedContent(id="tabs"):
            with TabPane("Register", id="register"):
                yield RegisterPane(self.service, id="register-pane")
            with TabPane("Review", id="review"):
                yield ReviewPane(self.service, id="review-pane")
            with TabPane("Device", id="device"):
                yield DevicePane(self.device, id="device-pane")
            with TabPane("Evidence", id="evidence"):
                yield EvidencePane(self.evidence, id="evidence-pane")
            with TabPane("Safety case", id="case"):
                yield CasePane(self.evidence, id="case-pane")
            with TabPane("Export", id="export"):
                yield ExportPane(self.evidence, Path.cwd() / "audit-pack", id="export-pane")
            with TabPane("Analyses", id="analyses"):
                yield AnalysesPane(self.evidence, id="analyses-pane")
            with TabPane("Functions", id="functions"):
                yield SafetyFunctionsPane(self.evidence, id="functions-pane")
        yield KeyFooter(compact=True)

    def on_mount(self) -> None:
        self._toasts_shown = 0
        self._read_role()
        self.set_interval(0.5, self._repaint_when_a_toast_goes)
        self.apply_keymap(self.keymap)
        # The tabs are switched by 1–8 (or a click), never focused: Tab then cycles inside the
        # screen shown, whose keys stay in the footer (the Evidence footer lost them on Tab).
        self.query_one("#tabs", TabbedContent).query_one(Tabs).can_focus = False
        if getattr(self.service, "created", False):  # the only way but `init` to make one
            self.notify(
                f"No register at {self.service.url}: created one seeded with the EXAMPLE "
                "register (to be reviewed, not an assessment)",
                title="New register",
                severity="warning",
                timeout=30,
                markup=False,
            )
        self.query_one("#register-table").focus()
        if self.device_autostart:
            self.query_one(DevicePane).start()

    def _repaint_when_a_toast_goes(self) -> None:
        """Redraw the whole screen when a notification has timed out.

        Textual removes an expired toast but redraws only what changed under it, and on a
        screen where nothing else changes the toast stayed drawn for minutes (issue 19)."""
        shown = len(self._notifications)
        if shown < self._toasts_shown and self.screen_stack:  # none while the app shuts down
            self.screen.refresh(repaint=True, layout=True)
            self.refresh(repaint=True)
        self._toasts_shown = shown

    @work(thread=True, exclusive=True, group="whoami")
    def _read_role(self) -> None:
        """Read the user's role once, so that what they may not do is greyed from the start."""
        try:
            role = self.service.whoami().role
        except RegisterError:
            role = None
        self.call_from_thread(self.apply_permissions, Permissions(self.service.user, role))

    def apply_permissions(self, permissions: Permissions) -> None:
        """Tell the panes what the user may do (their actions greyed, with the reason)."""
        self.permissions = permissions
        self.query_one(EvidencePane).apply_permissions(permissions)
        self.query_one(ReviewPane).permissions = permissions

    def on_unmount(self) -> None:
        self.device.close()

    def apply_keymap(self, loaded: LoadedKeymap) -> None:
        """Use the keys of a keymap file, and say what was wrong with it."""
        self.keymap = loaded
        self.set_keymap(loaded.keys)
        for problem in loaded.problems:
            self.notify(problem, title="Keymap", severity="warning", timeout=10)

    # --- navigation --------------------------------------------------------------------

    def action_show_tab(self, tab: str) -> None:
        """Show one of the screens (tabs)."""
        tabs = self.query_one("#tabs", TabbedContent)
        if tabs.query(f"TabPane#{tab}"):
            tabs.active = tab
            self.call_after_refresh(self._focus_tab, tab)
        else:
            self.notify(f"The {tab} screen is not available in this build", severity="warning")

    def _focus_tab(self, tab: str, tries: int = 10) -> None:
        """Focus the first table (or tree, button, field) of the screen shown, so that its keys
        answer at once. Its widgets may not be laid out yet right after the switch (then
        nothing could take the focus, and the screen's keys did nothing): try again shortly."""
        pane = self.query_one(f"TabPane#{tab}", TabPane)
        if self.query_one("#tabs", TabbedContent).active != tab:
            return  # another screen was chosen meanwhile
        focused = pane.screen.focused  # the main screen's, even under a dialog just opened
        if focused is not None and pane in focused.ancestors:
            return  # the focus is already there
        for selector in ("DataTable", "Tree", "Button", "Input"):
            for widget in pane.query(selector):
                if widget.focusable:
                    widget.focus()
                    return
        if tries > 0:
            self.set_timer(0.05, lambda: self._focus_tab(tab, tries - 1))

    @on(TabbedContent.TabActivated, "#tabs")
    def _tab_activated(self, event: TabbedContent.TabActivated) -> None:
        """Read a screen's data when it is shown (the register's too, as the first tab)."""
        # The device screen has a key for every command: its footer takes two rows.
        footer = self.query_one(KeyFooter)
        footer.set_class(event.pane.id == "device", "-two-rows")
        footer.show_command_palette = event.pane.id != "device"
        if event.pane.id == "review":
            self.query_one(ReviewPane).reload()
        elif event.pane.id == "register":
            self.query_one(RegisterPane).reload()
        elif event.pane.id == "device":
            self.query_one(DevicePane).start()
        elif event.pane.id == "evidence":
            self.query_one(EvidencePane).reload()
        elif event.pane.id == "case":
            self.query_one(CasePane).reload()
        elif event.pane.id == "analyses" and self.query_one(AnalysesPane).analyses is None:
            self.query_one(AnalysesPane).reload()
        elif event.pane.id == "functions":
            self.query_one(SafetyFunctionsPane).reload()

    def run_pane_action(self, tab: str, action: str) -> None:
        """Show a screen and run one of its actions (from the command palette)."""
        self.action_show_tab(tab)
        pane = self.query_one(f"#{tab}-pane")
        getattr(pane, f"action_{action}")()

    def action_help(self) -> None:
        """Show every key and how to remap it."""
        self.push_screen(HelpScreen(self.binding_classes(), self._keymap, str(self.keymap.path)))

    # --- register ----------------------------------------------------------------------

    @on(RegisterPane.OpenHazard)
    def _open_hazard(self, message: RegisterPane.OpenHazard) -> None:
        self.open_editor(message.hazard)

    def open_editor(self, hazard: Hazard | None) -> None:
        """Open the hazard editor; the register list reloads after a save (review when shown).

        A new hazard needs the right to add one (else the reason, and no editor); a user who may
        not edit sees the hazard read-only, with the reason, before typing anything."""
        if hazard is None and not self.permissions.may(Action.ADD):
            self.notify(
                self.permissions.why_not(Action.ADD), title="Not allowed", severity="warning"
            )
            return

        def done(saved: Hazard | None) -> None:
            if saved is not None:
                self.query_one(RegisterPane).reload()

        self.push_screen(HazardEditor(self.service, hazard, self.permissions), done)

    def action_new_hazard(self) -> None:
        """Write a new hazard."""
        self.action_show_tab("register")
        self.open_editor(None)

    def open_hazard(self, hazard_id: str) -> None:
        """Show a hazard in the register screen and open its editor (e.g. from a gap)."""
        self.action_show_tab("register")
        self.query_one(RegisterPane).edit(hazard_id)

    @on(CasePane.Jump)
    def _jump(self, message: CasePane.Jump) -> None:
        if message.kind == "hazard":
            self.open_hazard(message.item)
        else:
            self.show_evidence(message.item)

    def show_evidence(self, evidence_id: str) -> None:
        """Show the evidence screen with one record under the cursor."""
        self.action_show_tab("evidence")
        pane = self.query_one(EvidencePane)
        pane.focus_on = evidence_id
        pane.reload()

    @work(thread=True, exclusive=True, group="audit-verify")
    def action_verify_audit(self) -> None:
        """Recompute the audit trail's hash chain and say what it found."""
        try:
            report = self.service.verify_audit()
        except RegisterError as exc:
            self.call_from_thread(self.notify, str(exc), severity="error")
            return
        severity = "information" if report.intact else "error"
        self.call_from_thread(self.notify, report.message, title="Audit trail", severity=severity)

    # --- device ------------------------------------------------------------------------

    def action_emergency_stop(self) -> None:
        """Send the emergency stop to the robot (works on every screen)."""
        self.query_one(DevicePane).emergency_stop()
