"""The register's FMEA: the worksheet stored beside the hazards, under the audit chain, signed.

One worksheet per register (`FMEA`), its failure modes in `sc_fmea_modes`. Every add, edit,
delete and import of a row is an event on `fmea:FM-…` carrying the row's `state` digest and
the sheet's (`sheet`), so `audit verify` names a row changed by hand (chain_state.py). Every
change is a new revision of the whole worksheet; reviews and acceptances sign a revision —
the digest of its canonical content — with the signer's Ed25519 key, in the hazards' signed
message format (`hazards.hazard.signed_message` with `FMEA` as the subject). Roles as for
hazards: engineers and admins change rows, reviewers and admins sign, everyone reads. A
reviewer who changed the worksheet since its last acceptance may not sign it, and a revision
with a priority-H row without a live action cannot be accepted.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

from pydantic import ValidationError
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from hazards.audit import utc_now
from hazards.errors import NotFound, PermissionDenied, RuleViolation, StaleRevision
from hazards.hazard import HazardStatus, Signature, SignatureMeaning
from hazards.persistence import AuditRow
from hazards.replay import Replayed, state_digest
from hazards.repository import Repository, canonical
from hazards.roles import Action, Role, allowed
from hazards.rules import check_comment, status_of
from hazards.signing import public_key_text, sign
from safetycase.chain_state import first_state_disagreement, newest_events
from safetycase.evidence_service import EvidenceService
from safetycase.fmea.errors import FmeaError
from safetycase.fmea.method import FmeaMethod, Priority, builtin_method
from safetycase.fmea.worksheet import ActionStatus, FailureMode, Worksheet, check_unique
from safetycase.persistence import FmeaModeRow, FmeaSheetRow, FmeaSignatureRow

SHEET = "FMEA"  # the worksheet's id: the subject of its signatures
SHEET_ENTITY = "fmea"
PREFIX = "fmea:"
DEFAULT_METHOD = "aiag_vda_dfmea"
SEED_AUTHOR = "example-seed"
ROW_ACTIONS = frozenset({"fmea-add", "fmea-edit", "fmea-delete", "fmea-import"})
T = TypeVar("T")


def mode_entity(mode_id: str) -> str:
    """The audit entity of one failure mode."""
    return f"{PREFIX}{mode_id}"


@dataclass(frozen=True)
class StoredSheet:
    """The register's worksheet: its rows, revision, status, signatures and last change."""

    worksheet: Worksheet
    method_id: str
    revision: int
    status: HazardStatus
    signatures: tuple[Signature, ...]
    updated_by: str
    updated_at: str

    def digest(self) -> str:
        """The hex SHA-256 of this revision's canonical content: what a signature signs."""
        return content_digest(self.worksheet.modes, self.method_id)


@dataclass(frozen=True)
class FmeaImport:
    """What an import did: failure modes created, edited and left unchanged (by id)."""

    revision: int
    created: tuple[str, ...] = ()
    edited: tuple[str, ...] = ()
    unchanged: tuple[str, ...] = ()

    def describe(self) -> str:
        """One line for the CLI."""
        parts = [
            f"{len(ids)} {name}"
            for name, ids in (
                ("created", self.created),
                ("edited", self.edited),
                ("unchanged", self.unchanged),
            )
            if ids
        ]
        return f"FMEA revision {self.revision}: " + (", ".join(parts) or "nothing to import")


