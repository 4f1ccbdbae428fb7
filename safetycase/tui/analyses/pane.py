"""The analyses pane: the FMEA worksheet by priority and the fault trees with their results.

Shows the register's analyses (its FMEA and fault trees, under the audit chain; the example
register's are EXAMPLE data), or those of the manifest `RISEGUARD_ANALYSES` names. `e` (or
Enter) on an FMEA row edits its S, O, D; on a basic event, its probability; either re-rates
or re-analyses at once. The edits stay on screen until `w` writes them: to the register as a
new FMEA revision and new tree revisions (audited events, refused if someone changed them
meanwhile), or back to the manifest's files.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar

from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.widgets import DataTable, Static

from hazards.errors import RegisterError
from safetycase.analyses import ENV_ANALYSES, LinkedTree, SafetyAnalyses, SinglePoint
from safetycase.errors import SafetyCaseError
from safetycase.evidence_service import EvidenceService
from safetycase.fmea.worksheet import FailureMode, Worksheet
from safetycase.fta.analysis import analyse
from safetycase.fta.model import BasicEvent
from safetycase.tui.form import FormDialog, FormField
from safetycase.tui.tables import cursor_key, move_cursor_to

__all__ = ["ENV_ANALYSES", "AnalysesPane", "with_probability", "with_ratings"]


def with_ratings(sheet: Worksheet, mode_id: str, s: int, o: int, d: int) -> Worksheet:
    """The worksheet with one row's S, O, D changed (validated as on reading)."""
    modes = tuple(
        FailureMode.model_validate(
            {**m.model_dump(), "severity": s, "occurrence": o, "detection": d}
        )
        if m.id == mode_id
        else m
        for m in sheet.modes
    )
    return Worksheet(modes, sheet.method)


def with_probability(linked: LinkedTree, event: str, p: float) -> LinkedTree:
    """The tree with one basic event's probability set (a rate becomes a probability), re-analysed
    for the same top event."""
    events = tuple(
        BasicEvent(e.name, probability=p, label=e.label, fmea_ref=e.fmea_ref)
        if e.name == event
        else e
        for e in linked.tree.basic_events
    )
    tree = dataclasses.replace(linked.tree, basic_events=events)
    return LinkedTree(linked.source, tree, analyse(tree, linked.analysis.top_event), linked.hazards)


