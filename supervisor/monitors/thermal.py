"""SF-THERMAL: driver and control-unit temperatures, warning and stop levels."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from device.drive.backend import CONTROL_UNIT_TEMPERATURE, DRIVER_TEMPERATURE, Feedback
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import NOTHING, Monitor, TickInputs, TimeFilter


class ThermalMonitor(Monitor):
    """SF-THERMAL: drivers and control unit against warning and stop limits, with a filter."""

    sf = SafetyFunction.THERMAL
    needs: ClassVar[Mapping[str, str]] = {
        DRIVER_TEMPERATURE: ("cannot see the drivers heat: their temperature is not read")
    }

    def __init__(self, s: SupervisorSettings) -> None:
        self.c = s.thermal
        self.warn = TimeFilter(self.c.filter_s)
        self.stop = TimeFilter(self.c.filter_s)
        c = self.c  # the four limits as plain floats: `check` runs every tick
        self._limits = (
            c.driver_stop_c,
            c.driver_warning_c,
            c.control_unit_stop_c,
            c.control_unit_warning_c,
        )

    def _worst(self, fb: Feedback) -> tuple[str, float, float, float]:
        c = self.c
        driver = max(fb.left.driver_temp_c, fb.right.driver_temp_c, fb.sub.driver_temp_c)
        unit = fb.control_unit_temp_c
        # whichever is nearer its stop limit
        if unit is None or driver - c.driver_stop_c >= unit - c.control_unit_stop_c:
            return "driver", driver, c.driver_warning_c, c.driver_stop_c
        return "control unit", unit, c.control_unit_warning_c, c.control_unit_stop_c

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None:
            return NOTHING
        d_stop, d_warn, u_stop, u_warn = self._limits
        a, b, s = fb.left.driver_temp_c, fb.right.driver_temp_c, fb.sub.driver_temp_c
        driver = a if a >= b and a >= s else b if b >= s else s
        unit = fb.control_unit_temp_c
        if unit is None:  # not fitted (said at configure time): the drivers only
            over_stop = driver > d_stop
            over_warn = driver > d_warn
        else:
            over_stop = driver > d_stop or unit > u_stop
            over_warn = driver > d_warn or unit > u_warn
        stop, warn = self.stop, self.warn
        if not (over_warn or over_stop) and stop.since is None and warn.since is None:
            stop.fired = warn.fired = False
            return NOTHING  # the common case: below both warning levels, both filters idle
        out: list[Detection] = []
        if self.stop.update(over_stop, x.time_s, x.period_s):
            what, t, _, limit = self._worst(fb)
            out.append(
                Detection(
                    "THERMAL_LIMIT", f"{what} at {t:.1f} °C (stop at {limit:.1f} °C)", t, limit
                )
            )
        elif self.warn.update(over_warn, x.time_s, x.period_s):
            what, t, limit, _ = self._worst(fb)
            out.append(
                Detection(
                    "THERMAL_WARNING",
                    f"{what} at {t:.1f} °C (warning at {limit:.1f} °C)",
                    t,
                    limit,
                )
            )
        return out

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback to read the temperatures"
        c = self.c
        driver = max(fb.left.driver_temp_c, fb.right.driver_temp_c, fb.sub.driver_temp_c)
        below = c.driver_stop_c - c.hysteresis_c
        if driver > below:
            return f"driver still at {driver:.1f} °C (must cool below {below:.1f} °C)"
        unit = fb.control_unit_temp_c
        below = c.control_unit_stop_c - c.hysteresis_c
        if unit is not None and unit > below:
            return f"control unit still at {unit:.1f} °C (must cool below {below:.1f} °C)"
        return None

    def rearm(self) -> None:
        self.stop.reset()

    def absent_notes(self, absent: frozenset[str]) -> list[str]:
        if CONTROL_UNIT_TEMPERATURE in absent:
            return [
                "no control-unit temperature sensor fitted: SF-THERMAL watches the drivers only"
            ]
        return []
