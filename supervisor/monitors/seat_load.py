"""SF-SEATLOAD: a user on the seat before `stand`, never above the design limit."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import SEAT_LOAD, Feedback
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import HOLD, MOVING, NOTHING, Monitor, TickInputs, TimeFilter


class SeatLoadMonitor(Monitor):
    """SF-SEATLOAD: during motion and hold the seat load stays under the design limit."""

    sf = SafetyFunction.SEATLOAD
    needs: ClassVar[Mapping[str, str]] = {
        SEAT_LOAD: ("cannot tell whether a user is on the seat: no seat load cell is read")
    }

    def __init__(self, s: SupervisorSettings) -> None:
        self.c = s.seat_load
        self.over = TimeFilter(self.c.filter_s)

    def start_problem(self, fb: Feedback) -> tuple[str, str] | None:
        """Before `stand`: (code, reason) when no user is present or the seat is overloaded."""
        c = self.c
        kg = fb.seat_load_kg
        if kg is None:
            return ("SEAT_NO_USER", "no seat load reading: a user on the seat cannot be confirmed")
        if kg < c.present_kg:
            return (
                "SEAT_NO_USER",
                f"no user on the seat ({kg:.1f} kg, need {c.present_kg:.1f} kg)",
            )
        if kg > c.max_kg:
            return (
                "SEAT_OVERLOAD",
                f"seat load {kg:.1f} kg above the {c.max_kg:.0f} kg design limit",
            )
        return None

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        # the recovery lowers whoever is on the seat: it is the way down, whatever the load
        if fb is None or x.recovering or (x.phase is not MOVING and x.phase is not HOLD):
            self.over.reset()
            return NOTHING
        kg = fb.seat_load_kg
        if kg is None:  # SF-FEEDBACK stops on a missing reading in this tick
            return NOTHING
        over = kg > self.c.max_kg
        if not over and self.over.since is None:
            self.over.fired = False
            return NOTHING  # the common case: under the limit, the filter idle
        if self.over.update(over, x.time_s, x.period_s):
            return [
                Detection(
                    "SEAT_OVERLOAD",
                    f"seat load {kg:.1f} kg above the {self.c.max_kg:.0f} kg limit",
                    kg,
                    self.c.max_kg,
                )
            ]
        return NOTHING

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback to read the seat load"
        if fb.seat_load_kg is None:
            return "no seat load reading"
        if fb.seat_load_kg > self.c.max_kg:
            return f"seat load still {fb.seat_load_kg:.1f} kg"
        return None

    def rearm(self) -> None:
        self.over.reset()
