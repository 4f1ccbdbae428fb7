"""Evidence records: entering by hand, verdicts, staleness, roles, the audit trail, storage."""

from __future__ import annotations

import pytest
from sqlalchemy import inspect

from hazards.errors import NotFound, PermissionDenied
from hazards.roles import Role
from safetycase.errors import InvalidEvidence
from safetycase.evidence import (
    DurabilityCriteria,
    EvidenceDraft,
    EvidenceKind,
    Result,
    VerificationDetails,
    running_version,
)
from safetycase.evidence_service import EvidenceService, open_evidence


def test_campaign_is_open_until_enough_cycles_then_passes(service: EvidenceService) -> None:
    campaign = service.start_campaign(
        "bench run", load_kg=10, speed=5, criteria=DurabilityCriteria(cycles_required=3)
    )
    assert campaign.result is Result.OPEN
    for duration in (8.30, 8.25):
        campaign = service.add_cycle(campaign.id, duration)
    assert campaign.result is Result.OPEN
    campaign = service.add_cycle(campaign.id, 8.28)
    assert campaign.result is Result.PASS
    assert [c.number for c in campaign.details.cycles] == [1, 2, 3]  # type: ignore[union-attr]
    assert campaign.details.durations_s == (8.30, 8.25, 8.28)  # type: ignore[union-attr]


def test_an_interrupted_or_too_slow_cycle_fails_the_campaign(service: EvidenceService) -> None:
    criteria = DurabilityCriteria(cycles_required=2, max_cycle_duration_s=9.0)
    slow = service.start_campaign("slow", load_kg=10, speed=5, criteria=criteria)
    assert service.add_cycle(slow.id, 9.5).result is Result.FAIL
    stopped = service.start_campaign("stopped", load_kg=20, speed=5, criteria=criteria)
    assert service.add_cycle(stopped.id, 4.0, completed=False).result is Result.FAIL


def test_temperature_log_fails_above_its_limit(service: EvidenceService) -> None:
    log = service.start_temperature_log("control unit", limit_c=35.0)
    log = service.add_temperature(log.id, control_unit_c=28.0, drivers_c=[29.0, 30.0], cycle=1)
    assert log.result is Result.PASS
    assert log.details.range_c == (28.0, 28.0)  # type: ignore[union-attr]
    log = service.add_temperature(log.id, control_unit_c=33.0, drivers_c=[36.5], cycle=2)
    assert log.result is Result.FAIL  # a driver went above 35 °C


def test_a_cycle_number_is_logged_once(service: EvidenceService) -> None:
    campaign = service.start_campaign("c", load_kg=10, speed=5)
    service.add_cycle(campaign.id, 8.0, number=7)
    with pytest.raises(InvalidEvidence, match="cycle 7 is logged already"):
        service.add_cycle(campaign.id, 8.0, number=7)


def test_evidence_from_another_version_is_stale(service: EvidenceService) -> None:
    old = service.add(
        EvidenceDraft(
            title="old run",
            software_version="0.0.9",
            details=VerificationDetails(safety_function="SF-SYNC", runs=4, passes=4),
        )
    )
    fresh = service.add_document("inspection of fixings", document_type="inspection")
    assert old.stale and not old.supports
    assert not fresh.stale and fresh.supports
    assert old.safety_functions == ("SF-SYNC",)  # a verification names its function
    assert [e.id for e in service.list_evidence(stale=True)] == [old.id]
    assert [e.id for e in service.list_evidence(stale=False)] == [fresh.id]
    later = EvidenceService(service.register, running="0.2.0")
    assert all(e.stale for e in later.list_evidence())


def test_list_filters_by_kind_hazard_and_safety_function(service: EvidenceService) -> None:
    doc = service.add_document("meeting", document_type="meeting", controls=["HZ-003/C-0001"])
    log = service.start_temperature_log("temps", safety_functions=["SF-THERMAL"])
    assert [e.id for e in service.list_evidence(EvidenceKind.DOCUMENT)] == [doc.id]
    assert [e.id for e in service.list_evidence(hazard="HZ-003")] == [doc.id]
    assert [e.id for e in service.list_evidence(safety_function="SF-THERMAL")] == [log.id]


def test_every_write_is_in_the_audit_chain_with_who_did_it(service: EvidenceService) -> None:
    before = service.register.info().events
    campaign = service.start_campaign("c", load_kg=10, speed=5)
    service.add_cycle(campaign.id, 8.1)
    events = service.register.events()
    mine = [e for e in events if e.entity == f"evidence:{campaign.id}"]
    assert [e.action for e in mine] == ["evidence-add", "evidence-cycle"]
    assert {e.actor for e in mine} == {"alice"}
    assert service.register.info().events == before + 2
    assert service.register.verify_audit().intact
    assert campaign.recorded_by == "alice"


