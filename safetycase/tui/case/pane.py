"""The safety-case pane: the argument computed from the register and its evidence, and its gaps.

The fault trees it cites are the register's (or those of the manifest `RISEGUARD_ANALYSES`
names), as for `riseguard case gaps`.

Enter on a gap (or on an element that stands for a hazard, a control or an evidence record)
jumps to that item: the hazard opens in the register's editor, evidence in the evidence screen.
"""

from __future__ import annotations

from typing import Any, ClassVar

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.message import Message
from textual.widgets import DataTable, Static, Tree
from textual.widgets.tree import TreeNode

from hazards.errors import RegisterError
from safetycase.analyses import configured_analyses
from safetycase.errors import SafetyCaseError
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import Gap, GapKind, find_gaps, pl_gaps, suspect_gaps
from safetycase.gsn import GsnNode, GsnType, SafetyCase, Support, build_safety_case
from safetycase.sf_service import SafetyFunctionService
from safetycase.tui.tables import Col, fit_columns
from safetycase.tui.theme import BAD, MUTED, OK, WARN

SUPPORT_STYLES: dict[Support, str] = {
    Support.SUPPORTED: OK,
    Support.UNSUPPORTED: f"bold {WARN}",
    Support.UNDEVELOPED: "bold #ff8cff",
    Support.FAILING: f"bold {BAD}",
    Support.STALE: f"italic {WARN}",
    Support.OPEN: WARN,
    Support.CONTEXT: MUTED,
}


def node_label(node: GsnNode) -> Text:
    """`G3 [supported] text`, coloured by how well the element is supported."""
    label = Text(f"{node.id} ", style="bold")
    if node.type not in (GsnType.CONTEXT, GsnType.ASSUMPTION, GsnType.JUSTIFICATION):
        label.append(f"[{node.support.value}] ", style=SUPPORT_STYLES[node.support])
    else:
        label.append(f"({node.type.value}) ", style=MUTED)
    label.append(node.text)
    return label


def jump_target(ref: str | None) -> tuple[str, str] | None:
    """Where an item reference leads: ("hazard", "HZ-001") or ("evidence", "EV-0001")."""
    if not ref:
        return None
    if ref.startswith("EV-"):
        return ("evidence", ref)
    if ref.startswith("SF-"):  # a safety function's record: `riseguard sf show`, no screen yet
        return None
    hazard = ref.split("/")[0]
    if "-" in hazard and hazard[:1].isalpha():
        return ("hazard", hazard)
    return None


GAP_COLUMNS = [
    Col("kind", "Kind", max(len(k.value) for k in GapKind)),
    Col("item", "Item", 12),
    Col("message", "What", share=1, minimum=20),
]
"""The kind whole (`control-without-evidence` was cut to `control-without-eviden`)."""


