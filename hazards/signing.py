"""Ed25519 signatures of reviews and acceptances: users' key pairs, what is signed, checking.

A signature signs the UTF-8 bytes of

    riseguard-signature/1\\n{hazard}\\n{revision}\\n{digest}\\n{meaning}\\n{signed_at}

(`digest` the hex SHA-256 of the revision's canonical content), so any Ed25519 tool checks it
from the audit pack's `signatures.json` without the database. Each user's private key lives
in their config folder (`user_config_dir("riseguard")/keys/NAME.pem`, or `RISEGUARD_KEYS`),
encrypted under a passphrase; the register stores the public keys. A passphrase comes from a
prompt, or non-interactively from the file named by `RISEGUARD_PASSPHRASE_FILE`; without
either, signing fails with one line and everything else works.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import (
    Ed25519PrivateKey,
    Ed25519PublicKey,
)
from platformdirs import user_config_dir

from hazards.errors import RuleViolation
from hazards.hazard import SIGNATURE_FORMAT, signed_message

ENV_KEYS = "RISEGUARD_KEYS"
ENV_PASSPHRASE_FILE = "RISEGUARD_PASSPHRASE_FILE"
EXAMPLE_MARK = "EXAMPLE"
__all__ = ["SIGNATURE_FORMAT", "signed_message"]

Passphrase = Callable[[str], bytes]
"""Gives the passphrase of a user's key (by user name), or raises SigningError."""


class SigningError(RuleViolation):
    """No key, no passphrase, a wrong passphrase, or a signature that does not verify."""


def b64(data: bytes) -> str:
    """Standard base64 text."""
    return base64.b64encode(data).decode("ascii")


def public_key_text(key: Ed25519PrivateKey | Ed25519PublicKey) -> str:
    """base64 of the raw 32 bytes of the public key."""
    public = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    raw = public.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
    return b64(raw)


def verify(public_key: str, signature: str, message: bytes) -> bool:
    """Whether `signature` (base64) is the key's (base64 raw) signature of `message`."""
    try:
        key = Ed25519PublicKey.from_public_bytes(base64.b64decode(public_key, validate=True))
        key.verify(base64.b64decode(signature, validate=True), message)
    except (InvalidSignature, ValueError, binascii.Error):
        return False
    return True


def key_dir() -> Path:
    """Where private keys live: `RISEGUARD_KEYS`, else the user config folder's keys/."""
    return Path(os.environ.get(ENV_KEYS) or Path(user_config_dir("riseguard")) / "keys")


def key_path(user: str) -> Path:
    """The private key file of a user."""
    return key_dir() / f"{user}.pem"


def passphrase_from_env(user: str) -> bytes:
    """The passphrase from the file `RISEGUARD_PASSPHRASE_FILE` names (non-interactive use)."""
    name = os.environ.get(ENV_PASSPHRASE_FILE)
    if not name:
        raise SigningError(
            f"signing as {user} needs the passphrase of their key: run in a terminal, or set "
            f"{ENV_PASSPHRASE_FILE} to a file holding it"
        )
    try:
        text = Path(name).read_bytes().rstrip(b"\r\n")
    except OSError as exc:
        raise SigningError(
            f"{ENV_PASSPHRASE_FILE}={name}: cannot read it ({exc.strerror})"
        ) from None
    if not text:
        raise SigningError(f"{ENV_PASSPHRASE_FILE}={name}: the file is empty")
    return text


def create_key(user: str, passphrase: bytes) -> tuple[Path, str]:
    """A new key pair for `user`: the private key written encrypted (0600); (path, public)."""
    if len(passphrase) < 8:
        raise SigningError("a key's passphrase needs at least 8 characters")
    path = key_path(user)
    if path.exists():
        raise SigningError(f"{path} exists: {user} has a key on this computer already")
    key = Ed25519PrivateKey.generate()
    pem = key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.BestAvailableEncryption(passphrase),
    )
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "wb") as handle:
        handle.write(pem)
    return path, public_key_text(key)


def load_key(user: str, passphrase: Passphrase) -> Ed25519PrivateKey:
    """The user's private key, decrypted with their passphrase (SigningError if it cannot be)."""
    path = key_path(user)
    try:
        pem = path.read_bytes()
    except FileNotFoundError:
        raise SigningError(
            f"{user} has no signing key on this computer ({path}): create one with "
            f"`riseguard keys create`"
        ) from None
    try:
        key = serialization.load_pem_private_key(pem, password=passphrase(user))
    except (ValueError, TypeError):
        raise SigningError(f"{path}: wrong passphrase (or not a key)") from None
    if not isinstance(key, Ed25519PrivateKey):
        raise SigningError(f"{path}: not an Ed25519 key")
    return key


def example_key(name: str) -> Ed25519PrivateKey:
    """A fixed EXAMPLE key for the seeded example register: public, never for real use."""
    seed = hashlib.sha256(f"riseguard {EXAMPLE_MARK} key, not secret: {name}".encode()).digest()
    return Ed25519PrivateKey.from_private_bytes(seed)


def sign(key: Ed25519PrivateKey, message: bytes) -> str:
    """base64 of the Ed25519 signature of `message`."""
    return b64(key.sign(message))


KEY_FORMAT = "riseguard-key/1"
REPLACE_FORMAT = "riseguard-key-replace/1"


def key_statement(user: str, public_key: str, at: str) -> bytes:
    """What a key signs to register itself (proof that the registrant holds it)."""
    return f"{KEY_FORMAT}\n{user}\n{public_key}\n{at}".encode()


def replacement_statement(user: str, old_key: str, new_key: str, at: str) -> bytes:
    """What a user's old key signs to hand over to their new one."""
    return f"{REPLACE_FORMAT}\n{user}\n{old_key}\n{new_key}\n{at}".encode()


def key_event_problem(user: str, old_key: str | None, after: Mapping[str, Any]) -> str | None:
    """Why a `user-key` event does not prove possession (or the hand-over), or None if it does.

    The new key's `proof` signs (user, key, time); replacing a key that was not revoked also
    needs the old key's `endorsement` of the new one.
    """
    public, at = str(after.get("public_key") or ""), str(after.get("at") or "")
    if not verify(public, str(after.get("proof") or ""), key_statement(user, public, at)):
        return f"{user}: the registered key did not sign its registration (no proof of possession)"
    if old_key and old_key != public:
        endorsement = str(after.get("endorsement") or "")
        if not verify(old_key, endorsement, replacement_statement(user, old_key, public, at)):
            return f"the key of {user} was replaced without the old key's signature"
    return None
