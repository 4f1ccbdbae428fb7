"""The limits of the machine (ISO 12100 §5.3): the register-level part of a risk assessment.

Use limits (intended use, the users and their abilities, reasonably foreseeable misuse),
space limits (range of movement, room around it) and time limits (life, service intervals):
what every hazard of the register is judged against. Beside them, the medical-device
classification decision: whether the robot is a personal care robot (ISO 13482) or medical
electrical equipment for rehabilitation (IEC 80601-2-78), which decides the standards the whole
file answers to. Stored with the register, changed by an event in the chain like a hazard.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

from hazards.hazard import PlainText

LIMITS_ENTITY = "register:limits"
LIMIT_FIELDS = ("intended_use", "foreseeable_misuse", "use", "space", "time", "classification")
LIMIT_LABELS = {
    "intended_use": "intended use",
    "foreseeable_misuse": "reasonably foreseeable misuse",
    "use": "use limits",
    "space": "space limits",
    "time": "time limits",
    "classification": "classification decision (ISO 13482 or IEC 80601-2-78)",
}


class MachineLimits(BaseModel):
    """The register's ISO 12100 §5.3 items, each a text (blank until written)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    intended_use: PlainText = ""
    foreseeable_misuse: PlainText = ""
    use: PlainText = ""  # users, their abilities, the modes of operation
    space: PlainText = ""  # range of movement, space for use and maintenance
    time: PlainText = ""  # life limit, service intervals
    classification: PlainText = ""  # the standard chosen, and why (a document item)

    def missing(self) -> list[str]:
        """The items still blank, by label."""
        return [LIMIT_LABELS[name] for name in LIMIT_FIELDS if not getattr(self, name).strip()]
