"""Importers of evidence: the supervisor's journal, `riseguard-supervisor verify --json`, and
`riseguard evaluate --json` (trajectory reproduction). Each yields drafts keyed by a source key,
so importing the same run twice creates nothing new (a campaign gains only its new cycles).

Bad input raises `InvalidEvidence` naming the file and the record or field; nothing is written.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from sqlalchemy import create_engine, inspect, text
from sqlalchemy.exc import SQLAlchemyError

from safetycase.errors import InvalidEvidence
from safetycase.evidence import (
    CycleEntry,
    DurabilityCriteria,
    DurabilityDetails,
    EvidenceDraft,
    RecoveryDetails,
    ReproductionDetails,
    TemperatureDetails,
    TemperatureReading,
    VerificationDetails,
    running_version,
)
from safetycase.evidence_service import EvidenceService, ImportSummary, validated

UNSTAMPED = "unstamped"


@dataclass(frozen=True)
class Links:
    """What imported records support, besides what they name themselves."""

    hazards: tuple[str, ...] = ()
    controls: tuple[str, ...] = ()
    safety_functions: tuple[str, ...] = ()


def _digest(data: Any) -> str:
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def journal_url(source: str) -> str:
    """A journal's SQLAlchemy URL: given as a URL, or a SQLite file path (which must exist)."""
    if "://" in source:
        return source
    path = Path(source).expanduser()
    if not path.is_file():
        raise InvalidEvidence(f"{source}: no such journal file")
    return f"sqlite:///{path.resolve()}"


def _rows(conn: Any, table: str, where: str) -> list[dict[str, Any]]:
    try:
        result = conn.execute(text(f"SELECT * FROM {table} ORDER BY id"))
    except SQLAlchemyError as exc:
        raise InvalidEvidence(f"{where}: table {table}: cannot be read ({exc})") from None
    return [dict(r._mapping) for r in result]


def _number(row: Mapping[str, Any], field: str, where: str) -> float:
    value = row.get(field)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidEvidence(f"{where}: field {field}: expected a number, got {value!r}")
    return float(value)


Rows = list[dict[str, Any]]


def read_journal(
    source: str,
    *,
    cycles_required: int = 150,
    temperature_limit_c: float = 40.0,
    software_version: str | None = None,
    config_hash: str | None = None,
    links: Links = Links(),
) -> list[tuple[str, EvidenceDraft]]:
    """One durability campaign and one temperature log per run of a supervisor journal.

    Records carry the software version and configuration hash of their run (the journal's
    `runs` table); `software_version` / `config_hash` override them, and a journal without a
    stamp for a run (written before runs were stamped) falls back to the running version and
    `unstamped`.
    """
    tables, stamps = _journal_tables(source)
    drafts: list[tuple[str, EvidenceDraft]] = []
    for run, data in sorted(_by_run(source, tables).items()):
        run_stamp = stamps.get(run, {})
        stamped = _RunStamp(
            run=run,
            version=software_version or str(run_stamp.get("software_version") or running_version()),
            config_hash=config_hash or str(run_stamp.get("config_hash") or UNSTAMPED),
            links=links,
        )
        entries = [
            _cycle_entry(row, f"{source}: cycles row id {row.get('id')}") for row in data["cycles"]
        ]
        if entries:
            criteria = DurabilityCriteria(
                cycles_required=cycles_required, max_temperature_c=temperature_limit_c
            )
            drafts.append(_campaign_draft(source, stamped, entries, data["faults"], criteria))
        readings = _readings(source, data, entries)
        if readings:
            drafts.append(_temperature_draft(source, stamped, readings, temperature_limit_c))
    if not drafts:
        raise InvalidEvidence(f"{source}: the journal holds no cycles and no temperatures")
    return drafts


@dataclass(frozen=True)
class _RunStamp:
    """A journal run and what its records carry: version, configuration hash, links."""

    run: str
    version: str
    config_hash: str
    links: Links


def _journal_tables(source: str) -> tuple[dict[str, Rows], dict[str, dict[str, Any]]]:
    """The journal's cycles, temperatures and faults, and its runs' stamps by run id."""
    url = journal_url(source)
    try:
        engine = create_engine(url)
        tables = set(inspect(engine).get_table_names())
    except SQLAlchemyError as exc:
        raise InvalidEvidence(f"{source}: not a readable journal ({exc})") from None
    missing = {"cycles", "temperatures"} - tables
    if missing:
        raise InvalidEvidence(f"{source}: not a supervisor journal (no table {sorted(missing)[0]})")
    with engine.connect() as conn:
        read = {
            "cycles": _rows(conn, "cycles", source),
            "temperatures": _rows(conn, "temperatures", source),
            "faults": _rows(conn, "faults", source) if "faults" in tables else [],
        }
        stamps = {
            str(row.get("run_id")): row
            for row in (_rows(conn, "runs", source) if "runs" in tables else [])
        }
    engine.dispose()
    return read, stamps


