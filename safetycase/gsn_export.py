"""Exports of the safety case: gsn2x-compatible YAML, Mermaid, Graphviz DOT, and SVG/PNG diagrams.

The diagram is drawn by Graphviz `dot` when it is on PATH, otherwise by the fallback the UI
layer passes in (`safetycase.figures.gsn_tree.draw_tree`, a matplotlib tree: this headless core
never imports matplotlib); `render_diagram` says which one drew it. Colours: green supported,
orange unsupported, grey undeveloped (with GSN's diamond), red failing evidence, amber stale.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

from safetycase.errors import RenderError
from safetycase.gsn import GsnNode, GsnType, SafetyCase, Support

DiagramFormat = Literal["svg", "png"]
Engine = Literal["auto", "dot", "matplotlib"]
DiagramDrawer = Callable[[SafetyCase, Path, DiagramFormat], None]
"""Draws the diagram into a file without Graphviz: the `matplotlib` engine, passed in."""

FILL: dict[Support, str] = {
    Support.SUPPORTED: "#d8f0d8",
    Support.UNSUPPORTED: "#ffd9b0",
    Support.UNDEVELOPED: "#e4e4e4",
    Support.FAILING: "#f7b4b4",
    Support.STALE: "#ffeb99",
    Support.OPEN: "#dbe8ff",
    Support.CONTEXT: "#ffffff",
}
LEGEND = (
    (Support.SUPPORTED, "supported"),
    (Support.UNSUPPORTED, "unsupported"),
    (Support.UNDEVELOPED, "undeveloped"),
    (Support.FAILING, "failing evidence"),
    (Support.STALE, "stale evidence"),
    (Support.OPEN, "open campaign"),
)


CHAR_WRAP = 40  # gsn2x wraps an element's text at the first space after this many characters
# gsn2x reads `*x*` as bold and `_x_` as italic when the mark follows a separator; it has no
# escape, so such a mark is replaced by a look-alike that is not markup (U+2217, U+FF3F).
_EMPHASIS_OPEN = re.compile(r"(^|(?<=[\s(\[{,;:]))([*_])")
_LOOK_ALIKE = {"*": "\u2217", "_": "\uff3f"}


def gsn2x_text(text: str) -> str:
    """The text as gsn2x shows it literally: no emphasis markup."""
    return _EMPHASIS_OPEN.sub(lambda m: m.group(1) + _LOOK_ALIKE[m.group(2)], text)


def natural_key(text: str) -> tuple[tuple[int, int | str], ...]:
    """Sort key that reads digit runs as numbers: C2 before C10, HZ-9 before HZ-10."""
    return tuple(
        (0, int(part)) if part.isdigit() else (1, part) for part in re.split(r"(\d+)", text) if part
    )


EvidenceUrl = Callable[[GsnNode], str | None]
"""Where a solution's evidence can be read (a link for gsn2x's `url`), or None."""


def pack_evidence_url(node: GsnNode) -> str | None:
    """The solution's row in the audit pack's HTML beside the YAML (`audit-pack.html#EV-…`)."""
    return f"audit-pack.html#{node.ref}" if node.ref else None


def to_gsn2x(
    case: SafetyCase, evidence_url: EvidenceUrl = pack_evidence_url
) -> dict[str, dict[str, object]]:
    """The gsn2x document as data: `{id: {text, supportedBy, inContextOf, undeveloped, url}}`,
    references in natural order (C2 before C10), each solution with the url of its evidence."""
    doc: dict[str, dict[str, object]] = {}
    for node in case.nodes:
        entry: dict[str, object] = {"text": gsn2x_text(node.text)}
        if node.supported_by:
            entry["supportedBy"] = sorted(node.supported_by, key=natural_key)
        if node.in_context_of:
            entry["inContextOf"] = list(node.in_context_of)
        if node.undeveloped and node.type in (GsnType.GOAL, GsnType.STRATEGY):
            assert not node.supported_by, f"{node.id}: undeveloped with supporting elements"
            entry["undeveloped"] = True
        url = evidence_url(node) if node.type is GsnType.SOLUTION else None
        if url:
            entry["url"] = url
        doc[node.id] = entry
    return doc


def to_yaml(case: SafetyCase, evidence_url: EvidenceUrl = pack_evidence_url) -> str:
    """gsn2x-compatible YAML (element ids G…, S…, Sn…, C…, A…, J… at the top level)."""
    header = (
        f"# Safety case of the sit-to-stand robot, computed by riseguard "
        f"{case.software_version}.\n# Render with gsn2x: gsn2x safety-case.yaml\n"
    )
    lines: list[str] = [
        "module:",
        "  name: riseguard",
        f"  brief: {json.dumps('Safety case computed on ' + case.software_version)}",
        f"  charWrap: {CHAR_WRAP}",
    ]
    for node_id, entry in to_gsn2x(case, evidence_url).items():
        lines.append(f"{node_id}:")
        for key, value in entry.items():
            if isinstance(value, list):
                lines.append(f"  {key}: [{', '.join(value)}]")
            elif isinstance(value, bool):
                lines.append(f"  {key}: {'true' if value else 'false'}")
            else:
                lines.append(f"  {key}: {json.dumps(value, ensure_ascii=False)}")
    body = "\n".join(lines) + "\n"
    return header + body


def _mermaid_id(node_id: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", node_id)


def _mermaid_text(text: str) -> str:
    return text.replace('"', "#quot;").replace("<", "#lt;").replace(">", "#gt;")


_MERMAID_SHAPES = {
    GsnType.GOAL: ('["', '"]'),
    GsnType.STRATEGY: ('[/"', '"/]'),
    GsnType.SOLUTION: ('(("', '"))'),
    GsnType.CONTEXT: ('("', '")'),
    GsnType.ASSUMPTION: ('(["', '"])'),
    GsnType.JUSTIFICATION: ('(["', '"])'),
}
_TYPE_MARK = {GsnType.ASSUMPTION: " (A)", GsnType.JUSTIFICATION: " (J)"}


def _mermaid_node(node: GsnNode) -> str:
    """One element in its GSN shape: id, text, (A)/(J) and the undeveloped diamond."""
    left, right = _MERMAID_SHAPES[node.type]
    label = f"{node.id}: {node.text}{_TYPE_MARK.get(node.type, '')}"
    if node.undeveloped:
        label += " ◇ undeveloped"
    return f"    {_mermaid_id(node.id)}{left}{_mermaid_text(label)}{right}"


def to_mermaid(case: SafetyCase) -> str:
    """A Mermaid flowchart: GSN shapes, solid edges for supportedBy, dotted for inContextOf."""
    lines = ["flowchart TB"]
    lines.extend(_mermaid_node(node) for node in case.nodes)
    for node in case.nodes:
        for child in node.supported_by:
            lines.append(f"    {_mermaid_id(node.id)} --> {_mermaid_id(child)}")
        for child in node.in_context_of:
            lines.append(f"    {_mermaid_id(node.id)} -.-> {_mermaid_id(child)}")
    for support, fill in FILL.items():
        lines.append(f"    classDef {support.value} fill:{fill},stroke:#333")
    for support in Support:
        members = [_mermaid_id(n.id) for n in case.nodes if n.support is support]
        if members:
            lines.append(f"    class {','.join(members)} {support.value}")
    return "\n".join(lines) + "\n"


def wrap_lines(text: str, width: int = 38) -> list[str]:
    """An element's text in lines of at most `width` characters (one empty line for none)."""
    return textwrap.wrap(text, width) or [""]


