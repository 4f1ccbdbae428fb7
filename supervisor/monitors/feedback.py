"""SF-FEEDBACK: every value read from the drives and sensors is checked before it is believed.

A reading that is not finite, outside its physical range, frozen (a position unchanged while the
axis is commanded to move) or stale (its timestamp not newer than the last one) is a fault in
the tick it is read: every other monitor compares against thresholds, and a comparison with NaN
is false, so without this check a NaN reading would pass them all. A sensor the backend
declares absent (`DriveBackend.absent_sensors`) is not checked; the monitors that need it say
so once, at configure time (`absent_notes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from device.drive.backend import Feedback
from device.model.geometry import Geometry
from supervisor.faults import Detection, Fault, SafetyFunction
from supervisor.monitors.base import MOVING, NOTHING, Monitor, TickInputs

_isfinite = math.isfinite


@dataclass(frozen=True)
class FeedbackRanges:
    """The physical range of each reading (a value outside cannot be a true measurement)."""

    stroke_margin_m: float = 0.02
    """Positions may read this far outside their stroke windows (the stoppers are at 5 mm)."""
    load_pct: tuple[float, float] = (0.0, 1000.0)
    temperature_c: tuple[float, float] = (-40.0, 150.0)
    seat_load_kg: tuple[float, float] = (-20.0, 500.0)
    frozen_travel_m: float = 0.001
    """An axis reading must change once its commanded position has moved this far."""


_NON_FINITE = "reads a non-finite value"


def invalid_reading(fb: Feedback) -> str | None:
    """What is wrong with the first unusable value of a reading ("left position reads a
    non-finite value", …), or None when every value is usable.

    An absent control-unit sensor is None and skipped. The seat load, mains and e-stop inputs
    have no optional reading: the supervisor configures only on a backend that has them (their
    monitors refuse the configure otherwise), so a None there is a reading that went missing.
    """
    if not _isfinite(fb.time_s):
        return f"timestamp {_NON_FINITE}"
    for name, a in (("left", fb.left), ("right", fb.right), ("sub", fb.sub)):
        if not _isfinite(a.position_m):
            return f"{name} position {_NON_FINITE}"
        if not _isfinite(a.load_factor_pct):
            return f"{name} load factor {_NON_FINITE}"
        if not _isfinite(a.driver_temp_c):
            return f"{name} driver temperature {_NON_FINITE}"
    cu = fb.control_unit_temp_c
    if cu is not None and not _isfinite(cu):
        return f"control-unit temperature {_NON_FINITE}"
    return _tower_problem(fb)


def _tower_problem(fb: Feedback) -> str | None:
    """The seat load, mains and e-stop inputs: missing or non-finite, or None."""
    kg = fb.seat_load_kg
    if kg is None:
        return "seat load is missing from the reading"
    if not _isfinite(kg):
        return f"seat load {_NON_FINITE}"
    if fb.mains_ok is None:
        return "mains input is missing from the reading"
    if fb.estop_pressed is None:
        return "e-stop input is missing from the reading"
    return None


class FeedbackMonitor(Monitor):
    """SF-FEEDBACK: non-finite, out-of-range, frozen or stale readings, in their tick."""

    sf = SafetyFunction.FEEDBACK

    def __init__(self, geometry: Geometry, ranges: FeedbackRanges | None = None) -> None:
        r = self.ranges = ranges or FeedbackRanges()
        m = r.stroke_margin_m
        self._main = (geometry.main_stroke.min_m - m, geometry.main_stroke.max_m + m)
        self._sub = (geometry.sub_stroke.min_m - m, geometry.sub_stroke.max_m + m)
        self.last_time_s: float | None = None
        self._last_reading: tuple[float, ...] = ()
        self._cmd_at_change: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.problem: str | None = None
        """What is wrong with the latest reading (None: it was valid)."""
        self.fired: set[str] = set()
        self._bounds = (*self._main, *self._sub, *r.load_pct, *r.temperature_c, *r.seat_load_kg)

    def _plausible(self, fb: Feedback) -> bool:
        """The fast path: every reading inside its range (a NaN fails every comparison too)."""
        mlo, mhi, slo, shi, llo, lhi, tlo, thi, klo, khi = self._bounds
        a, b, c = fb.left, fb.right, fb.sub
        cu = fb.control_unit_temp_c
        kg = fb.seat_load_kg
        return (
            mlo <= a.position_m <= mhi
            and mlo <= b.position_m <= mhi
            and slo <= c.position_m <= shi
            and llo <= a.load_factor_pct <= lhi
            and llo <= b.load_factor_pct <= lhi
            and llo <= c.load_factor_pct <= lhi
            and tlo <= a.driver_temp_c <= thi
            and tlo <= b.driver_temp_c <= thi
            and tlo <= c.driver_temp_c <= thi
            and (cu is None or tlo <= cu <= thi)
            and kg is not None
            and klo <= kg <= khi
            and fb.mains_ok is not None
            and fb.estop_pressed is not None
        )

    def check(self, x: TickInputs) -> list[Detection]:
        fb = x.feedback
        if fb is None:
            return NOTHING
        last = self.last_time_s
        frozen = None
        if x.phase is MOVING:
            a, b, c = fb.left, fb.right, fb.sub
            lr = self._last_reading
            if (
                lr
                and a.position_m == lr[0]
                and b.position_m == lr[1]
                and c.position_m == lr[2]
                and a.load_factor_pct == lr[3]
                and b.load_factor_pct == lr[4]
                and c.load_factor_pct == lr[5]
            ):
                frozen = self._frozen(fb, x)
            else:  # the common case in motion: the reading changed
                self._last_reading = (
                    a.position_m,
                    b.position_m,
                    c.position_m,
                    a.load_factor_pct,
                    b.load_factor_pct,
                    c.load_factor_pct,
                )
                self._cmd_at_change = (x.cmd_left_m, x.cmd_right_m, x.cmd_sub_m)
        else:  # not commanded to move: a new motion starts afresh
            self._last_reading = ()
        if frozen is None and self._plausible(fb) and (last is None or fb.time_s > last):
            self.last_time_s = fb.time_s  # the common case: a valid reading
            if self.problem is not None:
                self.problem = None
            if self.fired:
                self.fired.clear()
            return NOTHING
        found = self._classify(fb, frozen)
        if found is None:
            found = (
                "FEEDBACK_STALE",
                f"feedback timestamp {fb.time_s:.3f} s not newer than the last {last:.3f} s",
            )
        else:
            self.last_time_s = fb.time_s if _isfinite(fb.time_s) else last
        code, message = found
        self.problem = message
        if code in self.fired:
            return NOTHING
        self.fired.add(code)
        return [Detection(code, message, 1.0, 0.0)]

    def _classify(self, fb: Feedback, frozen: str | None) -> tuple[str, str] | None:
        """The first problem of a reading the fast path rejected: (code, message), or None."""
        bad = invalid_reading(fb)
        if bad is not None:
            return "FEEDBACK_INVALID", bad
        out = self._out_of_range(fb)
        if out is not None:
            return "FEEDBACK_RANGE", out
        if frozen is not None:
            return "FEEDBACK_FROZEN", frozen
        return None

    def _out_of_range(self, fb: Feedback) -> str | None:
        r = self.ranges
        for name, a, (lo, hi) in (
            ("left", fb.left, self._main),
            ("right", fb.right, self._main),
            ("sub", fb.sub, self._sub),
        ):
            if not lo <= a.position_m <= hi:
                return (
                    f"{name} position {a.position_m * 1000:.1f} mm outside its physical range "
                    f"{lo * 1000:.1f}–{hi * 1000:.1f} mm"
                )
            if not r.load_pct[0] <= a.load_factor_pct <= r.load_pct[1]:
                return f"{name} load factor {a.load_factor_pct:.1f} % outside {r.load_pct}"
            if not r.temperature_c[0] <= a.driver_temp_c <= r.temperature_c[1]:
                t = a.driver_temp_c
                return f"{name} driver temperature {t:.1f} °C outside {r.temperature_c}"
        cu = fb.control_unit_temp_c
        if cu is not None and not r.temperature_c[0] <= cu <= r.temperature_c[1]:
            return f"control-unit temperature {cu:.1f} °C outside {r.temperature_c}"
        kg = fb.seat_load_kg
        if kg is not None and not r.seat_load_kg[0] <= kg <= r.seat_load_kg[1]:
            return f"seat load {kg:.1f} kg outside {r.seat_load_kg}"
        return None

    def _frozen(self, fb: Feedback, x: TickInputs) -> str | None:
        """In motion, the reading unchanged since the last tick (`check` compared it): frozen
        once the command has moved `frozen_travel_m` since the reading last changed.

        The reading is every axis's position and load factor together: one stalled axis read by
        an exact encoder keeps its position, but the others move on (SF-SYNC and SF-FOLLOWING
        catch the stall); drives that answer with old values keep all of them.
        """
        at = self._cmd_at_change
        travel = max(
            abs(x.cmd_left_m - at[0]), abs(x.cmd_right_m - at[1]), abs(x.cmd_sub_m - at[2])
        )
        if travel < self.ranges.frozen_travel_m:
            return None
        return (
            f"readings frozen (left at {fb.left.position_m * 1000:.3f} mm) while the axes were "
            f"commanded {travel * 1000:.1f} mm on"
        )

    def cause_cleared(self, fault: Fault, x: TickInputs) -> str | None:
        fb = x.feedback
        if fb is None:
            return "no feedback to check"
        bad = invalid_reading(fb)
        if bad is not None:
            return f"still: {bad}"
        if self.problem is not None:
            return f"feedback still invalid: {self.problem}"
        return None

    def rearm(self) -> None:
        self.fired.clear()
        self._last_reading = ()

    @property
    def valid(self) -> bool:
        """Whether the latest reading passed every check."""
        return self.problem is None
