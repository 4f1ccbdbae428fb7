"""The hazard record of the register (risk-method.md): what can go wrong, its estimates, controls.

Everything is a frozen pydantic model. A `HazardDraft` is what an author writes; a `Hazard` is a
stored record (draft + revision, status, who changed it last, the signatures on it).
ISO 14971 vocabulary maps onto the same fields: situation = hazardous situation, control = risk
control measure, residual = residual risk, rationale = ALARP / benefit-risk rationale.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from enum import StrEnum
from typing import Annotated, Any, Literal, Self

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from hazards.limits import ID_MAX, INT_MAX, NAME_MAX, TEXT_MAX, TIME_MAX, XML_ILLEGAL
from hazards.method import BandCode, RiskMethod, Score

STORED = {"stored": True}
"""Validation context of rows read back from the register: text written before a limit
existed is read as it is (exports replace what XML cannot hold), never refused."""


def _plain(text: str, info: ValidationInfo) -> str:
    """Text that every sheet format can hold: no control characters but tab and line breaks,
    nothing XML cannot hold (U+FFFE, U+FFFF, surrogates), at most TEXT_MAX characters."""
    if info.context is not None and info.context.get("stored"):
        return text
    found = XML_ILLEGAL.search(text)
    if found:
        code = ord(found.group())
        kind = "control character" if code < 0x20 else "character"
        raise ValueError(f"contains the {kind} U+{code:04X}, which XML cannot hold")
    if len(text) > TEXT_MAX:
        raise ValueError(f"holds {len(text)} characters: at most {TEXT_MAX}")
    return text


PlainText = Annotated[str, AfterValidator(_plain)]
Name = Annotated[str, Field(min_length=1, max_length=NAME_MAX)]
Timestamp = Annotated[str, Field(max_length=TIME_MAX)]
HAZARD_ID_PATTERN = r"^[A-Z][A-Z0-9]*-[0-9]{3,}$"
SAFETY_FUNCTION_PATTERN = r"^SF-[A-Z0-9]+$"
CONTROL_ID_PATTERN = r"^([A-Z][A-Z0-9]*-[0-9]{3,})/C-([0-9]{4,})$"
"""A control's stable id (`HZ-001/C-0003`): assigned by the register, never reused."""
_CONTROL_ID = re.compile(CONTROL_ID_PATTERN)


def control_id(hazard_id: str, number: int) -> str:
    """The stable id of a hazard's control number `number` (`HZ-001/C-0003`)."""
    return f"{hazard_id}/C-{number:04d}"


def control_number(ref: str) -> tuple[str, int] | None:
    """`HZ-001/C-0003` → (`HZ-001`, 3); None if `ref` is not a control id."""
    match = _CONTROL_ID.fullmatch(ref)
    return (match.group(1), int(match.group(2))) if match else None


class HazardCategory(StrEnum):
    """Hazard type: ISO 12100 Annex B groups and the robot-specific hazards of ISO 13482."""

    MECHANICAL = "mechanical"
    ELECTRICAL = "electrical"
    THERMAL = "thermal"
    NOISE = "noise"
    VIBRATION = "vibration"
    RADIATION = "radiation"
    MATERIAL = "material"
    ERGONOMIC = "ergonomic"
    ENVIRONMENT = "environment"
    COMBINATION = "combination"
    ENERGY_STORAGE = "energy-storage"  # ISO 13482: energy storage and supply
    START_RESTART = "start-restart"  # ISO 13482: robot start-up and restart
    ROBOT_MOTION = "robot-motion"  # ISO 13482: robot motion (stability, posture)
    DURABILITY = "durability"  # ISO 13482: insufficient durability
    CONTACT = "contact"  # ISO 13482: contact with moving components
    CONTROL_FAILURE = "control-failure"  # ISO 13482: safety-related control functions


class Person(StrEnum):
    """Who may be harmed."""

    USER = "user"
    CAREGIVER = "caregiver"
    BYSTANDER = "bystander"
    MAINTAINER = "maintainer"


class LifecyclePhase(StrEnum):
    """Life-cycle phase of the machine in which the hazard arises (ISO 12100 5.4)."""

    TRANSPORT = "transport"
    INSTALLATION = "installation"
    COMMISSIONING = "commissioning"
    SETUP = "setup"
    USE = "use"
    CLEANING = "cleaning"
    FAULT_FINDING = "fault-finding"
    MAINTENANCE = "maintenance"
    DECOMMISSIONING = "decommissioning"


