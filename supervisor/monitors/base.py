"""What every monitor shares: the phase of the sequence, the tick's inputs, a time filter, the base.

Every tick the loop hands each monitor the same `TickInputs` (feedback, commanded positions and
speeds, the phase of the sequence); a monitor returns `Detection`s on the tick a condition
becomes true after its time filter (edges, not levels), and re-arms once the condition is gone.
`cause_cleared` answers the reset question: is the cause of a latched fault gone?
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import ClassVar

from device.drive.backend import Feedback
from supervisor.faults import Detection, Fault, SafetyFunction


class Phase(Enum):
    """What the sequence is doing, as far as the monitors care."""

    OFF = "off"  # drives not energised
    STILL = "still"  # energised, holding position (seat, ready, stop states)
    MOVING = "moving"  # stand or return: pulses are streaming
    HOLD = "hold"  # the standing posture is held
    DESCENT = "descent"  # power lost: the seat sinks under its own weight


# The phases as module constants, for the comparisons every monitor makes every tick: a member
# looked up on its Enum class goes through EnumType.__getattr__ on CPython 3.11 (0.3–1 µs a
# lookup), a module constant costs a dictionary read.
OFF = Phase.OFF
STILL = Phase.STILL
MOVING = Phase.MOVING
HOLD = Phase.HOLD
DESCENT = Phase.DESCENT


@dataclass(slots=True)
class TickInputs:
    """Everything a monitor may look at in one tick (SI units; treat as read-only)."""

    tick: int
    time_s: float
    period_s: float
    phase: Phase
    feedback: Feedback | None  # None when the read failed this tick
    cmd_left_m: float
    cmd_right_m: float
    cmd_sub_m: float
    cmd_main_speed_m_s: float
    cmd_sub_speed_m_s: float
    comm_ok: bool = True
    deadline_missed: bool = False
    planned_margin_deg: float = math.nan  # the schedule's margin at this step (motion only)
    recovering: bool = False  # the hold-to-run recovery motion (left/right being re-synced)


NOTHING: list[Detection] = []
"""The common result of a check: never mutated (callers only read it)."""


class TimeFilter:
    """A condition must hold for `hold_s` before it trips; fires once until it goes false."""

    __slots__ = ("fired", "hold_s", "since")

    def __init__(self, hold_s: float) -> None:
        self.hold_s = hold_s
        self.since: float | None = None
        self.fired = False

    def update(self, condition: bool, now: float, period: float) -> bool:
        """True on the tick the filtered condition first holds."""
        if not condition:
            self.since = None
            self.fired = False
            return False
        if self.since is None:
            self.since = now
        if not self.fired and now - self.since + period > self.hold_s - 1e-9:
            self.fired = True
            return True
        return False

    def reset(self) -> None:
        """Forget the history (after an operator reset)."""
        self.since = None
        self.fired = False


class Monitor:
    """Base: a safety function ID, `check` per tick, `cause_cleared` for resets."""

    sf: SafetyFunction

    def check(self, x: TickInputs) -> list[Detection]:
        """Detections that became true this tick."""
        raise NotImplementedError

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        """None when the cause of `fault` is gone, else the reason it is not."""
        return None

    def rearm(self) -> None:
        """Forget filter state after an operator reset."""

    needs: ClassVar[Mapping[str, str]] = {}
    """Sensors without which this safety function is blind: sensor name -> what it cannot see."""

    def absent_notes(self, absent: frozenset[str]) -> list[str]:
        """At configure time: what this monitor cannot watch without the `absent` sensors."""
        return []

    def blind_reasons(self, absent: frozenset[str]) -> list[str]:
        """At configure time: why this safety function cannot work at all (refuses configure)."""
        return [f"{self.sf.value} {why}" for sensor, why in self.needs.items() if sensor in absent]
