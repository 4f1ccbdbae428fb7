"""The repository: one session's reads and writes, converting ORM rows ↔ domain models.

Nothing above this module sees a row; nothing below it sees a domain rule. Writes assume the
caller holds the chain-head lock (`lock`), which `RegisterService` takes first in every write.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from typing import Any, cast

from pydantic import BaseModel, ConfigDict
from sqlalchemy import ColumnElement, delete, func, or_, select, update
from sqlalchemy.orm import Session

from hazards.audit import AuditEvent, Row, chain_event
from hazards.errors import StaleRevision, StorageError
from hazards.hazard import (
    STORED,
    Hazard,
    HazardCategory,
    HazardDraft,
    HazardStatus,
    HazardSummary,
    LifecyclePhase,
    Signature,
    assess,
)
from hazards.method import BandCode, RiskMethod
from hazards.persistence import (
    AuditHeadRow,
    AuditRow,
    BaselineRow,
    HazardRow,
    MetaRow,
    SignatureRow,
    UserRow,
    lock_chain_head,
)
from hazards.roles import Role, User


class HazardFilter(BaseModel):
    """What to list: each field narrows the list; `band` is the final (residual or initial) band."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    band: BandCode | None = None
    status: HazardStatus | None = None
    category: HazardCategory | None = None
    phase: LifecyclePhase | None = None
    safety_function: str | None = None
    text: str | None = None


def canonical(data: Any) -> str:
    """Canonical JSON text (sorted keys, UTF-8): what the audit trail stores and hashes."""
    return json.dumps(data, sort_keys=True, ensure_ascii=False, separators=(",", ":"))


