"""What the user of the TUI may do, known before they start: greyed actions with the reason.

The register and the evidence service still check every write (and log a refusal); this reads
the same permission tables (hazards.roles, safetycase.evidence_service) up front, so that a
reviewer is told at once that a verification campaign or an edit is not theirs to make, rather
than after the work (issue 19: a whole campaign ran, then "may not import-evidence").
"""

from __future__ import annotations

from dataclasses import dataclass

from hazards.roles import Action, Role, allowed
from safetycase.evidence_service import EVIDENCE_PERMISSIONS, IMPORT, LOG, RECORD

EVIDENCE_WORDS = {LOG: "log measurements", RECORD: "record evidence", IMPORT: "import evidence"}


@dataclass(frozen=True)
class Permissions:
    """The user's name and role (None: not a user of this register, so nothing is allowed)."""

    user: str
    role: Role | None

    def may(self, action: Action) -> bool:
        """Whether the user may perform a register action (add, edit, review, accept…)."""
        return self.role is not None and allowed(self.role, action)

    def may_evidence(self, what: str) -> bool:
        """Whether the user may do one of the evidence service's writes (LOG, RECORD, IMPORT)."""
        return self.role is not None and self.role in EVIDENCE_PERMISSIONS[what]

    def why_not(self, action: Action) -> str:
        """Why a register action is not allowed, in the register's own words."""
        who = [r.value for r in Role if allowed(r, action)]
        return f"{self._who()} may not {action.value}: {'/'.join(who)} may"

    def why_not_evidence(self, what: str) -> str:
        """Why an evidence write is not allowed."""
        who = sorted(r.value for r in EVIDENCE_PERMISSIONS[what])
        return f"{self._who()} may not {EVIDENCE_WORDS[what]} ({what}): {'/'.join(who)} may"

    def _who(self) -> str:
        if self.role is None:
            return f"{self.user} (not a user of this register)"
        return f"{self.user} ({self.role.value})"


EVERYTHING = Permissions("?", Role.ADMIN)
"""Until the user's role is read: the services refuse what is not allowed anyway."""