class ControlStep(StrEnum):
    """The ISO 12100 three-step method, in its order of precedence."""

    DESIGN = "design"  # 1. inherently safe design measures
    SAFEGUARD = "safeguard"  # 2. safeguarding and complementary protective measures
    INFORMATION = "information"  # 3. information for use

    @property
    def order(self) -> int:
        """1, 2 or 3: the step's place in the three-step method."""
        return {"design": 1, "safeguard": 2, "information": 3}[self.value]


class HazardStatus(StrEnum):
    """Where a hazard's current revision stands in review."""

    OPEN = "open"  # changed since the last signature: pending review
    REVIEWED = "reviewed"  # the current revision carries a review signature
    CHANGES_REQUESTED = "changes-requested"  # a reviewer asked for changes to this revision
    ACCEPTED = "accepted"  # the current revision carries an acceptance signature


SignatureMeaning = Literal["reviewed", "changes-requested", "accepted"]


class Control(BaseModel):
    """A risk control measure: its step, what it is, the safety function it relies on, evidence."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    id: str = Field(default="", pattern=r"^(|[A-Z][A-Z0-9]*-[0-9]{3,}/C-[0-9]{4,})$", max_length=64)
    step: ControlStep
    description: PlainText = Field(min_length=1)
    safety_function: str | None = Field(default=None, pattern=SAFETY_FUNCTION_PATTERN)
    verification: PlainText = ""


class Estimate(BaseModel):
    """A risk estimate: one score per scale of the register's method, by scale key."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    scores: dict[str, int]

    def evaluate(self, method: RiskMethod, what: str = "estimate") -> Score:
        """R and band of this estimate under the method."""
        return method.score(self.scores, what)


ISO_12100_FIELDS = ("task", "hazard_zone", "hazardous_event", "data_sources", "uncertainty")
"""The hazard identification fields of ISO 12100 §5.4–5.5 beyond situation and harm."""
OPTIONAL_FIELDS: tuple[str, ...] = ISO_12100_FIELDS
"""Content fields added after the first release: left out of the stored JSON while empty."""

SIGNATURE_FORMAT = "riseguard-signature/1"


def signed_message(hazard: str, revision: int, digest: str, meaning: str, signed_at: str) -> bytes:
    """The exact bytes a review or acceptance signs (the audit pack's signatures.json)."""
    return f"{SIGNATURE_FORMAT}\n{hazard}\n{revision}\n{digest}\n{meaning}\n{signed_at}".encode()


class Signature(BaseModel):
    """A signed review: who, when (UTC ISO 8601), what meaning, which revision and content."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    signer: Name
    at: Timestamp
    meaning: SignatureMeaning
    revision: int = Field(ge=1, le=INT_MAX)
    digest: str = Field(pattern=r"^[0-9a-f]{64}$")
    comment: PlainText = ""
    public_key: str = Field(default="", max_length=64)  # base64 of the signer's raw key
    signature: str = Field(default="", max_length=128)  # base64 Ed25519 over `message`

    def message(self, hazard_id: str) -> bytes:
        """The bytes this signature signs."""
        return signed_message(hazard_id, self.revision, self.digest, self.meaning, self.at)


class HazardDraft(BaseModel):
    """The authored content of a hazard: everything but its record keeping."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    id: str = Field(pattern=HAZARD_ID_PATTERN, max_length=ID_MAX)
    title: PlainText = Field(min_length=1)
    category: HazardCategory
    situation: PlainText = ""
    harm: PlainText = ""
    persons: tuple[Person, ...] = (Person.USER,)
    phase: LifecyclePhase = LifecyclePhase.USE
    task: PlainText = ""  # what the person is doing (ISO 12100 §5.4, task identification)
    hazard_zone: PlainText = ""  # where on or around the machine (ISO 12100 3.11)
    hazardous_event: PlainText = ""  # the event that can cause harm (ISO 12100 3.9)
    data_sources: PlainText = ""  # what the estimate rests on (ISO 12100 §5.5.3 / 5.6)
    uncertainty: PlainText = ""  # how sure those data are
    initial: Estimate
    controls: tuple[Control, ...] = ()
    residual: Estimate | None = None
    rationale: PlainText = ""

    @field_validator("controls")
    @classmethod
    def _three_step_order(cls, controls: tuple[Control, ...]) -> tuple[Control, ...]:
        """Controls are listed in the ISO 12100 order: design, then safeguards, then information."""
        return tuple(sorted(controls, key=lambda c: c.step.order))

    @field_validator("persons")
    @classmethod
    def _persons_unique(cls, persons: tuple[Person, ...]) -> tuple[Person, ...]:
        """Each person once, in a stable order."""
        order = list(Person)
        return tuple(sorted(set(persons), key=order.index))

    @model_validator(mode="after")
    def _control_ids_own(self) -> Self:
        """Each control id names this hazard and appears once (blank: assigned on storing)."""
        seen: set[str] = set()
        for control in self.controls:
            if not control.id:
                continue
            owner = control_number(control.id)
            if owner is None or owner[0] != self.id:
                raise ValueError(f"control {control.id} is not a control id of {self.id}")
            if control.id in seen:
                raise ValueError(f"control {control.id} appears twice")
            seen.add(control.id)
        return self

    def stored_data(self) -> dict[str, Any]:
        """The content as JSON data, fields added since the first release left out while
        empty (so a register's stored text and digests do not change when a field is added)."""
        data = self.model_dump(mode="json")
        for name in OPTIONAL_FIELDS:
            if data.get(name) in ("", [], None):
                data.pop(name, None)
        return data

    def content_json(self) -> str:
        """Canonical JSON of the content, as the register stores it (control ids included)."""
        return json.dumps(self.stored_data(), sort_keys=True, ensure_ascii=False)

    def signed_json(self) -> str:
        """Canonical JSON of what a signature signs: the content without the control ids.

        The ids are the register's bookkeeping (assigned, never edited, under the audit
        chain); leaving them out keeps every signature made before they existed valid.
        """
        data = self.stored_data()
        for control in data["controls"]:
            control.pop("id", None)
        return json.dumps(data, sort_keys=True, ensure_ascii=False)

    def digest(self) -> str:
        """SHA-256 of the signed content: binds a signature to exactly what was read."""
        return hashlib.sha256(self.signed_json().encode()).hexdigest()

    def control(self, ref: str) -> Control | None:
        """The control with this stable id, or None."""
        return next((c for c in self.controls if c.id == ref), None)

    @property
    def safety_functions(self) -> tuple[str, ...]:
        """The safety function IDs the controls rely on, each once, in control order."""
        seen: dict[str, None] = {}
        for control in self.controls:
            if control.safety_function:
                seen[control.safety_function] = None
        return tuple(seen)


