"""SF-ESTOP: the emergency-stop input."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import ESTOP_INPUT
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import NOTHING, Monitor, TickInputs


class EstopMonitor(Monitor):
    """SF-ESTOP: the emergency-stop input, on its first tick (no filter)."""

    sf = SafetyFunction.ESTOP
    needs: ClassVar[Mapping[str, str]] = {
        ESTOP_INPUT: ("cannot see the emergency-stop button: no e-stop input is read")
    }

    def __init__(self) -> None:
        self.pressed = False

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None:
            return NOTHING
        if fb.estop_pressed and not self.pressed:
            self.pressed = True
            return [Detection("ESTOP", "emergency-stop button pressed", 1.0, 0.0)]
        if not fb.estop_pressed:
            self.pressed = False
        return NOTHING

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        if x.feedback is None:
            return "no feedback to read the emergency-stop input"
        if x.feedback.estop_pressed:
            return "emergency-stop button still pressed"
        return None
