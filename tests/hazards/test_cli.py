"""`riseguard init / hazards / users / audit`: what a user sees, and the exit codes."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
from sqlalchemy import text
from typer.testing import CliRunner, Result

from hazards.service import open_register
from safetycase.cli import app
from tests.hazards.conftest import give_key, raw_engine

Run = Callable[..., Result]


@pytest.fixture
def run(fresh: Run, sqlite_url: str) -> Run:
    """`fresh` on a register `admin` created with `init` (seeded with the example)."""
    assert fresh("init").exit_code == 0
    return fresh


@pytest.fixture
def fresh(sqlite_url: str, monkeypatch: pytest.MonkeyPatch) -> Run:
    """Run the CLI on the test register (via RISEGUARD_DB, not created yet) as `admin`."""
    monkeypatch.setenv("RISEGUARD_DB", sqlite_url)
    monkeypatch.setenv("RISEGUARD_USER", "admin")
    runner = CliRunner()

    def invoke(*args: str) -> Result:
        return runner.invoke(app, list(args), catch_exceptions=False)

    return invoke


def test_init_creates_a_seeded_register_once(fresh: Run, sqlite_url: str) -> None:
    run = fresh
    result = run("init")
    assert result.exit_code == 0
    assert f"created {sqlite_url}: method care-robot-sheet, 15 hazards, admin is admin" in (
        result.stdout
    )
    assert "EXAMPLE register" in result.stdout
    again = run("init", "--empty")
    assert again.exit_code == 1
    assert "a register exists already; nothing was changed" in again.stderr


def test_init_empty_with_the_iso_method(fresh: Run) -> None:
    run = fresh
    result = run("init", "--empty", "--method", "iso14971-5x5")
    assert result.exit_code == 0 and "method iso14971-5x5, 0 hazards" in result.stdout
    listing = run("hazards", "list")
    assert "0 hazard(s)" in listing.stdout and "EXAMPLE" not in listing.stdout


def test_only_init_creates_a_register(fresh: Run, sqlite_url: str) -> None:
    result = fresh("hazards", "list", "--band", "low")
    assert result.exit_code == 2
    assert result.stderr == (
        f"error: {sqlite_url}: no register here (create one with `riseguard init`)\n"
    )
    assert not Path(sqlite_url.removeprefix("sqlite:///")).exists()
    assert fresh("init").exit_code == 0
    listed = fresh("hazards", "list", "--band", "low")
    assert "6 hazard(s)" in listed.stdout
    assert "HZ-005" in listed.stdout and "HZ-001" not in listed.stdout


def test_db_option_beats_the_environment(run: Run, tmp_path: Path) -> None:
    other = f"sqlite:///{tmp_path / 'other.db'}"
    assert run("init", "--empty", "--db", other).exit_code == 0
    listing = run("hazards", "list", "--db", other)
    assert "0 hazard(s)" in listing.stdout
    assert "15 hazard(s)" in run("hazards", "list").stdout


def test_list_filters_and_json(run: Run) -> None:
    rows = json.loads(run("hazards", "list", "--sf", "SF-STROKE", "--format", "json").stdout)
    assert [r["id"] for r in rows] == ["HZ-009", "HZ-013"]
    assert rows[0]["residual_band"] == "low"
    found = run("hazards", "list", "--search", "BALL BEARING")
    assert "HZ-001" in found.stdout and "1 hazard(s)" in found.stdout
    bad = run("hazards", "list", "--band", "medium")
    assert bad.exit_code == 2 and "expected low, alarp or intolerable" in bad.stderr


def test_add_edit_score_control_review_accept(run: Run, monkeypatch: pytest.MonkeyPatch) -> None:
    run("users", "add", "rita", "--role", "reviewer")
    monkeypatch.setenv("LOGNAME", "rita")  # rita, logged in, creates her key
    key = run("keys", "create", "--user", "rita")
    assert key.exit_code == 0 and "registered for rita" in key.stdout
    added = run(
        "hazards", "add", "HZ-016", "--title", "Cable across the floor",
        "--hazard", "mechanical", "--persons", "caregiver,bystander",
        "--score", "severity=2,frequency=2,probability=2,avoidance=1",
    )  # fmt: skip
    assert added.exit_code == 0 and "added HZ-016 revision 1" in added.stdout
    scored = run("hazards", "score", "HZ-016", "--rev", "1", "--residual", "frequency=1")
    assert scored.exit_code == 0
    assert "revision 2: initial R=10 (alarp), final R=8 (alarp)" in scored.stdout
    control = run(
        "hazards", "control", "HZ-016", "--rev", "2", "--step", "information",
        "--text", "Route the cable behind the robot",
    )  # fmt: skip
    assert "HZ-016 is at revision 3 (open)" in control.stdout
    refused = run("hazards", "accept", "HZ-016", "--rev", "3", "--user", "rita")
    assert refused.exit_code == 1 and "write an ALARP rationale" in refused.stderr
    edited = run("hazards", "edit", "HZ-016", "--rev", "3", "--rationale", "trip hazard")
    assert "revision 4" in edited.stdout
    accepted = run("hazards", "accept", "HZ-016", "--rev", "4", "--user", "rita")
    assert accepted.exit_code == 0 and "(accepted)" in accepted.stdout
    shown = run("hazards", "show", "HZ-016")
    assert "residual    S=2 F=1 Ps=2 A=1  R=8 (alarp)" in shown.stdout
    assert "r4 accepted by rita" in shown.stdout
    history = run("hazards", "history", "HZ-016").stdout
    assert "admin refused HZ-016" not in history and "rita refused HZ-016" in history


def test_bad_input_exits_2_with_one_line(run: Run) -> None:
    result = run(
        "hazards", "add", "HZ-016", "--title", "t", "--hazard", "mechanical",
        "--score", "severity=2,frequency=2,probability=2,avoidance=2",
    )  # fmt: skip
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines()[-1] == (
        "error: --score: avoidance = 2 is not one of (1, 3)"
    )
    missing = run(
        "hazards", "add", "HZ-016", "--title", "t", "--hazard", "mechanical",
        "--score", "severity=2",
    )  # fmt: skip
    assert missing.exit_code == 2 and "missing frequency" in missing.stderr
    bad_sf = run(
        "hazards", "control", "HZ-001", "--rev", "1", "--step", "safeguard",
        "--text", "x", "--sf", "sync",
    )  # fmt: skip
    assert bad_sf.exit_code == 2 and "expected a safety function ID like SF-SYNC" in bad_sf.stderr


def test_stale_edit_and_refused_role_exit_1(run: Run) -> None:
    run("users", "add", "olga", "--role", "operator")
    assert run("hazards", "edit", "HZ-002", "--rev", "1", "--harm", "x").exit_code == 0
    stale = run("hazards", "edit", "HZ-002", "--rev", "1", "--harm", "y")
    assert stale.exit_code == 1
    assert "you edited revision 1 but it is now at revision 2" in stale.stderr
    denied = run("hazards", "edit", "HZ-002", "--rev", "2", "--harm", "y", "--user", "olga")
    assert denied.exit_code == 1 and "olga (operator) may not edit" in denied.stderr
    unknown = run("hazards", "show", "HZ-999")
    assert unknown.exit_code == 1 and "no hazard HZ-999" in unknown.stderr


def test_export_import_round_trip_through_files(run: Run, tmp_path: Path) -> None:
    for fmt in ("csv", "xlsx", "json"):
        out = tmp_path / f"r.{fmt}"
        result = run("hazards", "export", "--format", fmt, "--out", str(out))
        assert result.exit_code == 0 and f"wrote {out}" in result.stderr
        copy = f"sqlite:///{tmp_path / f'{fmt}.db'}"
        assert run("init", "--empty", "--db", copy).exit_code == 0
        refused = run("hazards", "import", str(out), "--db", copy)
        assert refused.exit_code == 2 and "example-reviewer is not a user" in refused.stderr
        run("users", "add", "example-reviewer", "--role", "reviewer", "--db", copy)
        give_key(open_register(copy, "example-reviewer", create=False))  # the EXAMPLE key
        imported = run("hazards", "import", str(out), "--db", copy)
        assert "15 restored" in imported.stdout
        again = tmp_path / f"again.{fmt}"
        run("hazards", "export", "--format", fmt, "--out", str(again), "--db", copy)
        assert again.read_bytes() == out.read_bytes()
    stdout = run("hazards", "export", "--format", "csv")
    assert stdout.stdout_bytes == (tmp_path / "r.csv").read_bytes()


def test_import_of_a_bad_file_lists_every_problem_and_exits_2(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(
        "id,title,hazard,severity,frequency,probability,avoidance\n"
        "HZ-101,ok,thermal,1,1,1,1\n"
        "HZ-102,bad,thermal,5,1,1,1\n"
        "HZ-103,bad,heat,1,1,1,1\n"
    )
    result = run("hazards", "import", str(path))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines[0].startswith(f"error: {path}: row 3, column severity: expected")
    assert lines[1].startswith(f"error: {path}: row 4, column hazard: expected one of")
    assert lines[2] == "error: 2 problem(s); nothing was imported"
    assert "HZ-101" not in run("hazards", "list").stdout


def test_audit_verify_exit_codes(run: Run, sqlite_url: str) -> None:
    # the register's 22 events: a check writes nothing, so the EXAMPLE FMEA and trees (issue 17)
    # are seeded by the first command that reads them, never by `audit verify`
    ok = run("audit", "verify")
    assert ok.exit_code == 0 and ok.stdout.strip() == "audit trail intact: 22 events"
    engine = raw_engine(sqlite_url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE hz_audit SET note = 'nothing to see' WHERE seq = 4"))
    engine.dispose()
    broken = run("audit", "verify")
    assert broken.exit_code == 3
    assert broken.stderr.startswith("error: audit record #4 ")
    assert "does not match its hash" in broken.stderr
