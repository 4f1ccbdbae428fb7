"""A restore import verifies every signature and the acceptance rules: all or nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hazards.errors import InvalidSheet
from hazards.hazard import HazardDraft
from hazards.roles import Role
from hazards.service import init_register, open_register
from tests.hazards.conftest import give_key


def _entry(hazard_id: str, scores: tuple[int, int, int, int], signer: str) -> dict[str, object]:
    draft = HazardDraft.model_validate(
        {
            "id": hazard_id,
            "title": "restored",
            "category": "mechanical",
            "initial": {"scores": dict(zip(("S", "F", "Ps", "A"), scores, strict=True))},
        }
    )
    data = draft.model_dump(mode="json")
    S, F, Ps, A = scores
    return {
        "id": hazard_id, "title": "restored", "hazard": "mechanical", "situation": "",
        "harm": "", "persons": ["user"], "phase": "use",
        "initial": {"severity": S, "frequency": F, "probability": Ps, "avoidance": A},
        "controls": data["controls"], "residual": None, "rationale": "",
        "status": "accepted", "revision": 1, "created_by": "erik",
        "created_at": "2020-01-01T00:00:00+00:00", "updated_by": "erik",
        "updated_at": "2020-01-01T00:00:00+00:00",
        "signatures": [
            {"signer": signer, "at": "2020-01-02T00:00:00+00:00", "meaning": "accepted",
             "revision": 1, "digest": draft.digest(), "comment": "fine"}
        ],
    }  # fmt: skip


def test_forged_restores_are_refused_with_their_reasons_and_nothing_is_imported(
    tmp_path: Path,
) -> None:
    url = f"sqlite:///{tmp_path / 'r.db'}"
    admin = init_register(url, "admin", empty=True)
    document = {
        "format": "riseguard-register/1",
        "method": "care-robot-sheet",
        "hazards": [
            _entry("HZ-700", (4, 4, 4, 3), "ghost-notified-body"),  # R = 44, intolerable
            _entry("HZ-701", (1, 1, 1, 1), "admin"),  # signed by the importing admin
            _entry("HZ-702", (1, 1, 1, 1), "rita"),  # a claim: no Ed25519 signature
        ],
    }
    admin.add_user("rita", Role.REVIEWER)
    give_key(open_register(url, "rita", create=False))
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InvalidSheet) as refused:
        admin.import_file(path)
    problems = "\n".join(refused.value.problems)
    ghost = "ghost-notified-body"
    assert f"HZ-700: signature 1 (accepted by {ghost}): {ghost} is not a user" in problems
    assert "HZ-700 is restored as accepted, but HZ-700: initial (no residual" in problems
    assert "risk R=44 is intolerable" in problems
    assert "HZ-701: signature 1 (accepted by admin): it is by admin, who imports it" in problems
    assert "HZ-702: signature 1 (accepted by rita): it is not signed with a key" in problems
    assert admin.info().hazards == 0


def test_a_signed_record_restores_into_a_register_that_knows_the_signer(tmp_path: Path) -> None:
    source = f"sqlite:///{tmp_path / 'a.db'}"
    target = f"sqlite:///{tmp_path / 'b.db'}"
    admin = init_register(source, "admin")
    admin.add_user("rita", Role.REVIEWER)
    rita = open_register(source, "rita", create=False)
    public = give_key(rita)
    rita.accept("HZ-005", 1, "low")
    exported = tmp_path / "export.json"
    exported.write_bytes(admin.export("json"))
    copy = init_register(target, "admin", empty=True)
    copy.add_user("rita", Role.REVIEWER)
    with pytest.raises(InvalidSheet, match="3 problem"):
        copy.import_file(exported)  # rita has no key in the copy, example-reviewer is unknown
    assert give_key(open_register(target, "rita", create=False)) == public  # rita, in person
    example = admin.users()[1]
    assert example.name == "example-reviewer" and example.public_key
    copy.add_user(example.name, example.role)
    give_key(open_register(target, example.name, create=False))
    result = copy.import_file(exported)
    assert len(result.restored) == 15
    assert copy.get("HZ-005").status.value == "accepted"
    assert copy.verify_audit().intact
