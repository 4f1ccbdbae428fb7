"""The permission matrix, enforced by the service, with every refusal in the audit trail."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from hazards.errors import PermissionDenied
from hazards.hazard import Estimate, HazardCategory, HazardDraft
from hazards.roles import PERMISSIONS, Action, Role
from hazards.service import RegisterService

Team = dict[str, RegisterService]

NEW = HazardDraft(
    id="HZ-200",
    title="t",
    category=HazardCategory.THERMAL,
    initial=Estimate(scores={"S": 1, "F": 1, "Ps": 1, "A": 1}),
)

ACTIONS: dict[str, Callable[[RegisterService], object]] = {
    "add": lambda s: s.add(NEW),
    "edit": lambda s: s.edit("HZ-006", 1, {"harm": "changed"}),
    "review": lambda s: s.review("HZ-006", 1),
    "accept": lambda s: s.accept("HZ-006", 1),
    "manage-users": lambda s: s.add_user("zoe", Role.OPERATOR),
}

EXPECTED = {
    "olga": set(),
    "erik": {"add", "edit"},
    "rita": {"review", "accept"},
    "admin": {"add", "edit", "review", "accept", "manage-users"},
}


@pytest.mark.parametrize("user", sorted(EXPECTED))
@pytest.mark.parametrize("action", sorted(ACTIONS))
def test_permission_matrix(team: Team, user: str, action: str) -> None:
    service = team[user]
    before = len(service.events())
    if action in EXPECTED[user]:
        ACTIONS[action](service)
        events = service.events()
        assert len(events) == before + 1
        assert events[-1].actor == user and events[-1].action != "refused"
    else:
        with pytest.raises(PermissionDenied, match=f"{user} \\(\\w+\\) may not {action}"):
            ACTIONS[action](service)
        events = service.events()
        assert len(events) == before + 1
        assert (events[-1].actor, events[-1].action) == (user, "refused")
        assert events[-1].note.startswith(f"{action}: ")


def test_everyone_known_may_read_and_verify(team: Team) -> None:
    for service in team.values():
        assert len(service.list_hazards()) == 15
        assert service.verify_audit().intact


def test_an_unknown_user_is_refused_and_logged(
    team: Team, open_as: Callable[[str], RegisterService]
) -> None:
    stranger = open_as("mallory")
    with pytest.raises(PermissionDenied, match="mallory is not a user of this register"):
        stranger.list_hazards()
    with pytest.raises(PermissionDenied, match="mallory is not a user"):
        stranger.add(NEW)
    refused = [e for e in team["admin"].events() if e.action == "refused"]
    assert [e.actor for e in refused] == ["mallory", "mallory"]


def test_the_matrix_gives_admin_everything_and_operators_only_reading() -> None:
    assert PERMISSIONS[Role.ADMIN] == frozenset(Action)
    assert PERMISSIONS[Role.OPERATOR] == {Action.READ, Action.EXPORT, Action.VERIFY}
    assert Action.ACCEPT not in PERMISSIONS[Role.ENGINEER]
    assert Action.EDIT not in PERMISSIONS[Role.REVIEWER]
