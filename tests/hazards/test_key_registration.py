"""Registering a key proves possession (issue 15): the key signs (user, key, time), replay
checks it; only the user registers their key; a replacement needs the old key or a revocation."""

from __future__ import annotations

from pathlib import Path

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from sqlalchemy.orm import Session

from hazards.audit import utc_now
from hazards.errors import PermissionDenied, RuleViolation
from hazards.persistence import write_engine
from hazards.repository import Repository
from hazards.roles import Role
from hazards.service import RegisterService, init_register
from hazards.signing import SigningError, public_key_text
from tests.hazards.conftest import give_key, logged_in_as, register_own_key


def _team(tmp_path: Path) -> tuple[RegisterService, RegisterService]:
    admin = init_register(f"sqlite:///{tmp_path / 'r.db'}", "admin")
    admin.add_user("rita", Role.REVIEWER)
    return admin, RegisterService(admin.engine, admin.url, "rita")


def test_the_registration_event_carries_a_proof_that_replay_checks(tmp_path: Path) -> None:
    admin, rita = _team(tmp_path)
    public = give_key(rita)
    event = [e for e in admin.events() if e.action == "user-key"][-1]
    assert event.actor == "rita" and public in event.after and '"proof"' in event.after
    assert admin.verify_audit().intact
    rita.review("HZ-001", 1)  # a confirmed key signs
    admin.close()


def test_a_new_key_needs_the_old_keys_signature_or_a_revocation(tmp_path: Path) -> None:
    admin, rita = _team(tmp_path)
    old = Ed25519PrivateKey.generate()
    register_own_key(rita, old)
    new = Ed25519PrivateKey.generate()
    with pytest.raises(RuleViolation, match="rita has another key registered"):
        register_own_key(rita, new)  # whoever logs in as rita cannot just swap her key
    with logged_in_as("rita"):
        rita.register_key(new, previous=old)  # the old key hands over to the new one
    assert rita.whoami().public_key == public_key_text(new)
    with pytest.raises(PermissionDenied, match="rita may not revoke the key of admin"):
        rita.revoke_key("admin")
    own = pytest.raises(PermissionDenied, match="rita may not revoke the key of rita")
    with own, logged_in_as("rita"):  # else whoever logs in as rita could swap her key
        rita.revoke_key("rita")
    admin.revoke_key("rita")  # a lost key: an admin revokes it ...
    assert rita.whoami().public_key is None
    third = Ed25519PrivateKey.generate()
    register_own_key(rita, third)  # ... and rita registers a new one herself
    assert admin.verify_audit().intact
    admin.close()


def test_a_key_set_without_a_proof_cannot_sign_until_confirmed(tmp_path: Path) -> None:
    admin, rita = _team(tmp_path)
    public = give_key(rita)
    engine = write_engine(admin.engine)
    with Session(engine) as session, session.begin():  # as an admin's `keys set` used to
        repo = Repository(session)
        repo.lock()
        user = repo.user("rita")
        assert user is not None
        repo.put_user(user.model_copy(update={"public_key": public}))
        repo.append(utc_now(), "admin", "user-key", "user:rita", None, None, {"public_key": public})
    assert admin.verify_audit().intact  # history of before proofs: valid, but unconfirmed
    with pytest.raises(SigningError, match="carries no proof that rita holds it"):
        rita.review("HZ-001", 1)
    give_key(rita)  # `keys confirm`: the same key, now with its proof
    rita.review("HZ-001", 1)
    admin.close()
