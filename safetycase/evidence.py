"""Evidence records of the safety case: durability campaigns, temperature logs, verification runs,
trajectory reproduction evaluations and documents, each stamped with the version it came from.

All frozen pydantic models. A record's `result` is judged from its details (`judge`), except for
documents, whose result is entered. `stale` is true when the record's software version differs
from the running one (`running_version`).
"""

from __future__ import annotations

import re
from enum import StrEnum
from typing import Annotated, Literal, Self

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from device.software_identity import running_identity
from hazards.hazard import (
    HAZARD_ID_PATTERN,
    SAFETY_FUNCTION_PATTERN,
    control_id,
    control_number,
)

EVIDENCE_ID_PATTERN = r"^EV-[0-9]{4,}$"
POSITIONAL_REF = re.compile(r"([A-Z][A-Z0-9]*-[0-9]{3,}):C([1-9][0-9]*)")
"""A control reference of before stable ids (`HZ-001:C2`, the second control in order)."""


def _control_link(ref: str) -> str:
    """A link to a control names its stable id; a positional reference is refused (it would
    point at whatever control is at that place now)."""
    if control_number(ref) is not None:
        return ref
    if POSITIONAL_REF.fullmatch(ref):
        raise ValueError(
            f"{ref} is a positional control reference: name the control by its stable id "
            f"like HZ-001/C-0002 (`riseguard hazards show {ref.split(':')[0]}` lists them)"
        )
    raise ValueError(f"{ref[:60]!r} is not a control id like HZ-001/C-0002")


ControlLink = Annotated[str, AfterValidator(_control_link)]
PAPER_DURABILITY_CYCLES = 150


def running_version() -> str:
    """The running code's identity stamp (version from git + source digest): what fresh
    evidence is stamped with, and what makes older evidence stale."""
    return running_identity().stamp


def default_config_hash() -> str:
    """The configuration hash of the supervisor's default settings (stamps hand-entered records)."""
    from supervisor.config import SupervisorSettings

    return SupervisorSettings().config_hash()


class EvidenceKind(StrEnum):
    """What sort of proof a record is."""

    DURABILITY = "durability"
    TEMPERATURE = "temperature"
    VERIFICATION = "verification"
    RECOVERY = "recovery"
    REPRODUCTION = "reproduction"
    DOCUMENT = "document"


class Result(StrEnum):
    """The verdict of a record against its criteria; `open` while a campaign is under way."""

    PASS = "pass"
    FAIL = "fail"
    OPEN = "open"


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class CycleEntry(_Frozen):
    """One seat → stand → hold → return → seat cycle of a durability campaign."""

    number: int = Field(ge=1)
    duration_s: float = Field(gt=0)
    completed: bool = True
    load_kg: float | None = Field(default=None, ge=0)
    speed: int | None = Field(default=None, ge=1, le=10)
    peak_load_pct: float | None = Field(default=None, ge=0)
    max_temperature_c: float | None = None
    at: str = ""
    note: str = ""


class DurabilityCriteria(_Frozen):
    """What a durability campaign must show to pass (the paper: 150 cycles at 10 kg, speed 5)."""

    cycles_required: int = Field(default=PAPER_DURABILITY_CYCLES, ge=1)
    max_cycle_duration_s: float | None = Field(default=None, gt=0)
    max_temperature_c: float | None = None


class DurabilityDetails(_Frozen):
    """A durability campaign: load, speed setting, its cycles and its pass criteria."""

    kind: Literal["durability"] = "durability"
    load_kg: float = Field(ge=0)
    speed: int = Field(ge=1, le=10)
    criteria: DurabilityCriteria = DurabilityCriteria()
    cycles: tuple[CycleEntry, ...] = ()

    @property
    def durations_s(self) -> tuple[float, ...]:
        """Cycle durations in cycle order."""
        return tuple(c.duration_s for c in self.cycles)

    @property
    def cycles_completed(self) -> int:
        """How many cycles ended back at the seat."""
        return sum(1 for c in self.cycles if c.completed)


class TemperatureReading(_Frozen):
    """One temperature sample: control unit and drivers (°C) at a cycle or time."""

    cycle: int | None = Field(default=None, ge=0)
    time_s: float | None = Field(default=None, ge=0)
    control_unit_c: float | None = None
    drivers_c: tuple[float, ...] = ()
    at: str = ""

    @property
    def hottest_c(self) -> float | None:
        """The highest of the control-unit and driver temperatures."""
        values = [
            *self.drivers_c,
            *([self.control_unit_c] if self.control_unit_c is not None else []),
        ]
        return max(values) if values else None