def _by_run(source: str, tables: dict[str, Rows]) -> dict[str, dict[str, Rows]]:
    """The rows of each table grouped by run id (every row must name its run)."""
    runs: dict[str, dict[str, Rows]] = {}
    for kind, rows in tables.items():
        for row in rows:
            run = str(row.get("run_id") or "")
            if not run:
                raise InvalidEvidence(
                    f"{source}: {kind} row id {row.get('id')}: field run_id empty"
                )
            runs.setdefault(run, {"cycles": [], "temperatures": [], "faults": []})[kind].append(row)
    return runs


def _cycle_entry(row: Mapping[str, Any], where: str) -> CycleEntry:
    """A journal `cycles` row as a durability cycle (the highest of the three axes' loads)."""
    try:
        return CycleEntry(
            number=int(row["number"]),
            duration_s=_number(row, "duration_s", where),
            completed=bool(row["completed"]),
            load_kg=_number(row, "load_kg", where),
            speed=int(row["speed"]),
            peak_load_pct=max(
                _number(row, f"peak_load_{axis}_pct", where) for axis in ("left", "right", "sub")
            ),
            max_temperature_c=_number(row, "max_temperature_c", where),
            at=str(row.get("recorded_at") or ""),
        )
    except (KeyError, ValueError, TypeError, ValidationError) as exc:
        raise InvalidEvidence(f"{where}: {exc}") from None


def _campaign_draft(
    source: str,
    stamped: _RunStamp,
    entries: list[CycleEntry],
    faults: Rows,
    criteria: DurabilityCriteria,
) -> tuple[str, EvidenceDraft]:
    """A run's durability campaign (its faults' safety functions named in the title)."""
    run = stamped.run
    key = f"journal:{run}:durability"
    first = entries[0]
    faults_note = (
        f", {len(faults)} fault(s): "
        + ", ".join(sorted({str(f.get("safety_function")) for f in faults}))
        if faults
        else ""
    )
    return (
        key,
        validated(
            EvidenceDraft,
            f"{source}: run {run}",
            title=f"Durability campaign, journal run {run}{faults_note}",
            details=DurabilityDetails(
                load_kg=round(first.load_kg or 0.0, 1),
                speed=first.speed or 1,
                criteria=criteria,
                cycles=tuple(entries),
            ),
            software_version=stamped.version,
            config_hash=stamped.config_hash,
            hazards=stamped.links.hazards,
            controls=stamped.links.controls,
            safety_functions=stamped.links.safety_functions,
            source=key,
            observed_at=first.at,
        ),
    )


def _readings(
    source: str, data: dict[str, Rows], entries: list[CycleEntry]
) -> list[TemperatureReading]:
    """A run's temperature readings, each at the cycle under way when it was taken."""
    starts = sorted(
        (_number(row, "started_at_s", f"{source}: cycles row id {row.get('id')}"), e.number)
        for row, e in zip(data["cycles"], entries, strict=True)
    )
    readings: list[TemperatureReading] = []
    for row in data["temperatures"]:
        where = f"{source}: temperatures row id {row.get('id')}"
        at_s = _number(row, "time_s", where)
        cycle = max((n for start, n in starts if start <= at_s), default=0)
        drivers = tuple(
            _number(row, f"{axis}_c", where)
            for axis in ("left", "right", "sub")
            if row.get(f"{axis}_c") is not None
        )
        readings.append(
            TemperatureReading(
                cycle=cycle,
                time_s=at_s,
                control_unit_c=_number(row, "control_unit_c", where),
                drivers_c=drivers,
            )
        )
    return readings


def _temperature_draft(
    source: str, stamped: _RunStamp, readings: list[TemperatureReading], limit_c: float
) -> tuple[str, EvidenceDraft]:
    """A run's temperature log (control unit and the three drivers)."""
    run = stamped.run
    key = f"journal:{run}:temperature"
    return (
        key,
        validated(
            EvidenceDraft,
            f"{source}: run {run}",
            title=f"Temperature log (control unit, drivers L/R/sub), journal run {run}",
            details=TemperatureDetails(campaign=None, limit_c=limit_c, readings=tuple(readings)),
            software_version=stamped.version,
            config_hash=stamped.config_hash,
            hazards=stamped.links.hazards,
            controls=stamped.links.controls,
            safety_functions=stamped.links.safety_functions,
            source=key,
        ),
    )


