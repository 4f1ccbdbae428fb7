"""The evidence service: what the CLI, the TUI and the importers call to add and list evidence.

`open_evidence(url, user)` opens the register (creating it seeded if missing, as the register
does) and the evidence tables next to it. Every write is one transaction serialised on the
register's audit chain and recorded in it (who, when, what); refusals are logged and raised.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError
from sqlalchemy.exc import IntegrityError, OperationalError
from sqlalchemy.orm import Session

from hazards.audit import AuditReport, utc_now
from hazards.errors import NotFound, PermissionDenied, StorageError
from hazards.persistence import write_engine
from hazards.replay import Replayed
from hazards.repository import Repository
from hazards.roles import Role
from hazards.service import RegisterService, open_register
from safetycase.errors import InvalidEvidence
from safetycase.evidence import (
    CycleEntry,
    DocumentDetails,
    DocumentType,
    DurabilityCriteria,
    DurabilityDetails,
    Evidence,
    EvidenceDraft,
    EvidenceKind,
    Result,
    TemperatureDetails,
    TemperatureReading,
    control_hazard,
    judge,
    running_version,
)
from safetycase.evidence_state import first_evidence_disagreement, record_state
from safetycase.persistence import EvidenceStore, migrate

T = TypeVar("T")
M = TypeVar("M", bound=BaseModel)

# Who may do what with evidence. Operators run the robot, so they log cycles and readings.
LOG = "log-measurement"
RECORD = "record-evidence"
IMPORT = "import-evidence"
EVIDENCE_PERMISSIONS: dict[str, frozenset[Role]] = {
    LOG: frozenset({Role.OPERATOR, Role.ENGINEER, Role.ADMIN}),
    RECORD: frozenset({Role.ENGINEER, Role.REVIEWER, Role.ADMIN}),
    IMPORT: frozenset({Role.ENGINEER, Role.ADMIN}),
}


class ImportSummary(BaseModel):
    """What an import did: records created, records extended (new cycles/readings), unchanged."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    created: tuple[str, ...] = ()
    extended: tuple[str, ...] = ()
    unchanged: tuple[str, ...] = ()

    def describe(self) -> str:
        """One line: how many of each, and the ids."""
        parts = []
        for name, ids in (
            ("created", self.created),
            ("extended", self.extended),
            ("unchanged", self.unchanged),
        ):
            if ids:
                parts.append(f"{len(ids)} {name} ({', '.join(ids)})")
        return f"{self.source}: " + ("; ".join(parts) if parts else "nothing to import")


