"""`riseguard fmea`: the FMEA of the drive chain, in the register or in a CSV/XLSX file.

`show` lists the rows by priority, `check` lists what a reviewer would ask about (exit 3 when
there is anything), `coverage` gives the diagnostic coverage each safety function claims,
`export` writes the worksheet with RPN and AP, `example` writes the seeded example. Given a
FILE they read that file; without one, the register's worksheet (`--db`). `import`, `edit`,
`delete`, `review` and `accept` change the register's worksheet, each an audited event; a
review or acceptance signs the worksheet revision with the user's key. Bad input: one line
naming the file, row and column, exit 2, nothing written; a refusal (role, rule, stale
revision) exit 1.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from device.exit_codes import ExitCode
from safetycase.cli.exits import errors, fail
from safetycase.cli.register import DbOption, UserOption

fmea_app = typer.Typer(help="FMEA of the drive chain: action priority, findings, coverage per SF.")

WorksheetFile = Annotated[Path, typer.Argument(metavar="FILE", help="a .csv or .xlsx worksheet")]
OptionalFile = Annotated[
    Path | None,
    typer.Argument(
        metavar="[FILE]", help="a .csv or .xlsx worksheet (default: the register's, --db)"
    ),
]
Revision = Annotated[
    int, typer.Option("--revision", "-r", help="the worksheet revision you read (`fmea show`)")
]
Comment = Annotated[str, typer.Option(help="what you checked, or what should change")]
MethodFile = Annotated[
    Path | None,
    typer.Option(
        "--method",
        help="a method TOML file (default: the built-in AIAG-VDA action priority)",
    ),
]
Rpn = Annotated[bool, typer.Option("--rpn", help="rate by the built-in S × O × D method")]
AsJson = Annotated[bool, typer.Option("--json", help="print the result as JSON")]


def register(app: typer.Typer) -> None:
    """Add the `fmea` group to the app."""
    app.add_typer(fmea_app, name="fmea")


def _method(method: Path | None, rpn: bool) -> Any:
    from safetycase.fmea.method import builtin_method, load_method

    if method is not None and rpn:
        fail("--method and --rpn: expected one of them", ExitCode.BAD_INPUT, "fmea")
    if method is not None:
        return load_method(method)
    return builtin_method("rpn" if rpn else "aiag_vda_dfmea")


def _read(file: Path, method: Path | None, rpn: bool) -> Any:
    from safetycase.fmea.sheets import read_worksheet

    return read_worksheet(file, _method(method, rpn))


def _service(db: str | None, user: str | None) -> Any:
    """The register's FMEA service (only `init` creates a register); signing prompts in a
    terminal, else reads RISEGUARD_PASSPHRASE_FILE."""
    from safetycase.cli.evidence import open_service
    from safetycase.cli.register import _passphrase
    from safetycase.fmea.store import FmeaService

    evidence = open_service(db, user)
    evidence.register.passphrase = _passphrase
    return FmeaService(evidence)


def _sheet_of(
    file: Path | None, method: Path | None, rpn: bool, db: str | None, user: str | None
) -> tuple[Any, Any]:
    """(worksheet, stored sheet or None): from FILE, or the register's (rated by --method/--rpn
    when given, else by the register's method)."""
    import dataclasses

    if file is not None:
        return _read(file, method, rpn), None
    stored = _service(db, user).sheet()
    sheet = stored.worksheet
    if method is not None or rpn:
        sheet = dataclasses.replace(sheet, method=_method(method, rpn))
    return sheet, stored


