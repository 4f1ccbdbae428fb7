"""`riseguard init`, `riseguard hazards …`, `riseguard users …`, `riseguard audit verify|log`.

A thin layer over `hazards.service`: every command takes `--db URL` (or `RISEGUARD_DB`) and
`--user NAME` (or `RISEGUARD_USER`, else the OS login). Exit codes (docs/cli.md): 0 done,
1 refused by the register (role, rule, stale revision, unknown id), 2 bad input, 3 audit trail
broken, 4 database unavailable.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import typer

from device.exit_codes import ExitCode
from hazards.anchor import format_head, parse_head, read_head_file
from hazards.hazard import (
    Control,
    ControlStep,
    Hazard,
    HazardCategory,
    HazardDraft,
    HazardStatus,
    LifecyclePhase,
    assess,
)
from hazards.limits import printable
from hazards.method import BandCode, RiskMethod, load_method
from hazards.repository import HazardFilter
from hazards.roles import Role
from hazards.seed import EXAMPLE_NOTE
from hazards.service import RegisterService, init_register, open_register
from safetycase.cli.exits import errors, fail
from safetycase.cli.tui import TuiDb, TuiUser

if TYPE_CHECKING:
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

# The same --db/--user as the main job's, which start-up builds from the light `tui` module.
DbOption = TuiDb
UserOption = TuiUser
RevOption = Annotated[
    int, typer.Option("--rev", min=1, help="the revision you read (see `hazards show`)")
]

hazards_app = typer.Typer(help="The risk register: list, show, add, edit, score, sign, sheets.")
users_app = typer.Typer(help="Users of the register and their roles.")
audit_app = typer.Typer(help="The hash-chained audit trail.")
baseline_app = typer.Typer(help="Baselines: the register frozen under a name, and diffs.")
keys_app = typer.Typer(help="Your Ed25519 signing key: reviews and acceptances are signed.")
register_app = typer.Typer(help="The register as a whole: the limits of the machine.")
limits_app = typer.Typer(help="Limits of the machine, intended use, foreseeable misuse.")
register_app.add_typer(limits_app, name="limits")


# Choices named in the help text, which wraps at words (the type column broke them mid-word).
CATEGORY_HELP = "category, one of: " + ", ".join(c.value for c in HazardCategory)
PHASE_HELP = "life-cycle phase, one of: " + ", ".join(p.value for p in LifecyclePhase)
STATUS_HELP = "review status, one of: " + ", ".join(s.value for s in HazardStatus)
STEP_HELP = "ISO 12100 step, one of: " + ", ".join(c.value for c in ControlStep)
TASK_HELP = "the task the person is doing (ISO 12100 §5.4)"
ZONE_HELP = "the hazard zone: where on or around the machine"
EVENT_HELP = "the hazardous event that can cause the harm"
SOURCES_HELP = "the data the estimate rests on (tests, field data, literature)"
UNCERTAINTY_HELP = "how uncertain those data are"
TaskOption = Annotated[str, typer.Option(help=TASK_HELP)]
ZoneOption = Annotated[str, typer.Option(help=ZONE_HELP)]
EventOption = Annotated[str, typer.Option(help=EVENT_HELP)]
SourcesOption = Annotated[str, typer.Option(help=SOURCES_HELP)]
UncertaintyOption = Annotated[str, typer.Option(help=UNCERTAINTY_HELP)]


def register(app: typer.Typer) -> None:
    """Add init, hazards, users and audit to the app."""
    app.command("init")(init)
    app.add_typer(hazards_app, name="hazards")
    app.add_typer(users_app, name="users")
    app.add_typer(audit_app, name="audit")
    app.add_typer(keys_app, name="keys")
    app.add_typer(baseline_app, name="baseline")
    app.add_typer(register_app, name="register")


def _open(db: str | None, user: str | None) -> RegisterService:
    """The register at `db` as `user`: only `init` creates one (a mistyped path is an error).

    In a terminal, signing asks for the key's passphrase; otherwise it reads the file
    RISEGUARD_PASSPHRASE_FILE names (or fails with one line).
    """
    service = open_register(db, user, create=False)
    service.passphrase = _passphrase
    return service


def _passphrase(name: str) -> bytes:
    """The passphrase of `name`'s key: from RISEGUARD_PASSPHRASE_FILE, else a prompt."""
    import getpass
    import os

    from hazards.signing import ENV_PASSPHRASE_FILE, passphrase_from_env

    if os.environ.get(ENV_PASSPHRASE_FILE) or not sys.stdin.isatty():
        return passphrase_from_env(name)
    return getpass.getpass(f"passphrase of {name}'s signing key: ").encode()


