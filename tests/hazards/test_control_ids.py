"""Stable control ids (issue 15): `HZ-001/C-0003`, kept through edits and reorders, never reused."""

from __future__ import annotations

import pytest

from hazards.errors import RuleViolation
from hazards.hazard import Control, ControlStep, HazardDraft
from hazards.service import RegisterService


def _draft(*controls: Control) -> HazardDraft:
    return HazardDraft.model_validate(
        {"id": "HZ-100", "title": "Pinch", "category": "mechanical",
         "initial": {"scores": {"S": 2, "F": 2, "Ps": 2, "A": 1}}, "controls": controls}
    )  # fmt: skip


def _c(step: ControlStep, text: str) -> Control:
    return Control(step=step, description=text)


def _ids(service: RegisterService) -> list[tuple[str, str]]:
    return [(c.id, c.description) for c in service.get("HZ-100").controls]


def test_controls_get_ids_that_survive_reorder_edit_and_delete(sqlite_url: str) -> None:
    from hazards.service import init_register

    admin = init_register(sqlite_url, "admin", empty=True)
    admin.add(
        _draft(
            _c(ControlStep.DESIGN, "rounded edges"),
            _c(ControlStep.SAFEGUARD, "cover"),
            _c(ControlStep.INFORMATION, "warning label"),
        )
    )
    assert _ids(admin) == [
        ("HZ-100/C-0001", "rounded edges"),
        ("HZ-100/C-0002", "cover"),
        ("HZ-100/C-0003", "warning label"),
    ]
    design, cover, label = admin.get("HZ-100").controls
    # the cover becomes a design measure (moves first) and is reworded: it keeps its id
    moved = cover.model_copy(update={"step": ControlStep.DESIGN, "description": "fixed cover"})
    admin.edit("HZ-100", 1, {"controls": [label, moved, design]})
    assert _ids(admin) == [
        ("HZ-100/C-0002", "fixed cover"),
        ("HZ-100/C-0001", "rounded edges"),
        ("HZ-100/C-0003", "warning label"),
    ]
    # the label is deleted; the next control is C-0004, never the deleted C-0003 again
    admin.edit("HZ-100", 2, {"controls": [moved, design]})
    admin.add_control("HZ-100", 3, _c(ControlStep.INFORMATION, "manual section 4"))
    assert _ids(admin)[-1] == ("HZ-100/C-0004", "manual section 4")
    assert admin.verify_audit().intact
    # a deleted id cannot be brought back for another control
    revived = Control(id="HZ-100/C-0003", step=ControlStep.INFORMATION, description="new text")
    with pytest.raises(RuleViolation, match="C-0003 is not a control of HZ-100 now"):
        admin.edit("HZ-100", 4, {"controls": [*admin.get("HZ-100").controls, revived]})
    admin.close()


def test_a_control_id_of_another_hazard_is_refused() -> None:
    with pytest.raises(ValueError, match="HZ-200/C-0001 is not a control id of HZ-100"):
        _draft(Control(id="HZ-200/C-0001", step=ControlStep.DESIGN, description="x"))


def test_the_signed_digest_does_not_cover_the_ids() -> None:
    bare = _draft(_c(ControlStep.DESIGN, "rounded edges"))
    numbered = _draft(
        Control(id="HZ-100/C-0007", step=ControlStep.DESIGN, description="rounded edges")
    )
    assert bare.digest() == numbered.digest()
    assert bare.content_json() != numbered.content_json()  # stored (and replayed) with the id
