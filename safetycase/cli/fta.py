"""`riseguard fta analyse TREE.xml`: a fault tree in Open-PSA MEF XML, analysed exactly;
`fta list|import|export|delete`: the register's fault trees, under the audit chain.

More files after the first are read with it as one model (as SCRAM reads a tree and a file of
its basic events).

Prints the top event, the exact and rare-event probabilities, the minimal cut sets, the single
points of failure and the importance of each basic event, for people, or as JSON (`--json`);
`--dot`, `--svg` or `--png` also draws the tree into a file. Exit codes: 0 done; 2 bad input
(one line `FILE: line L: what was expected` on stderr, nothing written).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from device.files.atomic_write import write_atomically
from safetycase.cli.tui import TuiDb as DbOption
from safetycase.cli.tui import TuiUser as UserOption
from safetycase.fta.analysis import FUSSELL_VESELY_METHOD, Analysis, analyse
from safetycase.fta.drawing import render, to_dot
from safetycase.fta.errors import FaultTreeError
from safetycase.fta.mef import DEFAULT_MISSION_TIME_H, MefError, read_mef
from safetycase.fta.model import FaultTree

EXIT_OK = 0
EXIT_BAD_INPUT = 2
SHOWN_CUT_SETS = 50  # the text lists this many; --json lists all

fta_app = typer.Typer(help="Fault trees (Open-PSA MEF XML): minimal cut sets, probabilities.")


def register(app: typer.Typer) -> None:
    """Add the `fta` group to the app."""
    app.add_typer(fta_app, name="fta")


def _fail(message: str) -> NoReturn:
    typer.echo(message, err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _cut_set_lines(result: Analysis, tree: FaultTree) -> list[str]:
    lines: list[str] = []
    for number, cut in enumerate(result.minimal_cut_sets[:SHOWN_CUT_SETS], 1):
        product = 1.0
        for name in cut:
            event = tree.by_name[name]
            product *= getattr(event, "p", 1.0)
        lines.append(f"  {number:>4}  {' · '.join(cut) or '(no failure needed)'}  [{product:.3e}]")
    hidden = len(result.minimal_cut_sets) - SHOWN_CUT_SETS
    if hidden > 0:
        lines.append(f"        … and {hidden} more (--json lists them all)")
    return lines


def _importance_lines(result: Analysis) -> list[str]:
    width = max([len(name) for name in result.importance] + [10])
    lines = [f"  {'basic event':<{width}}  {'Birnbaum':>12}  {'Fussell–Vesely':>14}"]
    ranked = sorted(result.importance.items(), key=lambda kv: (-kv[1].fussell_vesely, kv[0]))
    for name, imp in ranked:
        lines.append(f"  {name:<{width}}  {imp.birnbaum:>12.4e}  {imp.fussell_vesely:>14.4e}")
    return lines


def report_text(result: Analysis, tree: FaultTree) -> str:
    """The results for people: probabilities, cut sets, single points, importance."""
    orders = ", ".join(f"order {k}: {v}" for k, v in sorted(result.order_counts.items()))
    spofs = result.single_points_of_failure
    lines = [
        f"fault tree {result.tree}, top event {result.top_event}: "
        f"{len(result.importance)} basic events, BDD of {result.bdd_nodes} nodes",
        f"P(top) exact       {result.probability_exact:.6e}",
        f"P(top) rare-event  {result.probability_rare_event:.6e}  "
        "(sum over the minimal cut sets of their products)",
        f"minimal cut sets: {len(result.minimal_cut_sets)}" + (f" ({orders})" if orders else ""),
        *_cut_set_lines(result, tree),
        "single points of failure: " + (", ".join(spofs) if spofs else "none"),
        f"importance (Birnbaum exact; Fussell–Vesely {FUSSELL_VESELY_METHOD} form):",
        *_importance_lines(result),
    ]
    return "\n".join(lines) + "\n"


def _drawing(
    tree: FaultTree, result: Analysis, dot: Path | None, svg: Path | None, png: Path | None
) -> tuple[Path, bytes] | None:
    """The file and bytes for --dot/--svg/--png, rendered before anything is written."""
    text = to_dot(tree, analysis=result)
    if dot is not None:
        return dot, text.encode("utf-8")
    if svg is not None:
        return svg, render(text, "svg")
    if png is not None:
        return png, render(text, "png")
    return None


def _write(path: Path, data: bytes) -> None:
    """Write the drawing whole or not at all (a temporary sibling renamed over `path`)."""
    if path.is_dir():
        raise IsADirectoryError(21, "is a directory", str(path))

    def write(tmp: Path) -> None:
        tmp.write_bytes(data)

    write_atomically(path, write)


@fta_app.command("analyse")
def analyse_command(
    tree_files: Annotated[
        list[Path],
        typer.Argument(
            metavar="TREE.xml [MORE.xml]...",
            help="an Open-PSA MEF file (more files are read as one model)",
        ),
    ],
    top: Annotated[
        str | None, typer.Option(help="the gate to analyse (default: the one no gate uses)")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the results as JSON")] = False,
    dot: Annotated[Path | None, typer.Option(help="also write the tree as DOT text")] = None,
    svg: Annotated[Path | None, typer.Option(help="also draw the tree as SVG (needs dot)")] = None,
    png: Annotated[Path | None, typer.Option(help="also draw the tree as PNG (needs dot)")] = None,
    mission_time: Annotated[
        float, typer.Option(help="hours, for <system-mission-time> in the file")
    ] = DEFAULT_MISSION_TIME_H,
) -> None:
    """Minimal cut sets, exact and rare-event top probability, importance, single points."""
    tree_file = tree_files[0]
    if sum(x is not None for x in (dot, svg, png)) > 1:
        _fail(f"{tree_file}: --dot, --svg, --png: expected one drawing at a time")
    try:
        tree = read_mef(tree_files, mission_time)
        result = analyse(tree, top)
        drawing = _drawing(tree, result, dot, svg, png)
        if drawing is not None:
            _write(*drawing)
    except MefError as exc:
        _fail(str(exc))
    except FaultTreeError as exc:
        _fail(f"{tree_file}: {exc}")
    except OSError as exc:
        _fail(f"{exc.filename}: cannot be written: {exc.strerror}")
    if as_json:
        typer.echo(json.dumps(result.to_json(), indent=2))
    else:
        typer.echo(report_text(result, tree), nl=False)
    if drawing is not None:
        typer.echo(f"wrote {drawing[0]}", err=True)


@fta_app.command("example")
def example_command(
    out: Annotated[Path, typer.Option(help="the folder to write (created; must be empty)")],
) -> None:
    """Write the seeded analyses of the example register: its FMEA, three fault trees and the
    manifest linking them to hazards (`riseguard case gaps --analyses OUT/analyses.toml`)."""
    from safetycase.analyses import EXAMPLE_TREES, example_manifest, example_tree_xml
    from safetycase.fmea.example import example_csv

    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        _fail(f"{out}: expected a new or empty folder")
    files = {name: example_tree_xml(name) for name in EXAMPLE_TREES}
    files["drive-chain.csv"] = example_csv()
    files["analyses.toml"] = example_manifest().encode("utf-8")
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            _write(out / name, data)
    except OSError as exc:
        _fail(f"{exc.filename}: cannot be written: {exc.strerror}")
    typer.echo(f"wrote {len(files)} files to {out}")


@fta_app.command("list")
def list_command(db: DbOption = None, user: UserOption = None) -> None:
    """The register's fault trees: name, revision, hazards, top event and its probability."""
    from safetycase.analyses import register_analyses
    from safetycase.cli.evidence import open_service
    from safetycase.cli.exits import errors

    with errors("fta list"):
        analyses = register_analyses(open_service(db, user))
    for linked, revision in zip(analyses.trees, analyses.tree_revisions, strict=False):
        a = linked.analysis
        typer.echo(
            f"{linked.tree.name:<24} r{revision:<3} {' '.join(linked.hazards):<24} "
            f"top {a.top_event}  P={a.probability_exact:.3e}  "
            f"single points: {', '.join(a.single_points_of_failure) or 'none'}"
        )
    typer.echo(f"{len(analyses.trees)} fault trees in the register")