class Hazard(HazardDraft):
    """A stored hazard: its content plus revision, status, last author and signatures."""

    revision: int = Field(ge=1, le=INT_MAX)
    status: HazardStatus
    created_by: Name
    created_at: Timestamp
    updated_by: Name
    updated_at: Timestamp
    signatures: tuple[Signature, ...] = ()

    def draft(self) -> HazardDraft:
        """The authored content alone."""
        return HazardDraft.model_validate(
            {name: getattr(self, name) for name in HazardDraft.model_fields}, context=STORED
        )

    def snapshot(self) -> dict[str, Any]:
        """Everything about the record, as JSON-ready data (audit before/after)."""
        return self.model_dump(mode="json")


class Assessment(BaseModel):
    """A hazard's two sheets computed under the method: initial and residual R and band."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    initial: Score
    residual: Score | None

    @property
    def final_band(self) -> BandCode:
        """The band that decides acceptance: the residual one, or the initial without controls."""
        return (self.residual or self.initial).band

    @property
    def final_risk(self) -> int:
        """R after controls (or before, when there is no residual estimate yet)."""
        return (self.residual or self.initial).risk


def assess(hazard: HazardDraft, method: RiskMethod) -> Assessment:
    """Both estimates of a hazard scored under the method."""
    return Assessment(
        initial=hazard.initial.evaluate(method, f"{hazard.id} initial"),
        residual=hazard.residual.evaluate(method, f"{hazard.id} residual")
        if hazard.residual is not None
        else None,
    )


@dataclass(frozen=True, slots=True)
class HazardSummary:
    """One row of the register list: enough to filter, sort and show without loading controls.

    A slotted dataclass rather than a pydantic model: the list of 10,000 rows is built in
    milliseconds from trusted rows of the register's own table.
    """

    id: str
    title: str
    category: HazardCategory
    phase: LifecyclePhase
    status: HazardStatus
    revision: int
    initial_risk: int
    initial_band: BandCode
    residual_risk: int | None
    residual_band: BandCode | None
    safety_functions: tuple[str, ...]
    updated_by: str
    updated_at: str

    @property
    def final_band(self) -> BandCode:
        """The band that decides acceptance: residual if estimated, else initial."""
        return self.residual_band or self.initial_band

    def to_json(self) -> dict[str, Any]:
        """JSON-ready data (enums as their values)."""
        data = {name: getattr(self, name) for name in self.__slots__}
        data["category"] = self.category.value
        data["phase"] = self.phase.value
        data["status"] = self.status.value
        data["safety_functions"] = list(self.safety_functions)
        return data
