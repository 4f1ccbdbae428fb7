"""The register's service API: what the CLI, the TUI and the safety case call.

`open_register(url, user)` gives a `RegisterService` acting as one user. Every write is one
transaction serialised on the audit chain head; permissions and domain rules are checked
inside it; every refusal (role, rule, stale revision) is appended to the audit trail and raised.
"""

from __future__ import annotations

import getpass
import hashlib
import json
import os
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal, TypeVar

from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from pydantic import BaseModel, ConfigDict, ValidationError
from sqlalchemy import Engine, text
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import Session

from hazards.audit import AuditEvent, AuditReport, utc_now, verify_rows
from hazards.baseline import BaselineInfo, Snapshot, snapshot
from hazards.baseline import check_name as check_baseline_name
from hazards.baseline import diff as baseline_diff
from hazards.control_ids import assign as assign_control_ids
from hazards.errors import (
    AlreadyExists,
    BadInput,
    InvalidSheet,
    NotFound,
    PermissionDenied,
    RegisterError,
    RuleViolation,
    StaleRevision,
    StorageError,
)
from hazards.hazard import (
    Assessment,
    Control,
    Hazard,
    HazardDraft,
    HazardStatus,
    HazardSummary,
    Signature,
    SignatureMeaning,
    assess,
)
from hazards.limits import check_user_name
from hazards.machine import LIMIT_FIELDS, LIMITS_ENTITY, MachineLimits
from hazards.method import RiskMethod, default_method, method_from_data
from hazards.persistence import (
    BaselineRow,
    has_tables,
    make_engine,
    migrate,
    resolve_url,
    schema_is_current,
    sqlite_path,
    write_engine,
)
from hazards.replay import Replayed, first_disagreement, state_digest
from hazards.repository import HazardFilter, Repository, canonical
from hazards.roles import Action, Role, User, allowed
from hazards.rules import check_acceptable, check_comment, check_signer, status_of
from hazards.seed import EXAMPLE_LIMITS, example_hazards
from hazards.signing import (
    Passphrase,
    SigningError,
    example_key,
    key_path,
    key_statement,
    load_key,
    passphrase_from_env,
    public_key_text,
    replacement_statement,
    sign,
)
from hazards.suspect import Reliance, reliance

ENV_USER = "RISEGUARD_USER"
SEED_AUTHOR = "example-seed"
T = TypeVar("T")


def default_user(engine: Engine | None = None) -> str:
    """`RISEGUARD_USER`, else who this process is to the system: the PostgreSQL session user
    on a server, else the OS login name."""
    chosen = os.environ.get(ENV_USER)
    if chosen:
        return chosen
    if engine is not None and engine.dialect.name == "postgresql":
        try:
            with engine.connect() as conn:
                return str(conn.execute(text("SELECT session_user")).scalar_one())
        except OperationalError:
            pass  # the open that follows reports the server
    return getpass.getuser()


class RegisterInfo(BaseModel):
    """What a register is: where, which method, who created it, whether it is the example."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    url: str
    method_id: str
    method_name: str
    created_at: str
    created_by: str
    example: bool
    hazards: int
    events: int


class ImportResult(BaseModel):
    """What an import did: hazards created, edited, restored and left unchanged (by id)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    created: tuple[str, ...] = ()
    edited: tuple[str, ...] = ()
    restored: tuple[str, ...] = ()
    unchanged: tuple[str, ...] = ()
    limits: bool = False  # the machine's limits were changed (a JSON export holds them)


def _first_revision(draft: HazardDraft, author: str, now: str) -> Hazard:
    """A new hazard record: revision 1, open, created and last changed by `author` at `now`;
    its controls numbered C-0001, C-0002, … (ids given with them kept)."""
    return Hazard.model_validate(
        {
            **assign_control_ids(draft, None, 0).model_dump(),
            "revision": 1,
            "status": HazardStatus.OPEN,
            "created_by": author,
            "created_at": now,
            "updated_by": author,
            "updated_at": now,
        }
    )


def _signed(
    repo: Repository,
    method: RiskMethod,
    old: Hazard,
    signer: str,
    meaning: SignatureMeaning,
    comment: str,
    key: Ed25519PrivateKey,
    at: str | None = None,
) -> Hazard:
    """Sign the current revision of `old` with `key` (rules already checked) and log it."""
    now = at or utc_now()
    unsigned = Signature(
        signer=signer,
        at=now,
        meaning=meaning,
        revision=old.revision,
        digest=old.draft().digest(),
        comment=comment,
        public_key=public_key_text(key),
    )
    signature = unsigned.model_copy(update={"signature": sign(key, unsigned.message(old.id))})
    signatures = (*old.signatures, signature)
    hazard = old.model_copy(
        update={"signatures": signatures, "status": status_of(old.revision, signatures)}
    )
    repo.replace(hazard, method, old.revision)
    repo.append(
        now,
        signer,
        "accept" if meaning == "accepted" else "review",
        old.id,
        old.revision,
        {"status": old.status.value},
        {"status": hazard.status.value, "signature": signature.model_dump(mode="json")},
    )
    return hazard