def _load_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidEvidence(f"{path}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InvalidEvidence(f"{path}: not JSON ({exc})") from None


def verification_drafts(
    data: Any, where: str, links: Links = Links()
) -> list[tuple[str, EvidenceDraft]]:
    """One record per safety function of a `verify --json` object (`records` list), then one
    per fault kind of its recovery campaign (`recovery` list; absent in older documents)."""
    if not isinstance(data, dict):
        raise InvalidEvidence(f"{where}: expected a JSON object with `records`")
    records = data.get("records")
    if not isinstance(records, list) or not records:
        raise InvalidEvidence(f"{where}: field records: expected a non-empty list")
    recovery = data.get("recovery", [])
    if not isinstance(recovery, list):
        raise InvalidEvidence(f"{where}: field recovery: expected a list")
    run = _digest(data)
    return [
        *(
            _verification_draft(data, rec, f"{where}: records[{index}]", run, links)
            for index, rec in enumerate(records, start=1)
        ),
        *(
            _recovery_draft(data, rec, f"{where}: recovery[{index}]", run, links)
            for index, rec in enumerate(recovery, start=1)
        ),
    ]


_WORST = ("worst_detection_latency_s", "worst_reaction_latency_s", "worst_travel_after_stop_mm")


def _verification_draft(
    data: dict[str, Any], rec: Any, at: str, run: str, links: Links
) -> tuple[str, EvidenceDraft]:
    """One safety function's record (its version and hash, else the document's)."""
    if not isinstance(rec, dict):
        raise InvalidEvidence(f"{at}: expected an object")
    sf = rec.get("safety_function")
    rec_version = rec.get("software_version", data.get("software_version"))
    rec_stamp = rec.get("config_hash", data.get("config_hash"))
    for field, value in (
        ("safety_function", sf),
        ("software_version", rec_version),
        ("config_hash", rec_stamp),
    ):
        if not isinstance(value, str) or not value:
            raise InvalidEvidence(f"{at}: field {field}: expected a string")
    _check_runs(rec, at)
    worst = {field: _optional_number(rec, field, at) for field in _WORST}
    key = f"verify:{rec_version}:{rec_stamp}:{sf}:{run}"
    try:
        details = VerificationDetails(
            safety_function=str(sf),
            runs=int(rec["runs"]),
            passes=int(rec["passes"]),
            worst_detection_latency_s=worst["worst_detection_latency_s"],
            worst_reaction_latency_s=worst["worst_reaction_latency_s"],
            worst_travel_after_stop_mm=worst["worst_travel_after_stop_mm"],
            max_pulses_after_stop=rec.get("max_pulses_after_stop"),
            injections=tuple(str(k) for k in rec.get("injections") or ()),
            states_covered=rec.get("states_covered") or {},
        )
    except ValidationError as exc:
        raise InvalidEvidence(_first_field_error(exc, at)) from None
    title = f"Verification of {sf}: fault injection against the simulated plant"
    return key, _verify_draft(
        data, at, key, title, details, str(rec_version), str(rec_stamp), links
    )


def _recovery_draft(
    data: dict[str, Any], rec: Any, at: str, run: str, links: Links
) -> tuple[str, EvidenceDraft]:
    """One fault kind's recovery record, stamped with the document's version and hash."""
    if not isinstance(rec, dict):
        raise InvalidEvidence(f"{at}: expected an object")
    version, stamp = data.get("software_version"), data.get("config_hash")
    for field, value in (("software_version", version), ("config_hash", stamp)):
        if not isinstance(value, str) or not value:
            raise InvalidEvidence(f"{at}: field {field}: expected a string")
    for field in ("kind", "safety_function"):
        if not isinstance(rec.get(field), str):
            raise InvalidEvidence(f"{at}: field {field}: expected a string")
    _check_runs(rec, at)
    states = rec.get("states_covered") or []
    if not isinstance(states, list) or not all(isinstance(s, str) for s in states):
        raise InvalidEvidence(f"{at}: field states_covered: expected a list of state names")
    key = f"verify:{version}:{stamp}:recovery:{rec['kind']}:{run}"
    try:
        details = RecoveryDetails(
            fault_kind=rec["kind"],
            safety_function=rec["safety_function"],
            runs=rec["runs"],
            passes=rec["passes"],
            states_covered=tuple(states),
            worst_time_to_recover_s=_optional_number(rec, "worst_time_to_recover_s", at),
            worst_sync_error_during_recovery_mm=_optional_number(
                rec, "worst_sync_error_during_recovery_mm", at
            ),
        )
    except ValidationError as exc:
        raise InvalidEvidence(_first_field_error(exc, at)) from None
    title = (
        f"Recovery from {details.fault_kind} ({details.safety_function}'s stop) to the seat: "
        "the documented recovery against the simulated plant"
    )
    return key, _verify_draft(data, at, key, title, details, str(version), str(stamp), links)


def _check_runs(rec: Mapping[str, Any], at: str) -> None:
    """`runs` and `passes` are integers (not booleans)."""
    for field in ("runs", "passes"):
        value = rec.get(field)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidEvidence(f"{at}: field {field}: expected an integer, got {value!r}")


def _first_field_error(exc: ValidationError, at: str) -> str:
    first = exc.errors()[0]
    field = ".".join(str(p) for p in first["loc"])
    return f"{at}: field {field}: {first['msg']}"


def _verify_draft(
    data: Mapping[str, Any],
    at: str,
    key: str,
    title: str,
    details: VerificationDetails | RecoveryDetails,
    version: str,
    stamp: str,
    links: Links,
) -> EvidenceDraft:
    """A campaign record of verify's document, for the safety function it exercised."""
    return validated(
        EvidenceDraft,
        at,
        title=title,
        details=details,
        software_version=version,
        config_hash=stamp,
        safety_functions=(details.safety_function, *links.safety_functions),
        hazards=links.hazards,
        controls=links.controls,
        source=key,
        observed_at=str(data.get("generated_at") or ""),
    )


def _optional_number(rec: Mapping[str, Any], field: str, at: str) -> float | None:
    """A number field that may be absent or null."""
    value = rec.get(field)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidEvidence(f"{at}: field {field}: expected a number, got {value!r}")
    return float(value)


def read_verification(path: Path, links: Links = Links()) -> list[tuple[str, EvidenceDraft]]:
    """The records of a `riseguard-supervisor verify --json` output file."""
    return verification_drafts(_load_json(path), str(path), links)


def read_reproduction(
    path: Path, *, limit_pct: float = 5.0, condition: str = "", links: Links = Links()
) -> list[tuple[str, EvidenceDraft]]:
    """A `riseguard evaluate --json` output: median nearest distances against a % of movement."""
    data = _load_json(path)
    if not isinstance(data, dict):
        raise InvalidEvidence(f"{path}: expected a JSON object")
    errors: dict[str, float] = {}
    for field in (
        "knee_median_nearest_mm",
        "hip_median_nearest_mm",
        "knee_rmse_to_mean_mm",
        "hip_rmse_to_mean_mm",
    ):
        if field in data:
            errors[field.removesuffix("_mm")] = _number(data, field, str(path))
    if not errors:
        raise InvalidEvidence(f"{path}: field hip_median_nearest_mm: missing")
    total = _number(data, "total_movement_mm", str(path))
    limit = total * limit_pct / 100.0
    limits = {k: limit for k in errors if "median_nearest" in k}
    key = f"evaluate:{_digest(data)}"
    trials = data.get("trials")
    count = len(trials) if isinstance(trials, list) else 0
    return [
        (
            key,
            validated(
                EvidenceDraft,
                str(path),
                title=f"Trajectory reproduction, {count} trial(s) against {data.get('target', '?')}"
                f" (limit {limit_pct:g} % of {total:.0f} mm)",
                details=ReproductionDetails(
                    condition=condition, errors_mm=errors, limits_mm=limits
                ),
                hazards=links.hazards,
                controls=links.controls,
                safety_functions=links.safety_functions,
                source=key,
            ),
        )
    ]


def import_journal(service: EvidenceService, source: str, **options: Any) -> ImportSummary:
    """Import a supervisor journal (URL or SQLite file) in one transaction (idempotent)."""
    drafts = read_journal(source, **options)
    campaigns = {
        key: key.removesuffix(":temperature") + ":durability"
        for key, _draft in drafts
        if key.endswith(":temperature")
    }
    return service.import_records(source, drafts, campaigns)


def import_verification(
    service: EvidenceService, path: Path, links: Links = Links()
) -> ImportSummary:
    """Import a `verify --json` file in one transaction (idempotent)."""
    return service.import_records(str(path), read_verification(path, links))


def import_reproduction(service: EvidenceService, path: Path, **options: Any) -> ImportSummary:
    """Import a `riseguard evaluate --json` file in one transaction (idempotent)."""
    return service.import_records(str(path), read_reproduction(path, **options))
