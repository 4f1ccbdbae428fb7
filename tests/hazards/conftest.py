"""Shared fixtures of the register tests: one database per test, on SQLite and on PostgreSQL.

PostgreSQL tests read `RISEGUARD_TEST_PG_URL` and skip (with the reason) when it is unset;
each test gets a fresh schema through `search_path`, dropped afterwards.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from unittest.mock import patch

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from sqlalchemy import Engine, create_engine, text
from sqlalchemy.engine import make_url

from hazards.roles import Role
from hazards.service import EXAMPLE_REVIEWER, RegisterService, init_register, open_register
from hazards.signing import create_key, example_key, key_path, load_key, public_key_text

PASSPHRASE = b"test passphrase"

PG_ENV = "RISEGUARD_TEST_PG_URL"


def _pg_base() -> str:
    base = os.environ.get(PG_ENV)
    if not base:
        pytest.skip(f"{PG_ENV} is unset: PostgreSQL tests skip (bash .ci/run sets it)")
    return base


@contextmanager
def fresh_schema() -> Iterator[str]:
    """A PostgreSQL URL whose search_path is a new schema, dropped afterwards."""
    base = _pg_base()
    schema = f"hz_test_{uuid.uuid4().hex[:12]}"
    admin = create_engine(base)
    with admin.begin() as conn:
        conn.execute(text(f'CREATE SCHEMA "{schema}"'))
    url = make_url(base).update_query_dict({"options": f"-csearch_path={schema}"})
    try:
        yield url.render_as_string(hide_password=False)
    finally:
        with admin.begin() as conn:
            conn.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))
        admin.dispose()


@pytest.fixture
def pg_url() -> Iterator[str]:
    """A PostgreSQL URL on a fresh schema of its own (dropped after the test)."""
    with fresh_schema() as url:
        yield url


@pytest.fixture
def other_pg_url() -> Iterator[str]:
    """A second, independent PostgreSQL schema (for moving registers between databases)."""
    with fresh_schema() as url:
        yield url


@pytest.fixture
def sqlite_url(tmp_path: Path) -> str:
    """A SQLite file in the test's temporary directory (not created yet)."""
    return f"sqlite:///{tmp_path / 'register.db'}"


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """The same storage test on both engines."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'register.db'}"
    url: str = request.getfixturevalue("pg_url")
    return url


@pytest.fixture(autouse=True)
def signing_keys(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Private keys in a folder of the test's; the passphrase from a file (non-interactive)."""
    home = tmp_path_factory.mktemp("signing")
    keys = home / "keys"
    secret = home / "passphrase"
    secret.write_bytes(PASSPHRASE + b"\n")
    monkeypatch.setenv("RISEGUARD_KEYS", str(keys))
    monkeypatch.setenv("RISEGUARD_PASSPHRASE_FILE", str(secret))
    return keys


@contextmanager
def logged_in_as(name: str) -> Iterator[None]:
    """Act as if the operating system (or PostgreSQL) knew this process as `name`."""
    with patch.object(RegisterService, "identity", lambda _self: name):
        yield


def register_own_key(service: RegisterService, key: Ed25519PrivateKey) -> str:
    """Register `key` as the service user's own (logged in as them); the public key."""
    with logged_in_as(service.user):
        service.register_key(key)
    return public_key_text(key)


def give_key(service: RegisterService) -> str:
    """The service user's key pair (created on this computer if missing), registered by the
    user themself with its proof of possession; the public key."""
    if service.user == EXAMPLE_REVIEWER:
        return register_own_key(service, example_key(service.user))
    if not key_path(service.user).exists():
        create_key(service.user, PASSPHRASE)
    return register_own_key(service, load_key(service.user, lambda _name: PASSPHRASE))


OpenAs = Callable[[str], RegisterService]


@pytest.fixture
def open_as(db_url: str) -> Iterator[OpenAs]:
    """Open the test register as a named user (services are closed after the test)."""
    opened: list[RegisterService] = []

    def factory(user: str) -> RegisterService:
        service = open_register(db_url, user)
        opened.append(service)
        return service

    yield factory
    for service in opened:
        service.close()


@pytest.fixture
def team(db_url: str) -> Iterator[dict[str, RegisterService]]:
    """A seeded register created by `admin`, with users of every role (sharing one engine)."""
    creator = init_register(db_url, "admin")
    for name, role in (
        ("olga", Role.OPERATOR),
        ("erik", Role.ENGINEER),
        ("emma", Role.ENGINEER),
        ("rita", Role.REVIEWER),
        ("ravi", Role.REVIEWER),
    ):
        creator.add_user(name, role)
    names = ("olga", "erik", "emma", "rita", "ravi")
    members = {name: RegisterService(creator.engine, creator.url, name) for name in names}
    for member in (creator, *members.values()):
        give_key(member)
    yield {"admin": creator, **members}
    creator.close()


def raw_engine(url: str) -> Engine:
    """A plain engine on the test database, for tampering with stored rows by raw SQL."""
    return create_engine(url)