def _store_limits(
    repo: Repository, now: str, actor: str, old: MachineLimits | None, new: MachineLimits
) -> None:
    """Store the machine's limits and log the change."""
    data = new.model_dump(mode="json")
    repo.set_meta("limits", json.dumps(data, sort_keys=True, ensure_ascii=False))
    before = old.model_dump(mode="json") if old is not None else None
    repo.append(now, actor, "limits", LIMITS_ENTITY, None, before, data)


def _keep_an_admin(repo: Repository, name: str, what: str) -> None:
    """Refuse to leave the register without an admin (nobody could manage users again)."""
    admins = [u.name for u in repo.users() if u.role == Role.ADMIN]
    if admins == [name]:
        raise RuleViolation(
            f"{name} is the last admin and cannot be {what}: make another user admin first"
        )


def _diff(before: Mapping[str, Any], after: Mapping[str, Any]) -> tuple[dict[str, Any], ...]:
    """The top-level fields that differ, as (before, after) dictionaries."""
    keys = sorted(set(before) | set(after))
    changed = [k for k in keys if before.get(k) != after.get(k)]
    return {k: before.get(k) for k in changed}, {k: after.get(k) for k in changed}


class RegisterService:
    """The register as seen by one user: reads, checked writes, reviews, audit, sheets."""

    def __init__(self, engine: Engine, url: str, user: str) -> None:
        self.engine = engine
        self.url = url
        self.user = check_user_name(user)
        self.passphrase: Passphrase = passphrase_from_env  # the CLI prompts in a terminal
        self._writer = write_engine(engine)
        self._method: RiskMethod | None = None
        self.created = False
        # lists by (chain head, filter): any write anywhere moves the head and so refreshes them
        self._list_cache: dict[
            tuple[tuple[int, str] | None, HazardFilter | None], tuple[HazardSummary, ...]
        ] = {}

    def close(self) -> None:
        """Release the database connections (the service must not be used afterwards)."""
        self.engine.dispose()

    # --- sessions ----------------------------------------------------------------------

    @contextmanager
    def _read(self) -> Iterator[Repository]:
        with Session(self.engine) as session, session.begin():
            yield Repository(session)

    @contextmanager
    def _write(self) -> Iterator[Repository]:
        try:
            with Session(self._writer, expire_on_commit=False) as session, session.begin():
                repo = Repository(session)
                repo.lock()
                yield repo
        except OperationalError as exc:
            raise StorageError(f"{self.url}: write failed: {exc.orig}") from None

    def _refuse(self, action: str, entity: str, reason: str) -> None:
        """Log a refused action in the audit trail (its own transaction, after the rollback)."""
        with self._write() as repo:
            repo.append(utc_now(), self.user, "refused", entity, note=f"{action}: {reason}")

    def _checked(self, action: Action, entity: str, work: Callable[[Repository], T]) -> T:
        """Run a write as this user: role check, then the work; refusals logged and raised."""
        try:
            with self._write() as repo:
                self._require(repo, action)
                return work(repo)
        except (PermissionDenied, RuleViolation, StaleRevision, InvalidSheet) as exc:
            self._refuse(action.value, entity, str(exc))
            raise

    def _require(self, repo: Repository, action: Action) -> User:
        user = repo.user(self.user)
        if user is None:
            raise PermissionDenied(
                f"{self.user} is not a user of this register: an admin adds users with "
                f"`riseguard users add NAME --role ROLE`"
            )
        if not allowed(user.role, action):
            raise PermissionDenied(
                f"{self.user} ({user.role.value}) may not {action.value}: "
                f"{'/'.join(r.value for r in Role if allowed(r, action))} may"
            )
        return user

    @contextmanager
    def _reader(self) -> Iterator[Repository]:
        """A read transaction as this user; refused (and logged) unless the user may read."""
        refused = False
        with self._read() as repo:
            user = repo.user(self.user)
            if user is not None and allowed(user.role, Action.READ):
                yield repo
            else:
                refused = True
        if refused:
            reason = f"{self.user} is not a user of this register"
            self._refuse(Action.READ.value, "register", reason)
            raise PermissionDenied(
                f"{reason}: an admin adds users with `riseguard users add NAME --role ROLE`"
            )

    # --- register ----------------------------------------------------------------------

    @property
    def method(self) -> RiskMethod:
        """The register's risk method (stored with it when it was created)."""
        if self._method is None:
            with self._read() as repo:
                text = repo.meta("method")
            if text is None:
                raise StorageError(f"{self.url}: not initialised (no risk method stored)")
            self._method = method_from_data(json.loads(text), f"{self.url} method")
        return self._method

    def info(self) -> RegisterInfo:
        """Where the register is, its method, its creator and its size."""
        with self._read() as repo:
            return RegisterInfo(
                url=self.url,
                method_id=self.method.id,
                method_name=self.method.name,
                created_at=repo.meta("created_at") or "",
                created_by=repo.meta("created_by") or "",
                example=repo.meta("example") == "true",
                hazards=repo.count(),
                events=repo.event_count(),
            )

    def whoami(self) -> User:
        """This service's user (PermissionDenied if the register does not know them)."""
        with self._reader() as repo:
            user = repo.user(self.user)
        if user is None:
            raise NotFound(f"{self.user} is not a user of this register")
        return user

    def users(self) -> list[User]:
        """Every user and role."""
        with self._reader() as repo:
            return repo.users()

    def add_user(self, name: str, role: Role) -> User:
        """Add a user or change their role (admin only; the last admin keeps the role)."""
        check_user_name(name)

        def work(repo: Repository) -> User:
            old = repo.user(name)
            if old is not None and old.role == Role.ADMIN and role != Role.ADMIN:
                _keep_an_admin(repo, name, "demoted")
            now = utc_now()
            user = User(
                name=name,
                role=role,
                created_by=old.created_by if old else self.user,
                created_at=old.created_at if old else now,
                public_key=old.public_key if old else None,
            )
            repo.put_user(user)
            repo.append(
                now,
                self.user,
                "user",
                f"user:{name}",
                before={"role": old.role.value} if old else None,
                after={"role": role.value},
            )
            return user

        return self._checked(Action.MANAGE_USERS, f"user:{name}", work)

    def register_key(
        self, key: Ed25519PrivateKey, previous: Ed25519PrivateKey | None = None
    ) -> User:
        """Register this user's own public key, proving possession: the key signs (user, key,
        time), and the event carrying that proof is checked again by every `audit verify`.

        Only as who one is to the system (the OS login, or the PostgreSQL session user on a
        server), never on someone else's behalf, not even by an admin. A key that replaces
        one not revoked needs the old key's signature too (`previous`); the same key again
        confirms a key registered before proofs existed.
        """
        name = self.user
        identity = self.identity()
        at = utc_now()
        public = public_key_text(key)
        after: dict[str, Any] = {
            "public_key": public,
            "at": at,
            "proof": sign(key, key_statement(name, public, at)),
        }

        def work(repo: Repository) -> User:
            old = repo.user(name)
            if old is None:
                raise NotFound(f"{name} is not a user of this register")
            if name != identity:
                raise PermissionDenied(
                    f"{name} may not register a key: a user registers only their own key, as "
                    f"who they are to the system ({identity})"
                )
            if old.public_key and old.public_key != public:
                if previous is None or public_key_text(previous) != old.public_key:
                    raise RuleViolation(
                        f"{name} has another key registered: replace it with "
                        f"`riseguard keys rotate` (the old key signs the new one), or ask an "
                        f"admin to revoke it first (`riseguard keys revoke {name}`)"
                    )
                statement = replacement_statement(name, old.public_key, public, at)
                after["endorsement"] = sign(previous, statement)
            user = old.model_copy(update={"public_key": public})
            repo.put_user(user)
            repo.append(
                at, name, "user-key", f"user:{name}", None, {"public_key": old.public_key}, after
            )
            return user

        return self._checked(Action.READ, f"user:{name}", work)

    def revoke_key(self, name: str) -> User:
        """Revoke a user's key (admin only: a lost or compromised key); the user signs again
        only after registering a new key of their own. Not the user themself: that would let
        whoever logs in as them replace their key without the old one."""
        check_user_name(name)

        def work(repo: Repository) -> User:
            old = repo.user(name)
            if old is None:
                raise NotFound(f"{name} is not a user of this register")
            acting = repo.user(self.user)
            if acting is None or acting.role != Role.ADMIN:
                raise PermissionDenied(
                    f"{self.user} may not revoke the key of {name}: an admin may"
                )
            if old.public_key is None:
                raise RuleViolation(f"{name} has no key to revoke")
            user = old.model_copy(update={"public_key": None})
            repo.put_user(user)
            repo.append(
                utc_now(),
                self.user,
                "user-key-revoked",
                f"user:{name}",
                None,
                {"public_key": old.public_key},
                {"public_key": None},
            )
            return user

        return self._checked(Action.READ, f"user:{name}", work)

    def identity(self) -> str:
        """Who this process is to the system: the PostgreSQL session user on a server, else
        the OS login (not a `--user` claim, nor RISEGUARD_USER)."""
        if self.engine.dialect.name == "postgresql":
            with self.engine.connect() as conn:
                return str(conn.execute(text("SELECT session_user")).scalar_one())
        return getpass.getuser()

    def remove_user(self, name: str) -> User:
        """Remove a user (admin only; never the last admin). Their signatures stay."""
        check_user_name(name)

        def work(repo: Repository) -> User:
            old = repo.user(name)
            if old is None:
                raise NotFound(f"{name} is not a user of this register")
            if old.role == Role.ADMIN:
                _keep_an_admin(repo, name, "removed")
            repo.delete_user(name)
            repo.append(
                utc_now(),
                self.user,
                "user-removed",
                f"user:{name}",
                before={"role": old.role.value},
                after=None,
            )
            return old

        return self._checked(Action.MANAGE_USERS, f"user:{name}", work)

    # --- the machine's limits (ISO 12100 §5.3) -------------------------------------------

    def machine_limits(self) -> MachineLimits:
        """The register's limits of the machine, intended use and foreseeable misuse."""
        with self._reader() as repo:
            text = repo.meta("limits")
        return MachineLimits.model_validate_json(text) if text else MachineLimits()

    def set_machine_limits(self, changes: Mapping[str, str]) -> MachineLimits:
        """Change some of the limits (engineer or admin); an event in the chain."""
        unknown = sorted(set(changes) - set(LIMIT_FIELDS))
        if unknown:
            raise BadInput(f"limits: unknown item(s) {', '.join(unknown)}")

        def work(repo: Repository) -> MachineLimits:
            text = repo.meta("limits")
            old = MachineLimits.model_validate_json(text) if text else MachineLimits()
            try:
                new = MachineLimits.model_validate({**old.model_dump(), **changes})
            except ValidationError as exc:
                first = exc.errors()[0]
                where = ".".join(str(p) for p in first["loc"])
                raise RuleViolation(f"limits: {where}: {first['msg']}") from None
            if new != old:
                _store_limits(repo, utc_now(), self.user, old if text else None, new)
            return new

        return self._checked(Action.EDIT, LIMITS_ENTITY, work)

    # --- reads -------------------------------------------------------------------------

    def list_hazards(self, where: HazardFilter | None = None) -> list[HazardSummary]:
        """The register list (summaries by id), filtered by band, status, category, SF, text."""
        with self._reader() as repo:
            head = repo.head()
            key = (head, where)
            cached = self._list_cache.get(key)
            if cached is not None:
                return list(cached)
            rows = repo.summaries(where)
        fresh = {k: v for k, v in self._list_cache.items() if k[0] == head}
        fresh[key] = tuple(rows)
        self._list_cache = dict(list(fresh.items())[-16:])
        return rows

    def pending(self) -> list[HazardSummary]:
        """Hazards whose current revision carries no signature yet (changes awaiting review)."""
        return self.list_hazards(HazardFilter(status=HazardStatus.OPEN))

    def get(self, hazard_id: str) -> Hazard:
        """The current revision of one hazard (NotFound if there is none)."""
        with self._reader() as repo:
            hazard = repo.hazard(hazard_id)
        if hazard is None:
            raise NotFound(f"no hazard {hazard_id} in this register")
        return hazard

    def hazards(self) -> list[Hazard]:
        """Every hazard in full, by id (controls, estimates, signatures)."""
        with self._reader() as repo:
            return repo.hazards()

    def assess(self, hazard: HazardDraft) -> Assessment:
        """Initial and residual R and band of a hazard under the register's method."""
        return assess(hazard, self.method)

    def history(self, hazard_id: str) -> list[AuditEvent]:
        """Every audit event about one hazard, oldest first (including refusals)."""
        with self._reader() as repo:
            return repo.events(hazard_id)

    def events(self, limit: int | None = None) -> list[AuditEvent]:
        """The audit trail (the newest `limit` events), oldest first."""
        with self._reader() as repo:
            return repo.events(limit=limit)

    def reliance(self) -> Reliance:
        """Control changes and what relied on them (signatures, evidence), from the trail."""
        with self._reader() as repo:
            return reliance(repo.audit_rows())

    def verify_audit(self) -> AuditReport:
        """Recompute the hash chain and replay it against the tables: intact with a count, or
        the first broken record or the first table row that disagrees with the events."""
        return self.replay()[0]

    def head(self) -> tuple[int, str]:
        """The chain head (sequence number, hash): what to keep outside the database."""
        with self._reader() as repo:
            head = repo.head()
        if head is None:
            raise StorageError(f"{self.url}: the register has no audit chain head")
        return head

    def check_anchor(self, seq: int, digest: str) -> str | None:
        """Why the head `seq:digest` kept elsewhere is not on this chain, or None if it is.

        Call it on a chain that verified intact: then the stored hash of record `seq` is the
        chain's own, and a different one means the history up to there was rewritten.
        """
        with self._reader() as repo:
            stored = repo.hash_at(seq)
            head = repo.head()
        newest = head[0] if head else 0
        if stored is None:
            return (
                f"head {seq}:{digest[:12]}… is not on this chain: it ends at record #{newest} "
                f"(rolled back, or another register)"
            )
        if stored != digest:
            return (
                f"head {seq}:{digest[:12]}… is not on this chain: record #{seq} has hash "
                f"{stored[:12]}… (the chain was rewritten, or another register)"
            )
        return None

    def replay(
        self, also: Callable[[Session, Replayed], str | None] | None = None
    ) -> tuple[AuditReport, Replayed]:
        """The chain check with the replay against the tables, and the replayed register.

        One read transaction on one snapshot (PostgreSQL: REPEATABLE READ), so a write
        committed meanwhile is never taken for a table changed behind the trail's back.
        `also` checks more tables (the safety case's evidence) in the same snapshot.
        """
        replayed = Replayed()
        engine = self.engine
        if engine.dialect.name == "postgresql":
            engine = engine.execution_options(isolation_level="REPEATABLE READ")
        with Session(engine) as session, session.begin():
            repo = Repository(session)
            if repo.user(self.user) is None:
                refused = True
            else:
                refused = False
                report = verify_rows(repo.audit_rows(), repo.head(), replayed.apply)
                if not report.intact:
                    return report, replayed
                problem = first_disagreement(repo, replayed, self.method)
                if problem is None and also is not None:
                    problem = also(session, replayed)
        if refused:
            with self._reader():
                pass  # logs the refusal and raises PermissionDenied
        if problem is not None:
            return AuditReport(intact=False, count=report.count, message=problem), replayed
        return report, replayed

    # --- writes ------------------------------------------------------------------------

    def _checked_draft(self, data: Mapping[str, Any]) -> HazardDraft:
        try:
            draft = HazardDraft.model_validate(data)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            raise RuleViolation(f"{data.get('id', '?')}: {where}: {first['msg']}") from None
        try:
            assess(draft, self.method)
        except ValueError as exc:
            raise RuleViolation(str(exc)) from None
        return draft

    def add(self, draft: HazardDraft) -> Hazard:
        """Add a new hazard at revision 1 (AlreadyExists if the id is taken)."""
        self._checked_draft(draft.model_dump())

        def work(repo: Repository) -> Hazard:
            if repo.hazard(draft.id) is not None:
                raise AlreadyExists(f"{draft.id} exists already: edit it, or choose another id")
            now = utc_now()
            hazard = _first_revision(draft, self.user, now)
            repo.insert(hazard, self.method)
            repo.append(now, self.user, "add", hazard.id, 1, None, hazard.draft().model_dump())
            return hazard

        return self._checked(Action.ADD, draft.id, work)

    def _revise(self, repo: Repository, old: Hazard, new: HazardDraft, action: str) -> Hazard:
        """Store a new revision by this user (no-op if nothing changed); new controls get
        fresh ids, kept ones keep theirs."""
        new = assign_control_ids(new, old.controls, repo.control_numbers_used(old.id))
        if new == old.draft():
            return old
        now = utc_now()
        revision = old.revision + 1
        hazard = Hazard.model_validate(
            {
                **new.model_dump(),
                "revision": revision,
                "status": status_of(revision, old.signatures),
                "created_by": old.created_by,
                "created_at": old.created_at,
                "updated_by": self.user,
                "updated_at": now,
                "signatures": old.signatures,
            }
        )
        repo.replace(hazard, self.method, old.revision)
        before, after = _diff(old.draft().model_dump(mode="json"), new.model_dump(mode="json"))
        repo.append(now, self.user, action, hazard.id, revision, before, after)
        return hazard

    def _current(self, repo: Repository, hazard_id: str, expected_revision: int) -> Hazard:
        old = repo.hazard(hazard_id)
        if old is None:
            raise NotFound(f"no hazard {hazard_id} in this register")
        if old.revision != expected_revision:
            raise StaleRevision(hazard_id, expected_revision, old.revision)
        return old

    def edit(self, hazard_id: str, expected_revision: int, changes: Mapping[str, Any]) -> Hazard:
        """Change content fields; StaleRevision unless still at `expected_revision`."""
        if "id" in changes and changes["id"] != hazard_id:
            raise RuleViolation(f"{hazard_id}: the id of a hazard cannot change")

        def work(repo: Repository) -> Hazard:
            old = self._current(repo, hazard_id, expected_revision)
            data = {**old.draft().model_dump(), **changes}
            return self._revise(repo, old, self._checked_draft(data), "edit")

        return self._checked(Action.EDIT, hazard_id, work)

    def score(
        self,
        hazard_id: str,
        expected_revision: int,
        *,
        initial: Mapping[str, int] | None = None,
        residual: Mapping[str, int] | None = None,
    ) -> Hazard:
        """Change scores (by scale key, e.g. {"S": 3}); a first residual starts from the initial."""

        def work(repo: Repository) -> Hazard:
            old = self._current(repo, hazard_id, expected_revision)
            data = old.draft().model_dump()
            if initial:
                data["initial"] = {"scores": {**old.initial.scores, **initial}}
            if residual:
                base = (old.residual or old.initial).scores
                data["residual"] = {"scores": {**base, **residual}}
            return self._revise(repo, old, self._checked_draft(data), "edit")

        return self._checked(Action.EDIT, hazard_id, work)

    def add_control(self, hazard_id: str, expected_revision: int, control: Control) -> Hazard:
        """Add a risk control measure (kept in ISO 12100 three-step order)."""

        def work(repo: Repository) -> Hazard:
            old = self._current(repo, hazard_id, expected_revision)
            data = old.draft().model_dump()
            data["controls"] = [*data["controls"], control.model_dump()]
            return self._revise(repo, old, self._checked_draft(data), "edit")

        return self._checked(Action.EDIT, hazard_id, work)

    def _signing_key(self, action: Action) -> Ed25519PrivateKey | None:
        """The signer's private key, read before the write lock (a prompt may wait); None when
        the role may not sign anyway (the write then refuses and logs it)."""
        with self._read() as repo:
            user = repo.user(self.user)
            confirmed = user is not None and repo.key_confirmed(user)
        if user is None or not allowed(user.role, action):
            return None
        if user.public_key is None:
            raise SigningError(
                f"{self.user} has no public key in this register: create a key pair with "
                f"`riseguard keys create`"
            )
        if not confirmed:
            raise SigningError(
                f"the key registered for {self.user} carries no proof that {self.user} holds "
                f"it (set before proofs, or by an admin): confirm it with `riseguard keys "
                f"confirm` as {self.user}"
            )
        key = load_key(self.user, self.passphrase)
        if public_key_text(key) != user.public_key:
            raise SigningError(
                f"{key_path(self.user)} is not the key this register holds for {self.user}"
            )
        return key

    def _sign(
        self, hazard_id: str, revision: int, meaning: SignatureMeaning, comment: str
    ) -> Hazard:
        action = Action.ACCEPT if meaning == "accepted" else Action.REVIEW
        key = self._signing_key(action)

        def work(repo: Repository) -> Hazard:
            old = repo.hazard(hazard_id)
            if old is None:
                raise NotFound(f"no hazard {hazard_id} in this register")
            check_signer(old, self.user, repo.authors_since_acceptance(hazard_id), revision)
            check_comment(meaning, comment)
            if meaning == "accepted":
                check_acceptable(old, self.method)
            assert key is not None  # the role allows signing (checked again by _checked)
            return _signed(repo, self.method, old, self.user, meaning, comment, key)

        return self._checked(action, hazard_id, work)

    def review(
        self,
        hazard_id: str,
        revision: int,
        meaning: Literal["reviewed", "changes-requested"] = "reviewed",
        comment: str = "",
    ) -> Hazard:
        """Sign a review of this revision ("reviewed" or "changes-requested" with a comment)."""
        return self._sign(hazard_id, revision, meaning, comment)

    def accept(self, hazard_id: str, revision: int, comment: str = "") -> Hazard:
        """Sign the acceptance of this revision's residual risk (domain rules apply)."""
        return self._sign(hazard_id, revision, "accepted", comment)

    # --- baselines ----------------------------------------------------------------------

    def create_baseline(self, name: str) -> BaselineInfo:
        """Freeze the register under `name` (reviewer/admin): its content hash in the chain."""
        check_baseline_name(name)

        def work(repo: Repository) -> BaselineInfo:
            if name in repo.baseline_rows():
                raise AlreadyExists(f"baseline {name} exists already: choose another name")
            frozen = snapshot(repo.hazards())
            content = canonical(frozen)
            digest = hashlib.sha256(content.encode()).hexdigest()
            now = utc_now()
            head = repo.head()
            seq = head[0] + 1 if head else 1  # the event that creates it
            repo.put_baseline(
                BaselineRow(
                    name=name,
                    created_by=self.user,
                    created_at=now,
                    seq=seq,
                    content_hash=digest,
                    content=content,
                )
            )
            after = {"content_hash": digest, "hazards": len(frozen)}
            repo.append(now, self.user, "baseline", f"baseline:{name}", None, None, after)
            return BaselineInfo(
                name=name,
                created_by=self.user,
                created_at=now,
                seq=seq,
                content_hash=digest,
                hazards=len(frozen),
            )

        return self._checked(Action.REVIEW, f"baseline:{name}", work)

    def baselines(self) -> list[BaselineInfo]:
        """Every baseline, oldest first."""
        with self._reader() as repo:
            return [
                BaselineInfo(
                    name=r.name,
                    created_by=r.created_by,
                    created_at=r.created_at,
                    seq=r.seq,
                    content_hash=r.content_hash,
                    hazards=len(json.loads(r.content)),
                )
                for r in repo.baseline_rows().values()
            ]

    def baseline_snapshot(self, name: str | None) -> Snapshot:
        """A baseline's frozen hazards (None: the working register now)."""
        with self._reader() as repo:
            if name is None:
                return snapshot(repo.hazards())
            row = repo.baseline_rows().get(name)
            content = row.content if row is not None else None
        if content is None:
            raise NotFound(f"no baseline {name} in this register")
        frozen: Snapshot = json.loads(content)
        return frozen

    def diff_baselines(self, first: str, second: str | None = None) -> list[str]:
        """Hazards added, removed and changed from baseline `first` to `second` (or now)."""
        return baseline_diff(
            self.baseline_snapshot(first), self.baseline_snapshot(second), self.method
        )

    # --- sheets ------------------------------------------------------------------------

    def export(self, fmt: Literal["csv", "xlsx", "json"]) -> bytes:
        """The whole register as a sheet: every field, deterministic bytes (round-trip exact)."""
        from hazards.sheets import export_sheet  # openpyxl loads only when a sheet is used

        with self._reader() as repo:
            hazards = repo.hazards()
            text = repo.meta("limits")
        limits = MachineLimits.model_validate_json(text) if text else None
        return export_sheet(hazards, self.method, fmt, limits)

    def import_file(self, path: Path) -> ImportResult:
        """Validate a whole sheet, then apply all of it in one transaction (or nothing)."""
        from hazards.sheets import plan_import, read_limits, read_sheet

        rows, problems = read_sheet(path, self.method)
        limits, limit_problems = read_limits(path)
        problems = limit_problems + problems

        def work(repo: Repository) -> ImportResult:
            user = self._require(repo, Action.IMPORT)
            may_restore = allowed(user.role, Action.RESTORE)
            plan = plan_import(rows, problems, repo, may_restore, self.method, self.user)
            created, edited, restored, unchanged = [], [], [], []
            for item in plan:
                if item.record is not None:
                    item = item.model_copy(
                        update={"record": assign_control_ids(item.record, None, 0)}
                    )
                    assert item.record is not None
                    repo.insert(item.record, self.method)
                    repo.append(
                        utc_now(),
                        self.user,
                        "restore",
                        item.record.id,
                        item.record.revision,
                        None,
                        item.record.snapshot(),
                        note=f"restored from {path.name}",
                    )
                    restored.append(item.record.id)
                elif item.current is None:
                    now = utc_now()
                    hazard = _first_revision(item.draft, self.user, now)
                    repo.insert(hazard, self.method)
                    repo.append(
                        now,
                        self.user,
                        "import",
                        hazard.id,
                        1,
                        None,
                        hazard.draft().model_dump(mode="json"),
                        note=f"imported from {path.name}",
                    )
                    created.append(hazard.id)
                elif item.draft == item.current.draft():
                    unchanged.append(item.draft.id)
                else:
                    self._revise(repo, item.current, item.draft, "import")
                    edited.append(item.draft.id)
            text = repo.meta("limits")
            old = MachineLimits.model_validate_json(text) if text else None
            changed = limits is not None and limits != old
            if changed:
                assert limits is not None
                _store_limits(repo, utc_now(), self.user, old, limits)
            return ImportResult(
                created=tuple(created),
                edited=tuple(edited),
                restored=tuple(restored),
                unchanged=tuple(unchanged),
                limits=changed,
            )

        return self._checked(Action.IMPORT, f"import:{path.name}", work)