def _scores(method: RiskMethod, text: str | None, option: str) -> dict[str, int]:
    """`severity=3,frequency=2` (sheet column names or scale keys) → scores by scale key."""
    if not text:
        return {}
    scores: dict[str, int] = {}
    for part in text.split(","):
        name, sep, value = part.partition("=")
        name = name.strip()
        scale = next((s for s in method.scales if name in (s.column, s.key)), None)
        if not sep or scale is None or not value.strip().lstrip("-").isdigit():
            cols = ",".join(f"{s.column}=N" for s in method.scales)
            fail(f"{option} {text}: expected {cols} (scales of {method.id})", ExitCode.BAD_INPUT)
        score = int(value)
        if score not in scale.scores:
            fail(
                f"{option}: {scale.column} = {score} is not one of {scale.scores}",
                ExitCode.BAD_INPUT,
            )
        scores[scale.key] = score
    return scores


def _persons(text: str | None) -> list[str] | None:
    return [p.strip() for p in text.split(",") if p.strip()] if text else None


def _banner(service: RegisterService) -> None:
    if service.info().example:
        typer.echo(f"NOTE: {EXAMPLE_NOTE}.")


def _estimate_text(method: RiskMethod, scores: dict[str, int], risk: int, band: str) -> str:
    parts = " ".join(f"{s.key}={scores[s.key]}" for s in method.scales)
    return f"{parts}  R={risk} ({band})"


def _show_text(hazard: Hazard, method: RiskMethod) -> str:
    a = assess(hazard, method)
    initial = _estimate_text(method, hazard.initial.scores, a.initial.risk, a.initial.band)
    lines = [
        f"{hazard.id}  {hazard.title}",
        f"  revision {hazard.revision}, {hazard.status.value}; "
        f"changed by {hazard.updated_by} at {hazard.updated_at}",
        f"  hazard      {hazard.category.value}",
        f"  situation   {hazard.situation}",
        f"  harm        {hazard.harm}",
        f"  persons     {', '.join(p.value for p in hazard.persons)}",
        f"  phase       {hazard.phase.value}",
        *(
            f"  {label:<11} {value}"
            for label, value in (
                ("task", hazard.task),
                ("zone", hazard.hazard_zone),
                ("event", hazard.hazardous_event),
                ("data", hazard.data_sources),
                ("uncertainty", hazard.uncertainty),
            )
            if value
        ),
        f"  initial     {initial}",
        "  controls",
    ]
    if not hazard.controls:
        lines.append("    (none)")
    for c in hazard.controls:
        sf = f" [{c.safety_function}]" if c.safety_function else ""
        lines.append(f"    {c.id}  {c.step.value}{sf}: {c.description}")
        if c.verification:
            lines.append(f"       evidence: {c.verification}")
    if hazard.residual is not None and a.residual is not None:
        residual = _estimate_text(method, hazard.residual.scores, a.residual.risk, a.residual.band)
    else:
        residual = "(not estimated)"
    lines.append(f"  residual    {residual}")
    lines.append(f"  rationale   {hazard.rationale or '(none)'}")
    lines.append("  signatures")
    if not hazard.signatures:
        lines.append("    (none)")
    for s in hazard.signatures:
        comment = f": {s.comment}" if s.comment else ""
        lines.append(f"    r{s.revision} {s.meaning} by {s.signer} at {s.at}{comment}")
    return "\n".join(lines)


