"""SF-SYNC: the left/right difference against the commanded one, its rate, a locked tier."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import MEASURED_POSITION
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import DESCENT, NOTHING, OFF, Monitor, TickInputs, TimeFilter


class SyncMonitor(Monitor):
    """SF-SYNC: left/right error (against the commanded difference), its rate, a locked tier."""

    sf = SafetyFunction.SYNC
    needs: ClassVar[Mapping[str, str]] = {
        MEASURED_POSITION: (
            "cannot see a left/right mismatch: positions are the commanded counts, not measured"
        )
    }

    def __init__(self, s: SupervisorSettings, period_s: float = 0.01) -> None:
        c = s.sync
        self.limit_m = c.limit_mm / 1000.0
        self.locked_m = c.locked_mm / 1000.0
        self.rate_m_s = c.rate_limit_mm_s / 1000.0
        self.rate_window_s = c.rate_window_s
        self.limit = TimeFilter(c.filter_s)
        self.rate = TimeFilter(0.0)  # the rate window itself filters
        self.locked = TimeFilter(0.0)
        self._lag = max(1, round(c.rate_window_s / period_s))
        self._history: deque[float] = deque(maxlen=self._lag + 1)
        self._recovery_best_m = math.inf
        """During a recovery: the smallest physical difference seen (it must not grow back)."""

    def start_recovery(self) -> None:
        """A recovery re-synchronises left and right: from now on the difference may only shrink."""
        self._recovery_best_m = math.inf

    def _recovery_check(self, physical: float) -> list[Detection]:
        """While recovering: the difference shrinks (within the limit) instead of a locked tier."""
        best = self._recovery_best_m = min(self._recovery_best_m, physical)
        if physical > best + self.limit_m:
            return [
                Detection(
                    "SYNC_LIMIT",
                    f"left/right difference grew back to {physical * 1000:.2f} mm during the "
                    f"recovery (best {best * 1000:.2f} mm, limit {self.limit_m * 1000:.1f} mm)",
                    physical * 1000,
                    (best + self.limit_m) * 1000,
                )
            ]
        return NOTHING

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None or x.phase is OFF or x.phase is DESCENT:
            self._history.clear()
            return NOTHING
        # left − right beyond what was commanded (0 when both got the same pulses)
        err = (fb.left.position_m - fb.right.position_m) - (x.cmd_left_m - x.cmd_right_m)
        physical = abs(fb.left.position_m - fb.right.position_m)
        if x.recovering:
            return self._recovery_check(physical) or self._limit_check(err, x)
        hist = self._history
        if (
            abs(err) < 0.25 * self.limit_m
            and physical < 0.5 * self.locked_m
            and self.limit.since is None
            and self.locked.since is None
            and self.rate.since is None
        ):
            hist.append(err)  # the common case: nothing near a limit, keep the rate history
            return NOTHING
        out: list[Detection] = []
        if self.locked.update(physical > self.locked_m, x.time_s, x.period_s):
            out.append(
                Detection(
                    "SYNC_LOCKED",
                    f"left/right differ by {physical * 1000:.2f} mm "
                    f"(locked limit {self.locked_m * 1000:.1f} mm): inspection needed",
                    physical * 1000,
                    self.locked_m * 1000,
                )
            )
        out.extend(self._limit_check(err, x))
        hist.append(err)
        rate = 0.0
        if len(hist) > self._lag:
            rate = abs(err - hist[0]) / (self._lag * x.period_s)
        # The rate tier catches a stalled side early, but only once the error is above noise.
        fast = rate > self.rate_m_s and abs(err) > 0.25 * self.limit_m
        if self.rate.update(fast, x.time_s, x.period_s) and not out:
            out.append(
                Detection(
                    "SYNC_RATE",
                    f"sync error growing at {rate * 1000:.1f} mm/s "
                    f"(limit {self.rate_m_s * 1000:.0f} mm/s)",
                    rate * 1000,
                    self.rate_m_s * 1000,
                )
            )
        return out

    def _limit_check(self, err: float, x: TickInputs) -> list[Detection]:
        """The resettable tier: left − right beyond the commanded difference, filtered."""
        if self.limit.update(abs(err) > self.limit_m, x.time_s, x.period_s):
            return [
                Detection(
                    "SYNC_LIMIT",
                    f"sync error {err * 1000:+.2f} mm beyond {self.limit_m * 1000:.1f} mm",
                    abs(err) * 1000,
                    self.limit_m * 1000,
                )
            ]
        return NOTHING

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback to check the left/right difference"
        physical = abs(fb.left.position_m - fb.right.position_m)
        if physical > self.locked_m and fault.code != "SYNC_LOCKED":
            return f"left/right still differ by {physical * 1000:.2f} mm"
        return None

    def rearm(self) -> None:
        self.limit.reset()
        self.rate.reset()
        self.locked.reset()
        self._history.clear()
