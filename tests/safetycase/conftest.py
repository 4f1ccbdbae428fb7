"""Shared fixtures of the safety-case tests: registers on temporary SQLite files (or a fresh
PostgreSQL schema from `RISEGUARD_TEST_PG_URL`), evidence services, and a real journal written
by the supervisor's simulator.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from safetycase.evidence import running_version
from safetycase.evidence_service import EvidenceService, open_evidence

PG_ENV = "RISEGUARD_TEST_PG_URL"


@pytest.fixture(autouse=True)
def _signing_keys(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> Path:
    """Signing keys in a folder of the test's, the passphrase from a file (non-interactive)."""
    from tests.hazards.conftest import PASSPHRASE

    home = tmp_path_factory.mktemp("signing")
    secret = home / "passphrase"
    secret.write_bytes(PASSPHRASE + b"\n")
    monkeypatch.setenv("RISEGUARD_KEYS", str(home / "keys"))
    monkeypatch.setenv("RISEGUARD_PASSPHRASE_FILE", str(secret))
    return home / "keys"


@contextmanager
def fresh_pg_schema() -> Iterator[str]:
    """A PostgreSQL URL whose search_path is a new schema, dropped afterwards."""
    base = os.environ.get(PG_ENV)
    if not base:
        pytest.skip(f"{PG_ENV} is unset: PostgreSQL tests skip (bash .ci/run sets it)")
    schema = f"sc_test_{uuid.uuid4().hex[:12]}"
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
def sqlite_url(tmp_path: Path) -> str:
    """A SQLite register file in the test's temporary directory (not created yet)."""
    return f"sqlite:///{tmp_path / 'register.db'}"


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """The same storage test on both engines."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'register.db'}"
        return
    with fresh_pg_schema() as url:
        yield url


@pytest.fixture
def service(sqlite_url: str) -> EvidenceService:
    """The evidence service of a fresh seeded register, as its admin `alice`."""
    return open_evidence(sqlite_url, "alice")


def run_simulator(
    journal: Path, cycles: int, *, speed: int = 10, seed: int = 0, version: str | None = None
) -> dict[str, Any]:
    """Run the supervisor's simulator briefly, journalling into `journal` (SQLite file)."""
    from supervisor.journal import Journal
    from supervisor.simulate import Scenario, SimulationRequest

    scenario = Scenario(SimulationRequest(cycles=cycles, load_kg=10.0, speed=speed, seed=seed))
    stamp = scenario.sup.settings.config_hash()
    sink = Journal(f"sqlite:///{journal}", config_hash=stamp, backend="sim", version=version)
    scenario.sup.journal = sink
    result = scenario.run().result()
    sink.close()
    return result


@pytest.fixture(scope="session")
def sim_journal(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """A real journal of two simulated cycles (10 kg, speed 10) and the simulator's result."""
    path = tmp_path_factory.mktemp("journal") / "journal.db"
    return path, run_simulator(path, 2)


def verify_json(tmp_path: Path, records: list[dict[str, Any]], **top: Any) -> Path:
    """A file in the shape of `riseguard-supervisor verify --json` (top level + `records`)."""
    data = {"software_version": running_version(), "config_hash": "4e26f6373a3d935c", **top}
    data["records"] = records
    path = tmp_path / f"verify-{uuid.uuid4().hex[:6]}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def recovery_record(kind: str, sf: str, runs: int = 5, passes: int = 5) -> dict[str, Any]:
    """One fault kind's record of verify's recovery campaign (its `recovery` list)."""
    return {
        "kind": kind,
        "safety_function": sf,
        "runs": runs,
        "passes": passes,
        "passed": passes == runs,
        "states_covered": ["hold", "stand"],
        "worst_time_to_recover_s": 21.3,
        "worst_sync_error_during_recovery_mm": 7.96,
    }


def sf_record(sf: str, runs: int = 5, passes: int = 5) -> dict[str, Any]:
    """One per-safety-function record of a verification campaign."""
    return {
        "safety_function": sf,
        "runs": runs,
        "passes": passes,
        "worst_detection_latency_s": 0.02,
        "worst_reaction_latency_s": 0.0,
        "worst_travel_after_stop_mm": 0.4,
    }


# A safety function carried by one two-channel Category 3 subsystem (`sf edit --subsystems`).
DC = {"fraction": 0.9, "basis": "entered", "source": "test: cross-monitoring"}
ONE_CHANNEL_CAT3 = [
    {
        "name": "two-channel stop",
        "category": "3",
        "channels": [
            [{"name": "A", "mttfd_years": 60.0, "mttfd_source": "test", "dc": DC}],
            [{"name": "B", "mttfd_years": 60.0, "mttfd_source": "test", "dc": DC}],
        ],
        "ccf": [
            {"measure": m, "how": "test"} for m in ("separation", "diversity", "protection", "emc")
        ],
    }
]
