"""Importing evidence: a real journal of the simulator, verify JSON, evaluate JSON; idempotency."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from safetycase.campaigns import run_verification
from safetycase.errors import InvalidEvidence
from safetycase.evidence import (
    DurabilityDetails,
    EvidenceKind,
    RecoveryDetails,
    Result,
    TemperatureDetails,
    VerificationDetails,
    running_version,
)
from safetycase.evidence_import import (
    Links,
    import_journal,
    import_reproduction,
    import_verification,
)
from safetycase.evidence_service import EvidenceService
from supervisor.verify_recovery import RECOVERY_KINDS
from tests.safetycase.conftest import recovery_record, run_simulator, sf_record, verify_json


def test_journal_of_a_simulated_run_becomes_a_campaign_and_a_temperature_log(
    service: EvidenceService, sim_journal: tuple[Path, dict[str, Any]]
) -> None:
    path, result = sim_journal
    summary = import_journal(service, str(path), cycles_required=2)
    assert len(summary.created) == 2
    campaign, log = service.list_evidence()
    assert isinstance(campaign.details, DurabilityDetails)
    assert isinstance(log.details, TemperatureDetails)
    assert campaign.details.durations_s == pytest.approx(result["cycle_durations_s"], abs=0.01)
    assert campaign.details.speed == 10 and campaign.result is Result.PASS
    assert log.details.campaign == campaign.id
    cycles_of_readings = {r.cycle for r in log.details.readings}
    assert 1 in cycles_of_readings and cycles_of_readings <= {0, 1, 2}
    journal_rows = sqlite3.connect(path).execute("SELECT COUNT(*) FROM temperatures").fetchone()
    assert len(log.details.readings) == journal_rows[0]
    assert max(r.hottest_c or 0 for r in log.details.readings) <= result["max_temperature_c"]
    assert campaign.software_version == running_version()


def test_journal_evidence_carries_its_runs_version_and_configuration(
    service: EvidenceService, tmp_path: Path
) -> None:
    path = tmp_path / "old.db"
    result = run_simulator(path, 1, version="0.0.1")
    import_journal(service, str(path), cycles_required=1)
    records = service.list_evidence()
    assert len(records) == 2
    for record in records:
        assert record.software_version == "0.0.1" and record.stale
        assert record.config_hash == result["config_hash"] != "unstamped"


def test_importing_the_same_journal_twice_creates_nothing(
    service: EvidenceService, sim_journal: tuple[Path, dict[str, Any]]
) -> None:
    path, _ = sim_journal
    first = import_journal(service, str(path))
    events = service.register.info().events
    second = import_journal(service, str(path))
    assert second.created == () and set(second.unchanged) == set(first.created)
    assert len(service.list_evidence()) == 2
    assert service.register.info().events == events


def test_a_campaign_short_of_its_cycles_stays_open(
    service: EvidenceService, sim_journal: tuple[Path, dict[str, Any]]
) -> None:
    import_journal(service, str(sim_journal[0]))  # the default asks for the paper's 150 cycles
    campaign = service.list_evidence(EvidenceKind.DURABILITY)[0]
    assert campaign.result is Result.OPEN


def test_a_second_run_in_the_journal_adds_a_second_campaign(
    service: EvidenceService, tmp_path: Path
) -> None:
    path = tmp_path / "journal.db"
    run_simulator(path, 1)
    assert len(import_journal(service, str(path)).created) == 2
    run_simulator(path, 1, seed=1)
    summary = import_journal(service, str(path))
    assert len(summary.created) == 2 and len(summary.unchanged) == 2


def test_missing_or_foreign_journal_is_refused_by_name(
    service: EvidenceService, tmp_path: Path
) -> None:
    with pytest.raises(InvalidEvidence, match="no such journal file"):
        import_journal(service, str(tmp_path / "none.db"))
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE cycles (id INTEGER)").connection.commit()
    with pytest.raises(InvalidEvidence, match="not a supervisor journal"):
        import_journal(service, str(other))
    assert service.list_evidence() == []


def test_verification_json_gives_one_record_per_safety_function(
    service: EvidenceService, tmp_path: Path
) -> None:
    path = verify_json(tmp_path, [sf_record("SF-SYNC"), sf_record("SF-OVERLOAD", runs=5, passes=4)])
    summary = import_verification(service, path, Links(controls=("HZ-004/C-0002",)))
    sync, overload = service.list_evidence()
    assert len(summary.created) == 2
    assert isinstance(sync.details, VerificationDetails)
    assert sync.safety_functions == ("SF-SYNC",) and sync.result is Result.PASS
    assert sync.details.worst_travel_after_stop_mm == 0.4
    assert overload.result is Result.FAIL and overload.controls == ("HZ-004/C-0002",)
    assert sync.config_hash == "4e26f6373a3d935c"
    again = import_verification(service, path)
    assert again.created == () and len(service.list_evidence()) == 2


def test_recovery_records_of_a_verify_file_land_as_evidence(
    service: EvidenceService, tmp_path: Path
) -> None:
    """`verify --json`'s `recovery` list: one record per fault kind, judged by its runs."""
    recovery = [
        recovery_record("sync_loss", "SF-SYNC"),
        recovery_record("estop", "SF-ESTOP", passes=4),
    ]
    path = verify_json(tmp_path, [sf_record("SF-SYNC")], recovery=recovery)
    summary = import_verification(service, path)
    assert len(summary.created) == 3
    sync, estop = service.list_evidence(EvidenceKind.RECOVERY)
    assert isinstance(sync.details, RecoveryDetails)
    assert sync.safety_functions == ("SF-SYNC",) and sync.result is Result.PASS
    assert (
        sync.summary() == "sync_loss: 5/5 recovered to the seat, in ≤ 21.3 s, sync error ≤ 7.96 mm"
    )
    assert estop.result is Result.FAIL and estop.safety_functions == ("SF-ESTOP",)
    assert import_verification(service, path).created == ()  # idempotent, like the rest
    bad = recovery_record("overload", "SF-OVERLOAD")
    bad["passes"] = 2.5
    with pytest.raises(InvalidEvidence, match=r"recovery\[1\]: field passes"):
        import_verification(service, verify_json(tmp_path, [sf_record("SF-SYNC")], recovery=[bad]))
    assert len(service.list_evidence()) == 3  # nothing of the refused file


