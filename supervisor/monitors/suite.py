"""The eleven monitors together, in a fixed order (most urgent first): what the loop runs each tick.

SF-FEEDBACK comes first: the others compare readings with thresholds, which a NaN passes.
"""

from __future__ import annotations

from dataclasses import replace

from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault
from supervisor.monitors.base import NOTHING, Monitor, TickInputs
from supervisor.monitors.estop import EstopMonitor
from supervisor.monitors.feedback import FeedbackMonitor
from supervisor.monitors.following import FollowingMonitor
from supervisor.monitors.overload import OverloadMonitor
from supervisor.monitors.power_loss import PowerLossMonitor
from supervisor.monitors.seat_load import SeatLoadMonitor
from supervisor.monitors.singular import SingularMonitor
from supervisor.monitors.stroke import StrokeMonitor
from supervisor.monitors.sync import SyncMonitor
from supervisor.monitors.thermal import ThermalMonitor
from supervisor.monitors.watchdog import WatchdogMonitor


class SafetyMonitors:
    """The eleven monitors together, in a fixed order; the loop calls `check` once per tick."""

    def __init__(
        self, settings: SupervisorSettings, geometry: Geometry, limits: ActuatorLimits
    ) -> None:
        self.sync = SyncMonitor(settings, limits.control_period_s)
        self.following = FollowingMonitor(settings)
        self.singular = SingularMonitor(settings, geometry, limits)
        self.stroke = StrokeMonitor(settings, geometry)
        self.overload = OverloadMonitor(settings)
        self.estop = EstopMonitor()
        self.power = PowerLossMonitor(settings)
        self.thermal = ThermalMonitor(settings)
        self.seat = SeatLoadMonitor(settings)
        self.watchdog = WatchdogMonitor(settings)
        self.feedback = FeedbackMonitor(geometry)
        self.all: tuple[Monitor, ...] = (
            self.feedback,
            self.estop,
            self.power,
            self.watchdog,
            self.seat,
            self.sync,
            self.following,
            self.stroke,
            self.singular,
            self.overload,
            self.thermal,
        )
        self.others = self.all[1:]
        self.by_sf = {m.sf: m for m in self.all}

    def check(self, x: TickInputs) -> list[Detection]:
        """All detections of this tick, most urgent safety function first."""
        out: list[Detection] | None = None
        found = self.feedback.check(x)
        if found:
            out = list(found)
        if self.feedback.problem is not None:
            # a reading SF-FEEDBACK rejects is seen by no other monitor (a NaN passes every
            # threshold, and the kinematics cannot take it): for them, nothing was read
            x = replace(x, feedback=None)
        for m in self.others:
            found = m.check(x)
            if found:
                if out is None:
                    out = []
                out.extend(found)
        return NOTHING if out is None else out

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        """None when the cause of the fault is gone, else why not."""
        return self.by_sf[fault.safety_function].cause_cleared(fault, x)

    def absent_notes(self, absent: frozenset[str]) -> list[str]:
        """At configure time: what each monitor cannot watch without the absent sensors."""
        return [note for m in self.all for note in m.absent_notes(absent)]

    def blind_reasons(self, absent: frozenset[str]) -> list[str]:
        """At configure time: each safety function that an absent sensor leaves blind, and why."""
        return [reason for m in self.all for reason in m.blind_reasons(absent)]

    def rearm(self) -> None:
        """After an operator reset: forget filters so a persisting cause trips again."""
        for m in self.all:
            m.rearm()