class CasePane(Vertical):
    """The argument above, the gaps below; Enter jumps to the item."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("r", "reload", "Recompute", id="case.reload"),
        Binding("g", "focus_gaps", "Gaps", id="case.gaps"),
        Binding("a", "focus_tree", "Argument", show=False, id="case.tree"),
    ]

    class Jump(Message):
        """Ask the app to show an item: a hazard or an evidence record."""

        def __init__(self, kind: str, item: str) -> None:
            super().__init__()
            self.kind = kind
            self.item = item

    def __init__(self, evidence: EvidenceService, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evidence = evidence
        self.gaps: list[Gap] = []
        self.case: SafetyCase | None = None

    def compose(self) -> ComposeResult:
        yield Static("computing the safety case…", id="case-summary", classes="summary")
        tree: Tree[GsnNode] = Tree("safety case", id="case-tree")
        yield tree
        yield Static("Gaps (Enter jumps to the item)", classes="section", id="gaps-heading")
        table: DataTable[str] = DataTable(id="gaps-table", cursor_type="row")
        fit_columns(table, GAP_COLUMNS, 80)
        yield table

    def reload(self) -> None:
        """Compute the case and its gaps again (in a worker)."""
        self._load()

    @work(thread=True, exclusive=True, group="case-load")
    def _load(self) -> None:
        register = self.evidence.register
        try:  # the register and the evidence read once for both, as the audit pack does
            hazards, evidence = register.hazards(), self.evidence.list_evidence()
            functions = [v for _, v in SafetyFunctionService(self.evidence).verdicts()]
            analyses, _path = configured_analyses(self.evidence)
            case = build_safety_case(
                hazards, register.method, evidence, self.evidence.running, functions, analyses
            )
            gaps = find_gaps(hazards, register.method, evidence, analyses) + pl_gaps(functions)
            gaps += suspect_gaps(register.reliance(), evidence)
        except (RegisterError, SafetyCaseError) as exc:
            self.app.call_from_thread(self.app.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._show, case, gaps)

    def on_resize(self) -> None:
        table = self.query_one("#gaps-table", DataTable)
        at = table.cursor_row
        if fit_columns(table, GAP_COLUMNS, self.size.width):
            self._show_gaps()
            if 0 <= at < table.row_count:
                table.move_cursor(row=at)  # the same gap under the cursor after a resize

    def _show(self, case: SafetyCase, gaps: list[Gap]) -> None:
        self.case, self.gaps = case, gaps
        counts = case.counts()
        verdict = "supported" if case.supported else "NOT supported"
        self.query_one("#case-summary", Static).update(
            f"top goal {verdict} on {case.software_version} · "
            + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
            + f" · {len(gaps)} gaps"
        )
        tree = self.query_one("#case-tree", Tree)
        tree.clear()
        nodes = {n.id: n for n in case.nodes}
        top = nodes[case.top]
        tree.root.set_label(node_label(top))
        tree.root.data = top
        self._grow(tree.root, top, nodes, {top.id})
        tree.root.expand()
        for child in tree.root.children:
            child.expand()
        self._show_gaps()

    def _show_gaps(self) -> None:
        table = self.query_one("#gaps-table", DataTable)
        table.clear()
        for i, gap in enumerate(self.gaps):
            table.add_row(gap.kind.value, gap.item, gap.message, key=str(i))
        self.query_one("#gaps-heading", Static).update(
            f"Gaps: {len(self.gaps)} (Enter jumps to the item)"
        )

    def _grow(
        self,
        branch: TreeNode[GsnNode],
        node: GsnNode,
        nodes: dict[str, GsnNode],
        seen: set[str],
    ) -> None:
        for child_id in (*node.in_context_of, *node.supported_by):
            child = nodes.get(child_id)
            if child is None or child_id in seen:
                continue
            below = child.supported_by or child.in_context_of
            if below:
                sub = branch.add(node_label(child), data=child)
                self._grow(sub, child, nodes, seen | {child_id})
            else:
                branch.add_leaf(node_label(child), data=child)

    @on(DataTable.RowSelected, "#gaps-table")
    def _gap_selected(self, event: DataTable.RowSelected) -> None:
        gap = self.gaps[int(str(event.row_key.value))]
        self.jump(gap.item if gap.item.startswith("EV-") else gap.hazard or gap.item)

    @on(Tree.NodeSelected, "#case-tree")
    def _node_selected(self, event: Tree.NodeSelected[GsnNode]) -> None:
        node = event.node.data
        if node is not None and node.ref and not event.node.children:
            self.jump(node.ref)

    def jump(self, ref: str | None) -> None:
        """Go to the item a gap or an element names."""
        target = jump_target(ref)
        if target is None:
            self.app.notify(f"{ref}: nothing to open for this item", severity="warning")
            return
        self.post_message(self.Jump(*target))

    def action_reload(self) -> None:
        """Compute the safety case again."""
        self.reload()

    def action_focus_gaps(self) -> None:
        """Move to the gaps list."""
        self.query_one("#gaps-table").focus()

    def action_focus_tree(self) -> None:
        """Move to the argument."""
        self.query_one("#case-tree").focus()
