"""Evidence names a control by its stable id (issue 15): reorders and deletions never move a
link; a positional reference is refused on input and read as the migration numbered it."""

from __future__ import annotations

import pytest
from sqlalchemy import create_engine, text

from hazards.hazard import Control, HazardDraft
from hazards.roles import Role
from hazards.service import RegisterService
from safetycase.errors import InvalidEvidence
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import GapKind, compute_gaps
from tests.hazards.conftest import give_key


def _hazard(service: EvidenceService) -> None:
    service.register.add(
        HazardDraft.model_validate(
            {"id": "HZ-100", "title": "Pinch", "category": "mechanical",
             "initial": {"scores": {"S": 1, "F": 2, "Ps": 1, "A": 1}},
             "controls": [{"step": "design", "description": "rounded edges"},
                          {"step": "safeguard", "description": "hinged cover"},
                          {"step": "information", "description": "warning label"}]}
        )
    )  # fmt: skip


def _unsupported(service: EvidenceService) -> set[str]:
    return {g.item for g in compute_gaps(service) if g.kind is GapKind.CONTROL_WITHOUT_EVIDENCE}


def test_a_link_stays_with_its_control_when_another_is_deleted(service: EvidenceService) -> None:
    _hazard(service)
    service.add_document("cover inspection", controls=["HZ-100/C-0002"])
    assert "HZ-100/C-0002" not in _unsupported(service)
    register = service.register
    _design, cover, label = register.get("HZ-100").controls
    register.edit("HZ-100", 1, {"controls": [cover, label]})  # the first control goes
    # by position the link would now name the label; by id it still names the cover
    assert {"HZ-100/C-0003"} <= _unsupported(service)
    assert "HZ-100/C-0002" not in _unsupported(service)


def test_a_positional_reference_is_refused_with_one_line(service: EvidenceService) -> None:
    with pytest.raises(InvalidEvidence) as raised:
        service.add_document("meeting", controls=["HZ-011:C1"])
    message = str(raised.value)
    assert "\n" not in message
    assert "HZ-011:C1 is a positional control reference" in message
    assert "riseguard hazards show HZ-011" in message


def test_a_stored_positional_link_reads_as_the_migrated_id(service: EvidenceService) -> None:
    record = service.add_document("meeting", controls=["HZ-011/C-0001"])
    engine = create_engine(service.url)
    with engine.begin() as conn:  # a row written before stable ids
        conn.execute(
            text("UPDATE sc_evidence SET controls = :c WHERE id = :i"),
            {"c": '["HZ-011:C1"]', "i": record.id},
        )
    engine.dispose()
    assert service.get(record.id).controls == ("HZ-011/C-0001",)


def _suspect(service: EvidenceService) -> list[tuple[str, str, str]]:
    kinds = (GapKind.SUSPECT_EVIDENCE, GapKind.SUSPECT_SIGNATURE)
    return [(g.kind.value, g.item, g.message) for g in compute_gaps(service) if g.kind in kinds]


def test_a_changed_control_makes_its_evidence_and_signatures_suspect(
    service: EvidenceService,
) -> None:
    _hazard(service)
    register = service.register
    register.add_user("rita", Role.REVIEWER)
    rita = RegisterService(register.engine, register.url, "rita")
    give_key(rita)
    record = service.add_document("cover inspection", controls=["HZ-100/C-0002"])
    rita.review("HZ-100", 1)
    assert _suspect(service) == []
    design, cover, label = register.get("HZ-100").controls
    reworded = cover.model_copy(update={"verification": "inspection every 6 months"})
    register.edit("HZ-100", 1, {"controls": [design, reworded, label]})
    assert _suspect(service) == [
        (
            "suspect-signature",
            "HZ-100",
            "HZ-100: the review of r1 by rita relied on HZ-100/C-0002, whose verification "
            "changed in r2: review HZ-100 again",
        ),
        (
            "suspect-evidence",
            record.id,
            f"{record.id} supports HZ-100/C-0002, whose verification changed in r2 after the "
            f"record: re-run it, or link it again "
            f"(`riseguard evidence link {record.id} --control HZ-100/C-0002`)",
        ),
    ]
    service.link(record.id, controls=["HZ-100/C-0002"])  # looked at again: linked again
    rita.review("HZ-100", 2)
    assert _suspect(service) == []
    # removing a control makes the records linked to it suspect too
    register.edit("HZ-100", 2, {"controls": [design, label]})
    assert [(k, i) for k, i, _ in _suspect(service)] == [
        ("suspect-signature", "HZ-100"),
        ("suspect-evidence", record.id),
    ]
    assert "which was removed in r3" in _suspect(service)[1][2]


def test_an_added_control_leaves_earlier_signatures_alone(service: EvidenceService) -> None:
    _hazard(service)
    register = service.register
    register.add_user("rita", Role.REVIEWER)
    rita = RegisterService(register.engine, register.url, "rita")
    give_key(rita)
    rita.review("HZ-100", 1)
    register.add_control(
        "HZ-100", 1, Control.model_validate({"step": "information", "description": "manual"})
    )
    assert _suspect(service) == []


def test_information_for_use_alone_needs_a_rationale(service: EvidenceService) -> None:
    register = service.register
    register.add(
        HazardDraft.model_validate(
            {"id": "HZ-100", "title": "Hot surface", "category": "thermal",
             "initial": {"scores": {"S": 1, "F": 2, "Ps": 1, "A": 1}},
             "controls": [{"step": "information", "description": "warning label"}]}
        )
    )  # fmt: skip

    def kinds() -> list[GapKind]:
        return [g.kind for g in compute_gaps(service) if g.item == "HZ-100"]

    assert GapKind.INFORMATION_ONLY in kinds()
    register.edit("HZ-100", 1, {"rationale": "a guard would block the caregiver's grip"})
    assert GapKind.INFORMATION_ONLY not in kinds()
