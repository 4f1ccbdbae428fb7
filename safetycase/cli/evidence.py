"""`riseguard evidence …`: list, enter and import the evidence of the safety case.

Every command takes `--db URL` (or `RISEGUARD_DB`) and `--user NAME` (or `RISEGUARD_USER`) as
the register's commands do. Exit codes (docs/cli.md): 0 done, 1 refused (role, unknown id),
2 bad input (one line naming the file, record or field; nothing written), 4 database unavailable.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from device.exit_codes import ExitCode
from safetycase.cli.exits import errors, fail
from safetycase.cli.register import DbOption, UserOption
from safetycase.evidence import (
    DocumentType,
    DurabilityCriteria,
    Evidence,
    EvidenceKind,
    Result,
)
from safetycase.evidence_service import EvidenceService, open_evidence

evidence_app = typer.Typer(help="Evidence: durability, temperatures, verification runs, documents.")

HazardLinks = Annotated[
    list[str] | None, typer.Option("--hazard", help="hazard id it supports (repeatable)")
]
ControlLinks = Annotated[
    list[str] | None,
    typer.Option(
        "--control", help="control it supports by its id, e.g. HZ-001/C-0002 (repeatable)"
    ),
]
SfLinks = Annotated[
    list[str] | None, typer.Option("--sf", help="safety function ID it supports (repeatable)")
]
JsonFlag = Annotated[bool, typer.Option("--json", help="print JSON")]


def register(app: typer.Typer) -> None:
    """Add the `evidence` group to the app."""
    app.add_typer(evidence_app, name="evidence")


def open_service(db: str | None, user: str | None) -> EvidenceService:
    """The evidence service of the register at `db`, acting as `user` (only `init` creates one)."""
    return open_evidence(db, user, create=False)


def _line(e: Evidence) -> str:
    stale = " STALE" if e.stale else ""
    supports = ",".join((*e.safety_functions, *e.hazards, *e.controls)) or "-"
    return (
        f"{e.id}  {e.kind.value:<12} {e.result.value:<4}{stale:<6} v{e.software_version:<8} "
        f"{supports:<24} {e.title} — {e.summary()}"
    )


@evidence_app.command("list")
def list_cmd(
    kind: Annotated[
        EvidenceKind | None,
        typer.Option(
            metavar="KIND",
            help="only this kind, one of: " + ", ".join(k.value for k in EvidenceKind),
        ),
    ] = None,
    hazard: Annotated[str | None, typer.Option(help="only records linked to this hazard")] = None,
    sf: Annotated[str | None, typer.Option(help="only records of this safety function")] = None,
    stale: Annotated[
        bool | None, typer.Option("--stale/--current", help="only stale / only current records")
    ] = None,
    as_json: JsonFlag = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """List evidence records: id, kind, result, staleness, version, what it supports."""
    with errors():
        service = open_service(db, user)
        records = service.list_evidence(kind, hazard=hazard, safety_function=sf, stale=stale)
    if as_json:
        typer.echo(json.dumps([r.model_dump(mode="json") for r in records], indent=2))
        return
    if not records:
        typer.echo("no evidence records")
        return
    for record in records:
        typer.echo(_line(record))
    stale_count = sum(1 for r in records if r.stale)
    typer.echo(f"{len(records)} record(s), {stale_count} stale (running version {service.running})")


@evidence_app.command("show")
def show(
    evidence_id: Annotated[str, typer.Argument(help="EV-0001")],
    as_json: JsonFlag = False,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Show one record in full."""
    with errors():
        record = open_service(db, user).get(evidence_id)
    if as_json:
        typer.echo(json.dumps(record.model_dump(mode="json"), indent=2))
        return
    typer.echo(_line(record))
    typer.echo(
        f"config {record.config_hash}, source {record.source}, recorded by {record.recorded_by} "
        f"at {record.recorded_at}"
    )