def test_operators_log_cycles_but_may_not_import_and_refusals_are_logged(
    service: EvidenceService,
) -> None:
    service.register.add_user("olga", Role.OPERATOR)
    operator = open_evidence(service.url, "olga")
    campaign = operator.start_campaign("by the operator", load_kg=10, speed=5)
    assert operator.add_cycle(campaign.id, 8.2).recorded_by == "olga"
    with pytest.raises(PermissionDenied, match="olga \\(operator\\) may not record-evidence"):
        operator.add_document("minutes")
    refused = [e for e in service.register.events() if e.action == "refused"]
    assert refused and refused[-1].actor == "olga"
    assert len(service.list_evidence()) == 1


def test_unknown_user_and_unknown_record_are_refused(service: EvidenceService) -> None:
    with pytest.raises(PermissionDenied):
        open_evidence(service.url, "mallory").add_document("x")
    with pytest.raises(NotFound):
        service.add_cycle("EV-0099", 8.0)
    with pytest.raises(NotFound):
        service.get("EV-0099")


def test_bad_input_names_the_field_and_writes_nothing(service: EvidenceService) -> None:
    events = service.register.info().events
    with pytest.raises(InvalidEvidence, match="controls"):
        service.add_document("bad link", controls=["HZ-1:2"])
    campaign = service.start_campaign("c", load_kg=10, speed=5)
    with pytest.raises(InvalidEvidence, match="duration_s"):
        service.add_cycle(campaign.id, -1.0)
    assert len(service.list_evidence()) == 1
    assert service.get(campaign.id).details.cycles == ()  # type: ignore[union-attr]
    # only the campaign's creation and the logged refusals were appended
    actions = [e.action for e in service.register.events()[events:]]
    assert actions.count("evidence-add") == 1


def test_link_adds_what_a_record_supports(service: EvidenceService) -> None:
    doc = service.add_document("inspection")
    linked = service.link(doc.id, controls=["HZ-011/C-0001"], hazards=["HZ-011"])
    assert linked.controls == ("HZ-011/C-0001",) and linked.hazards == ("HZ-011",)
    assert service.link(doc.id, controls=["HZ-011/C-0001"]).controls == ("HZ-011/C-0001",)


def test_storage_round_trip_and_own_version_table(db_url: str) -> None:
    service = open_evidence(db_url, "alice")
    campaign = service.start_campaign("stored", load_kg=10, speed=5)
    service.add_cycle(campaign.id, 8.3, peak_load_pct=71.5, max_temperature_c=29.0)
    log = service.start_temperature_log("stored temps", campaign=campaign.id)
    service.add_temperature(log.id, control_unit_c=29.5, drivers_c=[30.0, 30.5, 31.0], cycle=1)
    again = open_evidence(db_url, "alice")
    assert again.list_evidence() == service.list_evidence()
    tables = set(inspect(again.register.engine).get_table_names())
    assert {"alembic_version_safetycase", "alembic_version_hazards", "sc_evidence"} <= tables
    stored = again.get(log.id)
    assert stored.details.readings[0].drivers_c == (30.0, 30.5, 31.0)  # type: ignore[union-attr]
    assert stored.details.campaign == campaign.id  # type: ignore[union-attr]


def test_concurrent_loggers_keep_every_cycle(db_url: str) -> None:
    from concurrent.futures import ThreadPoolExecutor

    service = open_evidence(db_url, "alice")
    campaign = service.start_campaign("two loggers", load_kg=10, speed=5)

    def log(n: int) -> None:
        open_evidence(db_url, "alice").add_cycle(campaign.id, 8.0 + n / 100)

    with ThreadPoolExecutor(max_workers=4) as pool:
        list(pool.map(log, range(12)))
    cycles = service.get(campaign.id).details.cycles  # type: ignore[union-attr]
    assert sorted(c.number for c in cycles) == list(range(1, 13))
    assert sorted(c.duration_s for c in cycles) == [8.0 + n / 100 for n in range(12)]
    assert service.register.verify_audit().intact


def test_evidence_from_the_same_version_but_other_sources_is_a_stale_gap(
    service: EvidenceService,
) -> None:
    from device.software_identity import parse_stamp
    from safetycase.gaps import GapKind, compute_gaps

    running = running_version()
    version, digest = parse_stamp(running)
    assert digest is not None  # the stamp carries the sources' digest, not just "0.1.0"
    other = f"{version} #{'0' * 8 if digest != '0' * 8 else '1' * 8}"
    for stamp in (other, "0.1.0"):  # other code of this version; the old constant version
        record = service.add(
            EvidenceDraft(
                title=f"run on {stamp}",
                software_version=stamp,
                details=VerificationDetails(safety_function="SF-SYNC", runs=4, passes=4),
            )
        )
        assert record.stale and not record.supports
    rows = [g for g in compute_gaps(service) if g.kind is GapKind.EVIDENCE_STALE]
    messages = " | ".join(g.message for g in rows)
    assert f"is from {other}, the running code is {running}" in messages
    assert f"sources {other[-8:]} → {digest}" in messages
    assert f"version 0.1.0 → {version}" in messages
