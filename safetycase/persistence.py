"""Storage of the evidence: SQLAlchemy ORM tables in the register's database, and migrations.

The only module of `safetycase` that knows tables. It reuses the register's URL resolution and
engines (`hazards.persistence`) and keeps its own Alembic scripts and version table
(`alembic_version_safetycase`). `EvidenceStore` converts rows ↔ domain records.
"""

from __future__ import annotations

import json
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from pydantic import TypeAdapter
from sqlalchemy import Engine, ForeignKey, Integer, String, Text, func, select, text
from sqlalchemy.engine import Connection
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column

from hazards.persistence import script_heads, write_engine
from hazards.repository import canonical
from safetycase.evidence import (
    CycleEntry,
    Details,
    DurabilityDetails,
    Evidence,
    EvidenceDraft,
    Result,
    TemperatureDetails,
    TemperatureReading,
    stored_control_ref,
)

VERSION_TABLE = "alembic_version_safetycase"
MIGRATIONS = Path(__file__).resolve().parent / "migrations"
_DETAILS: TypeAdapter[Details] = TypeAdapter(Details)


class Base(DeclarativeBase):
    """Declarative base of the safety case's tables (all prefixed `sc_`)."""


class EvidenceRow(Base):
    """An evidence record: searchable columns plus its details as JSON (cycles/readings apart)."""

    __tablename__ = "sc_evidence"

    id: Mapped[str] = mapped_column(String(16), primary_key=True)
    number: Mapped[int] = mapped_column(Integer, unique=True)
    kind: Mapped[str] = mapped_column(String(16), index=True)
    title: Mapped[str] = mapped_column(Text)
    result: Mapped[str] = mapped_column(String(8))
    software_version: Mapped[str] = mapped_column(String(64))
    config_hash: Mapped[str] = mapped_column(String(64))
    safety_functions: Mapped[str] = mapped_column(Text)  # JSON list
    hazards: Mapped[str] = mapped_column(Text)  # JSON list
    controls: Mapped[str] = mapped_column(Text)  # JSON list
    source: Mapped[str] = mapped_column(String(255), unique=True)
    observed_at: Mapped[str] = mapped_column(String(40))
    recorded_by: Mapped[str] = mapped_column(String(128))
    recorded_at: Mapped[str] = mapped_column(String(40))
    details: Mapped[str] = mapped_column(Text)


class CycleRow(Base):
    """One cycle of a durability campaign (its number is unique within the campaign)."""

    __tablename__ = "sc_cycles"

    evidence_id: Mapped[str] = mapped_column(
        String(16), ForeignKey("sc_evidence.id", ondelete="CASCADE"), primary_key=True
    )
    number: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    data: Mapped[str] = mapped_column(Text)


class TemperatureRow(Base):
    """One reading of a temperature log, in the order it was entered."""

    __tablename__ = "sc_temperatures"

    evidence_id: Mapped[str] = mapped_column(
        String(16), ForeignKey("sc_evidence.id", ondelete="CASCADE"), primary_key=True
    )
    position: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    data: Mapped[str] = mapped_column(Text)


class SafetyFunctionRow(Base):
    """A safety function's requirements record: its JSON, revision and who changed it last."""

    __tablename__ = "sc_safety_functions"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    revision: Mapped[int] = mapped_column(Integer)
    data: Mapped[str] = mapped_column(Text)
    updated_by: Mapped[str] = mapped_column(String(128))
    updated_at: Mapped[str] = mapped_column(String(40))


class FmeaSheetRow(Base):
    """The FMEA worksheet of the register: its revision (every change adds one) and method."""

    __tablename__ = "sc_fmea_sheets"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    revision: Mapped[int] = mapped_column(Integer)
    method: Mapped[str] = mapped_column(String(64))
    updated_by: Mapped[str] = mapped_column(String(128))
    updated_at: Mapped[str] = mapped_column(String(40))


class FmeaModeRow(Base):
    """One failure mode (a worksheet row) as JSON, its place in the sheet, its last change."""

    __tablename__ = "sc_fmea_modes"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    sheet: Mapped[str] = mapped_column(String(32), ForeignKey("sc_fmea_sheets.id"), index=True)
    position: Mapped[int] = mapped_column(Integer)
    data: Mapped[str] = mapped_column(Text)
    revision: Mapped[int] = mapped_column(Integer)  # the sheet revision of its last change
    updated_by: Mapped[str] = mapped_column(String(128))
    updated_at: Mapped[str] = mapped_column(String(40))