def _dot_label(node: GsnNode) -> str:
    lines = [node.id, *wrap_lines(node.text)]
    return "\\n".join(line.replace("\\", "\\\\").replace('"', '\\"') for line in lines)


def to_dot(case: SafetyCase, title: str | None = None, font: str = "Helvetica") -> str:
    """Graphviz DOT of the argument, left to right, GSN shapes and support colours (the title
    defaults to the whole case's; `font` is the family the text is laid out and drawn in)."""
    caption = f"Safety case — riseguard {case.software_version}" if title is None else title
    shape = {
        GsnType.GOAL: "box",
        GsnType.STRATEGY: "parallelogram",
        GsnType.SOLUTION: "ellipse",
        GsnType.CONTEXT: "box",
        GsnType.ASSUMPTION: "ellipse",
        GsnType.JUSTIFICATION: "ellipse",
    }
    out = [
        "digraph safety_case {",
        f'  graph [rankdir=LR, nodesep=0.12, ranksep=0.5, fontname="{font}", '
        f'label="{caption}", labelloc=t, fontsize=16];',
        f'  node [fontname="{font}", fontsize=10, style=filled, penwidth=1.2];',
        '  edge [arrowsize=0.7, color="#444444"];',
    ]
    for node in case.nodes:
        style = "filled,rounded" if node.type is GsnType.CONTEXT else "filled"
        extra = ""
        if node.type is GsnType.ASSUMPTION:
            extra = ', xlabel="A"'
        if node.type is GsnType.JUSTIFICATION:
            extra = ', xlabel="J"'
        out.append(
            f'  "{node.id}" [shape={shape[node.type]}, style="{style}", '
            f'fillcolor="{FILL[node.support]}", label="{_dot_label(node)}"{extra}];'
        )
        if node.undeveloped:
            out.append(
                f'  "{node.id}__undeveloped" [shape=diamond, label="", width=0.25, height=0.25, '
                f'fillcolor="{FILL[Support.UNDEVELOPED]}"];'
            )
            out.append(f'  "{node.id}" -> "{node.id}__undeveloped" [arrowhead=none];')
    for node in case.nodes:
        for child in node.supported_by:
            out.append(f'  "{node.id}" -> "{child}";')
        for child in node.in_context_of:
            out.append(f'  "{node.id}" -> "{child}" [style=dashed, arrowhead=empty];')
            out.append(f'  {{rank=same; "{node.id}"; "{child}";}}')
    cells = "".join(f'<TD BGCOLOR="{FILL[s]}">{text}</TD>' for s, text in LEGEND)
    out.append(
        '  legend [shape=plaintext, fillcolor="#ffffff", '
        f'label=<<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0"><TR>{cells}</TR></TABLE>>];'
    )
    out.append("}")
    return "\n".join(out) + "\n"


