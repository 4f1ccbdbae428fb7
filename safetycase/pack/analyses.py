"""The FMEA worksheet and the fault trees of the pack, with the trees' results and drawings.

`pack_analyses` is the one place the pack gets its analyses from: a manifest when one is given
(`safetycase.analyses.load_analyses`), else the register's own FMEA and fault trees (under the
audit chain; the example register is seeded with the EXAMPLE set), as `case gaps` and the
TUI's Case screen read them.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

from safetycase.analyses import SafetyAnalyses, load_analyses, register_analyses
from safetycase.evidence_service import EvidenceService
from safetycase.fmea.worksheet import Worksheet
from safetycase.fta.drawing import to_dot
from safetycase.pack.model import Cell, Table

_PRIORITY_BAND = {"H": "intolerable", "M": "alarp", "L": "low"}


def pack_analyses(service: EvidenceService, manifest: Path | None = None) -> SafetyAnalyses:
    """The analyses the pack shows: those a manifest names, or the register's own."""
    return load_analyses(manifest) if manifest is not None else register_analyses(service)


def fmea_sheet(sheet: Worksheet, source: str) -> Table:
    """The worksheet, highest priority first: item, mode, effects, cause, S/O/D, RPN, AP,
    the safety function that detects it with its DC, hazards and actions."""
    rows: list[tuple[Cell, ...]] = []
    codes: list[str | None] = []
    for rated in sheet.rated():
        m = rated.mode
        actions = "; ".join(f"{a.text} ({a.owner}, {a.status.value})" for a in m.actions)
        dc = f"{m.diagnostic_coverage:.0%}" if m.diagnostic_coverage is not None else ""
        rows.append(
            (
                m.id,
                m.item,
                m.function,
                m.failure_mode,
                m.local_effect,
                m.end_effect,
                m.cause,
                m.severity,
                m.occurrence,
                m.detection,
                rated.rpn,
                rated.priority.value,
                m.safety_function or "",
                dc,
                ", ".join(m.hazards),
                actions,
            )
        )
        codes.append(_PRIORITY_BAND[rated.priority.value])
    findings = sheet.findings()
    return Table(
        name="FMEA",
        title="FMEA of the drive chain (IEC 60812)",
        note=f"Method: {sheet.method.name}; source {source}; {len(findings)} finding(s)"
        + ("".join(f"; {f.message}" for f in findings[:8]) if findings else ""),
        headers=(
            "FM",
            "Item",
            "Function",
            "Failure mode",
            "Local effect",
            "End effect",
            "Cause",
            "S",
            "O",
            "D",
            "RPN",
            "AP",
            "Detected by",
            "DC",
            "Hazards",
            "Actions (owner, status)",
        ),
        rows=tuple(rows),
        band_column=11,
        band_codes=tuple(codes),
        id_columns=(0, 12),
        anchor_column=0,
        widths=(4, 8.5, 8, 9, 9, 9, 9, 2, 2, 2, 3, 2.5, 7, 3, 6, 12.5),
    )


def fault_tree_sheet(analyses: SafetyAnalyses) -> Table:
    """Per tree: top event, hazards, exact and rare-event P, cut sets, single points."""
    covered = {(p.tree.source, p.event.name): p for p in analyses.single_points()}
    rows: list[tuple[Cell, ...]] = []
    for linked in analyses.trees:
        a = linked.analysis
        spofs = []
        for name in a.single_points_of_failure:
            point = covered.get((linked.source, name))
            state = "covered" if point is not None and point.covered else "NOT covered"
            why = "" if point is None or point.covered else f": {point.reason()}"
            spofs.append(f"{name} ({state}{why})")
        rows.append(
            (
                linked.tree.name,
                a.top_event,
                ", ".join(linked.hazards),
                f"{a.probability_exact:.4g}",
                f"{a.probability_rare_event:.4g}",
                len(a.minimal_cut_sets),
                " | ".join("{" + ", ".join(s) + "}" for s in a.minimal_cut_sets),
                "; ".join(spofs) or "none",
            )
        )
    return Table(
        name="Fault trees",
        title="Fault trees (IEC 61025): top events, probabilities, minimal cut sets",
        note="P exact by BDD; rare-event approximation beside it; a single point of failure "
        "is covered when its FMEA failure mode is detected by a safety function",
        headers=(
            "Tree",
            "Top event",
            "Hazards",
            "P exact",
            "P rare-event",
            "Cut sets",
            "Minimal cut sets",
            "Single points of failure",
        ),
        rows=tuple(rows),
        id_columns=(0, 1),
        widths=(8, 8, 8, 5, 5, 3, 30, 20),
    )


LABEL_WIDTH = 18  # characters per line of an event's label in the pack's drawings
_LABEL = re.compile(r'label="((?:[^"\\]|\\.)*)"')


def _wrapped(dot: str, font: str) -> str:
    """The tree's DOT with its node labels wrapped at spaces (a tree of long one-line labels
    is too wide for a page; names stay whole) and its text in the pack's font."""

    def wrap(match: re.Match[str]) -> str:
        lines = match.group(1).split("\\n")
        out = [
            part
            for line in lines
            for part in (textwrap.wrap(line, LABEL_WIDTH, break_long_words=False) or [""])
        ]
        return 'label="' + "\\n".join(out) + '"'

    head, mark, body = dot.partition("  node [")
    return (head + mark + _LABEL.sub(wrap, body)).replace(
        "fontname=Helvetica", f'fontname="{font}"'
    )


def tree_dots(analyses: SafetyAnalyses, font: str = "Helvetica") -> list[tuple[str, str, str]]:
    """(name, title, DOT text) of every tree drawing (`fta.drawing.to_dot`, labels wrapped),
    with its analysis in the caption."""
    return [
        (
            f"fault-tree-{linked.tree.name}",
            f"Fault tree {linked.tree.name}: {linked.analysis.top_event}",
            _wrapped(to_dot(linked.tree, analysis=linked.analysis), font),
        )
        for linked in analyses.trees
    ]
