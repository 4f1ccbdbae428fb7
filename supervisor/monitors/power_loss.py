"""SF-POWERLOSS: mains lost, the descent speed, agreement on power return."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import MAINS_MONITOR, Feedback
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import DESCENT, NOTHING, Monitor, TickInputs


class PowerLossMonitor(Monitor):
    """SF-POWERLOSS: mains lost (edge), and the descent speed while it lasts."""

    sf = SafetyFunction.POWERLOSS
    needs: ClassVar[Mapping[str, str]] = {
        MAINS_MONITOR: ("cannot see a supply loss: no mains input is read")
    }

    def __init__(self, s: SupervisorSettings) -> None:
        self.max_descent_m_s = s.power_loss.max_descent_mm_s / 1000.0
        self.agreement_m = s.power_loss.agreement_mm / 1000.0
        self.lost = False
        self.prev: tuple[float, float] | None = None
        self.too_fast = False
        self.peak_descent_m_s = 0.0

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None:
            return NOTHING
        out: list[Detection] = []
        if not fb.mains_ok and not self.lost:
            self.lost = True
            self.too_fast = False
            self.peak_descent_m_s = 0.0
            out.append(Detection("POWER_LOSS", "main power lost", 0.0, 0.0))
        elif fb.mains_ok and x.phase is not DESCENT:
            self.lost = False
        main = 0.5 * (fb.left.position_m + fb.right.position_m)
        if x.phase is DESCENT and self.prev is not None and fb.time_s > self.prev[0]:
            speed = (self.prev[1] - main) / (fb.time_s - self.prev[0])
            self.peak_descent_m_s = max(self.peak_descent_m_s, speed)
            if speed > self.max_descent_m_s and not self.too_fast:
                self.too_fast = True
                out.append(
                    Detection(
                        "DESCENT_TOO_FAST",
                        f"seat descending at {speed * 1000:.1f} mm/s "
                        f"(limit {self.max_descent_m_s * 1000:.0f} mm/s)",
                        speed * 1000,
                        self.max_descent_m_s * 1000,
                    )
                )
        self.prev = (fb.time_s, main)
        return out

    def agreement_problem(self, fb: Feedback) -> str | None:
        """After power returns: do the re-read left and right absolute positions agree?"""
        d = abs(fb.left.position_m - fb.right.position_m)
        if d > self.agreement_m:
            return (
                f"left/right absolute positions differ by {d * 1000:.2f} mm after power "
                f"return (limit {self.agreement_m * 1000:.1f} mm)"
            )
        return None

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback from the drivers yet"
        if not fb.mains_ok:
            return "main power still off"
        return None