def _parse_rating(text: str, what: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 10:
        raise ValueError(f"{what}: expected a whole number 1-10, got {text!r}")
    return int(text)


class AnalysesPane(Vertical):
    """FMEA rows above, trees and the basic events of the chosen tree below."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("e", "edit", "Edit", id="analyses.edit"),
        Binding("r", "reload", "Re-read", id="analyses.reload"),
        Binding("w", "write", "Write", id="analyses.write"),
    ]

    def __init__(self, evidence: EvidenceService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evidence = evidence
        self.analyses: SafetyAnalyses | None = None
        self.path: Path | None = None
        self.edited = False
        self.fmea_edited = False
        self.trees_edited: set[str] = set()  # names of the trees edited on screen
        self.tree_index = 0

    def compose(self) -> ComposeResult:
        yield Static("reading the analyses…", id="analyses-summary", classes="summary")
        fmea: DataTable[str] = DataTable(id="fmea-table", cursor_type="row")
        for label, key in (("AP", "ap"), ("ID", "id"), ("S", "s"), ("O", "o"), ("D", "d")):
            fmea.add_column(label, key=key)
        fmea.add_column("RPN", key="rpn")
        fmea.add_column("Detected by", key="sf")
        fmea.add_column("Item: failure mode", key="what")
        yield fmea
        yield Static("Fault trees", classes="section")
        trees: DataTable[str] = DataTable(id="trees-table", cursor_type="row")
        for label in ("Tree", "Hazards", "P(top) exact", "Cut sets", "Single points"):
            trees.add_column(label, key=label.lower())
        yield trees
        yield Static("Basic events of the tree", classes="section", id="events-heading")
        events: DataTable[str] = DataTable(id="events-table", cursor_type="row")
        for label in ("Event", "p", "FMEA", "Birnbaum", "What"):
            events.add_column(label, key=label.lower())
        yield events

    def reload(self) -> None:
        """Read the analyses again (edits on screen are dropped)."""
        self._load()

    @work(thread=True, exclusive=True, group="analyses-load")
    def _load(self) -> None:
        from safetycase.analyses import configured_analyses

        try:
            analyses, path = configured_analyses(self.evidence)
        except (SafetyCaseError, RegisterError) as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._loaded, analyses, path)

    def _loaded(self, analyses: SafetyAnalyses, path: Path | None) -> None:
        self.path, self.edited = path, False
        self.fmea_edited, self.trees_edited = False, set()
        self.show(analyses)

    def _source(self, analyses: SafetyAnalyses) -> str:
        if self.path is not None:
            return str(self.path)
        example = analyses.fmea is not None and any(m.example for m in analyses.fmea.modes)
        revision = analyses.fmea_revision
        fmea = f"FMEA revision {revision}" if revision else "no FMEA yet"
        return f"the register ({fmea}{', EXAMPLE data' if example else ''})"

    def show(self, analyses: SafetyAnalyses) -> None:
        """Put the analyses on screen (the cursors stay on their rows)."""
        self.analyses = analyses
        points = analyses.single_points()
        uncovered = [p for p in points if not p.covered]
        source = self._source(analyses)
        rows = len(analyses.fmea.modes) if analyses.fmea else 0
        self.query_one("#analyses-summary", Static).update(
            f"{source}{' · edited, not written' if self.edited else ''} · {rows} failure modes"
            f" · {len(analyses.trees)} trees · {len(uncovered)} uncovered single points"
        )
        self._fill_fmea(analyses.fmea)
        self._fill_trees(analyses.trees, points)
        self._fill_events()

    def _fill_fmea(self, sheet: Worksheet | None) -> None:
        table = self.query_one("#fmea-table", DataTable)
        keep = cursor_key(table)
        table.clear()
        for r in sheet.rated() if sheet else []:
            m = r.mode
            sf = m.safety_function.value if m.safety_function else "-"
            table.add_row(
                r.priority.value,
                m.id,
                str(m.severity),
                str(m.occurrence),
                str(m.detection),
                str(r.rpn),
                sf,
                f"{m.item}: {m.failure_mode}",
                key=m.id,
            )
        move_cursor_to(table, keep)

    def _fill_trees(self, trees: tuple[LinkedTree, ...], points: list[SinglePoint]) -> None:
        table = self.query_one("#trees-table", DataTable)
        table.clear()
        for i, linked in enumerate(trees):
            mine = [p for p in points if p.tree is linked]
            spofs = (
                ", ".join(p.event.name + ("" if p.covered else " (uncovered)") for p in mine)
                or "none"
            )
            a = linked.analysis
            table.add_row(
                linked.tree.name,
                " ".join(linked.hazards),
                f"{a.probability_exact:.3e}",
                str(len(a.minimal_cut_sets)),
                spofs,
                key=str(i),
            )
        if trees:
            self.tree_index = min(self.tree_index, len(trees) - 1)
            table.move_cursor(row=self.tree_index)

    def _fill_events(self) -> None:
        table = self.query_one("#events-table", DataTable)
        keep = cursor_key(table)
        table.clear()
        if self.analyses is None or not self.analyses.trees:
            return
        linked = self.analyses.trees[self.tree_index]
        self.query_one("#events-heading", Static).update(
            f"Basic events of {linked.tree.name} (top event {linked.analysis.top_event})"
        )
        for e in linked.tree.basic_events:
            imp = linked.analysis.importance.get(e.name)
            table.add_row(
                e.name,
                f"{e.p:.3g}",
                e.fmea_ref or "-",
                f"{imp.birnbaum:.3e}" if imp else "-",
                e.label,
                key=e.name,
            )
        move_cursor_to(table, keep)

    @on(DataTable.RowHighlighted, "#trees-table")
    def _tree_chosen(self, event: DataTable.RowHighlighted) -> None:
        index = int(str(event.row_key.value))
        if index != self.tree_index:
            self.tree_index = index
            self._fill_events()

    @on(DataTable.RowSelected, "#fmea-table")
    @on(DataTable.RowSelected, "#events-table")
    def _row_selected(self, event: DataTable.RowSelected) -> None:
        self.action_edit()

    def action_edit(self) -> None:
        """Edit the S, O, D of the FMEA row, or the probability of the basic event, in focus."""
        focused = self.app.focused
        if self.analyses is None:
            return
        if focused is self.query_one("#events-table"):
            self._edit_event()
        else:
            self._edit_mode()

    def _edit_mode(self) -> None:
        sheet = self.analyses.fmea if self.analyses else None
        mode_id = cursor_key(self.query_one("#fmea-table", DataTable))
        if sheet is None or mode_id is None:
            return
        mode = next(m for m in sheet.modes if m.id == mode_id)
        fields = [
            FormField("s", "Severity S", str(mode.severity)),
            FormField("o", "Occurrence O", str(mode.occurrence)),
            FormField("d", "Detection D", str(mode.detection)),
        ]

        def entered(values: dict[str, str] | None) -> None:
            if values is None or self.analyses is None or sheet is None:
                return
            try:
                s, o, d = (_parse_rating(values[k], k.upper()) for k in ("s", "o", "d"))
            except ValueError as exc:
                self.app.notify(f"{mode_id}: {exc}", severity="error")
                return
            self.edited = self.fmea_edited = True
            self.show(
                dataclasses.replace(self.analyses, fmea=with_ratings(sheet, mode_id, s, o, d))
            )

        self.app.push_screen(FormDialog(f"{mode_id}: {mode.failure_mode}", fields), entered)

    def _edit_event(self) -> None:
        assert self.analyses is not None
        name = cursor_key(self.query_one("#events-table", DataTable))
        if name is None or not self.analyses.trees:
            return
        index = self.tree_index
        linked = self.analyses.trees[index]
        event = next(e for e in linked.tree.basic_events if e.name == name)
        fields = [FormField("p", "Probability", f"{event.p:.6g}")]

        def entered(values: dict[str, str] | None) -> None:
            if values is None or self.analyses is None:
                return
            try:
                p = float(values["p"])
                if not 0.0 <= p <= 1.0:
                    raise ValueError
            except ValueError:
                self.app.notify(f"{name}: expected a probability 0-1", severity="error")
                return
            trees = list(self.analyses.trees)
            trees[index] = with_probability(linked, name, p)
            self.edited = True
            self.trees_edited.add(linked.tree.name)
            self.show(dataclasses.replace(self.analyses, trees=tuple(trees)))

        self.app.push_screen(FormDialog(f"{linked.tree.name}: {name}", fields), entered)

    def action_reload(self) -> None:
        """Read the analyses again (edits on screen are dropped)."""
        self.reload()

    def action_write(self) -> None:
        """Write the edits: to the register (new revisions) or back to the manifest's files."""
        if self.analyses is None or not self.edited:
            self.app.notify("nothing edited to write", severity="information")
            return
        if self.path is None:
            self._write_register(self.analyses, self.fmea_edited, set(self.trees_edited))
        else:
            self._write(self.analyses, self.path)

    @work(thread=True, group="analyses-write")
    def _write_register(self, analyses: SafetyAnalyses, fmea: bool, trees: set[str]) -> None:
        from safetycase.fmea.store import FmeaService
        from safetycase.fta.store import TreeService

        written = []
        try:
            if fmea and analyses.fmea is not None:
                result = FmeaService(self.evidence).import_worksheet(
                    analyses.fmea, "the TUI", revision=analyses.fmea_revision or 0
                )
                written.append(f"FMEA revision {result.revision}")
            service = TreeService(self.evidence)
            for linked, revision in zip(analyses.trees, analyses.tree_revisions, strict=False):
                if linked.tree.name in trees:
                    row = service.update_tree(linked.tree, revision)
                    written.append(f"tree {row.name} revision {row.revision}")
        except (SafetyCaseError, RegisterError) as exc:
            self.app.call_from_thread(
                self.app.notify, f"not written: {exc} (r re-reads)", severity="error"
            )
            return
        self.app.call_from_thread(
            self.app.notify, "wrote " + ", ".join(written) + " to the register"
        )
        self.app.call_from_thread(self.reload)

    @work(thread=True, group="analyses-write")
    def _write(self, analyses: SafetyAnalyses, manifest: Path) -> None:
        from safetycase.analyses import write_back

        try:
            written = write_back(analyses, manifest)
        except (OSError, SafetyCaseError) as exc:
            self.app.call_from_thread(self.app.notify, f"not written: {exc}", severity="error")
            return
        self.edited = False
        self.app.call_from_thread(self.show, analyses)
        self.app.call_from_thread(self.app.notify, f"wrote {', '.join(written)}")
