"""`riseguard case show|gaps|export`: the safety case computed from the register and evidence.

`--db`/`--user` as for every command. `gaps --strict` exits 1 when there is any gap (for CI);
`export` writes gsn2x YAML, Mermaid, DOT, SVG or PNG to `--out` (whole or not at all) or prints
the text formats.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from device.exit_codes import ExitCode
from safetycase.cli.evidence import open_service
from safetycase.cli.exits import errors, fail
from safetycase.cli.register import DbOption, UserOption
from safetycase.gsn import GsnType, SafetyCase, Support

case_app = typer.Typer(help="The safety case (GSN): show it, list its gaps, export it.")
CaseFormat = Literal["yaml", "mermaid", "dot", "svg", "png"]
MARK = {
    Support.SUPPORTED: "✔",
    Support.UNSUPPORTED: "✘",
    Support.UNDEVELOPED: "◇",
    Support.FAILING: "✘",
    Support.STALE: "≈",
    Support.OPEN: "…",
    Support.CONTEXT: " ",
}


def register(app: typer.Typer) -> None:
    """Add the `case` group to the app."""
    app.add_typer(case_app, name="case")


def tree_lines(case: SafetyCase) -> list[str]:
    """The argument as an indented tree: mark, id, support, text."""
    by_id = {n.id: n for n in case.nodes}
    lines: list[str] = []
    seen: set[str] = set()

    def walk(node_id: str, depth: int) -> None:
        node = by_id[node_id]
        again = node_id in seen
        seen.add(node_id)
        label = f"{'  ' * depth}{MARK[node.support]} {node.id} [{node.support.value}] {node.text}"
        lines.append(label + (" (see above)" if again and node.type is GsnType.SOLUTION else ""))
        if again:
            return
        for ctx in node.in_context_of:
            walk(ctx, depth + 1)
        for child in node.supported_by:
            walk(child, depth + 1)

    walk(case.top, 0)
    return lines


@case_app.command("show")
def show(
    as_json: Annotated[bool, typer.Option("--json", help="print the elements as JSON")] = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Print the safety case as a tree with each element's support."""
    from safetycase.gsn import compute_safety_case

    with errors():
        case = compute_safety_case(open_service(db, user))
    if as_json:
        typer.echo(json.dumps(case.model_dump(mode="json"), indent=2, ensure_ascii=False))
        return
    for line in tree_lines(case):
        typer.echo(line)
    counts = ", ".join(f"{v} {k}" for k, v in sorted(case.counts().items()))
    verdict = "supported" if case.supported else "NOT supported"
    typer.echo(f"top goal {verdict} on version {case.software_version}: {counts}")


AnalysesOption = Annotated[
    Path | None,
    typer.Option(
        "--analyses",
        envvar="RISEGUARD_ANALYSES",
        help="a manifest of another FMEA and fault trees (`riseguard fta example` writes one) "
        "instead of the register's: single points of failure no safety function covers "
        "become gaps",
    ),
]