class TemperatureDetails(_Frozen):
    """A temperature log over cycles (optionally of one durability campaign) and its limit."""

    kind: Literal["temperature"] = "temperature"
    campaign: str | None = Field(default=None, pattern=EVIDENCE_ID_PATTERN)
    limit_c: float = 40.0
    readings: tuple[TemperatureReading, ...] = ()

    @property
    def range_c(self) -> tuple[float, float] | None:
        """Lowest and highest control-unit temperature (or driver temperature if none)."""
        values = [r.control_unit_c for r in self.readings if r.control_unit_c is not None]
        if not values:
            values = [t for r in self.readings for t in r.drivers_c]
        return (min(values), max(values)) if values else None


class VerificationDetails(_Frozen):
    """A supervisor verification campaign of one safety function (fault injection runs)."""

    kind: Literal["verification"] = "verification"
    safety_function: str = Field(pattern=SAFETY_FUNCTION_PATTERN)
    runs: int = Field(ge=0)
    passes: int = Field(ge=0)
    worst_detection_latency_s: float | None = None
    worst_reaction_latency_s: float | None = None
    worst_travel_after_stop_mm: float | None = None
    max_pulses_after_stop: int | None = None
    injections: tuple[str, ...] = ()
    states_covered: dict[str, int] = Field(default_factory=dict)

    def summary(self) -> str:
        """Runs passed and the worst latencies."""
        parts = [f"{self.passes}/{self.runs} runs passed"]
        if self.worst_detection_latency_s is not None:
            parts.append(f"detect ≤ {self.worst_detection_latency_s * 1000:.0f} ms")
        if self.worst_reaction_latency_s is not None:
            parts.append(f"react ≤ {self.worst_reaction_latency_s * 1000:.0f} ms")
        if self.worst_travel_after_stop_mm is not None:
            parts.append(f"travel after stop ≤ {self.worst_travel_after_stop_mm:.2f} mm")
        return ", ".join(parts)


class RecoveryDetails(_Frozen):
    """A recovery campaign of one fault kind: the documented recovery (docs/recovery.md) from the
    stop it causes, back to the seated posture with no fault active, at random times and phases."""

    kind: Literal["recovery"] = "recovery"
    fault_kind: str = Field(min_length=1, max_length=64)
    safety_function: str = Field(pattern=SAFETY_FUNCTION_PATTERN)
    """The safety function whose stop the fault kind triggers."""
    runs: int = Field(ge=0)
    passes: int = Field(ge=0)
    states_covered: tuple[str, ...] = ()
    worst_time_to_recover_s: float | None = None
    worst_sync_error_during_recovery_mm: float | None = None

    def summary(self) -> str:
        """Runs recovered, the worst time to recover and the worst sync error on the way."""
        parts = [f"{self.fault_kind}: {self.passes}/{self.runs} recovered to the seat"]
        if self.worst_time_to_recover_s is not None:
            parts.append(f"in ≤ {self.worst_time_to_recover_s:.1f} s")
        if self.worst_sync_error_during_recovery_mm is not None:
            parts.append(f"sync error ≤ {self.worst_sync_error_during_recovery_mm:.2f} mm")
        return ", ".join(parts)


class ReproductionDetails(_Frozen):
    """A trajectory reproduction evaluation: errors (mm) per joint and metric, against limits."""

    kind: Literal["reproduction"] = "reproduction"
    condition: str = ""
    errors_mm: dict[str, float] = Field(default_factory=dict)
    limits_mm: dict[str, float] = Field(default_factory=dict)


DocumentType = Literal["meeting", "inspection", "review", "test-report", "other"]


class DocumentDetails(_Frozen):
    """A document entered by hand: a risk assessment meeting, an inspection, a report."""

    kind: Literal["document"] = "document"
    document_type: DocumentType = "other"
    date: str = ""
    reference: str = ""
    summary: str = ""
    result: Result = Result.PASS


Details = Annotated[
    DurabilityDetails
    | TemperatureDetails
    | VerificationDetails
    | RecoveryDetails
    | ReproductionDetails
    | DocumentDetails,
    Field(discriminator="kind"),
]


class EvidenceDraft(_Frozen):
    """What someone enters or an importer produces: links, stamp and details (no id yet)."""

    title: str = Field(min_length=1)
    details: Details
    software_version: str = Field(default_factory=running_version)
    config_hash: str = Field(default_factory=default_config_hash)
    safety_functions: tuple[Annotated[str, Field(pattern=SAFETY_FUNCTION_PATTERN)], ...] = ()
    hazards: tuple[Annotated[str, Field(pattern=HAZARD_ID_PATTERN)], ...] = ()
    controls: tuple[ControlLink, ...] = ()
    source: str = ""
    observed_at: str = ""

    @model_validator(mode="after")
    def _verification_names_its_function(self) -> Self:
        """A verification or recovery run always supports the safety function it exercised."""
        if (
            isinstance(self.details, VerificationDetails | RecoveryDetails)
            and self.details.safety_function not in self.safety_functions
        ):
            functions = (self.details.safety_function, *self.safety_functions)
            object.__setattr__(self, "safety_functions", functions)
        return self

    @property
    def kind(self) -> EvidenceKind:
        """The kind of evidence, from its details."""
        return EvidenceKind(self.details.kind)


