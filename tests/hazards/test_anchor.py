"""Anchored heads: a head kept outside the database catches a rewritten or rolled-back chain."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from sqlalchemy import text
from typer.testing import CliRunner, Result

from hazards.audit import GENESIS_HASH, event_hash
from hazards.service import init_register, open_register
from safetycase.cli import app
from tests.hazards.conftest import raw_engine


def _cli(db: str, *args: str) -> Result:
    return CliRunner().invoke(app, [*args, "--db", db, "--user", "admin"])


def _rewrite_chain(url: str, seq: int, note: str) -> None:
    """What an attacker with write access does: change one event, re-hash it and all after it."""
    engine = raw_engine(url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE hz_audit SET note = :n WHERE seq = :s"), {"n": note, "s": seq})
        rows = conn.execute(
            text(
                "SELECT seq, at, actor, action, entity, revision, before, after, note "
                "FROM hz_audit ORDER BY seq"
            )
        ).all()
        prev = GENESIS_HASH
        for row in rows:
            digest = event_hash(prev, *row)
            conn.execute(
                text("UPDATE hz_audit SET prev_hash = :p, hash = :h WHERE seq = :s"),
                {"p": prev, "h": digest, "s": row[0]},
            )
            prev = digest
        conn.execute(text("UPDATE hz_audit_head SET hash = :h"), {"h": prev})
    engine.dispose()


def test_a_rewritten_chain_verifies_alone_but_not_against_its_head(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'r.db'}"
    init_register(db, "admin").close()
    head = _cli(db, "audit", "head")
    assert head.exit_code == 0 and re.fullmatch(r"22:[0-9a-f]{64}\n", head.stdout)
    anchor = head.stdout.strip()
    ok = _cli(db, "audit", "verify", "--head", anchor)
    assert ok.exit_code == 0 and ok.stdout.strip().endswith("head #22 is on the chain")
    _rewrite_chain(db, 5, "rewritten")
    assert _cli(db, "audit", "verify").exit_code == 0  # the chain alone cannot tell
    caught = _cli(db, "audit", "verify", "--head", anchor)
    assert caught.exit_code == 3
    assert "is not on this chain: record #22 has hash" in caught.stderr
    assert "the chain was rewritten" in caught.stderr
    bad = _cli(db, "audit", "verify", "--head", "17:xyz")
    assert bad.exit_code == 2 and "expected SEQ:HASH" in bad.stderr


def test_a_rolled_back_register_is_caught_by_a_later_head(tmp_path: Path) -> None:
    path = tmp_path / "r.db"
    db = f"sqlite:///{path}"
    admin = init_register(db, "admin")
    admin.close()
    shutil.copy(path, tmp_path / "backup.db")
    admin = open_register(db, "admin", create=False)
    admin.edit("HZ-006", 1, {"harm": "burn"})
    admin.close()
    later = _cli(db, "audit", "head").stdout.strip()
    shutil.copy(tmp_path / "backup.db", path)  # the database restored from before the edit
    for suffix in ("-wal", "-shm"):
        Path(f"{path}{suffix}").unlink(missing_ok=True)
    caught = _cli(db, "audit", "verify", "--head", later)
    assert caught.exit_code == 3
    assert "is not on this chain: it ends at record #22 (rolled back" in caught.stderr


def test_the_pack_carries_its_head_and_a_register_is_checked_against_it(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'r.db'}"
    init_register(db, "admin").close()
    pack = tmp_path / "pack"
    exported = _cli(db, "export", "audit", "--out", str(pack))
    assert exported.exit_code == 0, exported.stderr
    head = json.loads((pack / "head.json").read_text())
    assert head["format"] == "riseguard-audit-head/1"
    assert (
        head["head"] == _cli(db, "audit", "head").stdout.strip() == f"{head['seq']}:{head['hash']}"
    )
    from openpyxl import load_workbook

    cover = load_workbook(pack / "audit-pack.xlsx")["Cover"]
    rows = {r[0]: r[1] for r in cover.iter_rows(values_only=True) if r and r[0]}
    assert str(rows["Audit head"]).startswith(head["head"])
    assert _cli(db, "audit", "verify", "--against", str(pack)).exit_code == 0
    _rewrite_chain(db, 2, "rewritten")
    caught = _cli(db, "audit", "verify", "--against", str(pack))
    assert caught.exit_code == 3 and "the chain was rewritten" in caught.stderr
    missing = _cli(db, "audit", "verify", "--against", str(tmp_path))
    assert missing.exit_code == 2 and "no head.json" in missing.stderr
