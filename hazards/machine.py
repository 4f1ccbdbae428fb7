"""The limits of the machine (ISO 12100 §5.3): the register-level part of a risk assessment.

Use limits (intended use, the users and their abilities, reasonably foreseeable misuse),
space limits (range of movement, room around it) and time limits (life, service intervals):
what every hazard of the register is judged against. Stored with the register, changed by an
event in the chain like a hazard.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

from hazards.hazard import PlainText

LIMITS_ENTITY = "register:limits"
LIMIT_FIELDS = ("intended_use", "foreseeable_misuse", "use", "space", "time")
LIMIT_LABELS = {
    "intended_use": "intended use",
    "foreseeable_misuse": "reasonably foreseeable misuse",
    "use": "use limits",
    "space": "space limits",
    "time": "time limits",
}


class MachineLimits(BaseModel):
    """The register's ISO 12100 §5.3 items, each a text (blank until written)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    intended_use: PlainText = ""
    foreseeable_misuse: PlainText = ""
    use: PlainText = ""  # users, their abilities, the modes of operation
    space: PlainText = ""  # range of movement, space for use and maintenance
    time: PlainText = ""  # life limit, service intervals

    def missing(self) -> list[str]:
        """The items still blank, by label."""
        return [LIMIT_LABELS[name] for name in LIMIT_FIELDS if not getattr(self, name).strip()]