class Evidence(EvidenceDraft):
    """A stored evidence record: id, verdict, who recorded it and when, and staleness."""

    id: str = Field(pattern=EVIDENCE_ID_PATTERN)
    result: Result
    recorded_by: str
    recorded_at: str
    stale: bool = False

    @property
    def supports(self) -> bool:
        """Whether it counts for the safety case: passing and from the running version."""
        return self.result is Result.PASS and not self.stale

    def summary(self) -> str:
        """One line about what the record shows (numbers, not prose)."""
        d = self.details
        if isinstance(d, DurabilityDetails):
            durations = d.durations_s
            mean = sum(durations) / len(durations) if durations else 0.0
            return (
                f"{d.cycles_completed}/{d.criteria.cycles_required} cycles at {d.load_kg:g} kg, "
                f"speed {d.speed}, mean cycle {mean:.2f} s"
            )
        if isinstance(d, TemperatureDetails):
            rng = d.range_c
            span = f"{rng[0]:.1f}–{rng[1]:.1f} °C" if rng else "no readings"
            return f"{len(d.readings)} readings, {span} (limit {d.limit_c:g} °C)"
        if isinstance(d, VerificationDetails | RecoveryDetails):
            return d.summary()
        if isinstance(d, ReproductionDetails):
            errs = ", ".join(f"{k} {v:.1f} mm" for k, v in sorted(d.errors_mm.items()))
            return f"{d.condition}: {errs}" if d.condition else errs
        return f"{d.document_type} {d.date} {d.reference}".strip()


def judge(
    details: DurabilityDetails
    | TemperatureDetails
    | VerificationDetails
    | RecoveryDetails
    | ReproductionDetails
    | DocumentDetails,
) -> Result:
    """The verdict of a record's details against their criteria (a document carries its own)."""
    if isinstance(details, DurabilityDetails):
        return _judge_durability(details)
    if isinstance(details, TemperatureDetails):
        return _judge_temperatures(details)
    if isinstance(details, VerificationDetails | RecoveryDetails):
        return _judge_runs(details)
    if isinstance(details, ReproductionDetails):
        return _judge_reproduction(details)
    return details.result


def _cycle_fails(cycle: CycleEntry, crit: DurabilityCriteria) -> bool:
    """A cycle that did not complete, took too long or ran too hot."""
    too_long = (
        crit.max_cycle_duration_s is not None and cycle.duration_s > crit.max_cycle_duration_s
    )
    too_hot = (
        crit.max_temperature_c is not None
        and cycle.max_temperature_c is not None
        and cycle.max_temperature_c > crit.max_temperature_c
    )
    return not cycle.completed or too_long or too_hot


def _judge_durability(details: DurabilityDetails) -> Result:
    """Fail at the first failing cycle; pass once enough cycles completed; open until then."""
    crit = details.criteria
    if any(_cycle_fails(cycle, crit) for cycle in details.cycles):
        return Result.FAIL
    return Result.PASS if details.cycles_completed >= crit.cycles_required else Result.OPEN


def _judge_temperatures(details: TemperatureDetails) -> Result:
    """Pass while the hottest reading stays within the limit; open without readings."""
    hottest = [h for r in details.readings if (h := r.hottest_c) is not None]
    if not hottest:
        return Result.OPEN
    return Result.PASS if max(hottest) <= details.limit_c else Result.FAIL


def _judge_runs(details: VerificationDetails | RecoveryDetails) -> Result:
    """Pass when every run (fault injection, or recovery) passed; open without runs."""
    if details.runs == 0:
        return Result.OPEN
    return Result.PASS if details.passes == details.runs else Result.FAIL


def _judge_reproduction(details: ReproductionDetails) -> Result:
    """Fail when an error exceeds its limit; open without errors."""
    if not details.errors_mm:
        return Result.OPEN
    for key, limit in details.limits_mm.items():
        if key in details.errors_mm and details.errors_mm[key] > limit:
            return Result.FAIL
    return Result.PASS


def control_hazard(ref: str) -> str:
    """The hazard a control link belongs to (`HZ-001/C-0002` → `HZ-001`)."""
    return ref.split("/")[0]


def stored_control_ref(ref: str) -> str:
    """A control link as stored: a positional one written before stable ids (`HZ-001:C2`)
    means the control that migration hazards_0004 numbered by that position (`HZ-001/C-0002`)."""
    match = POSITIONAL_REF.fullmatch(ref)
    return control_id(match.group(1), int(match.group(2))) if match else ref
