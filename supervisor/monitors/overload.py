"""SF-OVERLOAD: driver load factors, a warning level and a full-load timer; driver alarms."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import DRIVER_LOAD
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import DESCENT, HOLD, NOTHING, OFF, Monitor, TickInputs


class OverloadMonitor(Monitor):
    """SF-OVERLOAD: warning level, and a full-load timer that expires before the driver's alarm."""

    sf = SafetyFunction.OVERLOAD
    needs: ClassVar[Mapping[str, str]] = {
        DRIVER_LOAD: ("cannot time an overload: the drivers' load factor is not read")
    }

    def __init__(self, s: SupervisorSettings) -> None:
        c = s.overload
        self.warning = c.warning_pct
        self.full = c.full_pct
        self.timer_s = c.full_timer_s
        self.full_since: dict[str, float | None] = {"left": None, "right": None, "sub": None}
        self.timer_fired: set[str] = set()
        self.warned: set[str] = set()
        self.alarmed: set[str] = set()

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None or x.phase is OFF or x.phase is DESCENT:
            for k in self.full_since:
                self.full_since[k] = None
            return NOTHING
        quiet = self.warning - 5.0
        if (
            fb.left.load_factor_pct < quiet
            and fb.right.load_factor_pct < quiet
            and fb.sub.load_factor_pct < quiet
            and fb.left.alarm_code is None
            and fb.right.alarm_code is None
            and fb.sub.alarm_code is None
            and not (self.warned or self.alarmed or self.timer_fired)
            and self.full_since["left"] is None
            and self.full_since["right"] is None
            and self.full_since["sub"] is None
        ):
            return NOTHING  # the common case: every axis well below the warning level
        out: list[Detection] = []
        for axis, a in (("left", fb.left), ("right", fb.right), ("sub", fb.sub)):
            self._alarm(axis, a.alarm_code, out)
            self._warning(axis, a.load_factor_pct, out)
            self._full_load(axis, a.load_factor_pct, x, out)
        return out

    def _alarm(self, axis: str, code: int | None, out: list[Detection]) -> None:
        """A driver alarm, once per alarm (re-armed when the driver clears it)."""
        if code is not None and axis not in self.alarmed:
            self.alarmed.add(axis)
            out.append(
                Detection(
                    "DRIVER_ALARM", f"{axis} driver alarm 0x{code:02X}", float(code), 0.0, axis
                )
            )
        elif code is None:
            self.alarmed.discard(axis)

    def _warning(self, axis: str, pct: float, out: list[Detection]) -> None:
        """The warning level, once until the load falls 5 % below it."""
        if pct >= self.warning and axis not in self.warned:
            self.warned.add(axis)
            out.append(
                Detection(
                    "OVERLOAD_WARNING",
                    f"{axis} load factor {pct:.0f} % (warning at {self.warning:.0f} %)",
                    pct,
                    self.warning,
                    axis,
                )
            )
        elif pct < self.warning - 5.0:
            self.warned.discard(axis)

    def _full_load(self, axis: str, pct: float, x: TickInputs, out: list[Detection]) -> None:
        """The full-load timer: in hold a controlled return, in motion a stop, once per run."""
        if not pct >= self.full:  # (so that a NaN reading resets the timer, as below full)
            self.full_since[axis] = None
            self.timer_fired.discard(axis)
            return
        since = self.full_since[axis]
        if since is None:
            since = self.full_since[axis] = x.time_s
        held = x.time_s - since + x.period_s
        if held >= self.timer_s - 1e-9 and axis not in self.timer_fired:
            self.timer_fired.add(axis)
            code = "OVERLOAD_HOLD" if x.phase is HOLD else "OVERLOAD_MOTION"
            out.append(
                Detection(
                    code,
                    f"{axis} at {pct:.0f} % load for {held:.2f} s "
                    f"(timer {self.timer_s:.2f} s, before the driver's alarm)",
                    held,
                    self.timer_s,
                    axis,
                )
            )

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback to check the load factors"
        for axis, a in (("left", fb.left), ("right", fb.right), ("sub", fb.sub)):
            if a.alarm_code is not None:
                return f"{axis} driver still in alarm 0x{a.alarm_code:02X}"
            if fault.code == "OVERLOAD_MOTION" and a.load_factor_pct >= self.warning:
                return f"{axis} load factor still {a.load_factor_pct:.0f} %"
        return None

    def rearm(self) -> None:
        for k in self.full_since:
            self.full_since[k] = None
        self.timer_fired.clear()
        self.alarmed.clear()