@fmea_app.command("show")
def show(
    file: OptionalFile = None,
    method: MethodFile = None,
    rpn: Rpn = False,
    as_json: AsJson = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """The failure modes by priority (H first), with S, O, D, RPN and the detecting SF; without
    FILE, the register's worksheet with its revision, status and signatures."""
    with errors("fmea show"):
        sheet, stored = _sheet_of(file, method, rpn, db, user)
    rows = sheet.rated()
    if as_json:
        doc: dict[str, Any] = {
            "method": sheet.method.describe(),
            "failure_modes": [
                {**r.mode.model_dump(mode="json"), "rpn": r.rpn, "priority": r.priority.value}
                for r in rows
            ],
        }
        if stored is not None:
            doc["revision"] = stored.revision
            doc["status"] = stored.status.value
            doc["digest"] = stored.digest()
            doc["signatures"] = [s.model_dump(mode="json") for s in stored.signatures]
        typer.echo(json.dumps(doc, indent=2, ensure_ascii=False))
        return
    if stored is not None:
        typer.echo(
            f"FMEA of the register: revision {stored.revision}, {stored.status.value}"
            + (
                f", last changed by {stored.updated_by} at {stored.updated_at}"
                if stored.updated_by
                else ""
            )
        )
        for sig in stored.signatures:
            comment = f": {sig.comment}" if sig.comment else ""
            typer.echo(f"  r{sig.revision} {sig.meaning} by {sig.signer} at {sig.at}{comment}")
    typer.echo(f"method: {sheet.method.describe()}")
    typer.echo(
        f"{'AP':<3}{'id':<8}{'S':>3}{'O':>3}{'D':>3}{'RPN':>5}  {'SF':<13}item: failure mode"
    )
    for r in rows:
        m = r.mode
        sf = m.safety_function.value if m.safety_function else "-"
        typer.echo(
            f"{r.priority.value:<3}{m.id:<8}{m.severity:>3}{m.occurrence:>3}{m.detection:>3}"
            f"{r.rpn:>5}  {sf:<13}{m.item}: {m.failure_mode}"
        )
    counts = {p: sum(r.priority.value == p for r in rows) for p in "HML"}
    typer.echo(f"{len(rows)} failure modes: H {counts['H']}, M {counts['M']}, L {counts['L']}")


@fmea_app.command("check")
def check(
    file: OptionalFile = None,
    db: Annotated[
        str | None,
        typer.Option(
            help="the register (database URL): its worksheet without FILE, and its hazards "
            "to check the links against"
        ),
    ] = None,
    user: UserOption = None,
    method: MethodFile = None,
    rpn: Rpn = False,
) -> None:
    """What a reviewer would ask: H without action, SF without coverage, dangling hazards.

    Exit 3 when there are findings, 0 when there are none."""
    with errors("fmea check"):
        known = None
        if file is None:
            sheet, _stored = _sheet_of(None, method, rpn, db, user)
            known = {h.id for h in _service(db, user).register.hazards()}
        else:
            sheet = _read(file, method, rpn)
        if file is not None and db is not None:
            from hazards.service import open_register

            known = {h.id for h in open_register(db, user, create=False).hazards()}
    findings = sheet.findings(known)
    for f in findings:
        typer.echo(f.message)
    plural = "" if len(findings) == 1 else "s"
    typer.echo(f"{len(findings)} finding{plural} in {len(sheet.modes)} failure modes")
    if findings:
        raise typer.Exit(ExitCode.CHECK_FAILED)


@fmea_app.command("coverage")
def coverage(
    file: OptionalFile = None, as_json: AsJson = False, db: DbOption = None, user: UserOption = None
) -> None:
    """Per safety function, the failure modes it detects and the diagnostic coverage claimed
    (the DC_i of that function's DCavg)."""
    from safetycase.fmea.worksheet import coverage_by_function

    with errors("fmea coverage"):
        sheet, _stored = _sheet_of(file, None, False, db, user)
    table = coverage_by_function(sheet.modes)
    if as_json:
        doc = {
            sf.value: [
                {"mode": c.mode, "item": c.item, "diagnostic_coverage": c.diagnostic_coverage}
                for c in claims
            ]
            for sf, claims in table.items()
        }
        typer.echo(json.dumps(doc, indent=2, ensure_ascii=False))
        return
    for sf, claims in table.items():
        typer.echo(f"{sf.value}:")
        for c in claims:
            typer.echo(f"  {c.mode}  DC {c.diagnostic_coverage:.0%}  {c.item}")


@fmea_app.command("export")
def export(
    out: Annotated[Path, typer.Option(help="the file to write: .csv or .xlsx")],
    file: OptionalFile = None,
    method: MethodFile = None,
    rpn: Rpn = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Write the worksheet (FILE's, or the register's) with RPN and AP columns (CSV formulas
    neutralised); `fmea import` reads it back."""
    from safetycase.fmea.sheets import worksheet_csv, worksheet_xlsx

    with errors("fmea export"):
        sheet, _stored = _sheet_of(file, method, rpn, db, user)
    suffix = out.suffix.lower()
    if suffix not in (".csv", ".xlsx"):
        fail(f"{out}: expected a .csv or .xlsx file to write", ExitCode.BAD_INPUT, "fmea export")
    data = worksheet_csv(sheet) if suffix == ".csv" else worksheet_xlsx(sheet)
    _write(out, data)
    typer.echo(f"wrote {out} ({len(sheet.modes)} failure modes)")


def _write(out: Path, data: bytes) -> None:
    from device.files.atomic_write import write_atomically

    def write(tmp: Path) -> None:
        tmp.write_bytes(data)

    try:
        write_atomically(out, write)
    except OSError as exc:
        fail(f"{out}: cannot be written: {exc.strerror}", ExitCode.BAD_INPUT, "fmea")


@fmea_app.command("example")
def example(out: Annotated[Path, typer.Option(help="the .csv file to write")]) -> None:
    """Write the seeded example worksheet of this robot's drive chain (rows marked EXAMPLE)."""
    from safetycase.fmea.example import example_csv

    if out.suffix.lower() != ".csv":
        fail(f"{out}: expected a .csv file to write", ExitCode.BAD_INPUT, "fmea example")
    _write(out, example_csv())
    typer.echo(f"wrote {out}")


@fmea_app.command("import")
def import_command(file: WorksheetFile, db: DbOption = None, user: UserOption = None) -> None:
    """Read a CSV/XLSX worksheet whole and store its rows in the register as one new revision
    (rows created or edited, each an audited event; rows the file lacks are kept)."""
    with errors("fmea import"):
        result = _service(db, user).import_file(file)
    typer.echo(result.describe())


@fmea_app.command("edit")
def edit_command(
    mode_id: Annotated[str, typer.Argument(metavar="FM-ID", help="the failure mode to change")],
    assignments: Annotated[
        list[str],
        typer.Argument(
            metavar="COLUMN=VALUE...",
            help="sheet columns and their new cells, e.g. S=7 O=3 'hazards=HZ-001 HZ-004'",
        ),
    ],
    revision: Revision,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Change cells of one failure mode of the register's worksheet (parsed as on import)."""
    from safetycase.fmea.store import parse_changes

    with errors("fmea edit"):
        service = _service(db, user)
        old = next((m for m in service.sheet().worksheet.modes if m.id == mode_id), None)
        if old is None:
            fail(
                f"no failure mode {mode_id} in the register's FMEA", ExitCode.BAD_INPUT, "fmea edit"
            )
        changes = parse_changes(assignments, old)
        stored = service.edit(mode_id, revision, changes)
    typer.echo(
        f"{mode_id}: {', '.join(sorted(changes)) or 'nothing changed'}; "
        f"FMEA revision {stored.revision}"
    )


@fmea_app.command("delete")
def delete_command(
    mode_id: Annotated[str, typer.Argument(metavar="FM-ID", help="the failure mode to remove")],
    revision: Revision,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Remove one failure mode from the register's worksheet (its history stays in the trail)."""
    with errors("fmea delete"):
        stored = _service(db, user).delete(mode_id, revision)
    typer.echo(f"{mode_id} deleted; FMEA revision {stored.revision}")


@fmea_app.command("review")
def review_command(
    revision: Revision,
    changes_requested: Annotated[
        bool, typer.Option("--changes-requested", help="ask for changes (say which: --comment)")
    ] = False,
    comment: Comment = "",
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Sign a review of the register's worksheet revision with your key."""
    meaning = "changes-requested" if changes_requested else "reviewed"
    with errors("fmea review"):
        stored = _service(db, user).review(revision, meaning, comment)
    typer.echo(f"FMEA revision {stored.revision}: {stored.status.value} (signed)")


@fmea_app.command("accept")
def accept_command(
    revision: Revision, comment: Comment = "", db: DbOption = None, user: UserOption = None
) -> None:
    """Sign the acceptance of the register's worksheet revision with your key (refused while a
    priority-H row has no action)."""
    with errors("fmea accept"):
        stored = _service(db, user).accept(revision, comment)
    typer.echo(f"FMEA revision {stored.revision}: {stored.status.value} (signed)")