@case_app.command("gaps")
def gaps(
    as_json: Annotated[bool, typer.Option("--json", help="print the rows as JSON")] = False,
    strict: Annotated[bool, typer.Option("--strict", help="exit 1 if there is any gap")] = False,
    analyses: AnalysesOption = None,
    matrix: Annotated[
        bool, typer.Option("--matrix", help="add the empty cells of the completeness matrix")
    ] = False,
    rationales: RationalesOption = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """List the gaps of the safety case: kind, item to jump to, message."""
    from safetycase.gaps import compute_gaps, matrix_gaps

    with errors():
        linked = None
        if analyses is not None:
            from safetycase.analyses import load_analyses

            linked = load_analyses(analyses)
        service = open_service(db, user)
        rows = compute_gaps(service, linked)
        if matrix or rationales is not None:
            from safetycase.completeness import build_matrix

            grid = build_matrix(service.register.hazards(), _rationales(rationales))
            rows.extend(matrix_gaps(grid))

    if as_json:
        typer.echo(json.dumps([g.model_dump(mode="json") for g in rows], indent=2))
    else:
        for gap in rows:
            typer.echo(f"{gap.kind.value:<26} {gap.item:<11} {gap.message}")
        typer.echo(f"{len(rows)} gap(s)")
    if strict and rows:
        raise typer.Exit(ExitCode.REFUSED)


RationalesOption = Annotated[
    Path | None,
    typer.Option(
        "--rationales",
        envvar="RISEGUARD_RATIONALES",
        help="a TOML file of 'considered, not applicable' cells of the completeness matrix "
        "(default: the seeded EXAMPLE rationales)",
    ),
]


def _rationales(path: Path | None) -> list[Any]:
    from safetycase.completeness import example_rationales, load_rationales

    return load_rationales(path) if path is not None else example_rationales()


@case_app.command("matrix")
def matrix(
    rationales: RationalesOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the matrix as JSON")] = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """The completeness matrix: ISO 12100 Annex B / ISO 13482 hazard types × life-cycle phases.

    A cell shows its number of hazards, `n/a` for a recorded rationale, or GAP. Exit 0; gaps
    also appear in `case gaps --rationales`."""
    from hazards.hazard import HazardCategory, LifecyclePhase
    from safetycase.completeness import build_matrix

    with errors():
        reasons = _rationales(rationales)
        grid = build_matrix(open_service(db, user).register.hazards(), reasons)
    if as_json:
        typer.echo(json.dumps(grid.to_json(), indent=2, ensure_ascii=False))
        return
    typer.echo(f"{'':<16}" + "".join(f"{p.value[:6]:>7}" for p in LifecyclePhase))
    for category in HazardCategory:
        cells = [grid.cell(category, p) for p in LifecyclePhase]
        marks = [
            str(len(c.hazards)) + ("!" if c.contradicted else "")
            if c.hazards
            else ("n/a" if c.rationale else "GAP")
            for c in cells
        ]
        typer.echo(f"{category.value:<16}" + "".join(f"{m:>7}" for m in marks))
    contradicted = grid.contradictions()
    typer.echo(
        f"{len(grid.gaps())} gaps (no hazard, no rationale), {len(contradicted)} cells where a "
        "rationale says not applicable but hazards exist (marked !)"
    )


@case_app.command("export")
def export(
    fmt: Annotated[str, typer.Option("--format", help="yaml, mermaid, dot, svg or png")] = "yaml",
    out: Annotated[Path | None, typer.Option(help="write here (needed for svg/png)")] = None,
    engine: Annotated[str, typer.Option(help="diagram engine: auto, dot or matplotlib")] = "auto",
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Export the safety case as gsn2x YAML, Mermaid, DOT, or an SVG/PNG diagram."""
    from device.files.atomic_write import write_atomically, write_text_atomically
    from safetycase.gsn import compute_safety_case
    from safetycase.gsn_export import render_diagram, to_dot, to_mermaid, to_yaml

    if fmt not in ("yaml", "mermaid", "dot", "svg", "png"):
        fail(f"--format {fmt}: expected yaml, mermaid, dot, svg or png", ExitCode.BAD_INPUT)
    if engine not in ("auto", "dot", "matplotlib"):
        fail(f"--engine {engine}: expected auto, dot or matplotlib", ExitCode.BAD_INPUT)
    if fmt in ("svg", "png") and out is None:
        fail(f"--format {fmt}: give --out FILE", ExitCode.BAD_INPUT)
    with errors():
        case = compute_safety_case(open_service(db, user))
    if fmt in ("svg", "png"):
        from safetycase.figures.gsn_tree import draw_tree

        assert out is not None
        used: list[str] = []
        write_atomically(
            out,
            lambda tmp: used.append(
                render_diagram(case, tmp, fmt, engine, fallback=draw_tree)  # type: ignore[arg-type]
            ),
        )
        typer.echo(f"wrote {out} ({fmt}, drawn by {used[0]})")
        return
    text = {"yaml": to_yaml, "mermaid": to_mermaid, "dot": to_dot}[fmt](case)
    if out is None:
        typer.echo(text, nl=False)
        return
    write_text_atomically(out, text)
    typer.echo(f"wrote {out} ({fmt})")