def test_verification_from_an_older_version_is_imported_as_stale(
    service: EvidenceService, tmp_path: Path
) -> None:
    path = verify_json(tmp_path, [sf_record("SF-ESTOP")], software_version="0.0.1")
    import_verification(service, path)
    (record,) = service.list_evidence()
    assert record.stale and record.software_version == "0.0.1"


def test_bad_verification_record_names_its_field_and_nothing_is_written(
    service: EvidenceService, tmp_path: Path
) -> None:
    bad = sf_record("SF-STROKE")
    bad["runs"] = "many"
    path = verify_json(tmp_path, [sf_record("SF-SYNC"), bad])
    with pytest.raises(InvalidEvidence, match=r"records\[2\]: field runs"):
        import_verification(service, path)
    not_json = tmp_path / "x.json"
    not_json.write_text("{", encoding="utf-8")
    with pytest.raises(InvalidEvidence, match="not JSON"):
        import_verification(service, not_json)
    assert service.list_evidence() == []


def test_run_verification_runs_the_supervisor_campaign_and_imports_it(
    service: EvidenceService,
) -> None:
    summary, result = run_verification(service, runs=1)
    records = service.list_evidence(EvidenceKind.VERIFICATION)
    recoveries = service.list_evidence(EvidenceKind.RECOVERY)
    assert len(records) == len(result["records"]) >= 10
    assert len(summary.created) == len(records) + len(recoveries)
    # the recovery campaign lands too: one record per fault kind, for the SF whose stop it is
    kinds = {r.details.fault_kind: r for r in recoveries if isinstance(r.details, RecoveryDetails)}
    assert set(kinds) == {r["kind"] for r in result["recovery"]} == set(RECOVERY_KINDS)
    assert kinds["sync_loss"].safety_functions == ("SF-SYNC",)
    assert kinds["nan_feedback"].safety_functions == ("SF-FEEDBACK",)
    for rec in result["recovery"]:
        assert kinds[rec["kind"]].result is (Result.PASS if rec["passed"] else Result.FAIL)
    functions = {r.safety_functions[0] for r in records}
    assert {"SF-SYNC", "SF-OVERLOAD", "SF-POWERLOSS", "SF-WATCHDOG"} <= functions
    by_sf = {r["safety_function"]: r for r in result["records"]}
    for record in records:
        source = by_sf[record.safety_functions[0]]
        assert record.result is (Result.PASS if source["passed"] else Result.FAIL)
        assert record.config_hash == result["config_hash"]


def test_reproduction_evaluation_passes_within_its_limit(
    service: EvidenceService, tmp_path: Path
) -> None:
    data = {
        "target": "reference.csv",
        "total_movement_mm": 400.0,
        "trials": [{}, {}],
        "knee_median_nearest_mm": 0.4,
        "hip_median_nearest_mm": 15.0,
        "knee_rmse_to_mean_mm": 6.0,
        "hip_rmse_to_mean_mm": 12.0,
    }
    path = tmp_path / "eval.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    import_reproduction(service, path, limit_pct=5.0, links=Links(controls=("HZ-008/C-0001",)))
    data["hip_median_nearest_mm"] = 25.0  # above 5 % of 400 mm
    path.write_text(json.dumps(data), encoding="utf-8")
    import_reproduction(service, path, limit_pct=5.0)
    within, beyond = service.list_evidence(EvidenceKind.REPRODUCTION)
    assert within.result is Result.PASS and beyond.result is Result.FAIL


def test_import_is_idempotent_on_both_engines(db_url: str, tmp_path: Path) -> None:
    from safetycase.evidence_service import open_evidence

    service = open_evidence(db_url, "alice")
    path = verify_json(tmp_path, [sf_record("SF-SYNC"), sf_record("SF-WATCHDOG")])
    assert len(import_verification(service, path).created) == 2
    assert len(import_verification(open_evidence(db_url, "alice"), path).unchanged) == 2
    assert [e.safety_functions for e in service.list_evidence()] == [
        ("SF-SYNC",),
        ("SF-WATCHDOG",),
    ]
