"""`riseguard export audit --out DIR [--format xlsx|html|pdf]`: the audit pack.

The risk sheets (initial analysis, re-analysis after measures), the SF sheet, the completeness
matrix, the FMEA and fault trees, the control and verification trace, signatures, evidence,
gaps and the safety-case diagram; the cover carries the document number and revision, the
sign-off block, the method's scales and bands, the scope, the standards and the audit head.
`--format` may be repeated; `all` writes the three.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from device.exit_codes import ExitCode
from safetycase.cli.evidence import open_service
from safetycase.cli.exits import errors, fail
from safetycase.cli.register import DbOption, UserOption

export_app = typer.Typer(help="Exports for auditors.")


def register(app: typer.Typer) -> None:
    """Add the `export` group to the app."""
    app.add_typer(export_app, name="export")


@export_app.command("audit")
def audit(
    out: Annotated[Path, typer.Option(help="folder to write the pack into")],
    fmt: Annotated[
        list[str] | None,
        typer.Option("--format", help="xlsx, html, pdf or all (repeatable; default xlsx)"),
    ] = None,
    document_number: Annotated[
        str, typer.Option("--document-number", help="the pack's document number")
    ] = "RG-RA-001",
    revision: Annotated[
        str,
        typer.Option(help="the pack's revision (default E<seq>: the audit event it was made at)"),
    ] = "",
    prepared_by: Annotated[str, typer.Option(help="name(s) for 'prepared' (default: you)")] = "",
    reviewed_by: Annotated[
        str, typer.Option(help="name(s) for 'reviewed' (default: the review signers)")
    ] = "",
    approved_by: Annotated[
        str, typer.Option(help="name(s) for 'approved' (default: the acceptance signers)")
    ] = "",
    analyses: Annotated[
        Path | None,
        typer.Option(help="analyses manifest (FMEA and fault trees; default: the register's)"),
    ] = None,
    rationales: Annotated[
        Path | None,
        typer.Option(help="completeness rationales TOML (default: the example set)"),
    ] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Write the audit pack (risk sheets, SF sheet, completeness, FMEA, fault trees, trace,
    signatures, evidence, safety case)."""
    from safetycase.audit_pack import AuditFormat, PackOptions, export_audit
    from safetycase.figures.gsn_tree import draw_tree

    chosen: list[AuditFormat] = []
    for name in fmt or ["xlsx"]:
        if name == "all":
            chosen.extend(["xlsx", "html", "pdf"])
        elif name in ("xlsx", "html", "pdf"):
            chosen.append(name)  # type: ignore[arg-type]
        else:
            fail(f"--format {name}: expected xlsx, html, pdf or all", ExitCode.BAD_INPUT)
    if out.exists() and not out.is_dir():
        fail(f"--out {out}: exists and is not a folder", ExitCode.BAD_INPUT)
    from supervisor.cli_format import progress_on_stderr

    with errors():  # the named files read first: a bad one is one line, before any progress
        if analyses is not None:
            from safetycase.analyses import load_analyses

            load_analyses(analyses)
        if rationales is not None:
            from safetycase.completeness import load_rationales

            load_rationales(rationales)
        service = open_service(db, user)
        options = PackOptions(
            document_number=document_number,
            revision=revision,
            prepared_by=prepared_by,
            reviewed_by=reviewed_by,
            approved_by=approved_by,
        )
        with progress_on_stderr("audit pack") as report_progress:
            report_progress(0, len(chosen), "writing " + ", ".join(chosen))
            paths = export_audit(
                service,
                out,
                chosen,
                options=options,
                analyses=analyses,
                rationales=rationales,
                diagram=draw_tree,
            )
            report_progress(len(chosen), len(chosen), "written")
        report = service.verify()
    for path in paths:
        typer.echo(f"wrote {path}")
    typer.echo(f"software {service.running}; {report.message}")