@evidence_app.command("add-cycle")
def add_cycle(
    duration: Annotated[float, typer.Option("--duration", help="cycle duration, s (> 0)")],
    campaign: Annotated[
        str | None, typer.Option(help="campaign EV id (omit to start a new campaign)")
    ] = None,
    failed: Annotated[bool, typer.Option("--failed", help="the cycle did not complete")] = False,
    number: Annotated[int | None, typer.Option(help="cycle number (default: next)")] = None,
    peak_load: Annotated[float | None, typer.Option(help="peak load factor, %")] = None,
    max_temp: Annotated[float | None, typer.Option(help="highest temperature, °C")] = None,
    note: Annotated[str, typer.Option(help="remark")] = "",
    title: Annotated[str, typer.Option(help="new campaign: title")] = "Durability campaign",
    load_kg: Annotated[float, typer.Option(help="new campaign: load on the seat, kg")] = 10.0,
    speed: Annotated[int, typer.Option(help="new campaign: speed setting 1..10")] = 5,
    cycles_required: Annotated[int, typer.Option(help="new campaign: cycles to pass")] = 150,
    max_duration: Annotated[
        float | None, typer.Option(help="new campaign: longest acceptable cycle, s")
    ] = None,
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Log one durability cycle by hand (starts a campaign when --campaign is not given)."""
    with errors():
        service = open_service(db, user)
        if campaign is None:
            started = service.start_campaign(
                title,
                load_kg=load_kg,
                speed=speed,
                criteria=DurabilityCriteria(
                    cycles_required=cycles_required, max_cycle_duration_s=max_duration
                ),
                hazards=hazard or (),
                controls=control or (),
                safety_functions=sf or (),
            )
            typer.echo(f"started campaign {started.id}: {started.title}")
            campaign = started.id
        record = service.add_cycle(
            campaign,
            duration,
            completed=not failed,
            number=number,
            peak_load_pct=peak_load,
            max_temperature_c=max_temp,
            note=note,
        )
    typer.echo(f"{record.id}: {record.summary()} — {record.result.value}")


@evidence_app.command("add-temperature")
def add_temperature(
    log: Annotated[
        str | None, typer.Option(help="temperature log EV id (omit to start one)")
    ] = None,
    control_unit: Annotated[float | None, typer.Option(help="control-unit temperature, °C")] = None,
    driver: Annotated[
        list[float] | None, typer.Option(help="driver temperature, °C (repeatable: L, R, sub)")
    ] = None,
    cycle: Annotated[int | None, typer.Option(help="at this cycle")] = None,
    time_s: Annotated[float | None, typer.Option(help="at this time into the run, s")] = None,
    campaign: Annotated[str | None, typer.Option(help="new log: of this campaign")] = None,
    limit: Annotated[float, typer.Option(help="new log: highest acceptable, °C")] = 40.0,
    title: Annotated[str, typer.Option(help="new log: title")] = "Temperature log",
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Log one temperature reading by hand (starts a log when --log is not given)."""
    if control_unit is None and not driver:
        fail("--control-unit or --driver: give at least one temperature", ExitCode.BAD_INPUT)
    with errors():
        service = open_service(db, user)
        if log is None:
            started = service.start_temperature_log(
                title,
                campaign=campaign,
                limit_c=limit,
                hazards=hazard or (),
                controls=control or (),
                safety_functions=sf or (),
            )
            typer.echo(f"started temperature log {started.id}: {started.title}")
            log = started.id
        record = service.add_temperature(
            log, control_unit_c=control_unit, drivers_c=driver or (), cycle=cycle, time_s=time_s
        )
    typer.echo(f"{record.id}: {record.summary()} — {record.result.value}")


@evidence_app.command("add-document")
def add_document(
    title: Annotated[str, typer.Argument(help="what the document is")],
    doc_type: Annotated[
        str, typer.Option("--type", help="meeting, inspection, review, test-report or other")
    ] = "other",
    date: Annotated[str, typer.Option(help="date, e.g. 2026-12-01")] = "",
    reference: Annotated[str, typer.Option(help="file, URL or archive reference")] = "",
    summary: Annotated[str, typer.Option(help="what it found")] = "",
    failed: Annotated[bool, typer.Option("--failed", help="it found the measure lacking")] = False,
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Enter a document by hand: a risk assessment meeting, an inspection, a report."""
    allowed = ("meeting", "inspection", "review", "test-report", "other")
    if doc_type not in allowed:
        fail(f"--type {doc_type}: expected one of {', '.join(allowed)}", ExitCode.BAD_INPUT)
    kind: DocumentType = doc_type  # type: ignore[assignment]
    with errors():
        record = open_service(db, user).add_document(
            title,
            document_type=kind,
            date=date,
            reference=reference,
            summary=summary,
            result=Result.FAIL if failed else Result.PASS,
            hazards=hazard or (),
            controls=control or (),
            safety_functions=sf or (),
        )
    typer.echo(f"{record.id}: {record.title} — {record.result.value}")


@evidence_app.command("link")
def link(
    evidence_id: Annotated[str, typer.Argument(help="EV-0001")],
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Say what an existing record supports (hazards, controls, safety functions)."""
    if not (hazard or control or sf):
        fail("give --hazard, --control or --sf", ExitCode.BAD_INPUT)
    with errors():
        record = open_service(db, user).link(
            evidence_id, hazards=hazard or (), controls=control or (), safety_functions=sf or ()
        )
    typer.echo(_line(record))


@evidence_app.command("import-journal")
def import_journal_cmd(
    source: Annotated[str, typer.Argument(help="journal URL or SQLite file")],
    cycles_required: Annotated[int, typer.Option(help="cycles a campaign needs to pass")] = 150,
    temperature_limit: Annotated[float, typer.Option(help="highest acceptable, °C")] = 40.0,
    software_version: Annotated[
        str | None, typer.Option(help="version the journal came from (default: running)")
    ] = None,
    config_hash: Annotated[
        str | None, typer.Option(help="supervisor configuration hash of the run")
    ] = None,
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Import a supervisor journal: per run a durability campaign and a temperature log."""
    from safetycase.evidence_import import Links, import_journal

    with errors():
        service = open_service(db, user)
        summary = import_journal(
            service,
            source,
            cycles_required=cycles_required,
            temperature_limit_c=temperature_limit,
            software_version=software_version,
            config_hash=config_hash,
            links=Links(tuple(hazard or ()), tuple(control or ()), tuple(sf or ())),
        )
    typer.echo(summary.describe())


@evidence_app.command("import-verification")
def import_verification_cmd(
    path: Annotated[Path, typer.Argument(help="riseguard-supervisor verify --json output")],
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Import a verification campaign: one record per safety function."""
    from safetycase.evidence_import import Links, import_verification

    with errors():
        service = open_service(db, user)
        summary = import_verification(
            service, path, Links(tuple(hazard or ()), tuple(control or ()), ())
        )
    typer.echo(summary.describe())


@evidence_app.command("import-evaluation")
def import_evaluation_cmd(
    path: Annotated[Path, typer.Argument(help="riseguard evaluate --json output")],
    limit_pct: Annotated[float, typer.Option(help="acceptable median error, % of movement")] = 5.0,
    condition: Annotated[str, typer.Option(help="e.g. '10 kg, speed 5'")] = "",
    hazard: HazardLinks = None,
    control: ControlLinks = None,
    sf: SfLinks = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Import a trajectory reproduction evaluation."""
    from safetycase.evidence_import import Links, import_reproduction

    with errors():
        service = open_service(db, user)
        summary = import_reproduction(
            service,
            path,
            limit_pct=limit_pct,
            condition=condition,
            links=Links(tuple(hazard or ()), tuple(control or ()), tuple(sf or ())),
        )
    typer.echo(summary.describe())


@evidence_app.command("run-verification")
def run_verification_cmd(
    runs: Annotated[int, typer.Option(min=1, help="fault-injection runs per safety function")] = 20,
    seed: Annotated[int, typer.Option(help="random seed of the campaign")] = 0,
    config: Annotated[Path | None, typer.Option(help="supervisor settings TOML")] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Run the supervisor's verification campaign against the simulated plant and import it."""
    from safetycase.campaigns import run_verification
    from supervisor.cli_format import progress_on_stderr

    with errors():  # a bad settings file is a SettingsError: exit 2
        service = open_service(db, user)
        with progress_on_stderr("verification") as report:
            summary, result = run_verification(
                service, runs=runs, seed=seed, config=config, progress=report
            )
    for rec in result.get("records", []):
        typer.echo(
            f"{rec.get('safety_function', '?'):<13} {rec.get('passes')}/{rec.get('runs')} passed"
        )
    typer.echo(summary.describe())


@evidence_app.command("plot")
def plot(
    out: Annotated[Path, typer.Option(help="folder for the PNG files")] = Path("."),
    campaign: Annotated[str | None, typer.Option(help="only this campaign and its logs")] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Draw coverage per hazard, cycle durations per campaign and temperatures per log (PNG)."""
    from safetycase.figures.evidence import write_evidence_figures

    with errors():
        service = open_service(db, user)
        if campaign is not None:
            service.get(campaign)
        paths = write_evidence_figures(service, out, campaign)
    for path in paths:
        typer.echo(f"wrote {path}")
