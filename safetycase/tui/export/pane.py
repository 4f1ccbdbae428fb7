"""The export pane: choose a format and a folder, write the audit pack in a worker, list files."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar, cast

from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.widgets import Button, Input, Label, Select, Static

from hazards.errors import RegisterError
from safetycase.audit_pack import AuditFormat, export_audit
from safetycase.errors import SafetyCaseError
from safetycase.evidence_service import EvidenceService

FORMATS: tuple[tuple[str, str], ...] = (
    ("xlsx", "XLSX workbook (risk sheets, trace, signatures)"),
    ("html", "HTML page with the safety-case diagram"),
    ("pdf", "PDF (where a renderer is installed)"),
    ("all", "all three"),
)


class ExportPane(Vertical):
    """The audit-pack export form and what the last export wrote."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("ctrl+s", "export", "Export", priority=True, id="export.run"),
    ]

    def __init__(self, evidence: EvidenceService, default_dir: Path, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evidence = evidence
        self.default_dir = default_dir
        self.running = False

    def compose(self) -> ComposeResult:
        yield Static("Audit pack", classes="title")
        yield Static(
            "The risk sheets (initial analysis and re-analysis after measures), the control and "
            "verification trace, signatures with meaning and revision, the evidence list, the "
            "safety-case diagram, and the software version and audit-chain check on the cover.",
            classes="dim",
        )
        with Horizontal(classes="field"):
            yield Label("Format", classes="form-label")
            yield Select(
                [(label, key) for key, label in FORMATS],
                value="xlsx",
                allow_blank=False,
                id="export-format",
                compact=True,
            )
        with Horizontal(classes="field"):
            yield Label("Folder", classes="form-label")
            yield Input(str(self.default_dir), id="export-dir", compact=True)
        with Horizontal(classes="buttons"):
            yield Button("Export (ctrl+s)", variant="primary", id="export-run", compact=True)
        yield Static("", id="export-result")

    def formats(self) -> list[AuditFormat]:
        """The formats chosen."""
        chosen = str(self.query_one("#export-format", Select).value)
        if chosen == "all":
            return ["xlsx", "html", "pdf"]
        return [cast(AuditFormat, chosen)]

    @on(Button.Pressed, "#export-run")
    @on(Input.Submitted, "#export-dir")
    def action_export(self) -> None:
        """Write the audit pack (in a worker)."""
        if self.running:
            self.app.notify("An export is already running", severity="warning")
            return
        folder = self.query_one("#export-dir", Input).value.strip()
        if not folder:
            self.app.notify("Choose a folder to write the audit pack into", severity="error")
            return
        self.running = True
        self.query_one("#export-result", Static).update("exporting…")
        self._export(Path(folder).expanduser(), self.formats())

    @work(thread=True, exclusive=True, group="export")
    def _export(self, folder: Path, formats: list[AuditFormat]) -> None:
        from safetycase.figures.gsn_tree import draw_tree  # matplotlib: only without Graphviz

        try:
            written = export_audit(self.evidence, folder, formats, diagram=draw_tree)
        except (RegisterError, SafetyCaseError, OSError, ValueError, RuntimeError) as exc:
            self.app.call_from_thread(self._done, [], str(exc))
            return
        self.app.call_from_thread(self._done, written, "")

    def _done(self, written: list[Path], error: str) -> None:
        self.running = False
        result = self.query_one("#export-result", Static)
        if error:
            result.update(f"not exported: {error}")
            self.app.notify(error, title="Export refused", severity="error", timeout=10)
            return
        result.update("written:\n" + "\n".join(f"  {p}" for p in written))
        self.app.notify(f"Audit pack written to {written[-1].parent}", title="Export")
