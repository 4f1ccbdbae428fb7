"""Safety-function records: seeded, PLr from the hazards, PL from subsystems, edits audited."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hazards.errors import PermissionDenied, StaleRevision
from hazards.roles import Role
from hazards.service import open_register
from safetycase.cli import app
from safetycase.evidence_import import import_verification
from safetycase.evidence_service import open_evidence
from safetycase.functional_safety.errors import FunctionalSafetyError
from safetycase.functional_safety.levels import PerformanceLevel
from safetycase.functional_safety.records import example_records
from safetycase.sf_service import SafetyFunctionService
from tests.safetycase.conftest import ONE_CHANNEL_CAT3, sf_record, verify_json

runner = CliRunner()


@pytest.fixture
def service(sqlite_url: str) -> SafetyFunctionService:
    return SafetyFunctionService(open_evidence(sqlite_url, "alice"))


def test_every_safety_function_is_seeded_with_its_requirements() -> None:
    ids = [r.id for r in example_records()]
    assert len(ids) == len(set(ids)) == 11 and "SF-FEEDBACK" in ids
    assert all(r.example and r.triggering_event and r.safe_state for r in example_records())


def test_plr_comes_from_the_hazards_that_cite_the_function(service: SafetyFunctionService) -> None:
    verdicts = {s.record.id: v for s, v in service.verdicts()}
    sync = verdicts["SF-SYNC"]
    assert sync.plr is not None and sync.plr.governed_by == ("HZ-001",)
    assert sync.plr.plr is PerformanceLevel.E
    # Three Category B subsystems at PL b in series: Table 11 lowers it to a.
    assert sync.result is not None and sync.result.pl is PerformanceLevel.A
    assert sync.problems == ("PL a < PLr e",) and not sync.meets
    assert verdicts["SF-ESTOP"].problems == (
        "no PL: no subsystem (sensor, logic, actuator) is recorded",
    )


def test_an_edit_is_checked_audited_and_refused_when_stale(
    service: SafetyFunctionService, tmp_path: Path
) -> None:
    before = service.get("SF-STROKE")
    saved = service.edit(
        "SF-STROKE", before.revision, {"subsystems": ONE_CHANNEL_CAT3, "example": False}
    )
    assert saved.revision == before.revision + 1
    verdict = dict((s.record.id, v) for s, v in service.verdicts())["SF-STROKE"]
    assert verdict.result is not None and verdict.result.pl is not None
    assert verdict.plr is not None and verdict.result.pl.at_least(verdict.plr.plr)
    assert verdict.meets
    with pytest.raises(StaleRevision):
        service.edit("SF-STROKE", before.revision, {"name": "again"})
    events = service.evidence.register.events()
    assert any(e.action == "edit-safety-function" and e.entity == "SF-STROKE" for e in events)
    report = service.evidence.register.verify_audit()  # the chain, replayed, still agrees
    assert report.intact, report
    with pytest.raises(FunctionalSafetyError, match="response_time_ms"):
        service.edit("SF-STROKE", saved.revision, {"response_time_ms": -3})


def test_verification_evidence_only_on_another_version_keeps_pl_from_being_shown(
    service: SafetyFunctionService, tmp_path: Path
) -> None:
    """PL ≥ PLr is shown only while the function's verification evidence is on this code:
    a campaign run on another software version (and none on this one) is a problem."""
    saved = service.edit("SF-STROKE", 1, {"subsystems": ONE_CHANNEL_CAT3})
    assert dict((s.record.id, v) for s, v in service.verdicts())["SF-STROKE"].meets
    old = verify_json(tmp_path, [sf_record("SF-STROKE")], software_version="0.0.1+gdead")
    (record_id,) = import_verification(service.evidence, old).created
    verdict = dict((s.record.id, v) for s, v in service.verdicts())["SF-STROKE"]
    assert not verdict.meets
    (problem,) = verdict.problems
    assert problem.startswith(
        f"verification evidence only on another software version: {record_id}"
    )
    assert "0.0.1+gdead" in problem and service.evidence.running in problem
    import_verification(service.evidence, verify_json(tmp_path, [sf_record("SF-STROKE")]))
    assert dict((s.record.id, v) for s, v in service.verdicts())["SF-STROKE"].meets
    assert saved.revision == 2


def test_a_reviewer_may_not_edit_and_the_refusal_is_logged(sqlite_url: str) -> None:
    admin = open_register(sqlite_url, "alice")
    admin.add_user("rita", Role.REVIEWER)
    service = SafetyFunctionService(open_evidence(sqlite_url, "rita"))
    with pytest.raises(PermissionDenied, match="rita \\(reviewer\\) may not edit"):
        service.edit("SF-SYNC", 1, {"name": "x"})
    log = admin.events()
    assert any(e.action == "refused" and e.entity == "SF-SYNC" for e in log)


def test_sf_cli_list_show_edit(sqlite_url: str, tmp_path: Path) -> None:
    assert runner.invoke(app, ["init", "--db", sqlite_url, "--user", "alice"]).exit_code == 0
    base = ["--db", sqlite_url, "--user", "alice"]
    listed = json.loads(runner.invoke(app, ["sf", "list", "--json", *base]).stdout)
    assert {r["id"] for r in listed} >= {"SF-SYNC", "SF-FEEDBACK"}
    shown = runner.invoke(app, ["sf", "show", "SF-SYNC", *base])
    assert "PLr e (set by HZ-001)" in shown.stdout and "problem: PL a < PLr e" in shown.stdout
    subs = tmp_path / "subs.json"
    subs.write_text(json.dumps(ONE_CHANNEL_CAT3))
    done = runner.invoke(
        app, ["sf", "edit", "SF-STROKE", "--rev", "1", "--subsystems", str(subs), *base]
    )
    assert done.exit_code == 0 and "SF-STROKE saved at revision 2" in done.stdout
    stale = runner.invoke(app, ["sf", "edit", "SF-STROKE", "--rev", "1", "--name", "x", *base])
    assert stale.exit_code == 1 and "now at revision 2" in stale.output
    subs.write_text("[{")
    bad = runner.invoke(
        app, ["sf", "edit", "SF-STROKE", "--rev", "2", "--subsystems", str(subs), *base]
    )
    assert bad.exit_code == 2 and "expected a JSON list of subsystems" in bad.output
    gaps = json.loads(runner.invoke(app, ["case", "gaps", "--json", *base]).stdout)
    pl_rows = {g["item"] for g in gaps if g["kind"] == "pl-not-shown"}
    assert "SF-SYNC" in pl_rows and "SF-STROKE" not in pl_rows