def _run_dot(dots: Sequence[str], fmt: str) -> str:
    """Several DOT graphs through one run of `dot` (one process for a whole pack)."""
    dot = shutil.which("dot")
    if dot is None:
        raise RenderError("graphviz `dot` is not on PATH (apt-get install graphviz)")
    done = subprocess.run(
        [dot, f"-T{fmt}"], input="".join(dots).encode(), check=True, capture_output=True
    )
    return done.stdout.decode("utf-8")


def render_svgs(dots: Sequence[str]) -> list[str]:
    """Several DOT graphs drawn as SVG documents by one run of `dot`."""
    if not dots:
        return []
    parts = _run_dot(dots, "svg").split("<?xml ")[1:]
    if len(parts) != len(dots):
        raise RenderError(f"dot drew {len(parts)} of {len(dots)} diagrams")
    return ["<?xml " + part for part in parts]


def render_layouts(dots: Sequence[str]) -> list[dict[str, Any]]:
    """Several DOT graphs laid out by one run of `dot`: each graph's JSON with its xdot
    drawing operations (`_draw_`, `_ldraw_`, …), for a document engine to draw."""
    if not dots:
        return []
    text, decoder, at = _run_dot(dots, "json"), json.JSONDecoder(), 0
    out: list[dict[str, Any]] = []
    while len(out) < len(dots):
        while at < len(text) and text[at].isspace():
            at += 1
        graph, at = decoder.raw_decode(text, at)
        out.append(graph)
    return out


def dot_available() -> bool:
    """Whether Graphviz `dot` is on PATH."""
    return shutil.which("dot") is not None


def render_diagram(
    case: SafetyCase,
    path: Path,
    fmt: DiagramFormat,
    engine: Engine = "auto",
    *,
    fallback: DiagramDrawer | None = None,
) -> str:
    """Draw the diagram into `path` as SVG or PNG; returns the engine that drew it.

    `dot` when asked for or (auto) when on PATH, else `fallback` (RenderError if none).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    if engine == "dot" or (engine == "auto" and dot_available()):
        dot = shutil.which("dot")
        if dot is None:
            raise RenderError("graphviz `dot` is not on PATH (apt-get install graphviz)")
        args = [dot, f"-T{fmt}", "-o", str(path)]
        if fmt == "png":
            args.insert(1, "-Gdpi=110")
        subprocess.run(args, input=to_dot(case).encode(), check=True, capture_output=True)
        return "dot"
    if fallback is None:
        raise RenderError("graphviz `dot` is not on PATH and no other diagram engine was given")
    fallback(case, path, fmt)
    return "matplotlib"