def _register_exists(engine: Engine) -> bool:
    if not has_tables(engine):
        return False
    if not schema_is_current(engine):
        return True
    with Session(engine) as session:
        return Repository(session).meta("created_at") is not None


def _create(engine: Engine, user: str, empty: bool, method: RiskMethod | None) -> bool:
    """Create the register once (serialised on the chain head): False if another process did."""
    migrate(engine)
    chosen = method or default_method()
    with Session(write_engine(engine), expire_on_commit=False) as session, session.begin():
        repo = Repository(session)
        repo.lock()
        if repo.meta("created_at") is not None:
            return False
        now = utc_now()
        repo.set_meta("method", chosen.to_json())
        repo.set_meta("created_at", now)
        repo.set_meta("created_by", user)
        repo.set_meta("example", "false" if empty else "true")
        repo.put_user(User(name=user, role=Role.ADMIN, created_by=user, created_at=now))
        method_data = json.loads(chosen.to_json())
        init = {"method": chosen.id, "method_digest": state_digest(method_data)}
        repo.append(now, user, "init", "register", None, None, init)
        repo.append(now, user, "user", f"user:{user}", None, None, {"role": Role.ADMIN.value})
        if not empty:
            for draft in example_hazards(chosen):
                hazard = _first_revision(draft, SEED_AUTHOR, now)
                repo.insert(hazard, chosen)
                repo.append(
                    now,
                    SEED_AUTHOR,
                    "add",
                    hazard.id,
                    1,
                    None,
                    hazard.draft().model_dump(mode="json"),
                    note="example register: to be reviewed, not an assessment",
                )
            _example_signatures(repo, chosen, now)
            _store_limits(repo, now, SEED_AUTHOR, None, EXAMPLE_LIMITS)
    return True


