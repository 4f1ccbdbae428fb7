"""Signatures that are signatures: Ed25519 keys, signed reviews, an auditor's own check."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hazards.errors import PermissionDenied, RuleViolation
from hazards.roles import Role
from hazards.service import RegisterService, init_register, open_register
from hazards.signing import SigningError, create_key, key_path, load_key
from safetycase.cli import app
from tests.hazards.conftest import PASSPHRASE, give_key

CHECKER = Path(__file__).resolve().parent.parent / "auditor" / "check_signatures.py"


def _signed_register(tmp_path: Path) -> tuple[str, RegisterService]:
    url = f"sqlite:///{tmp_path / 'r.db'}"
    admin = init_register(url, "admin")
    admin.add_user("rita", Role.REVIEWER)
    rita = open_register(url, "rita", create=False)
    give_key(rita)
    rita.review("HZ-001", 1, "reviewed", "checked against §4.7")
    rita.accept("HZ-005", 1, "low residual")
    return url, rita


def test_a_signature_verifies_with_the_registered_key(tmp_path: Path) -> None:
    _url, rita = _signed_register(tmp_path)
    sig = rita.get("HZ-005").signatures[-1]
    assert sig.public_key == rita.whoami().public_key and len(sig.signature) == 88
    from hazards.signing import verify

    assert verify(sig.public_key, sig.signature, sig.message("HZ-005"))
    assert not verify(sig.public_key, sig.signature, sig.message("HZ-004"))
    assert key_path("rita").stat().st_mode & 0o077 == 0  # the private key is private
    assert b"ENCRYPTED PRIVATE KEY" in key_path("rita").read_bytes()


def test_signing_without_a_passphrase_fails_with_one_line_and_all_else_works(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    url, rita = _signed_register(tmp_path)
    monkeypatch.delenv("RISEGUARD_PASSPHRASE_FILE")
    with pytest.raises(SigningError, match="needs the passphrase of their key"):
        rita.review("HZ-002", 1)
    assert rita.get("HZ-002").status.value == "open"
    result = CliRunner().invoke(
        app, ["hazards", "review", "HZ-002", "--rev", "1", "--db", url, "--user", "rita"]
    )
    assert result.exit_code == 1 and result.stderr.count("\n") == 1
    assert "RISEGUARD_PASSPHRASE_FILE" in result.stderr
    listed = CliRunner().invoke(app, ["hazards", "list", "--db", url, "--user", "rita"])
    assert listed.exit_code == 0


def test_acting_as_someone_else_needs_their_key(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'r.db'}"
    admin = init_register(url, "admin")
    give_key(admin)
    admin.add_user("alice2", Role.REVIEWER)  # the admin's made-up second reviewer
    admin.edit("HZ-005", 1, {"harm": "pinched fingers"})
    alice2 = open_register(url, "alice2", create=False)
    with pytest.raises(SigningError, match="alice2 has no public key in this register"):
        alice2.accept("HZ-005", 2)
    # a key for alice2 is registered only by alice2 as who she is to the system: the admin
    # claiming to be alice2 (--user) is refused, and no command sets another user's key
    create_key("alice2", PASSPHRASE)
    key = load_key("alice2", lambda _name: PASSPHRASE)
    with pytest.raises(PermissionDenied, match="registers only their own key"):
        alice2.register_key(key)  # this process is not logged in as alice2
    assert not hasattr(admin, "set_key")
    with pytest.raises(RuleViolation, match="changed this hazard"):
        admin.accept("HZ-005", 2)


def test_a_user_registers_their_own_first_key_as_their_os_login(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    url = f"sqlite:///{tmp_path / 'r.db'}"
    init_register(url, "admin").add_user("rita", Role.REVIEWER)
    monkeypatch.setenv("LOGNAME", "rita")  # getpass.getuser(): rita is logged in
    created = CliRunner().invoke(app, ["keys", "create", "--db", url, "--user", "rita"])
    assert created.exit_code == 0 and "registered for rita" in created.stdout
    again = CliRunner().invoke(app, ["keys", "create", "--db", url, "--user", "rita"])
    assert again.exit_code == 1 and "has a key on this computer already" in again.stderr


def test_an_auditor_checks_signatures_json_without_riseguard(tmp_path: Path) -> None:
    url, _rita = _signed_register(tmp_path)
    pack = tmp_path / "pack"
    exported = CliRunner().invoke(
        app, ["export", "audit", "--out", str(pack), "--db", url, "--user", "admin"]
    )
    assert exported.exit_code == 0, exported.stderr
    entries = json.loads((pack / "signatures.json").read_text())
    assert [(e["hazard"], e["meaning"], e["signer"]) for e in entries] == [
        ("HZ-001", "reviewed", "rita"),
        ("HZ-005", "accepted", "rita"),
        ("HZ-015", "reviewed", "example-reviewer"),  # the seeded EXAMPLE signatures
        ("HZ-015", "accepted", "example-reviewer"),
    ]
    assert set(entries[0]) == {
        "hazard", "revision", "digest", "signer", "meaning", "signed_at", "public_key",
        "signature",
    }  # fmt: skip
    imports = [
        line.split()[1]
        for line in CHECKER.read_text().splitlines()
        if line.startswith(("import ", "from "))
    ]
    assert imports == ["base64", "json", "sys", "cryptography.exceptions",
                       "cryptography.hazmat.primitives.asymmetric.ed25519"]  # fmt: skip
    run = [sys.executable, "-I", str(CHECKER), str(pack / "signatures.json")]
    checked = subprocess.run(run, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert checked.stdout.splitlines()[-1] == "4 of 4 signature(s) verified"
    entries[1]["meaning"] = "reviewed"  # someone edits the pack
    (pack / "signatures.json").write_text(json.dumps(entries))
    tampered = subprocess.run(run, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert tampered.returncode == 1 and "BAD HZ-005 r1 reviewed by rita" in tampered.stdout


@pytest.mark.postgres
def test_on_a_server_the_identity_defaults_to_the_session_user(
    pg_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sqlalchemy import create_engine
    from sqlalchemy import text as sql

    monkeypatch.delenv("RISEGUARD_USER", raising=False)
    engine = create_engine(pg_url)
    with engine.connect() as conn:
        session_user = conn.execute(sql("SELECT session_user")).scalar_one()
    engine.dispose()
    service = init_register(pg_url, empty=True)
    assert service.user == session_user == service.identity()
    create_key(service.user, PASSPHRASE)
    service.register_key(load_key(service.user, lambda _name: PASSPHRASE))  # as who they are
    service.close()