class EvidenceService:
    """Evidence as seen by one user of a register: reads, checked writes, imports."""

    def __init__(self, register: RegisterService, running: str | None = None) -> None:
        self.register = register
        self.running = running or running_version()

    @property
    def user(self) -> str:
        """Who this service acts as."""
        return self.register.user

    @property
    def url(self) -> str:
        """The database URL (the register's)."""
        return self.register.url

    # --- sessions ----------------------------------------------------------------------

    @contextmanager
    def _read(self) -> Iterator[EvidenceStore]:
        with Session(self.register.engine) as session, session.begin():
            yield EvidenceStore(session, self.running)

    @contextmanager
    def _write(self) -> Iterator[tuple[Repository, EvidenceStore]]:
        try:
            with (
                Session(write_engine(self.register.engine), expire_on_commit=False) as session,
                session.begin(),
            ):
                repo = Repository(session)
                repo.lock()
                yield repo, EvidenceStore(session, self.running)
        except OperationalError as exc:
            raise StorageError(f"{self.url}: write failed: {exc.orig}") from None
        except IntegrityError as exc:
            raise StorageError(f"{self.url}: write refused by the database: {exc.orig}") from None

    def _checked(
        self, action: str, entity: str, work: Callable[[Repository, EvidenceStore], T]
    ) -> T:
        """Run a write as this user: role check, then the work; refusals logged and raised."""
        try:
            with self._write() as (repo, store):
                user = repo.user(self.user)
                if user is None:
                    raise PermissionDenied(
                        f"{self.user} is not a user of this register: an admin adds users with "
                        f"`riseguard users add NAME --role ROLE`"
                    )
                roles = EVIDENCE_PERMISSIONS[action]
                if user.role not in roles:
                    raise PermissionDenied(
                        f"{self.user} ({user.role.value}) may not {action}: "
                        f"{'/'.join(sorted(r.value for r in roles))} may"
                    )
                return work(repo, store)
        except (PermissionDenied, InvalidEvidence, NotFound) as exc:
            with self._write() as (repo, _store):
                repo.append(utc_now(), self.user, "refused", entity, note=f"{action}: {exc}")
            raise

    # --- reads -------------------------------------------------------------------------

    def verify(self) -> AuditReport:
        """The register's chain and replay check, and the safety case's tables (evidence,
        safety-function records, FMEA) against their events in the same snapshot: intact with
        a count, or the first record that disagrees."""
        from safetycase.fmea.store import first_fmea_disagreement
        from safetycase.fta.store import first_tree_disagreement
        from safetycase.sf_service import first_sf_disagreement

        def tables(session: Session, replayed: Replayed) -> str | None:
            return (
                first_evidence_disagreement(session, replayed)
                or first_sf_disagreement(session, replayed)
                or first_fmea_disagreement(session, replayed)
                or first_tree_disagreement(session, replayed)
            )

        return self.register.replay(tables)[0]

    def list_evidence(
        self,
        kind: EvidenceKind | None = None,
        *,
        hazard: str | None = None,
        safety_function: str | None = None,
        stale: bool | None = None,
    ) -> list[Evidence]:
        """Every record by id, narrowed by kind, hazard/control link, safety function, staleness."""
        self.register.whoami()
        with self._read() as store:
            records = store.all(kind.value if kind else None)
        if hazard is not None:
            records = [
                r
                for r in records
                if hazard in r.hazards or any(control_hazard(c) == hazard for c in r.controls)
            ]
        if safety_function is not None:
            records = [r for r in records if safety_function in r.safety_functions]
        if stale is not None:
            records = [r for r in records if r.stale == stale]
        return records

    def get(self, evidence_id: str) -> Evidence:
        """One record (NotFound if there is none)."""
        self.register.whoami()
        with self._read() as store:
            record = store.get(evidence_id)
        if record is None:
            raise NotFound(f"no evidence {evidence_id} in this register")
        return record

    # --- writes ------------------------------------------------------------------------

    def _insert(
        self, repo: Repository, store: EvidenceStore, draft: EvidenceDraft, source: str | None
    ) -> Evidence:
        now = utc_now()
        key = source or draft.source
        if not key:
            key = f"manual:{store.next_id()[0]}"
        record = store.insert(draft, judge(draft.details), self.user, now, key)
        repo.append(
            now,
            self.user,
            "evidence-add",
            f"evidence:{record.id}",
            None,
            None,
            {
                "kind": record.kind.value,
                "title": record.title,
                "result": record.result.value,
                "software_version": record.software_version,
                "config_hash": record.config_hash,
                "source": record.source,
                "supports": [*record.safety_functions, *record.hazards, *record.controls],
                "state": record_state(store.session, record.id),
            },
        )
        return record

    def add(self, draft: EvidenceDraft, source: str | None = None) -> Evidence:
        """Store a new record of any kind (its verdict judged from its details)."""
        action = IMPORT if source else RECORD
        return self._checked(action, "evidence", lambda r, s: self._insert(r, s, draft, source))

    def add_document(
        self,
        title: str,
        *,
        document_type: DocumentType = "other",
        date: str = "",
        reference: str = "",
        summary: str = "",
        result: Result = Result.PASS,
        hazards: Iterable[str] = (),
        controls: Iterable[str] = (),
        safety_functions: Iterable[str] = (),
    ) -> Evidence:
        """Enter a document by hand: a risk assessment meeting, an inspection, a report."""
        draft = self._draft(
            title=title,
            details=DocumentDetails(
                document_type=document_type,
                date=date,
                reference=reference,
                summary=summary,
                result=result,
            ),
            hazards=tuple(hazards),
            controls=tuple(controls),
            safety_functions=tuple(safety_functions),
        )
        return self._checked(RECORD, "evidence", lambda r, s: self._insert(r, s, draft, None))

    def start_campaign(
        self,
        title: str,
        *,
        load_kg: float,
        speed: int,
        criteria: DurabilityCriteria | None = None,
        hazards: Iterable[str] = (),
        controls: Iterable[str] = (),
        safety_functions: Iterable[str] = (),
    ) -> Evidence:
        """Start a durability campaign (cycles are added to it one by one)."""
        draft = self._draft(
            title=title,
            details=DurabilityDetails(
                load_kg=load_kg, speed=speed, criteria=criteria or DurabilityCriteria()
            ),
            hazards=tuple(hazards),
            controls=tuple(controls),
            safety_functions=tuple(safety_functions),
        )
        return self._checked(LOG, "evidence", lambda r, s: self._insert(r, s, draft, None))

    def add_cycle(
        self,
        campaign_id: str,
        duration_s: float,
        *,
        completed: bool = True,
        number: int | None = None,
        peak_load_pct: float | None = None,
        max_temperature_c: float | None = None,
        note: str = "",
    ) -> Evidence:
        """Log one durability cycle by hand (numbered after the last one unless given)."""

        def work(repo: Repository, store: EvidenceStore) -> Evidence:
            campaign = self._kind(store, campaign_id, DurabilityDetails)
            details = campaign.details
            assert isinstance(details, DurabilityDetails)
            n = (
                number
                if number is not None
                else max((c.number for c in details.cycles), default=0) + 1
            )
            if store.has_cycle(campaign_id, n):
                raise InvalidEvidence(f"{campaign_id}: cycle {n} is logged already")
            cycle = validated(
                CycleEntry,
                f"{campaign_id} cycle {n}",
                number=n,
                duration_s=duration_s,
                completed=completed,
                load_kg=details.load_kg,
                speed=details.speed,
                peak_load_pct=peak_load_pct,
                max_temperature_c=max_temperature_c,
                at=utc_now(),
                note=note,
            )
            store.add_cycle(campaign_id, cycle)
            return self._rejudge(repo, store, campaign_id, "cycle", cycle.model_dump(mode="json"))

        return self._checked(LOG, f"evidence:{campaign_id}", work)

    def start_temperature_log(
        self,
        title: str,
        *,
        campaign: str | None = None,
        limit_c: float = 40.0,
        hazards: Iterable[str] = (),
        controls: Iterable[str] = (),
        safety_functions: Iterable[str] = ("SF-THERMAL",),
    ) -> Evidence:
        """Start a temperature log (optionally of a durability campaign) with its limit."""

        def work(repo: Repository, store: EvidenceStore) -> Evidence:
            if campaign is not None:
                self._kind(store, campaign, DurabilityDetails)
            draft = self._draft(
                title=title,
                details=TemperatureDetails(campaign=campaign, limit_c=limit_c),
                hazards=tuple(hazards),
                controls=tuple(controls),
                safety_functions=tuple(safety_functions),
            )
            return self._insert(repo, store, draft, None)

        return self._checked(LOG, "evidence", work)

    def add_temperature(
        self,
        log_id: str,
        *,
        control_unit_c: float | None = None,
        drivers_c: Iterable[float] = (),
        cycle: int | None = None,
        time_s: float | None = None,
    ) -> Evidence:
        """Log one temperature reading by hand (control unit and/or drivers, °C)."""
        drivers = tuple(drivers_c)
        if control_unit_c is None and not drivers:
            raise InvalidEvidence(
                f"{log_id}: a reading needs a control-unit or a driver temperature"
            )

        def work(repo: Repository, store: EvidenceStore) -> Evidence:
            self._kind(store, log_id, TemperatureDetails)
            reading = validated(
                TemperatureReading,
                f"{log_id} reading",
                cycle=cycle,
                time_s=time_s,
                control_unit_c=control_unit_c,
                drivers_c=drivers,
                at=utc_now(),
            )
            store.add_reading(log_id, reading)
            return self._rejudge(
                repo, store, log_id, "temperature", reading.model_dump(mode="json")
            )

        return self._checked(LOG, f"evidence:{log_id}", work)

    def link(
        self,
        evidence_id: str,
        *,
        hazards: Iterable[str] = (),
        controls: Iterable[str] = (),
        safety_functions: Iterable[str] = (),
    ) -> Evidence:
        """Add what a record supports (hazards, controls `HZ-001/C-0002`, safety functions)."""

        def work(repo: Repository, store: EvidenceStore) -> Evidence:
            old = store.get(evidence_id)
            if old is None:
                raise NotFound(f"no evidence {evidence_id} in this register")
            new = validated(
                EvidenceDraft,
                evidence_id,
                **{
                    **old.model_dump(include=set(EvidenceDraft.model_fields)),
                    "hazards": _merge(old.hazards, hazards),
                    "controls": _merge(old.controls, controls),
                    "safety_functions": _merge(old.safety_functions, safety_functions),
                },
            )
            store.set_links(evidence_id, new.safety_functions, new.hazards, new.controls)
            repo.append(
                utc_now(),
                self.user,
                "evidence-link",
                f"evidence:{evidence_id}",
                None,
                {"supports": [*old.safety_functions, *old.hazards, *old.controls]},
                {
                    "supports": [*new.safety_functions, *new.hazards, *new.controls],
                    "state": record_state(store.session, evidence_id),
                },
            )
            record = store.get(evidence_id)
            assert record is not None
            return record

        return self._checked(RECORD, f"evidence:{evidence_id}", work)

    def import_records(
        self,
        source: str,
        drafts: list[tuple[str, EvidenceDraft]],
        campaigns: dict[str, str] | None = None,
    ) -> ImportSummary:
        """Store imported records in one transaction; a source key seen before is not duplicated.

        A durability campaign or temperature log seen before gains only its new cycles/readings.
        `campaigns` maps a temperature log's source key to its campaign's source key.
        """

        def work(repo: Repository, store: EvidenceStore) -> ImportSummary:
            created: list[str] = []
            extended: list[str] = []
            unchanged: list[str] = []
            for key, draft in drafts:
                old = store.by_source(key)
                campaign_key = (campaigns or {}).get(key)
                if old is None and campaign_key and isinstance(draft.details, TemperatureDetails):
                    campaign = store.by_source(campaign_key)
                    if campaign is not None:
                        details = draft.details.model_copy(update={"campaign": campaign.id})
                        draft = draft.model_copy(update={"details": details})
                if old is None:
                    created.append(self._insert(repo, store, draft, key).id)
                    continue
                added = self._extend(store, old, draft)
                if added:
                    self._rejudge(repo, store, old.id, "import", {"added": added, "source": key})
                    extended.append(old.id)
                else:
                    unchanged.append(old.id)
            return ImportSummary(
                source=source,
                created=tuple(created),
                extended=tuple(extended),
                unchanged=tuple(unchanged),
            )

        return self._checked(IMPORT, f"import:{source}", work)

    # --- internals ---------------------------------------------------------------------

    def _extend(self, store: EvidenceStore, old: Evidence, draft: EvidenceDraft) -> int:
        """Add the cycles/readings of `draft` that `old` lacks; how many were added."""
        added = 0
        if isinstance(old.details, DurabilityDetails) and isinstance(
            draft.details, DurabilityDetails
        ):
            for cycle in draft.details.cycles:
                if not store.has_cycle(old.id, cycle.number):
                    store.add_cycle(old.id, cycle)
                    added += 1
        if isinstance(old.details, TemperatureDetails) and isinstance(
            draft.details, TemperatureDetails
        ):
            seen = {(r.cycle, r.time_s) for r in old.details.readings}
            for reading in draft.details.readings:
                if (reading.cycle, reading.time_s) not in seen:
                    store.add_reading(old.id, reading)
                    seen.add((reading.cycle, reading.time_s))
                    added += 1
        return added

    def _rejudge(
        self, repo: Repository, store: EvidenceStore, evidence_id: str, what: str, data: object
    ) -> Evidence:
        record = store.get(evidence_id)
        assert record is not None
        result = judge(record.details)
        store.set_result(evidence_id, result)
        repo.append(
            utc_now(),
            self.user,
            f"evidence-{what}",
            f"evidence:{evidence_id}",
            None,
            {"result": record.result.value},
            {"result": result.value, what: data, "state": record_state(store.session, evidence_id)},
        )
        return record.model_copy(update={"result": result})

    def _kind(self, store: EvidenceStore, evidence_id: str, kind: type[BaseModel]) -> Evidence:
        record = store.get(evidence_id)
        if record is None:
            raise NotFound(f"no evidence {evidence_id} in this register")
        if not isinstance(record.details, kind):
            raise InvalidEvidence(
                f"{evidence_id} is {record.kind.value} evidence, not "
                f"{kind.model_fields['kind'].default}"
            )
        return record

    def _draft(self, **fields: object) -> EvidenceDraft:
        return validated(EvidenceDraft, str(fields.get("title", "evidence")), **fields)


def validated(model: type[M], what: str, /, **fields: object) -> M:
    """The model built from `fields`, or InvalidEvidence naming `what`, the field and the fault."""
    try:
        return model.model_validate(fields)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise InvalidEvidence(f"{what}: {where}: {first['msg']}") from None


def _merge(old: tuple[str, ...], new: Iterable[str]) -> tuple[str, ...]:
    seen = dict.fromkeys(old)
    seen.update(dict.fromkeys(new))
    return tuple(seen)


def open_evidence(
    url: str | None = None, user: str | None = None, *, create: bool = True, seed: bool = True
) -> EvidenceService:
    """Open the register at `url` (or `RISEGUARD_DB`, or the default file) and its evidence.

    `seed=False` for a check that must not write (`audit verify`): the example register's
    EXAMPLE analyses are then not seeded on this opening, so the chain is read as it is."""
    register = open_register(url, user, create=create)
    from safetycase.analyses import seed_example_analyses

    try:
        migrate(register.engine)
    except OperationalError as exc:
        raise StorageError(f"{register.url}: cannot open: {exc.orig}") from None
    service = EvidenceService(register)
    if seed:
        seed_example_analyses(service)  # the example register's EXAMPLE FMEA and trees, once
    return service