# --- init ---------------------------------------------------------------------------------


def init(
    db: DbOption = None,
    user: UserOption = None,
    empty: Annotated[bool, typer.Option("--empty", help="no example hazards")] = False,
    method: Annotated[
        str | None,
        typer.Option(
            "--method",
            help="risk method: care-robot-sheet, iso14971-5x5, or a .toml/.json method file",
        ),
    ] = None,
) -> None:
    """Create a register (seeded with the example register unless --empty); you become admin."""
    with errors():
        chosen = load_method(method) if method else None
        service = init_register(db, user, empty=empty, method=chosen)
        info = service.info()
        typer.echo(
            f"created {info.url}: method {info.method_id}, {info.hazards} hazards, "
            f"{service.user} is admin"
        )
        _banner(service)


# --- hazards ------------------------------------------------------------------------------


@hazards_app.command("list")
def list_hazards(
    db: DbOption = None,
    user: UserOption = None,
    band: Annotated[str | None, typer.Option(help="final band: low, alarp or intolerable")] = None,
    status: Annotated[HazardStatus | None, typer.Option(metavar="STATUS", help=STATUS_HELP)] = None,
    category: Annotated[
        HazardCategory | None, typer.Option("--hazard", metavar="CATEGORY", help=CATEGORY_HELP)
    ] = None,
    phase: Annotated[LifecyclePhase | None, typer.Option(metavar="PHASE", help=PHASE_HELP)] = None,
    sf: Annotated[str | None, typer.Option("--sf", help="safety function, e.g. SF-SYNC")] = None,
    search: Annotated[str | None, typer.Option(help="text anywhere in the hazard")] = None,
    pending: Annotated[bool, typer.Option(help="only hazards awaiting review")] = False,
    fmt: Annotated[Literal["table", "json"], typer.Option("--format")] = "table",
) -> None:
    """List hazards with initial and residual R and band, filtered."""
    if band is not None and band not in ("low", "alarp", "intolerable"):
        fail(f"--band {band}: expected low, alarp or intolerable", ExitCode.BAD_INPUT)
    with errors():
        service = _open(db, user)
        where = HazardFilter(
            band=_band(band),
            status=HazardStatus.OPEN if pending else status,
            category=category,
            phase=phase,
            safety_function=sf,
            text=search,
        )
        rows = service.list_hazards(where)
        if fmt == "json":
            typer.echo(json.dumps([r.to_json() for r in rows], indent=2, ensure_ascii=False))
            return
        _banner(service)
        typer.echo(f"{'id':<8} {'rev':>3} {'status':<17} {'initial':>14} {'residual':>14}  title")
        for r in rows:
            residual = f"{r.residual_risk} {r.residual_band}" if r.residual_risk else "—"
            initial = f"{r.initial_risk} {r.initial_band}"
            typer.echo(
                f"{r.id:<8} {r.revision:>3} {r.status.value:<17} {initial:>14} "
                f"{residual:>14}  {r.title}"
            )
        typer.echo(f"{len(rows)} hazard(s)")


def _band(text: str | None) -> BandCode | None:
    if text == "low":
        return "low"
    if text == "alarp":
        return "alarp"
    if text == "intolerable":
        return "intolerable"
    return None


@hazards_app.command("show")
def show(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    db: DbOption = None,
    user: UserOption = None,
    fmt: Annotated[Literal["text", "json"], typer.Option("--format")] = "text",
) -> None:
    """Show one hazard: both sheets (initial, residual), controls, signatures."""
    with errors():
        service = _open(db, user)
        hazard = service.get(hazard_id)
        if fmt == "json":
            a = assess(hazard, service.method)
            data = {**hazard.model_dump(mode="json"), "assessment": a.model_dump(mode="json")}
            typer.echo(json.dumps(data, indent=2, ensure_ascii=False))
        else:
            typer.echo(_show_text(hazard, service.method))


