"""Baselines: the register frozen under a name, and what changed between two of them.

`riseguard baseline create NAME` stores every hazard's snapshot (content, scores, controls,
record, signatures) as canonical JSON with its SHA-256, and appends the hash to the chain, so
the baseline itself is checked by `audit verify`. `baseline diff A B` (B defaults to the
working register) lists hazards added, removed and changed, with their scores, controls and
signatures; the audit pack names the newest baseline and how far the register moved since.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict

from hazards.errors import BadInput
from hazards.hazard import Hazard, assess
from hazards.method import RiskMethod

BASELINE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")
WORKING = "(working register)"

Snapshot = dict[str, dict[str, Any]]
"""Hazard id → the hazard's full record as JSON data."""


class BaselineInfo(BaseModel):
    """A baseline's name, who froze it when, at which chain head, its hash and size."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    created_by: str
    created_at: str
    seq: int
    content_hash: str
    hazards: int


def check_name(name: str) -> str:
    """A baseline name: 1-64 letters, digits, `. _ -`; BadInput otherwise."""
    if not BASELINE_NAME.fullmatch(name):
        raise BadInput(f"baseline name {name[:80]!r}: expected 1 to 64 letters, digits, . _ -")
    return name


def snapshot(hazards: list[Hazard]) -> Snapshot:
    """Every hazard's record as JSON data, by id."""
    return {h.id: h.snapshot() for h in hazards}


def _risk(data: Mapping[str, Any], method: RiskMethod, which: str) -> str:
    hazard = Hazard.model_validate(data)
    a = assess(hazard, method)
    score = a.initial if which == "initial" else a.residual
    return f"{score.risk} {score.band}" if score is not None else "—"


def _control_changes(old: list[dict[str, Any]], new: list[dict[str, Any]]) -> str | None:
    """Controls added, removed and changed, matched by stable id (by text for a baseline
    frozen before the ids)."""
    by_id = all(c.get("id") for c in (*old, *new))

    def keyed(controls: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
        return {str(c["id"] if by_id else c["description"]): c for c in controls}

    before, after = keyed(old), keyed(new)
    added = [k for k in after if k not in before]
    removed = [k for k in before if k not in after]
    changed = [k for k in after if k in before and before[k] != after[k]]
    if not (added or removed or changed):
        return None
    text = f"controls +{len(added)} −{len(removed)}"
    return text + (f", changed {', '.join(changed)}" if changed else "")


def _changes(old: Mapping[str, Any], new: Mapping[str, Any], method: RiskMethod) -> list[str]:
    """What differs in one hazard, for people."""
    parts: list[str] = []
    for which in ("initial", "residual"):
        before, after = _risk(old, method, which), _risk(new, method, which)
        if before != after:
            parts.append(f"{which} R {before} → {after}")
    controls = _control_changes(old["controls"], new["controls"])
    if controls:
        parts.append(controls)
    signed = [s for s in new["signatures"] if s not in old["signatures"]]
    for s in signed:
        parts.append(f"signed r{s['revision']} {s['meaning']} by {s['signer']}")
    if len(new["signatures"]) < len(old["signatures"]):
        parts.append("signatures removed")
    skip = {"initial", "residual", "controls", "signatures", "updated_at", "updated_by"}
    fields = [k for k in sorted(set(old) | set(new)) if k not in skip and old.get(k) != new.get(k)]
    fields = [k for k in fields if k not in ("status", "revision")]
    if fields:
        parts.append("changed " + ", ".join(fields))
    if old.get("status") != new.get("status"):
        parts.append(f"status {old.get('status')} → {new.get('status')}")
    if old.get("revision") != new.get("revision"):
        parts.append(f"revision {old.get('revision')} → {new.get('revision')}")
    return parts


def diff(a: Snapshot, b: Snapshot, method: RiskMethod) -> list[str]:
    """One line per hazard added, removed or changed from `a` to `b`, by id."""
    lines: list[str] = []
    for hazard_id in sorted(set(a) | set(b)):
        if hazard_id not in a:
            lines.append(f"added    {hazard_id}  {b[hazard_id]['title']}")
        elif hazard_id not in b:
            lines.append(f"removed  {hazard_id}  {a[hazard_id]['title']}")
        elif a[hazard_id] != b[hazard_id]:
            lines.append(
                f"changed  {hazard_id}  " + "; ".join(_changes(a[hazard_id], b[hazard_id], method))
            )
    return lines