class Repository:
    """Reads and writes of one session; `lock()` first when writing."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self._head: AuditHeadRow | None = None

    # --- register meta and users -------------------------------------------------------

    def lock(self) -> None:
        """Take the write lock on the chain head (serialises every writer)."""
        self._head = lock_chain_head(self.session)

    def meta(self, key: str) -> str | None:
        """A register setting, or None."""
        row = self.session.get(MetaRow, key)
        return row.value if row is not None else None

    def set_meta(self, key: str, value: str) -> None:
        """Store a register setting."""
        self.session.merge(MetaRow(key=key, value=value))

    def user(self, name: str) -> User | None:
        """The user with this name, or None."""
        row = self.session.get(UserRow, name)
        return _user(row) if row is not None else None

    def users(self) -> list[User]:
        """Every user, by name."""
        rows = self.session.execute(select(UserRow).order_by(UserRow.name)).scalars()
        return [_user(r) for r in rows]

    def put_user(self, user: User) -> None:
        """Create or update a user."""
        self.session.merge(
            UserRow(
                name=user.name,
                role=user.role.value,
                created_by=user.created_by,
                created_at=user.created_at,
                public_key=user.public_key,
            )
        )

    def delete_user(self, name: str) -> None:
        """Remove a user's row."""
        self.session.execute(delete(UserRow).where(UserRow.name == name))

    # --- hazards -----------------------------------------------------------------------

    def hazard(self, hazard_id: str) -> Hazard | None:
        """The current revision of a hazard with its signatures, or None."""
        row = self.session.get(HazardRow, hazard_id)
        if row is None:
            return None
        sigs = self._signatures(SignatureRow.hazard_id == hazard_id)
        return _hazard(row, sigs.get(hazard_id, []))

    def _signatures(self, where: ColumnElement[bool] | None = None) -> dict[str, list[Signature]]:
        """The signatures (all, or those `where` selects) by hazard id, in signing order."""
        query = select(SignatureRow).order_by(SignatureRow.hazard_id, SignatureRow.position)
        if where is not None:
            query = query.where(where)
        sigs: dict[str, list[Signature]] = {}
        for s in self.session.execute(query).scalars():
            sigs.setdefault(s.hazard_id, []).append(_signature(s))
        return sigs

    def hazards(self) -> list[Hazard]:
        """Every hazard with its signatures, by id (for exports and the safety case)."""
        sigs = self._signatures()
        query = select(
            HazardRow.content,
            HazardRow.revision,
            HazardRow.status,
            HazardRow.created_by,
            HazardRow.created_at,
            HazardRow.updated_by,
            HazardRow.updated_at,
            HazardRow.id,
        ).order_by(HazardRow.id)
        rows = self.session.connection().execute(query)
        return [
            _hazard_from(content, revision, status, cb, ca, ub, ua, sigs.get(hid, []))
            for content, revision, status, cb, ca, ub, ua, hid in rows
        ]

    def hazards_by_id(self, ids: Iterable[str]) -> dict[str, Hazard]:
        """The hazards among `ids` that exist, with their signatures (in batches of 500)."""
        wanted = list(dict.fromkeys(ids))
        found: dict[str, Hazard] = {}
        for start in range(0, len(wanted), 500):
            batch = wanted[start : start + 500]
            sigs = self._signatures(SignatureRow.hazard_id.in_(batch))
            for row in self.session.execute(
                select(HazardRow).where(HazardRow.id.in_(batch))
            ).scalars():
                found[row.id] = _hazard(row, sigs.get(row.id, []))
        return found

    def count(self) -> int:
        """How many hazards the register holds."""
        return int(self.session.execute(select(func.count()).select_from(HazardRow)).scalar_one())

    def summaries(self, where: HazardFilter | None = None) -> list[HazardSummary]:
        """The register list, filtered in SQL, by id."""
        query = select(
            HazardRow.id,
            HazardRow.title,
            HazardRow.category,
            HazardRow.phase,
            HazardRow.status,
            HazardRow.revision,
            HazardRow.initial_risk,
            HazardRow.initial_band,
            HazardRow.residual_risk,
            HazardRow.residual_band,
            HazardRow.safety_functions,
            HazardRow.updated_by,
            HazardRow.updated_at,
        ).order_by(HazardRow.id)
        if where is not None:
            if where.band is not None:
                final = func.coalesce(HazardRow.residual_band, HazardRow.initial_band)
                query = query.where(final == where.band)
            if where.status is not None:
                query = query.where(HazardRow.status == where.status.value)
            if where.category is not None:
                query = query.where(HazardRow.category == where.category.value)
            if where.phase is not None:
                query = query.where(HazardRow.phase == where.phase.value)
            if where.safety_function:
                query = query.where(
                    HazardRow.safety_functions.contains(f" {where.safety_function} ")
                )
            if where.text:
                needle = where.text.lower()
                query = query.where(
                    or_(
                        func.lower(HazardRow.id).contains(needle, autoescape=True),
                        func.lower(HazardRow.content).contains(needle, autoescape=True),
                    )
                )
        categories = {c.value: c for c in HazardCategory}
        phases = {p.value: p for p in LifecyclePhase}
        statuses = {s.value: s for s in HazardStatus}
        return [
            HazardSummary(
                hid,
                title,
                categories[category],
                phases[phase],
                statuses[status],
                revision,
                initial_risk,
                cast(BandCode, initial_band),
                residual_risk,
                cast("BandCode | None", residual_band),
                tuple(sfs.split()),
                updated_by,
                updated_at,
            )
            for (
                hid,
                title,
                category,
                phase,
                status,
                revision,
                initial_risk,
                initial_band,
                residual_risk,
                residual_band,
                sfs,
                updated_by,
                updated_at,
            ) in self.session.connection().execute(query)
        ]

    def insert(self, hazard: Hazard, method: RiskMethod) -> None:
        """Store a new hazard (and any signatures it carries)."""
        self.session.add(_row(hazard, method))
        if hazard.signatures:
            self.session.flush()  # the signatures' foreign key needs the hazard row first
            self._write_signatures(hazard)

    def replace(self, hazard: Hazard, method: RiskMethod, expected_revision: int) -> None:
        """Store a new revision, refusing (StaleRevision) if the stored one is not `expected`."""
        values = row_values(hazard, method)
        values.pop("id")
        result = self.session.execute(
            update(HazardRow)
            .where(HazardRow.id == hazard.id, HazardRow.revision == expected_revision)
            .values(**values)
            .execution_options(synchronize_session=False)
        )
        if getattr(result, "rowcount", 0) != 1:
            current = self.hazard(hazard.id)
            raise StaleRevision(hazard.id, expected_revision, current.revision if current else 0)
        self.session.execute(delete(SignatureRow).where(SignatureRow.hazard_id == hazard.id))
        self._write_signatures(hazard)
        self.session.expire_all()

    def _write_signatures(self, hazard: Hazard) -> None:
        for position, sig in enumerate(hazard.signatures):
            self.session.add(
                SignatureRow(
                    hazard_id=hazard.id,
                    position=position,
                    signer=sig.signer,
                    at=sig.at,
                    meaning=sig.meaning,
                    revision=sig.revision,
                    digest=sig.digest,
                    comment=sig.comment,
                    public_key=sig.public_key,
                    signature=sig.signature,
                )
            )

    # --- audit trail -------------------------------------------------------------------

    def append(
        self,
        at: str,
        actor: str,
        action: str,
        entity: str,
        revision: int | None = None,
        before: Any = None,
        after: Any = None,
        note: str = "",
    ) -> AuditEvent:
        """Append one event to the chain (needs `lock()`); before/after are JSON-ready data."""
        if self._head is None:
            raise StorageError("internal: audit append without the chain-head lock")
        head = self._head
        event = chain_event(
            head.hash,
            head.seq + 1,
            at,
            actor,
            action,
            entity,
            revision,
            canonical(before) if before is not None else "",
            canonical(after) if after is not None else "",
            note,
        )
        self.session.add(AuditRow(**event.model_dump()))
        head.seq, head.hash = event.seq, event.hash
        return event

    def events(self, entity: str | None = None, limit: int | None = None) -> list[AuditEvent]:
        """Audit events in chain order, optionally of one entity; `limit` keeps the newest."""
        query = select(AuditRow)
        if entity is not None:
            query = query.where(AuditRow.entity == entity)
        if limit is not None:
            query = query.order_by(AuditRow.seq.desc()).limit(limit)
            rows = list(reversed(self.session.execute(query).scalars().all()))
        else:
            rows = list(self.session.execute(query.order_by(AuditRow.seq)).scalars())
        return [_event(r) for r in rows]

    def authors_since_acceptance(self, hazard_id: str) -> set[str]:
        """Everyone who changed the hazard since its last acceptance (they may not sign it)."""
        last_accept = self.session.execute(
            select(func.max(AuditRow.seq)).where(
                AuditRow.entity == hazard_id, AuditRow.action == "accept"
            )
        ).scalar_one()
        query = select(AuditRow.actor).where(
            AuditRow.entity == hazard_id,
            AuditRow.action.in_(("add", "edit", "import", "restore")),
        )
        if last_accept is not None:
            query = query.where(AuditRow.seq > last_accept)
        return set(self.session.execute(query).scalars())

    def control_numbers_used(self, hazard_id: str) -> int:
        """The highest control number the hazard ever used (0 if none): every add, edit,
        import and restore of it keeps its controls, so a deleted control's number is known."""
        from hazards.control_ids import numbers_in

        query = select(AuditRow.before, AuditRow.after).where(AuditRow.entity == hazard_id)
        used = {0}
        for before, after in self.session.execute(query):
            for text in (before, after):
                if '"controls"' in text:
                    data = json.loads(text)
                    if isinstance(data, dict) and isinstance(data.get("controls"), list):
                        used |= numbers_in(data["controls"])
        return max(used)

    def key_registration(self, name: str) -> dict[str, Any] | None:
        """The `after` of the user's newest `user-key` event (their key and its proof)."""
        query = (
            select(AuditRow.after)
            .where(AuditRow.entity == f"user:{name}", AuditRow.action == "user-key")
            .order_by(AuditRow.seq.desc())
            .limit(1)
        )
        text = self.session.execute(query).scalar_one_or_none()
        data = json.loads(text) if text else None
        return data if isinstance(data, dict) else None

    def key_confirmed(self, user: User) -> bool:
        """Whether the user's registered key came with their proof of possession."""
        from hazards.signing import key_event_problem

        registration = self.key_registration(user.name)
        return (
            user.public_key is not None
            and registration is not None
            and registration.get("public_key") == user.public_key
            and key_event_problem(user.name, None, registration) is None
        )

    def event_count(self) -> int:
        """How many events the chain holds."""
        return int(self.session.execute(select(func.count()).select_from(AuditRow)).scalar_one())

    def audit_rows(self, batch: int = 20_000) -> Iterator[Row]:
        """Every stored event as a plain tuple, in sequence order, streamed in batches."""
        cols = (
            AuditRow.seq,
            AuditRow.at,
            AuditRow.actor,
            AuditRow.action,
            AuditRow.entity,
            AuditRow.revision,
            AuditRow.before,
            AuditRow.after,
            AuditRow.note,
            AuditRow.prev_hash,
            AuditRow.hash,
        )
        last = None
        while True:
            query = select(*cols).order_by(AuditRow.seq).limit(batch)
            if last is not None:
                query = query.where(AuditRow.seq > last)
            rows = self.session.connection().execute(query).all()
            yield from rows
            if len(rows) < batch:
                return
            last = rows[-1][0]

    def hazard_rows(self) -> dict[str, dict[str, Any]]:
        """Every hazard row as stored, all columns by name (for the replay check)."""
        columns = HazardRow.__table__.columns
        query = select(*columns).order_by(HazardRow.id)
        return {row.id: dict(row._mapping) for row in self.session.connection().execute(query)}

    def signature_rows(self) -> dict[str, list[dict[str, Any]]]:
        """Every signature as stored, by hazard, in position order (for the replay check)."""
        found: dict[str, list[dict[str, Any]]] = {}
        for s in self.session.execute(
            select(SignatureRow).order_by(SignatureRow.hazard_id, SignatureRow.position)
        ).scalars():
            found.setdefault(s.hazard_id, []).append(
                {
                    "signer": s.signer,
                    "at": s.at,
                    "meaning": s.meaning,
                    "revision": s.revision,
                    "digest": s.digest,
                    "comment": s.comment,
                    "public_key": s.public_key,
                    "signature": s.signature,
                }
            )
        return found

    def put_baseline(self, row: BaselineRow) -> None:
        """Store a new baseline."""
        self.session.add(row)

    def baseline_rows(self) -> dict[str, BaselineRow]:
        """Every baseline row, by name."""
        rows = self.session.execute(select(BaselineRow).order_by(BaselineRow.seq)).scalars()
        return {r.name: r for r in rows}

    def hash_at(self, seq: int) -> str | None:
        """The stored hash of event `seq`, or None if there is no such event."""
        found = self.session.execute(select(AuditRow.hash).where(AuditRow.seq == seq))
        return found.scalar_one_or_none()

    def head(self) -> tuple[int, str] | None:
        """The stored chain head (sequence, hash), or None if missing."""
        row = self.session.get(AuditHeadRow, 1)
        return (row.seq, row.hash) if row is not None else None


