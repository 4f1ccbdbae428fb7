"""Evidence names a control by its stable id (issue 15): reorders and deletions never move a
link; a positional reference is refused on input and read as the migration numbered it."""

from __future__ import annotations

import pytest
from sqlalchemy import create_engine, text

from hazards.hazard import HazardDraft
from safetycase.errors import InvalidEvidence
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import GapKind, compute_gaps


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
    design, cover, label = register.get("HZ-100").controls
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