def content_digest(modes: Sequence[FailureMode], method_id: str) -> str:
    """SHA-256 of the canonical worksheet content (method and rows in order)."""
    data = {"method": method_id, "modes": [m.model_dump(mode="json") for m in modes]}
    text = json.dumps(data, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# --- rows as data (what the state digests cover) -----------------------------------------


def _mode_rows(session: Session) -> dict[str, dict[str, Any]]:
    query = select(*FmeaModeRow.__table__.columns)
    return {r.id: dict(r._mapping) for r in session.connection().execute(query)}


def _sheet_data(session: Session) -> dict[str, Any] | None:
    row = session.connection().execute(select(*FmeaSheetRow.__table__.columns)).first()
    if row is None:
        return None
    signatures = session.execute(
        select(FmeaSignatureRow.position, FmeaSignatureRow.data).order_by(FmeaSignatureRow.position)
    )
    return {"row": dict(row._mapping), "signatures": [[p, d] for p, d in signatures]}


def _mode_state(session: Session, mode_id: str) -> str:
    return state_digest(_mode_rows(session)[mode_id])


def _sheet_state(session: Session) -> str:
    session.flush()
    return state_digest(_sheet_data(session))


def first_fmea_disagreement(session: Session, replayed: Replayed) -> str | None:
    """The first FMEA row (or the sheet) that differs from its newest event, as one line."""
    rows = _mode_rows(session)
    entities = {mode_entity(k) for k in rows} | {e for e in replayed.last if e.startswith(PREFIX)}
    recorded = newest_events(session, replayed, entities | {SHEET_ENTITY})
    problem = first_state_disagreement(
        "sc_fmea_modes",
        rows,
        {e: r for e, r in recorded.items() if e != SHEET_ENTITY},
        entity=mode_entity,
    )
    if problem is not None:
        return problem
    sheet = _sheet_data(session)
    if not recorded:
        if sheet is None:
            return None
        return f"sc_fmea_sheets {SHEET}: a sheet no event made: the table was changed outside"
    newest = max(recorded.values(), key=lambda r: r.seq)
    want = newest.after.get("sheet") if isinstance(newest.after, dict) else None
    if sheet is None or state_digest(sheet) != want:
        return (
            f"sc_fmea_sheets {SHEET}: its revision or signatures (sc_fmea_signatures) differ "
            f"from its last event #{newest.seq}: the table was changed outside the register"
        )
    return None


# --- reading -----------------------------------------------------------------------------


def _method(method_id: str) -> FmeaMethod:
    return builtin_method(method_id)


def read_sheet(session: Session) -> StoredSheet | None:
    """The register's worksheet in this session, or None if it has none."""
    sheet = session.get(FmeaSheetRow, SHEET)
    if sheet is None:
        return None
    rows = session.execute(
        select(FmeaModeRow).where(FmeaModeRow.sheet == SHEET).order_by(FmeaModeRow.position)
    ).scalars()
    modes = tuple(FailureMode.model_validate_json(r.data) for r in rows)
    signatures = tuple(
        Signature.model_validate_json(d)
        for d in session.execute(
            select(FmeaSignatureRow.data)
            .where(FmeaSignatureRow.sheet == SHEET)
            .order_by(FmeaSignatureRow.position)
        ).scalars()
    )
    return StoredSheet(
        worksheet=Worksheet(modes, _method(sheet.method)),
        method_id=sheet.method,
        revision=sheet.revision,
        status=status_of(sheet.revision, signatures),
        signatures=signatures,
        updated_by=sheet.updated_by,
        updated_at=sheet.updated_at,
    )


def _empty_sheet() -> StoredSheet:
    return StoredSheet(
        Worksheet((), _method(DEFAULT_METHOD)), DEFAULT_METHOD, 0, HazardStatus.OPEN, (), "", ""
    )


# --- writing -----------------------------------------------------------------------------


def _apply(
    repo: Repository,
    user: str,
    action: str,
    changes: Sequence[tuple[str, FailureMode | None]],
    note: str = "",
) -> None:
    """Store the changed rows (None deletes one) as one new revision, one event per row."""
    session = repo.session
    now = utc_now()
    sheet = session.get(FmeaSheetRow, SHEET)
    if sheet is None:
        sheet = FmeaSheetRow(
            id=SHEET, revision=0, method=DEFAULT_METHOD, updated_by=user, updated_at=now
        )
        session.add(sheet)
    sheet.revision, sheet.updated_by, sheet.updated_at = sheet.revision + 1, user, now
    last = session.execute(select(func.max(FmeaModeRow.position))).scalar()
    position = int(last or 0)
    befores: dict[str, Any] = {}
    for mode_id, mode in changes:
        row = session.get(FmeaModeRow, mode_id)
        befores[mode_id] = json.loads(row.data) if row is not None else None
        if mode is None:
            if row is not None:
                session.delete(row)
            continue
        data = canonical(mode.model_dump(mode="json"))
        if row is None:
            position += 1
            row = FmeaModeRow(id=mode_id, sheet=SHEET, position=position)
            session.add(row)
        row.data, row.revision, row.updated_by, row.updated_at = data, sheet.revision, user, now
    session.flush()
    sheet_state = _sheet_state(session)
    for mode_id, mode in changes:
        before = befores[mode_id]
        if mode is None:
            after: dict[str, Any] = {"deleted": True, "state": None, "sheet": sheet_state}
        else:
            dumped = mode.model_dump(mode="json")
            shown = (
                dumped
                if before is None
                else {k: v for k, v in dumped.items() if before.get(k) != v}
            )
            if before is not None:
                before = {k: before.get(k) for k in shown}
            after = {"mode": shown, "state": _mode_state(session, mode_id), "sheet": sheet_state}
        repo.append(now, user, action, mode_entity(mode_id), sheet.revision, before, after, note)


def _live_action_missing(sheet: StoredSheet) -> list[str]:
    return [
        r.mode.id
        for r in sheet.worksheet.rated()
        if r.priority is Priority.HIGH
        and not any(a.status is not ActionStatus.REJECTED for a in r.mode.actions)
    ]


def _authors_since_acceptance(session: Session) -> set[str]:
    last_accept = session.execute(
        select(func.max(AuditRow.seq)).where(
            AuditRow.entity == SHEET_ENTITY, AuditRow.action == "fmea-accept"
        )
    ).scalar_one()
    query = select(AuditRow.actor).where(
        AuditRow.entity.startswith(PREFIX), AuditRow.action.in_(tuple(ROW_ACTIONS))
    )
    if last_accept is not None:
        query = query.where(AuditRow.seq > last_accept)
    return set(session.execute(query).scalars())


class FmeaService:
    """The register's worksheet as one user sees it: reads, checked writes, signatures."""

    def __init__(self, evidence: EvidenceService) -> None:
        self.evidence = evidence
        self.register = evidence.register

    @property
    def user(self) -> str:
        """Who this service acts as."""
        return self.register.user

    @contextmanager
    def _session(self) -> Iterator[Session]:
        with self.evidence._read() as store:
            yield store.session

    def sheet(self) -> StoredSheet:
        """The worksheet as stored now (an empty one before the first row)."""
        from safetycase.analyses import seed_example_analyses

        self.register.whoami()
        seed_example_analyses(self.evidence)
        with self._session() as session:
            return read_sheet(session) or _empty_sheet()

    def history(self, mode_id: str | None = None) -> list[Any]:
        """The audit events of one failure mode, or of the worksheet's signatures."""
        return self.register.history(mode_entity(mode_id) if mode_id else SHEET_ENTITY)

    def _checked(self, action: Action, work: Callable[[Repository], T]) -> T:
        """Run a write as this user: role check, then the work; refusals logged and raised."""
        try:
            with self.evidence._write() as (repo, _store):
                user = repo.user(self.user)
                if user is None or not allowed(user.role, action):
                    who = f"{self.user} ({user.role.value})" if user else f"{self.user} (no user)"
                    roles = "/".join(r.value for r in Role if allowed(r, action))
                    raise PermissionDenied(f"{who} may not {action.value} the FMEA: {roles} may")
                return work(repo)
        except (PermissionDenied, RuleViolation, StaleRevision, NotFound) as exc:
            with self.evidence._write() as (repo, _store):
                note = f"fmea-{action.value}: {exc}"
                repo.append(utc_now(), self.user, "refused", SHEET_ENTITY, note=note)
            raise

    def _current(self, repo: Repository, revision: int) -> StoredSheet:
        sheet = read_sheet(repo.session) or _empty_sheet()
        if sheet.revision != revision:
            raise StaleRevision(SHEET, revision, sheet.revision)
        return sheet

    def add(self, mode: FailureMode, revision: int) -> StoredSheet:
        """Add a failure mode to the worksheet read at `revision`."""

        def work(repo: Repository) -> StoredSheet:
            sheet = self._current(repo, revision)
            if any(m.id == mode.id for m in sheet.worksheet.modes):
                raise RuleViolation(f"{mode.id} is in the FMEA already: edit it instead")
            _apply(repo, self.user, "fmea-add", [(mode.id, mode)])
            return self._after(repo)

        return self._checked(Action.ADD, work)

    def edit(self, mode_id: str, revision: int, changes: Mapping[str, Any]) -> StoredSheet:
        """Change fields of one failure mode (JSON-ready values, validated as on import)."""

        def work(repo: Repository) -> StoredSheet:
            sheet = self._current(repo, revision)
            old = next((m for m in sheet.worksheet.modes if m.id == mode_id), None)
            if old is None:
                raise NotFound(f"no failure mode {mode_id} in the FMEA of this register")
            if changes.get("id", mode_id) != mode_id:
                raise RuleViolation(f"{mode_id}: the id of a failure mode cannot change")
            try:
                new = FailureMode.model_validate({**old.model_dump(mode="json"), **changes})
            except ValidationError as exc:
                err = exc.errors()[0]
                field = ".".join(str(p) for p in err["loc"])
                raise RuleViolation(f"{mode_id}: {field}: {err['msg']}") from None
            if new != old:
                _apply(repo, self.user, "fmea-edit", [(mode_id, new)])
            return self._after(repo)

        return self._checked(Action.EDIT, work)

    def delete(self, mode_id: str, revision: int) -> StoredSheet:
        """Remove one failure mode (its history stays in the audit trail)."""

        def work(repo: Repository) -> StoredSheet:
            sheet = self._current(repo, revision)
            if not any(m.id == mode_id for m in sheet.worksheet.modes):
                raise NotFound(f"no failure mode {mode_id} in the FMEA of this register")
            _apply(repo, self.user, "fmea-delete", [(mode_id, None)])
            return self._after(repo)

        return self._checked(Action.EDIT, work)

    def import_worksheet(
        self, worksheet: Worksheet, source: str, revision: int | None = None
    ) -> FmeaImport:
        """Create and edit the rows of `worksheet` in one revision (rows it lacks are kept);
        with `revision`, refused (StaleRevision) unless the worksheet is still at it."""
        check_unique(worksheet.modes, source)

        def work(repo: Repository) -> FmeaImport:
            sheet = read_sheet(repo.session) or _empty_sheet()
            if revision is not None and sheet.revision != revision:
                raise StaleRevision(SHEET, revision, sheet.revision)
            old = {m.id: m for m in sheet.worksheet.modes}
            created = [m.id for m in worksheet.modes if m.id not in old]
            edited = [m.id for m in worksheet.modes if m.id in old and old[m.id] != m]
            unchanged = [m.id for m in worksheet.modes if old.get(m.id) == m]
            changes = [(m.id, m) for m in worksheet.modes if old.get(m.id) != m]
            if changes:
                _apply(repo, self.user, "fmea-import", changes, f"imported from {source}")
            now = self._after(repo).revision
            return FmeaImport(now, tuple(created), tuple(edited), tuple(unchanged))

        return self._checked(Action.IMPORT, work)

    def import_file(self, path: Path) -> FmeaImport:
        """Read a CSV/XLSX worksheet whole (FmeaError naming row and column), then import it."""
        from safetycase.fmea.sheets import read_worksheet

        return self.import_worksheet(read_worksheet(path, _method(DEFAULT_METHOD)), path.name)

    def export(self, fmt: Literal["csv", "xlsx"]) -> bytes:
        """The worksheet as CSV or XLSX bytes (with RPN and AP)."""
        from safetycase.fmea.sheets import worksheet_csv, worksheet_xlsx

        sheet = self.sheet().worksheet
        return worksheet_csv(sheet) if fmt == "csv" else worksheet_xlsx(sheet)

    def review(
        self,
        revision: int,
        meaning: Literal["reviewed", "changes-requested"] = "reviewed",
        comment: str = "",
    ) -> StoredSheet:
        """Sign a review of this worksheet revision."""
        return self._sign(revision, meaning, comment)

    def accept(self, revision: int, comment: str = "") -> StoredSheet:
        """Sign the acceptance of this worksheet revision (no H row without a live action)."""
        return self._sign(revision, "accepted", comment)

    def _sign(self, revision: int, meaning: SignatureMeaning, comment: str) -> StoredSheet:
        action = Action.ACCEPT if meaning == "accepted" else Action.REVIEW
        key = self.register._signing_key(action)  # the register's key checks, not a copy

        def work(repo: Repository) -> StoredSheet:
            sheet = read_sheet(repo.session)
            if sheet is None or not sheet.worksheet.modes:
                raise NotFound("the FMEA of this register has no rows to sign")
            if revision != sheet.revision:
                raise RuleViolation(
                    f"{SHEET}: you signed revision {revision} but the current revision is "
                    f"{sheet.revision}: read it again and sign what is there"
                )
            if self.user in _authors_since_acceptance(repo.session):
                raise RuleViolation(
                    f"{SHEET}: {self.user} changed the worksheet since its last acceptance "
                    f"and cannot sign it: ask another reviewer"
                )
            check_comment(meaning, comment)
            missing = _live_action_missing(sheet) if meaning == "accepted" else []
            if missing:
                raise RuleViolation(
                    f"{SHEET}: {', '.join(missing)} have priority H and no action: add one "
                    f"before accepting the worksheet"
                )
            assert key is not None  # the role may sign (checked again by _checked)
            _store_signature(repo, sheet, self.user, meaning, comment, key)
            return self._after(repo)

        return self._checked(action, work)

    def _after(self, repo: Repository) -> StoredSheet:
        return read_sheet(repo.session) or _empty_sheet()


def _store_signature(
    repo: Repository,
    sheet: StoredSheet,
    signer: str,
    meaning: SignatureMeaning,
    comment: str,
    key: Any,
    at: str | None = None,
) -> None:
    now = at or utc_now()
    unsigned = Signature(
        signer=signer,
        at=now,
        meaning=meaning,
        revision=sheet.revision,
        digest=sheet.digest(),
        comment=comment,
        public_key=public_key_text(key),
    )
    signature = unsigned.model_copy(update={"signature": sign(key, unsigned.message(SHEET))})
    session = repo.session
    last = session.execute(select(func.max(FmeaSignatureRow.position))).scalar()
    session.add(
        FmeaSignatureRow(
            sheet=SHEET,
            position=int(last or 0) + 1,
            data=canonical(signature.model_dump(mode="json")),
        )
    )
    status = status_of(sheet.revision, (*sheet.signatures, signature))
    repo.append(
        now,
        signer,
        "fmea-accept" if meaning == "accepted" else "fmea-review",
        SHEET_ENTITY,
        sheet.revision,
        {"status": sheet.status.value},
        {
            "status": status.value,
            "signature": signature.model_dump(mode="json"),
            "sheet": _sheet_state(session),
        },
    )


def seed_example_fmea(repo: Repository) -> bool:
    """Give the example register its EXAMPLE drive-chain worksheet, as chain events, once:
    never again after any FMEA event (rows deleted stay deleted); whether it did."""
    from safetycase.fmea.example import example_worksheet

    session = repo.session
    if session.get(FmeaSheetRow, SHEET) is not None:
        return False
    seen = session.execute(
        select(AuditRow.seq).where(AuditRow.entity.startswith(PREFIX)).limit(1)
    ).first()
    if seen is not None:
        return False
    sheet = example_worksheet()
    note = "example register: EXAMPLE FMEA, to be reviewed, not an analysis"
    _apply(repo, SEED_AUTHOR, "fmea-import", [(m.id, m) for m in sheet.modes], note)
    return True


def parse_changes(assignments: Sequence[str], old: FailureMode) -> dict[str, Any]:
    """`COLUMN=VALUE` pairs (the sheet's columns: S, O, D, hazards, actions …) as changes of
    `old`, parsed as an imported cell would be (FmeaError naming the column otherwise)."""
    from safetycase.fmea.sheets import COLUMNS, mode_cells, parse_mode

    cells = mode_cells(old)
    for text in assignments:
        column, sep, value = text.partition("=")
        if not sep or column not in COLUMNS or column == "id":
            raise FmeaError(
                f"{text!r}: expected COLUMN=VALUE with a column of "
                f"{', '.join(c for c in COLUMNS if c != 'id')}"
            )
        cells[column] = value
    new = parse_mode(cells, old.id)
    before, after = old.model_dump(mode="json"), new.model_dump(mode="json")
    return {k: v for k, v in after.items() if before.get(k) != v}
