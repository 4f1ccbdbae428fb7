"""SF-FOLLOWING: commanded (integrated pulses) against fed-back position, per axis."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import MEASURED_POSITION
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, SafetyFunction
from supervisor.monitors.base import DESCENT, NOTHING, OFF, Monitor, TickInputs, TimeFilter


class FollowingMonitor(Monitor):
    """SF-FOLLOWING: |commanded − feedback| per axis within floor + |speed| × lag."""

    sf = SafetyFunction.FOLLOWING
    needs: ClassVar[Mapping[str, str]] = {
        MEASURED_POSITION: (
            "cannot see a following error: positions are the commanded counts, not measured"
        )
    }

    def __init__(self, s: SupervisorSettings) -> None:
        c = s.following
        self.floor_m = c.floor_mm / 1000.0
        self.lag_s = c.lag_s
        self.filters = {a: TimeFilter(c.filter_s) for a in ("left", "right", "sub")}

    def window_m(self, speed_m_s: float) -> float:
        """The allowed following error at a commanded speed."""
        return self.floor_m + abs(speed_m_s) * self.lag_s

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None or x.phase is OFF or x.phase is DESCENT:
            return NOTHING
        main_w = self.floor_m + abs(x.cmd_main_speed_m_s) * self.lag_s
        sub_w = self.floor_m + abs(x.cmd_sub_speed_m_s) * self.lag_s
        el = abs(x.cmd_left_m - fb.left.position_m)
        er = abs(x.cmd_right_m - fb.right.position_m)
        es = abs(x.cmd_sub_m - fb.sub.position_m)
        f = self.filters
        if (
            el <= main_w
            and er <= main_w
            and es <= sub_w
            and f["left"].since is None
            and f["right"].since is None
            and f["sub"].since is None
        ):
            return NOTHING  # the common case: every axis inside its window
        out: list[Detection] = []
        for axis, err, w in (("left", el, main_w), ("right", er, main_w), ("sub", es, sub_w)):
            if self.filters[axis].update(err > w, x.time_s, x.period_s):
                out.append(
                    Detection(
                        "FOLLOWING_ERROR",
                        f"{axis} axis {err * 1000:.2f} mm behind its command "
                        f"(window {w * 1000:.2f} mm)",
                        err * 1000,
                        w * 1000,
                        axis,
                    )
                )
        return out

    def rearm(self) -> None:
        for f in self.filters.values():
            f.reset()