EXAMPLE_REVIEWER = "example-reviewer"
EXAMPLE_SIGNED = "HZ-015"  # reviewed, then accepted, by the example reviewer


def _example_signatures(repo: Repository, method: RiskMethod, now: str) -> None:
    """A reviewer with a fixed, public EXAMPLE key signs one example hazard, so that a fresh
    audit pack shows real, checkable signatures. EXAMPLE keys prove nothing about anyone."""
    hazard = repo.hazard(EXAMPLE_SIGNED)
    if hazard is None or not _acceptable(hazard, method):
        return
    key = example_key(EXAMPLE_REVIEWER)
    public = public_key_text(key)
    reviewer = User(
        name=EXAMPLE_REVIEWER, role=Role.REVIEWER, created_by=SEED_AUTHOR, created_at=now,
        public_key=public,
    )  # fmt: skip
    repo.put_user(reviewer)
    entity = f"user:{EXAMPLE_REVIEWER}"
    repo.append(now, SEED_AUTHOR, "user", entity, None, None, {"role": Role.REVIEWER.value})
    proof = sign(key, key_statement(EXAMPLE_REVIEWER, public, now))  # the key registers itself
    registration = {"public_key": public, "at": now, "proof": proof}
    repo.append(now, EXAMPLE_REVIEWER, "user-key", entity, None, {"public_key": None}, registration)
    note = "EXAMPLE signature with the EXAMPLE key: not a real review"
    hazard = _signed(repo, method, hazard, EXAMPLE_REVIEWER, "reviewed", note, key, now)
    _signed(repo, method, hazard, EXAMPLE_REVIEWER, "accepted", note, key, now)