class FmeaSignatureRow(Base):
    """A signed review or acceptance of a worksheet revision (hazards' Signature as JSON)."""

    __tablename__ = "sc_fmea_signatures"

    sheet: Mapped[str] = mapped_column(
        String(32), ForeignKey("sc_fmea_sheets.id"), primary_key=True
    )
    position: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    data: Mapped[str] = mapped_column(Text)


class FaultTreeRow(Base):
    """A fault tree of the safety case: its Open-PSA MEF XML, top gate and hazards (JSON)."""

    __tablename__ = "sc_fault_trees"

    name: Mapped[str] = mapped_column(String(128), primary_key=True)
    position: Mapped[int] = mapped_column(Integer)
    xml: Mapped[str] = mapped_column(Text)
    top: Mapped[str | None] = mapped_column(String(128), nullable=True)
    hazards: Mapped[str] = mapped_column(Text)  # JSON list of hazard ids
    revision: Mapped[int] = mapped_column(Integer)
    updated_by: Mapped[str] = mapped_column(String(128))
    updated_at: Mapped[str] = mapped_column(String(40))


def _alembic_config(connection: Connection) -> Config:
    """Alembic configured in code: this package's scripts and version table, a live connection."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    config.attributes["connection"] = connection
    return config


def schema_is_current(engine: Engine) -> bool:
    """Whether the evidence tables exist at the newest migration."""
    with engine.connect() as conn:
        context = MigrationContext.configure(conn, opts={"version_table": VERSION_TABLE})
        current = context.get_current_heads()
    return set(current) == script_heads(MIGRATIONS)


def migrate(engine: Engine) -> None:
    """Bring the evidence tables to the newest migration (serialised against other processes)."""
    if schema_is_current(engine):
        return
    with write_engine(engine).begin() as conn:
        if conn.dialect.name == "postgresql":
            conn.execute(text("SELECT pg_advisory_xact_lock(4711015)"))
        command.upgrade(_alembic_config(conn), "head")


class EvidenceStore:
    """One session's evidence reads and writes; `running` decides which records are stale."""

    def __init__(self, session: Session, running: str) -> None:
        self.session = session
        self.running = running

    def next_id(self) -> tuple[str, int]:
        """The next free evidence id and number (`EV-0001`, 1)."""
        number = int(self.session.execute(select(func.max(EvidenceRow.number))).scalar() or 0) + 1
        return f"EV-{number:04d}", number

    def by_source(self, source: str) -> Evidence | None:
        """The record imported from this source key, or None."""
        row = self.session.execute(
            select(EvidenceRow).where(EvidenceRow.source == source)
        ).scalar_one_or_none()
        return self._record(row) if row is not None else None

    def get(self, evidence_id: str) -> Evidence | None:
        """The record with this id, or None."""
        row = self.session.get(EvidenceRow, evidence_id)
        return self._record(row) if row is not None else None

    def all(self, kind: str | None = None) -> list[Evidence]:
        """Every record (optionally of one kind), by number."""
        query = select(EvidenceRow).order_by(EvidenceRow.number)
        if kind is not None:
            query = query.where(EvidenceRow.kind == kind)
        rows = list(self.session.execute(query).scalars())
        cycles: dict[str, list[CycleEntry]] = {}
        for c in self.session.execute(select(CycleRow).order_by(CycleRow.number)).scalars():
            cycles.setdefault(c.evidence_id, []).append(CycleEntry.model_validate_json(c.data))
        readings: dict[str, list[TemperatureReading]] = {}
        for t in self.session.execute(
            select(TemperatureRow).order_by(TemperatureRow.position)
        ).scalars():
            readings.setdefault(t.evidence_id, []).append(
                TemperatureReading.model_validate_json(t.data)
            )
        return [self._record(r, cycles.get(r.id, []), readings.get(r.id, [])) for r in rows]

    def insert(
        self, draft: EvidenceDraft, result: Result, user: str, at: str, source: str
    ) -> Evidence:
        """Store a new record (cycles and readings into their tables); returns it with its id."""
        evidence_id, number = self.next_id()
        details = draft.details
        head = details.model_dump(mode="json")
        head.pop("cycles", None)
        head.pop("readings", None)
        self.session.add(
            EvidenceRow(
                id=evidence_id,
                number=number,
                kind=details.kind,
                title=draft.title,
                result=result.value,
                software_version=draft.software_version,
                config_hash=draft.config_hash,
                safety_functions=canonical(list(draft.safety_functions)),
                hazards=canonical(list(draft.hazards)),
                controls=canonical(list(draft.controls)),
                source=source,
                observed_at=draft.observed_at,
                recorded_by=user,
                recorded_at=at,
                details=canonical(head),
            )
        )
        self.session.flush()
        if isinstance(details, DurabilityDetails):
            for cycle in details.cycles:
                self.add_cycle(evidence_id, cycle)
        if isinstance(details, TemperatureDetails):
            for reading in details.readings:
                self.add_reading(evidence_id, reading)
        record = self.get(evidence_id)
        assert record is not None
        return record

    def add_cycle(self, evidence_id: str, cycle: CycleEntry) -> None:
        """Store one cycle of a campaign."""
        self.session.add(
            CycleRow(
                evidence_id=evidence_id, number=cycle.number, data=canonical(cycle.model_dump())
            )
        )
        self.session.flush()

    def has_cycle(self, evidence_id: str, number: int) -> bool:
        """Whether the campaign holds a cycle with this number."""
        return self.session.get(CycleRow, (evidence_id, number)) is not None

    def add_reading(self, evidence_id: str, reading: TemperatureReading) -> None:
        """Append one reading to a temperature log."""
        last = self.session.execute(
            select(func.max(TemperatureRow.position)).where(
                TemperatureRow.evidence_id == evidence_id
            )
        ).scalar()
        self.session.add(
            TemperatureRow(
                evidence_id=evidence_id,
                position=int(last or 0) + 1,
                data=canonical(reading.model_dump()),
            )
        )
        self.session.flush()

    def set_result(self, evidence_id: str, result: Result) -> None:
        """Store a record's re-judged verdict."""
        row = self.session.get(EvidenceRow, evidence_id)
        if row is not None:
            row.result = result.value
            self.session.flush()

    def set_links(
        self,
        evidence_id: str,
        safety_functions: tuple[str, ...],
        hazards: tuple[str, ...],
        controls: tuple[str, ...],
    ) -> None:
        """Replace what a record supports."""
        row = self.session.get(EvidenceRow, evidence_id)
        if row is not None:
            row.safety_functions = canonical(list(safety_functions))
            row.hazards = canonical(list(hazards))
            row.controls = canonical(list(controls))
            self.session.flush()

    def _record(
        self,
        row: EvidenceRow,
        cycles: list[CycleEntry] | None = None,
        readings: list[TemperatureReading] | None = None,
    ) -> Evidence:
        data = json.loads(row.details)
        if row.kind == "durability":
            if cycles is None:
                cycles = [
                    CycleEntry.model_validate_json(c.data)
                    for c in self.session.execute(
                        select(CycleRow)
                        .where(CycleRow.evidence_id == row.id)
                        .order_by(CycleRow.number)
                    ).scalars()
                ]
            data["cycles"] = [c.model_dump() for c in cycles]
        if row.kind == "temperature":
            if readings is None:
                readings = [
                    TemperatureReading.model_validate_json(t.data)
                    for t in self.session.execute(
                        select(TemperatureRow)
                        .where(TemperatureRow.evidence_id == row.id)
                        .order_by(TemperatureRow.position)
                    ).scalars()
                ]
            data["readings"] = [r.model_dump() for r in readings]
        return Evidence(
            id=row.id,
            title=row.title,
            details=_DETAILS.validate_python(data),
            software_version=row.software_version,
            config_hash=row.config_hash,
            safety_functions=tuple(json.loads(row.safety_functions)),
            hazards=tuple(json.loads(row.hazards)),
            controls=tuple(stored_control_ref(c) for c in json.loads(row.controls)),
            source=row.source,
            observed_at=row.observed_at,
            result=Result(row.result),
            recorded_by=row.recorded_by,
            recorded_at=row.recorded_at,
            stale=row.software_version != self.running,
        )