@hazards_app.command("history")
def history(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Every change and refusal about one hazard, from the audit trail."""
    with errors():
        for event in _open(db, user).history(hazard_id):
            detail = event.note or event.after
            typer.echo(printable(f"{event.describe()}  {detail[:160]}"))


@hazards_app.command("add")
def add(
    hazard_id: Annotated[str, typer.Argument(metavar="ID", help="e.g. HZ-016")],
    title: Annotated[str, typer.Option(help="short name of the hazard")],
    hazard: Annotated[
        HazardCategory, typer.Option("--hazard", metavar="CATEGORY", help=CATEGORY_HELP)
    ],
    score: Annotated[
        str,
        typer.Option(help="initial scores, e.g. severity=3,frequency=2,probability=2,avoidance=1"),
    ],
    db: DbOption = None,
    user: UserOption = None,
    situation: Annotated[str, typer.Option(help="hazardous situation")] = "",
    harm: Annotated[str, typer.Option(help="the harm that may result")] = "",
    persons: Annotated[str, typer.Option(help="comma-separated: user, caregiver, …")] = "user",
    phase: Annotated[
        LifecyclePhase, typer.Option(metavar="PHASE", help=PHASE_HELP)
    ] = LifecyclePhase.USE,
    residual: Annotated[str | None, typer.Option(help="residual scores, same form")] = None,
    rationale: Annotated[str, typer.Option(help="ALARP rationale")] = "",
    task: TaskOption = "",
    zone: ZoneOption = "",
    event: EventOption = "",
    data_sources: SourcesOption = "",
    uncertainty: UncertaintyOption = "",
) -> None:
    """Add a hazard (revision 1, open for review)."""
    with errors():
        service = _open(db, user)
        method = service.method
        data = {
            "id": hazard_id,
            "title": title,
            "category": hazard,
            "situation": situation,
            "harm": harm,
            "persons": _persons(persons) or ["user"],
            "phase": phase,
            "initial": {"scores": _scores(method, score, "--score")},
            "residual": {"scores": _scores(method, residual, "--residual")} if residual else None,
            "rationale": rationale,
            "task": task,
            "hazard_zone": zone,
            "hazardous_event": event,
            "data_sources": data_sources,
            "uncertainty": uncertainty,
        }
        try:
            draft = HazardDraft.model_validate(data)
            method.check(draft.initial.scores, "--score")
            if draft.residual is not None:
                method.check(draft.residual.scores, "--residual")
        except ValueError as exc:
            fail(_first_line(exc), ExitCode.BAD_INPUT)
        created = service.add(draft)
        typer.echo(f"added {created.id} revision {created.revision}")


def _first_line(exc: Exception) -> str:
    from pydantic import ValidationError

    if isinstance(exc, ValidationError):
        err = exc.errors()[0]
        return f"{'.'.join(str(p) for p in err['loc'])}: {err['msg']}"
    return str(exc).splitlines()[0]


@hazards_app.command("edit")
def edit(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    rev: RevOption,
    db: DbOption = None,
    user: UserOption = None,
    title: Annotated[str | None, typer.Option()] = None,
    hazard: Annotated[
        HazardCategory | None, typer.Option("--hazard", metavar="CATEGORY", help=CATEGORY_HELP)
    ] = None,
    situation: Annotated[str | None, typer.Option()] = None,
    harm: Annotated[str | None, typer.Option()] = None,
    persons: Annotated[str | None, typer.Option(help="comma-separated")] = None,
    phase: Annotated[LifecyclePhase | None, typer.Option(metavar="PHASE", help=PHASE_HELP)] = None,
    rationale: Annotated[str | None, typer.Option()] = None,
    task: Annotated[str | None, typer.Option(help=TASK_HELP)] = None,
    zone: Annotated[str | None, typer.Option(help=ZONE_HELP)] = None,
    event: Annotated[str | None, typer.Option(help=EVENT_HELP)] = None,
    data_sources: Annotated[str | None, typer.Option(help=SOURCES_HELP)] = None,
    uncertainty: Annotated[str | None, typer.Option(help=UNCERTAINTY_HELP)] = None,
) -> None:
    """Change text fields of a hazard; refused if someone changed it since revision --rev."""
    changes = {
        k: v
        for k, v in {
            "title": title,
            "category": hazard,
            "situation": situation,
            "harm": harm,
            "persons": _persons(persons),
            "phase": phase,
            "rationale": rationale,
            "task": task,
            "hazard_zone": zone,
            "hazardous_event": event,
            "data_sources": data_sources,
            "uncertainty": uncertainty,
        }.items()
        if v is not None
    }
    if not changes:
        fail("nothing to change: give at least one of --title, --hazard, …", ExitCode.BAD_INPUT)
    _write(db, user, lambda s: s.edit(hazard_id, rev, changes))


def _write(db: str | None, user: str | None, work: Callable[[RegisterService], Hazard]) -> None:
    with errors():
        result = work(_open(db, user))
        typer.echo(f"{result.id} is at revision {result.revision} ({result.status.value})")


@hazards_app.command("score")
def score(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    rev: RevOption,
    db: DbOption = None,
    user: UserOption = None,
    initial: Annotated[str | None, typer.Option(help="e.g. severity=3,probability=2")] = None,
    residual: Annotated[str | None, typer.Option(help="e.g. frequency=1")] = None,
) -> None:
    """Change initial and/or residual scores (unnamed scales keep their value)."""
    if not initial and not residual:
        fail("nothing to score: give --initial and/or --residual", ExitCode.BAD_INPUT)
    with errors():
        service = _open(db, user)
        first = _scores(service.method, initial, "--initial")
        second = _scores(service.method, residual, "--residual")
        result = service.score(hazard_id, rev, initial=first or None, residual=second or None)
        a = assess(result, service.method)
        final = a.residual or a.initial
        typer.echo(
            f"{result.id} is at revision {result.revision}: initial R={a.initial.risk} "
            f"({a.initial.band}), final R={final.risk} ({final.band})"
        )


@hazards_app.command("control")
def control(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    rev: RevOption,
    step: Annotated[ControlStep, typer.Option(metavar="STEP", help=STEP_HELP)],
    text: Annotated[str, typer.Option("--text", help="what the measure is")],
    db: DbOption = None,
    user: UserOption = None,
    sf: Annotated[str | None, typer.Option("--sf", help="safety function, e.g. SF-SYNC")] = None,
    evidence: Annotated[str, typer.Option(help="its verification evidence")] = "",
) -> None:
    """Add a risk control measure (kept in the three-step order)."""
    try:
        measure = Control(step=step, description=text, safety_function=sf, verification=evidence)
    except ValueError as exc:
        fail(
            f"--sf {sf}: expected a safety function ID like SF-SYNC ({_first_line(exc)})",
            ExitCode.BAD_INPUT,
        )
    _write(db, user, lambda s: s.add_control(hazard_id, rev, measure))


@hazards_app.command("review")
def review(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    rev: RevOption,
    db: DbOption = None,
    user: UserOption = None,
    changes_requested: Annotated[
        bool, typer.Option("--changes-requested", help="ask for changes (needs --comment)")
    ] = False,
    comment: Annotated[str, typer.Option()] = "",
) -> None:
    """Sign a review of revision --rev (never of your own change)."""
    if changes_requested and not comment.strip():
        fail("--changes-requested: say what should change with --comment", ExitCode.BAD_INPUT)
    meaning: Literal["reviewed", "changes-requested"] = (
        "changes-requested" if changes_requested else "reviewed"
    )
    _write(db, user, lambda s: s.review(hazard_id, rev, meaning, comment))


@hazards_app.command("accept")
def accept(
    hazard_id: Annotated[str, typer.Argument(metavar="ID")],
    rev: RevOption,
    db: DbOption = None,
    user: UserOption = None,
    comment: Annotated[str, typer.Option()] = "",
) -> None:
    """Sign the acceptance of revision --rev (ALARP needs a rationale; intolerable never)."""
    _write(db, user, lambda s: s.accept(hazard_id, rev, comment))


@hazards_app.command("import")
def import_sheet(
    file: Annotated[Path, typer.Argument(metavar="FILE", help=".csv, .xlsx or .json")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Import a sheet: every row is checked first; nothing is applied unless all are valid."""
    with errors():
        result = _open(db, user).import_file(file)
        typer.echo(
            f"imported {file}: {len(result.created)} created, {len(result.edited)} edited, "
            f"{len(result.restored)} restored, {len(result.unchanged)} unchanged"
            + ("; the limits of the machine updated" if result.limits else "")
        )


@hazards_app.command("export")
def export(
    fmt: Annotated[Literal["csv", "xlsx", "json"], typer.Option("--format")] = "csv",
    out: Annotated[Path | None, typer.Option("--out", help="file (default: stdout)")] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Export every field of every hazard (re-importable, byte-identical round trip)."""
    with errors():
        data = _open(db, user).export(fmt)
    if out is None:
        if fmt == "xlsx" and sys.stdout.isatty():
            fail("--format xlsx is binary: give --out FILE", ExitCode.BAD_INPUT)
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    tmp = out.with_name(out.name + ".part")
    try:
        tmp.write_bytes(data)
        tmp.replace(out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        fail(f"--out {out}: cannot write ({exc.strerror})", ExitCode.BAD_INPUT)
    typer.echo(f"wrote {out} ({len(data)} bytes)", err=True)


# --- users --------------------------------------------------------------------------------


@users_app.command("list")
def users_list(db: DbOption = None, user: UserOption = None) -> None:
    """Users and their roles."""
    with errors():
        for u in _open(db, user).users():
            typer.echo(f"{u.name:<20} {u.role.value:<9} added by {u.created_by} at {u.created_at}")


@users_app.command("add")
def users_add(
    name: Annotated[str, typer.Argument(metavar="NAME")],
    role: Annotated[Role, typer.Option(help="operator, engineer, reviewer or admin")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Add a user, or change their role (admin only)."""
    with errors():
        added = _open(db, user).add_user(name, role)
        typer.echo(f"{added.name} is {added.role.value}")


@users_app.command("remove")
def users_remove(
    name: Annotated[str, typer.Argument(metavar="NAME")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Remove a user (admin only; never the last admin); their signatures stay."""
    with errors():
        removed = _open(db, user).remove_user(name)
        typer.echo(f"{removed.name} removed (was {removed.role.value})")


# --- baselines ----------------------------------------------------------------------------


@baseline_app.command("create")
def baseline_create(
    name: Annotated[str, typer.Argument(metavar="NAME")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Freeze the register under NAME (reviewer/admin); its content hash goes into the chain."""
    with errors():
        info = _open(db, user).create_baseline(name)
    typer.echo(
        f"baseline {info.name}: {info.hazards} hazards, sha256 {info.content_hash}, "
        f"event #{info.seq}"
    )


@baseline_app.command("list")
def baseline_list(db: DbOption = None, user: UserOption = None) -> None:
    """The baselines, oldest first."""
    with errors():
        for b in _open(db, user).baselines():
            typer.echo(
                f"{b.name:<20} #{b.seq:<6} {b.hazards:>5} hazards  {b.content_hash[:16]}  "
                f"by {b.created_by} at {b.created_at}"
            )


@baseline_app.command("diff")
def baseline_diff(
    first: Annotated[str, typer.Argument(metavar="A")],
    second: Annotated[
        str | None, typer.Argument(metavar="[B]", help="default: the working register")
    ] = None,
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Hazards added, removed and changed from baseline A to B (scores, controls, signatures)."""
    with errors():
        lines = _open(db, user).diff_baselines(first, second)
    for line in lines:
        typer.echo(printable(line))
    typer.echo(f"{len(lines)} hazard(s) differ from {first} to {second or 'the working register'}")


# --- the machine's limits ------------------------------------------------------------------


@limits_app.command("show")
def limits_show(
    db: DbOption = None,
    user: UserOption = None,
    fmt: Annotated[Literal["text", "json"], typer.Option("--format")] = "text",
) -> None:
    """The limits of the machine (ISO 12100 §5.3): intended use, misuse, use, space, time;
    and the medical-device classification decision."""
    from hazards.machine import LIMIT_FIELDS, LIMIT_LABELS

    with errors():
        limits = _open(db, user).machine_limits()
    if fmt == "json":
        typer.echo(json.dumps(limits.model_dump(mode="json"), indent=2, ensure_ascii=False))
        return
    for name in LIMIT_FIELDS:
        typer.echo(printable(f"{LIMIT_LABELS[name]}: {getattr(limits, name) or '(not written)'}"))


@limits_app.command("edit")
def limits_edit(
    db: DbOption = None,
    user: UserOption = None,
    intended_use: Annotated[str | None, typer.Option(help="what the machine is for")] = None,
    misuse: Annotated[str | None, typer.Option(help="reasonably foreseeable misuse")] = None,
    use: Annotated[str | None, typer.Option(help="users, abilities, modes")] = None,
    space: Annotated[str | None, typer.Option(help="range of movement, room needed")] = None,
    time: Annotated[str | None, typer.Option(help="life limit, service intervals")] = None,
    classification: Annotated[
        str | None,
        typer.Option(
            help="medical-device classification decision: ISO 13482 or IEC 80601-2-78, why"
        ),
    ] = None,
) -> None:
    """Change some of the machine's limits (engineer or admin; logged in the audit trail)."""
    changes = {
        k: v
        for k, v in {
            "intended_use": intended_use,
            "foreseeable_misuse": misuse,
            "use": use,
            "space": space,
            "time": time,
            "classification": classification,
        }.items()
        if v is not None
    }
    if not changes:
        fail(
            "nothing to change: give --intended-use, --misuse, --use, --space, --time or "
            "--classification",
            ExitCode.BAD_INPUT,
        )
    with errors():
        limits = _open(db, user).set_machine_limits(changes)
    missing = limits.missing()
    typer.echo("limits saved" + (f"; still blank: {', '.join(missing)}" if missing else ""))


# --- keys ---------------------------------------------------------------------------------


def _own_key(service: RegisterService) -> Ed25519PrivateKey:
    """This user's private key from this computer (its passphrase from the file or a prompt)."""
    from hazards.signing import load_key

    return load_key(service.user, _passphrase)


@keys_app.command("create")
def keys_create(db: DbOption = None, user: UserOption = None) -> None:
    """Create your key pair (private key encrypted in your config folder) and register its
    public key with a proof of possession, as who you are to the system."""
    from hazards.signing import create_key, load_key

    with errors():
        service = _open(db, user)
        service.whoami()
        passphrase = _passphrase(service.user)
        if sys.stdin.isatty() and not os.environ.get("RISEGUARD_PASSPHRASE_FILE"):
            import getpass

            again = getpass.getpass("the same passphrase again: ").encode()
            if again != passphrase:
                fail("the two passphrases differ: nothing was created", ExitCode.BAD_INPUT)
        path, public = create_key(service.user, passphrase)
        try:
            service.register_key(load_key(service.user, lambda _name: passphrase))
        except Exception:
            path.unlink(missing_ok=True)  # a key the register refused is of no use
            raise
    typer.echo(f"wrote {path}; public key {public} registered for {service.user}")


@keys_app.command("confirm")
def keys_confirm(db: DbOption = None, user: UserOption = None) -> None:
    """Prove that you hold the key registered for you (one set before proofs existed)."""
    with errors():
        service = _open(db, user)
        registered = service.register_key(_own_key(service))
    typer.echo(f"public key {registered.public_key} confirmed for {service.user}")


@keys_app.command("rotate")
def keys_rotate(db: DbOption = None, user: UserOption = None) -> None:
    """Replace your key: a new pair, registered with the old key's signature; the old private
    key is kept beside it as NAME.pem.old."""
    from hazards.signing import create_key, key_path, load_key

    with errors():
        service = _open(db, user)
        old = _own_key(service)
        path = key_path(service.user)
        kept = path.with_suffix(".pem.old")
        path.replace(kept)
        passphrase = _passphrase(service.user)
        try:
            _path, public = create_key(service.user, passphrase)
            service.register_key(load_key(service.user, lambda _name: passphrase), old)
        except Exception:
            path.unlink(missing_ok=True)
            kept.replace(path)  # the register still holds the old key
            raise
    typer.echo(f"wrote {path}; public key {public} registered for {service.user}")


@keys_app.command("revoke")
def keys_revoke(
    name: Annotated[str, typer.Argument(metavar="NAME")],
    db: DbOption = None,
    user: UserOption = None,
) -> None:
    """Revoke a user's key (admin only: a lost key); they sign again after `keys create`."""
    with errors():
        _open(db, user).revoke_key(name)
    typer.echo(f"the key of {name} is revoked")


@keys_app.command("show")
def keys_show(db: DbOption = None, user: UserOption = None) -> None:
    """Print every user's registered public key (base64 of the raw 32 bytes)."""
    with errors():
        for u in _open(db, user).users():
            typer.echo(f"{u.name:<20} {u.public_key or '(no key)'}")


# --- audit --------------------------------------------------------------------------------


@audit_app.command("verify")
def verify(
    db: DbOption = None,
    user: UserOption = None,
    head: Annotated[
        str | None, typer.Option("--head", help="SEQ:HASH kept outside: must be on the chain")
    ] = None,
    against: Annotated[
        Path | None, typer.Option("--against", help="an audit pack folder (its head.json)")
    ] = None,
) -> None:
    """Recompute the hash chain and replay it against every table: exit 0 with the count, or 3
    naming the first broken record, the first row that disagrees, or a head not on the chain."""
    from safetycase.evidence_service import open_evidence

    with errors():
        anchors = [parse_head(head)] if head is not None else []
        if against is not None:
            anchors.append(read_head_file(against))
        service = open_evidence(db, user, create=False, seed=False)  # a check writes nothing
        report = service.verify()
        if not report.intact:
            fail(report.message, ExitCode.CHECK_FAILED)
        for seq, digest in anchors:
            problem = service.register.check_anchor(seq, digest)
            if problem is not None:
                fail(problem, ExitCode.CHECK_FAILED)
    pinned = "".join(f"; head #{seq} is on the chain" for seq, _ in anchors)
    typer.echo(report.message + pinned)


@audit_app.command("head")
def audit_head(db: DbOption = None, user: UserOption = None) -> None:
    """Print the chain head SEQ:HASH, to keep outside the database (`verify --head`)."""
    with errors():
        seq, digest = _open(db, user).head()
    typer.echo(format_head(seq, digest))


@audit_app.command("log")
def log(
    db: DbOption = None,
    user: UserOption = None,
    limit: Annotated[int, typer.Option(min=1, help="newest events to show")] = 20,
) -> None:
    """The newest events of the audit trail."""
    with errors():
        for event in _open(db, user).events(limit=limit):
            detail = event.note or event.after
            typer.echo(printable(f"{event.describe()}  {detail[:120]}"))
