"""Fixtures of the TUI tests: a fresh example register in a temporary SQLite file per test."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hazards.roles import Role
from hazards.service import RegisterService, open_register
from tests.hazards.conftest import give_key


@pytest.fixture(autouse=True)
def _record_notifications(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep the message of every notification an app shows, for `pilot.notifications`."""
    from textual.app import App

    from tests.safetycase.tui.pilot import NOTIFIED_ATTR

    original = App.notify

    def notify(self: App[Any], message: str, *args: Any, **kwargs: Any) -> None:
        self.__dict__.setdefault(NOTIFIED_ATTR, []).append(str(message))
        original(self, message, *args, **kwargs)

    monkeypatch.setattr(App, "notify", notify)


@pytest.fixture(autouse=True)
def _no_user_keymap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Never read the user's own keymap file in tests."""
    monkeypatch.setenv("RISEGUARD_KEYMAP", str(tmp_path / "no-keymap.toml"))


@pytest.fixture(scope="session")
def seeded_register(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A freshly created example register with its evidence tables, made once per session."""
    from safetycase.evidence_service import open_evidence

    path = tmp_path_factory.mktemp("template") / "register.db"
    evidence = open_evidence(f"sqlite:///{path}", "alice")
    evidence.register.engine.dispose()  # checkpoints the WAL into the file
    return path


@pytest.fixture
def db_url(tmp_path: Path, seeded_register: Path) -> str:
    """A temporary copy of the example register, created by `alice` (never the user's own)."""
    target = tmp_path / "register.db"
    shutil.copyfile(seeded_register, target)
    return f"sqlite:///{target}"


@pytest.fixture
def admin(db_url: str) -> RegisterService:
    """The example register, opened by its creator (admin) `alice`, with her signing key."""
    service = open_register(db_url, "alice")
    give_key(service)
    return service


@pytest.fixture
def reviewer(admin: RegisterService, db_url: str) -> Iterator[RegisterService]:
    """The same register as `bob`, a reviewer."""
    admin.add_user("bob", Role.REVIEWER)
    bob = open_register(db_url, "bob")
    give_key(bob)
    yield bob