def _user(row: UserRow) -> User:
    return User(
        name=row.name,
        role=Role(row.role),
        created_by=row.created_by,
        created_at=row.created_at,
        public_key=row.public_key,
    )


def _signature(row: SignatureRow) -> Signature:
    return Signature.model_validate(row, from_attributes=True)


def _hazard(row: HazardRow, signatures: list[Signature]) -> Hazard:
    return _hazard_from(
        row.content,
        row.revision,
        row.status,
        row.created_by,
        row.created_at,
        row.updated_by,
        row.updated_at,
        signatures,
    )


def _hazard_from(
    content: str,
    revision: int,
    status: str,
    created_by: str,
    created_at: str,
    updated_by: str,
    updated_at: str,
    signatures: list[Signature],
) -> Hazard:
    data = json.loads(content)
    data.update(
        revision=revision,
        status=status,
        created_by=created_by,
        created_at=created_at,
        updated_by=updated_by,
        updated_at=updated_at,
        signatures=signatures,
    )
    return Hazard.model_validate(data, context=STORED)


def row_values(hazard: Hazard, method: RiskMethod) -> dict[str, Any]:
    draft: HazardDraft = hazard.draft()
    assessment = assess(draft, method)
    return {
        "id": hazard.id,
        "title": hazard.title,
        "category": hazard.category.value,
        "phase": hazard.phase.value,
        "status": hazard.status.value,
        "revision": hazard.revision,
        "content": draft.content_json(),
        "initial_risk": assessment.initial.risk,
        "initial_band": assessment.initial.band,
        "residual_risk": assessment.residual.risk if assessment.residual else None,
        "residual_band": assessment.residual.band if assessment.residual else None,
        "safety_functions": " " + " ".join(hazard.safety_functions) + " ",
        "created_by": hazard.created_by,
        "created_at": hazard.created_at,
        "updated_by": hazard.updated_by,
        "updated_at": hazard.updated_at,
    }


def _row(hazard: Hazard, method: RiskMethod) -> HazardRow:
    return HazardRow(**row_values(hazard, method))


def _event(row: AuditRow) -> AuditEvent:
    return AuditEvent.model_validate(row, from_attributes=True)
