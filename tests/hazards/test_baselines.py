"""Baselines: freeze the register under a name, diff two of them, the pack names its own."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from sqlalchemy import text
from typer.testing import CliRunner, Result

from hazards.errors import AlreadyExists, BadInput
from hazards.service import RegisterService, init_register
from safetycase.cli import app
from tests.hazards.conftest import raw_engine


def test_a_baseline_freezes_the_register_and_diffs_name_what_changed(
    team: dict[str, RegisterService],
) -> None:
    admin, erik, rita = team["admin"], team["erik"], team["rita"]
    first = admin.create_baseline("release-1")
    assert first.hazards == 15 and len(first.content_hash) == 64
    erik.score("HZ-006", 1, residual={"F": 1})
    rita.accept("HZ-005", 1, "low")
    from hazards.hazard import HazardDraft

    erik.add(
        HazardDraft.model_validate(
            {"id": "HZ-016", "title": "Cable", "category": "mechanical",
             "initial": {"scores": {"S": 2, "F": 2, "Ps": 2, "A": 1}}}
        )
    )  # fmt: skip
    lines = admin.diff_baselines("release-1")
    assert lines[0].startswith(
        "changed  HZ-005  signed r1 accepted by rita; status open → accepted"
    )
    assert (
        lines[1].startswith("changed  HZ-006  residual R 5 low → 4 low") or "residual R" in lines[1]
    )
    assert "revision 1 → 2" in lines[1]
    assert lines[2] == "added    HZ-016  Cable"
    admin.create_baseline("release-2")
    assert admin.diff_baselines("release-1", "release-2") == lines
    assert admin.diff_baselines("release-2") == []
    with pytest.raises(AlreadyExists):
        admin.create_baseline("release-1")
    with pytest.raises(BadInput):
        admin.create_baseline("bad name!")
    assert admin.verify_audit().intact
    engine = raw_engine(admin.url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE hz_baselines SET content = replace(content, 'Cable', 'X')"))
    engine.dispose()
    message = admin.verify_audit().message
    assert message.startswith("hz_baselines release-2: its content does not match its hash")


def _cli(db: str, *args: str) -> Result:
    return CliRunner().invoke(app, [*args, "--db", db, "--user", "admin"])


def test_the_cli_and_the_pack_name_the_baseline(tmp_path: Path) -> None:
    from hazards.service import init_register

    db = f"sqlite:///{tmp_path / 'r.db'}"
    init_register(db, "admin").close()
    created = _cli(db, "baseline", "create", "v1")
    assert created.exit_code == 0 and created.stdout.startswith("baseline v1: 15 hazards, sha256 ")
    assert _cli(db, "hazards", "edit", "HZ-002", "--rev", "1", "--harm", "x").exit_code == 0
    diff = _cli(db, "baseline", "diff", "v1")
    assert diff.exit_code == 0
    assert diff.stdout.splitlines() == [
        "changed  HZ-002  changed harm; revision 1 → 2",
        "1 hazard(s) differ from v1 to the working register",
    ]
    assert _cli(db, "baseline", "diff", "v9").exit_code == 1
    pack = tmp_path / "pack"
    assert _cli(db, "export", "audit", "--out", str(pack)).exit_code == 0
    head = json.loads((pack / "head.json").read_text())
    assert head["baseline"].startswith("v1 (event #23, sha256 ")
    assert head["baseline"].endswith("1 hazard(s) changed since")


def test_the_diff_names_controls_by_their_stable_ids(tmp_path: Path) -> None:
    admin = init_register(f"sqlite:///{tmp_path / 'c.db'}", "admin")
    admin.create_baseline("before")
    design, guard = admin.get("HZ-001").controls
    reworded = guard.model_copy(update={"description": "Left/right difference watched"})
    admin.edit("HZ-001", 1, {"controls": [design, reworded]})
    assert admin.diff_baselines("before") == [
        "changed  HZ-001  controls +0 −0, changed HZ-001/C-0002; revision 1 → 2"
    ]
    admin.close()