@fta_app.command("import")
def import_command(
    tree_file: Annotated[Path, typer.Argument(metavar="TREE.xml", help="an Open-PSA MEF file")],
    hazards: Annotated[
        str, typer.Option(help="the hazards its top event stands for, e.g. HZ-002,HZ-004")
    ],
    top: Annotated[
        str | None, typer.Option(help="the gate to analyse (default: the one no gate uses)")
    ] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Store a fault tree in the register (replacing one of the same name), with the hazards
    its top event stands for: an audited event; the safety case cites it from then on."""
    from safetycase.cli.evidence import open_service
    from safetycase.cli.exits import errors
    from safetycase.fta.store import TreeService

    ids = tuple(h for h in hazards.replace(",", " ").split() if h)
    try:
        data = tree_file.read_bytes()
    except OSError as exc:
        _fail(f"{tree_file}: cannot be read: {exc.strerror}")
    try:
        with errors("fta import"):
            row = TreeService(open_service(db, user)).import_tree(data, tree_file.name, ids, top)
    except MefError as exc:
        _fail(str(exc))
    except FaultTreeError as exc:
        _fail(f"{tree_file}: {exc}")
    typer.echo(f"stored fault tree {row.name} revision {row.revision} for {' '.join(ids)}")


@fta_app.command("export")
def export_command(
    name: Annotated[str, typer.Argument(metavar="NAME", help="a tree of `riseguard fta list`")],
    out: Annotated[Path, typer.Option(help="the MEF .xml file to write")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Write a register's fault tree as Open-PSA MEF XML (for SCRAM, XFTA, `fta analyse`)."""
    from safetycase.cli.evidence import open_service
    from safetycase.cli.exits import errors
    from safetycase.fta.store import TreeService

    with errors("fta export"):
        xml = TreeService(open_service(db, user)).xml(name)
    try:
        _write(out, xml.encode("utf-8"))
    except OSError as exc:
        _fail(f"{out}: cannot be written: {exc.strerror}")
    typer.echo(f"wrote {out}")


@fta_app.command("delete")
def delete_command(
    name: Annotated[str, typer.Argument(metavar="NAME", help="a tree of `riseguard fta list`")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Remove a fault tree from the register (its history stays in the audit trail)."""
    from safetycase.cli.evidence import open_service
    from safetycase.cli.exits import errors
    from safetycase.fta.store import TreeService

    with errors("fta delete"):
        TreeService(open_service(db, user)).delete(name)
    typer.echo(f"deleted fault tree {name}")