def _acceptable(hazard: Hazard, method: RiskMethod) -> bool:
    try:
        check_acceptable(hazard, method)
    except RuleViolation:
        return False
    return True


def _engine(url: str | None, *, create: bool) -> tuple[Engine, str]:
    resolved = resolve_url(url)
    try:
        return make_engine(resolved, create_folder=create), resolved
    except (ImportError, OperationalError) as exc:
        raise StorageError(f"{resolved}: cannot open: {exc}") from None


def init_register(
    url: str | None = None,
    user: str | None = None,
    *,
    empty: bool = False,
    method: RiskMethod | None = None,
) -> RegisterService:
    """Create a register (seeded with the example unless `empty`); AlreadyExists if there is one.

    The creating user becomes its first admin.
    """
    engine, resolved = _engine(url, create=True)
    name = check_user_name(user or default_user(engine))
    try:
        if _register_exists(engine) or not _create(engine, name, empty, method):
            raise AlreadyExists(f"{resolved}: a register exists already; nothing was changed")
    except OperationalError as exc:
        raise StorageError(f"{resolved}: cannot open: {exc.orig}") from None
    return RegisterService(engine, resolved, name)


def open_register(
    url: str | None = None,
    user: str | None = None,
    *,
    create: bool = True,
    method: RiskMethod | None = None,
) -> RegisterService:
    """Open the register at `url` (or `RISEGUARD_DB`, or the default file) as `user`.

    A missing register is created and seeded with the example (unless `create` is False, then
    BadInput, and a missing SQLite file or folder is left uncreated); an older schema is
    migrated.
    """
    resolved = resolve_url(url)
    missing = f"{resolved}: no register here (create one with `riseguard init`)"
    engine, resolved = _engine(resolved, create=create)  # checks the URL, connects not yet
    path = sqlite_path(resolved)
    if not create and path is not None and not path.is_file():
        engine.dispose()
        raise BadInput(missing)
    name = check_user_name(user or default_user(engine))
    created = False
    try:
        if _register_exists(engine):
            migrate(engine)
        elif create:
            created = _create(engine, name, False, method)
        else:
            raise BadInput(missing)
    except OperationalError as exc:
        raise StorageError(f"{resolved}: cannot open: {exc.orig}") from None
    service = RegisterService(engine, resolved, name)
    service.created = created
    return service


__all__ = [
    "HazardFilter",
    "ImportResult",
    "RegisterError",
    "RegisterInfo",
    "RegisterService",
    "default_user",
    "init_register",
    "open_register",
]
