"""Storage: where the register lives, its own migration table, first-run creation, the seed."""

from __future__ import annotations

from pathlib import Path

import pytest
from sqlalchemy import inspect, text

from hazards.errors import BadInput
from hazards.hazard import ControlStep, assess
from hazards.method import BUILTIN_METHODS, default_method
from hazards.persistence import VERSION_TABLE, resolve_url, script_heads
from hazards.seed import example_hazards
from hazards.service import init_register, open_register
from tests.hazards.conftest import raw_engine

SAFETY_FUNCTIONS = {
    "SF-SYNC", "SF-FOLLOWING", "SF-SINGULAR", "SF-STROKE", "SF-OVERLOAD",
    "SF-ESTOP", "SF-POWERLOSS", "SF-THERMAL", "SF-SEATLOAD", "SF-WATCHDOG", "SF-FEEDBACK",
}  # fmt: skip


def test_url_resolution_order(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.delenv("RISEGUARD_DB", raising=False)
    assert resolve_url(None) == f"sqlite:///{tmp_path / 'data' / 'riseguard' / 'register.db'}"
    monkeypatch.setenv("RISEGUARD_DB", "postgresql+psycopg://u@h/db")
    assert resolve_url(None) == "postgresql+psycopg://u@h/db"
    assert resolve_url("sqlite:///x.db") == "sqlite:///x.db"
    assert resolve_url(str(tmp_path / "plain.db")) == f"sqlite:///{tmp_path / 'plain.db'}"


def test_the_default_register_is_created_in_the_user_data_directory(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.delenv("RISEGUARD_DB", raising=False)
    service = open_register(None, "me")
    assert service.created and len(service.list_hazards()) == 15
    assert (tmp_path / "data" / "riseguard" / "register.db").is_file()
    service.close()


def test_unsupported_and_missing_databases_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(BadInput, match="only sqlite:/// and postgresql"):
        open_register("mysql://x/y", "me")
    with pytest.raises(BadInput, match="no register here"):
        open_register(f"sqlite:///{tmp_path / 'none.db'}", "me", create=False)
    assert not (tmp_path / "none.db").exists()


def test_own_version_table_beside_another_packages_migrations(db_url: str) -> None:
    engine = raw_engine(db_url)
    with engine.begin() as conn:
        conn.execute(text("CREATE TABLE alembic_version (version_num VARCHAR(32) NOT NULL)"))
        conn.execute(text("INSERT INTO alembic_version VALUES ('safetycase_0007')"))
    service = init_register(db_url, "admin")
    with engine.connect() as conn:
        assert conn.execute(text("SELECT version_num FROM alembic_version")).scalar() == (
            "safetycase_0007"
        )
        newest = conn.execute(text(f"SELECT version_num FROM {VERSION_TABLE}")).scalar()
        assert {newest} == script_heads()
    assert {"hz_hazards", "hz_audit", "hz_audit_head"} <= set(inspect(engine).get_table_names())
    engine.dispose()
    service.close()


def test_sqlite_runs_in_wal_mode(sqlite_url: str) -> None:
    service = init_register(sqlite_url, "admin", empty=True)
    with service.engine.connect() as conn:
        assert conn.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
    service.close()


def test_example_register_residuals_end_between_5_and_9_as_in_the_paper() -> None:
    method = default_method()
    drafts = example_hazards(method)
    finals = [assess(d, method).final_risk for d in drafts]
    assert min(finals) >= 5 and max(finals) == 9
    for d in drafts:
        assert d.controls, d.id
        a = assess(d, method)
        assert a.residual is not None and a.residual.risk < a.initial.risk, d.id
        if a.final_band == "alarp":
            assert d.rationale, f"{d.id} is ALARP without a rationale"
        for c in d.controls:
            assert c.safety_function in SAFETY_FUNCTIONS or (
                c.safety_function is None
                and c.step in (ControlStep.DESIGN, ControlStep.INFORMATION)
            ), d.id


def test_every_named_safety_function_is_used_by_the_example() -> None:
    used = {sf for d in example_hazards(default_method()) for sf in d.safety_functions}
    assert used == SAFETY_FUNCTIONS


def test_the_example_register_is_marked_and_the_empty_one_is_not(tmp_path: Path) -> None:
    seeded = init_register(f"sqlite:///{tmp_path / 'a.db'}", "admin")
    empty = init_register(f"sqlite:///{tmp_path / 'b.db'}", "admin", empty=True)
    assert seeded.info().example and not empty.info().example
    assert {h.created_by for h in seeded.hazards()} == {"example-seed"}
    statuses = {h.id: h.status.value for h in seeded.hazards()}
    assert statuses.pop("HZ-015") == "accepted"  # signed with the EXAMPLE key
    assert set(statuses.values()) == {"open"}
    signer = seeded.get("HZ-015").signatures[-1]
    assert signer.signer == "example-reviewer" and "EXAMPLE" in signer.comment
    assert empty.list_hazards() == []
    seeded.close()
    empty.close()


def test_the_example_can_be_seeded_under_the_iso_method(tmp_path: Path) -> None:
    method = BUILTIN_METHODS["iso14971-5x5"]
    service = init_register(f"sqlite:///{tmp_path / 'iso.db'}", "admin", method=method)
    assert service.method.id == "iso14971-5x5"
    assert len(service.list_hazards()) == 15
    assert set(service.get("HZ-001").initial.scores) == {"S", "P"}
    service.close()
