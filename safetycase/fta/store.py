"""The register's fault trees: Open-PSA MEF XML with the top gate and hazards, under the chain.

Each tree is a row of `sc_fault_trees` (its XML as imported, the gate analysed, the hazards its
top event stands for: the manifest's entry, in the register). Every import, edit and delete
is an event on `tree:NAME` carrying the row's `state` digest, which `audit verify` compares
with the row (chain_state.py). Engineers and admins change trees; everyone reads them.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from hazards.audit import utc_now
from hazards.errors import NotFound, PermissionDenied, RuleViolation, StaleRevision
from hazards.persistence import AuditRow
from hazards.replay import Replayed, state_digest
from hazards.repository import Repository, canonical
from hazards.roles import Action, Role, allowed
from safetycase.chain_state import first_state_disagreement, newest_events
from safetycase.evidence_service import EvidenceService
from safetycase.fta.analysis import analyse
from safetycase.fta.mef import parse_mef, to_mef
from safetycase.fta.model import FaultTree
from safetycase.persistence import FaultTreeRow

PREFIX = "tree:"
SEED_AUTHOR = "example-seed"
NAME_MAX = 128  # the column's size, the same on SQLite and PostgreSQL


def tree_entity(name: str) -> str:
    """The audit entity of one fault tree."""
    return f"{PREFIX}{name}"


def _rows(session: Session) -> dict[str, dict[str, Any]]:
    query = select(*FaultTreeRow.__table__.columns)
    return {r.name: dict(r._mapping) for r in session.connection().execute(query)}


def first_tree_disagreement(session: Session, replayed: Replayed) -> str | None:
    """The first fault tree whose row differs from its newest event, as one line."""
    rows = _rows(session)
    entities = {tree_entity(k) for k in rows} | {e for e in replayed.last if e.startswith(PREFIX)}
    recorded = newest_events(session, replayed, entities)
    return first_state_disagreement("sc_fault_trees", rows, recorded, entity=tree_entity)


def stored_trees(session: Session) -> list[tuple[FaultTreeRow, FaultTree]]:
    """Every stored tree (row, parsed model), in the order they were added."""
    rows = session.execute(select(FaultTreeRow).order_by(FaultTreeRow.position)).scalars()
    return [(r, parse_mef(r.xml.encode("utf-8"), f"(register tree {r.name})")) for r in rows]


def put_tree(
    repo: Repository,
    user: str,
    action: str,
    xml: str,
    hazards: Sequence[str],
    top: str | None,
    note: str = "",
    expected_revision: int | None = None,
) -> FaultTreeRow:
    """Store (create or replace) the tree `xml` holds, analysed first (FaultTreeError if it
    cannot be), and append its event."""
    from safetycase.analyses import AnalysesError

    tree = parse_mef(xml.encode("utf-8"), "(tree)")
    for what, name in (("fault tree name", tree.name), ("top gate", top or "")):
        if len(name) > NAME_MAX:
            raise AnalysesError(f"{what} {name[:40]}…: expected at most {NAME_MAX} characters")
    analyse(tree, top)  # refuse a tree that cannot be analysed before storing it
    session = repo.session
    row = session.get(FaultTreeRow, tree.name)
    if expected_revision is not None and (row.revision if row else 0) != expected_revision:
        raise StaleRevision(tree.name, expected_revision, row.revision if row else 0)
    before = None
    now = utc_now()
    if row is None:
        last = session.execute(select(func.max(FaultTreeRow.position))).scalar()
        row = FaultTreeRow(name=tree.name, position=int(last or 0) + 1, revision=0)
        session.add(row)
    else:
        before = {"hazards": json.loads(row.hazards), "top": row.top, "xml": _digest(row.xml)}
    row.xml, row.top, row.hazards = xml, top, canonical(list(hazards))
    row.revision, row.updated_by, row.updated_at = row.revision + 1, user, now
    session.flush()
    after = {
        "hazards": list(hazards),
        "top": top,
        "xml": _digest(xml),
        "state": state_digest(_rows(session)[tree.name]),
    }
    repo.append(now, user, action, tree_entity(tree.name), row.revision, before, after, note)
    return row


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class TreeService:
    """The register's fault trees as one user sees them."""

    def __init__(self, evidence: EvidenceService) -> None:
        self.evidence = evidence

    def _write(self, action: Action, note: str, work: Any) -> Any:
        user_name = self.evidence.user
        try:
            with self.evidence._write() as (repo, _store):
                user = repo.user(user_name)
                if user is None or not allowed(user.role, action):
                    who = f"{user_name} ({user.role.value})" if user else f"{user_name} (no user)"
                    roles = "/".join(r.value for r in Role if allowed(r, action))
                    raise PermissionDenied(f"{who} may not {action.value} fault trees: {roles} may")
                return work(repo)
        except (PermissionDenied, RuleViolation, StaleRevision, NotFound) as exc:
            with self.evidence._write() as (repo, _store):
                repo.append(utc_now(), user_name, "refused", "tree", note=f"{note}: {exc}")
            raise

    def import_tree(
        self, data: bytes, source: str, hazards: Sequence[str], top: str | None = None
    ) -> FaultTreeRow:
        """Store the tree of an MEF document (replacing one of the same name)."""
        from safetycase.analyses import AnalysesError, check_hazard_ids

        try:
            xml = data.decode("utf-8")
        except UnicodeDecodeError:
            raise AnalysesError(f"{source}: expected UTF-8 XML") from None
        check_hazard_ids(hazards, source)

        def work(repo: Repository) -> FaultTreeRow:
            return put_tree(
                repo, self.evidence.user, "fta-import", xml, hazards, top, f"from {source}"
            )

        result: FaultTreeRow = self._write(Action.IMPORT, "fta-import", work)
        return result

    def update_tree(self, tree: FaultTree, revision: int) -> FaultTreeRow:
        """Store an edited tree (e.g. a probability changed on screen) read at `revision`."""

        def work(repo: Repository) -> FaultTreeRow:
            row = repo.session.get(FaultTreeRow, tree.name)
            if row is None:
                raise NotFound(f"no fault tree {tree.name} in this register")
            hazards, top = json.loads(row.hazards), row.top
            return put_tree(
                repo, self.evidence.user, "fta-edit", to_mef(tree), hazards, top, "", revision
            )

        result: FaultTreeRow = self._write(Action.EDIT, "fta-edit", work)
        return result

    def delete(self, name: str) -> None:
        """Remove a tree from the register (its history stays in the trail)."""

        def work(repo: Repository) -> None:
            row = repo.session.get(FaultTreeRow, name)
            if row is None:
                raise NotFound(f"no fault tree {name} in this register")
            repo.session.delete(row)
            after = {"deleted": True, "state": None}
            repo.append(
                utc_now(), self.evidence.user, "fta-delete", tree_entity(name), None, None, after
            )

        self._write(Action.EDIT, "fta-delete", work)

    def xml(self, name: str) -> str:
        """The stored MEF XML of one tree."""
        self.evidence.register.whoami()
        with self.evidence._read() as store:
            row = store.session.get(FaultTreeRow, name)
            if row is None:
                raise NotFound(f"no fault tree {name} in this register (see `riseguard fta list`)")
            return row.xml


def seed_example_trees(repo: Repository, trees: Sequence[tuple[str, Sequence[str]]]) -> bool:
    """Store the example register's trees (XML text, hazards) by the seed author, once: never
    again after any tree event (trees deleted stay deleted); whether it did."""
    session = repo.session
    seen = session.execute(
        select(AuditRow.seq).where(AuditRow.entity.startswith(PREFIX)).limit(1)
    ).first()
    if seen is not None or session.execute(select(FaultTreeRow.name).limit(1)).first():
        return False
    note = "example register: EXAMPLE fault tree, to be reviewed, not an analysis"
    for xml, hazards in trees:
        put_tree(repo, SEED_AUTHOR, "fta-import", xml, hazards, None, note)
    return True
