"""Stable control ids: `HZ-001/C-0003`, assigned by the register, never reused.

Evidence, gaps and the safety case name a control by its id, so reordering, editing or
deleting other controls never moves a link. A control written without an id (a new one) gets
the next number after every number the hazard ever used — the audit trail keeps the ones of
deleted controls — so an id once deleted never comes back for another control.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TypeVar

from hazards.errors import RuleViolation
from hazards.hazard import Control, HazardDraft, control_id, control_number

D = TypeVar("D", bound=HazardDraft)


def numbers_in(controls: Iterable[object]) -> set[int]:
    """The control numbers of controls given as JSON data or models (ids of other forms skipped)."""
    found: set[int] = set()
    for item in controls:
        ref = item.get("id") if isinstance(item, dict) else getattr(item, "id", "")
        owner = control_number(ref) if isinstance(ref, str) else None
        if owner is not None:
            found.add(owner[1])
    return found


def assign(draft: D, current: Iterable[Control] | None, used: int) -> D:
    """The draft with an id for every control: given ids kept, blank ones numbered after `used`.

    `current` are the stored hazard's controls (None for a new hazard): an existing hazard's
    draft may name only ids it holds now, since an id that was deleted is never reused.
    """
    if current is not None:
        held = {c.id for c in current}
        for control in draft.controls:
            if control.id and control.id not in held:
                raise RuleViolation(
                    f"{draft.id}: control {control.id} is not a control of {draft.id} now "
                    f"(a deleted control's id is never reused): leave the id blank for a new one"
                )
    if all(c.id for c in draft.controls):
        return draft
    number = max({used, *numbers_in(draft.controls)})
    controls: list[Control] = []
    for control in draft.controls:
        if not control.id:
            number += 1
            control = control.model_copy(update={"id": control_id(draft.id, number)})
        controls.append(control)
    return draft.model_copy(update={"controls": tuple(controls)})
