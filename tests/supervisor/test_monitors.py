"""Each monitor on hand-built feedback: thresholds, time filters, edges, clearing."""

from __future__ import annotations

import math

import pytest

from device.drive.backend import AxisFeedback, Feedback
from device.model.geometry import Geometry
from device.model.kinematics import forward
from device.model.limits import ActuatorLimits
from supervisor.config import SupervisorSettings
from supervisor.faults import Detection, Fault
from supervisor.monitors import (
    EstopMonitor,
    FollowingMonitor,
    OverloadMonitor,
    Phase,
    PowerLossMonitor,
    SeatLoadMonitor,
    SingularMonitor,
    StrokeMonitor,
    SyncMonitor,
    ThermalMonitor,
    TickInputs,
    WatchdogMonitor,
)

S = SupervisorSettings()
G = Geometry()
L = ActuatorLimits()
MAIN = 0.300
SUB = 0.030


def fb(
    t: float,
    *,
    left: float = MAIN,
    right: float = MAIN,
    sub: float = SUB,
    load: tuple[float, float, float] = (40.0, 40.0, 40.0),
    temp: float = 30.0,
    unit: float = 30.0,
    mains: bool = True,
    estop: bool = False,
    seat: float = 10.0,
    alarm: int | None = None,
) -> Feedback:
    return Feedback(
        time_s=t,
        left=AxisFeedback(left, load[0], temp),
        right=AxisFeedback(right, load[1], temp),
        sub=AxisFeedback(sub, load[2], temp, alarm),
        control_unit_temp_c=unit,
        mains_ok=mains,
        estop_pressed=estop,
        seat_load_kg=seat,
    )


def inputs(
    tick: int,
    f: Feedback | None,
    *,
    phase: Phase = Phase.MOVING,
    cmd: tuple[float, float, float] = (MAIN, MAIN, SUB),
    speed: tuple[float, float] = (0.0, 0.0),
    comm_ok: bool = True,
    missed: bool = False,
) -> TickInputs:
    return TickInputs(
        tick, tick * 0.01, 0.01, phase, f, *cmd, *speed, comm_ok=comm_ok, deadline_missed=missed
    )


def codes(found: list[Detection]) -> list[str]:
    return [d.code for d in found]


def test_sync_limit_needs_the_time_filter_and_fires_once() -> None:
    m = SyncMonitor(S)
    off = (S.sync.limit_mm + 0.5) / 1000.0
    seen = [codes(m.check(inputs(k, fb(k * 0.01, left=MAIN + off)))) for k in range(6)]
    first = next(i for i, c in enumerate(seen) if "SYNC_LIMIT" in c)
    assert first == round(S.sync.filter_s / 0.01) - 1
    assert sum("SYNC_LIMIT" in c for c in seen) == 1


def test_sync_error_is_against_the_commanded_difference() -> None:
    m = SyncMonitor(S)
    off = 0.005  # both the command and the feedback differ by 5 mm: no error
    for k in range(10):
        x = inputs(k, fb(k * 0.01, left=MAIN + off), cmd=(MAIN + off, MAIN, SUB))
        assert m.check(x) == []


def test_sync_locked_tier_fires_at_once_beyond_the_locked_limit() -> None:
    m = SyncMonitor(S)
    off = (S.sync.locked_mm + 1.0) / 1000.0
    assert "SYNC_LOCKED" in codes(m.check(inputs(0, fb(0.0, left=MAIN + off))))


def test_sync_rate_tier_trips_before_the_limit_on_a_fast_divergence() -> None:
    m = SyncMonitor(S)
    rate = 0.05  # 50 mm/s divergence, above the 40 mm/s rate limit
    found: list[str] = []
    k = 0
    while not found:
        err = rate * k * 0.01
        found = codes(m.check(inputs(k, fb(k * 0.01, left=MAIN + err))))
        k += 1
    assert found == ["SYNC_RATE"]
    assert err * 1000 < S.sync.limit_mm


def test_sync_not_watched_without_energised_drives() -> None:
    m = SyncMonitor(S)
    assert m.check(inputs(0, fb(0.0, left=MAIN + 0.05), phase=Phase.OFF)) == []


def test_following_window_grows_with_speed_above_its_floor() -> None:
    m = FollowingMonitor(S)
    assert m.window_m(0.0) == pytest.approx(S.following.floor_mm / 1000.0)
    assert m.window_m(0.2) == pytest.approx(S.following.floor_mm / 1000.0 + 0.2 * S.following.lag_s)
    lag = (S.following.floor_mm + 1.0) / 1000.0  # beyond the floor, inside the 200 mm/s window
    for k in range(10):
        x = inputs(k, fb(k * 0.01, sub=SUB - lag), speed=(0.2, 0.2))
        assert m.check(x) == []
    found = []
    for k in range(10, 20):
        found += codes(m.check(inputs(k, fb(k * 0.01, sub=SUB - lag), speed=(0.0, 0.0))))
    assert found == ["FOLLOWING_ERROR"]


def test_singular_monitor_stops_above_the_margin_and_not_on_the_planned_path() -> None:
    m = SingularMonitor(S, G, L)
    standing = forward(math.pi / 2, math.pi / 2, G)  # the reference's end: 7.18° margin
    ok = fb(
        0.0,
        left=float(standing.main_length),
        right=float(standing.main_length),
        sub=float(standing.sub_length),
    )
    assert m.check(inputs(0, ok)) == []
    # hip further forward than the reference: thigh 85.5° → margin ≈ 2.7°, under 3° + guard
    beyond = forward(math.pi / 2, math.radians(85.5), G)
    bad = ok._replace(
        left=AxisFeedback(float(beyond.main_length), 40, 30),
        right=AxisFeedback(float(beyond.main_length), 40, 30),
        sub=AxisFeedback(float(beyond.sub_length), 40, 30),
    )
    assert codes(m.check(inputs(2, bad))) == ["SINGULAR_MARGIN"]


def test_stroke_outside_the_soft_window_trips_per_axis_once() -> None:
    m = StrokeMonitor(S, G)
    top = G.main_stroke.max_m + (S.stroke.tolerance_mm + 0.5) / 1000.0
    assert codes(m.check(inputs(0, fb(0.0, left=top)))) == ["STROKE_LIMIT"]
    assert m.check(inputs(1, fb(0.01, left=top))) == []
    fault = Fault.from_detection(
        m.check(inputs(2, fb(0.02, right=top)))[0], at_s=0.02, tick=2, blackbox=()
    )
    assert m.cause_cleared(fault, inputs(3, fb(0.03, right=top))) is not None
    assert m.cause_cleared(fault, inputs(4, fb(0.04))) is None


@pytest.mark.parametrize(
    ("phase", "code"), [(Phase.HOLD, "OVERLOAD_HOLD"), (Phase.MOVING, "OVERLOAD_MOTION")]
)
def test_overload_timer_expires_before_the_driver_alarm(phase: Phase, code: str) -> None:
    m = OverloadMonitor(S)
    fired_at = None
    for k in range(600):
        found = codes(m.check(inputs(k, fb(k * 0.01, load=(50, 50, 100.0)), phase=phase)))
        if code in found:
            fired_at = k * 0.01
            break
    assert fired_at is not None
    assert fired_at == pytest.approx(S.overload.full_timer_s - 0.01, abs=0.011)
    assert fired_at < S.overload.driver_alarm_s


def test_overload_warning_is_an_edge_and_timer_restarts_below_full_load() -> None:
    m = OverloadMonitor(S)
    assert codes(m.check(inputs(0, fb(0.0, load=(92, 40, 40))))) == ["OVERLOAD_WARNING"]
    assert m.check(inputs(1, fb(0.01, load=(92, 40, 40)))) == []
    for k in range(100):  # 1.0 s at full load, then a drop, then 1.0 s again: no trip
        assert "OVERLOAD_MOTION" not in codes(m.check(inputs(k, fb(k * 0.01, load=(40, 40, 100)))))
    m.check(inputs(100, fb(1.0, load=(40, 40, 50))))
    for k in range(101, 201):
        assert "OVERLOAD_MOTION" not in codes(m.check(inputs(k, fb(k * 0.01, load=(40, 40, 100)))))


def test_estop_is_seen_on_its_first_tick() -> None:
    m = EstopMonitor()
    assert m.check(inputs(0, fb(0.0))) == []
    assert codes(m.check(inputs(1, fb(0.01, estop=True)))) == ["ESTOP"]
    assert m.check(inputs(2, fb(0.02, estop=True))) == []


def test_power_loss_edge_and_descent_speed_watch() -> None:
    m = PowerLossMonitor(S)
    assert codes(m.check(inputs(0, fb(0.0, mains=False)))) == ["POWER_LOSS"]
    fast = (S.power_loss.max_descent_mm_s + 20.0) / 1000.0
    found: list[str] = []
    for k in range(1, 5):
        found += codes(
            m.check(
                inputs(
                    k,
                    fb(
                        k * 0.01,
                        mains=False,
                        left=MAIN - fast * k * 0.01,
                        right=MAIN - fast * k * 0.01,
                    ),
                    phase=Phase.DESCENT,
                )
            )
        )
    assert found == ["DESCENT_TOO_FAST"]
    assert m.agreement_problem(fb(1.0, left=MAIN + 0.004)) is not None
    assert m.agreement_problem(fb(1.0, left=MAIN + 0.001)) is None


def test_thermal_warning_then_stop_after_the_filter_and_hysteresis_on_reset() -> None:
    m = ThermalMonitor(S)
    c = S.thermal
    n = round(c.filter_s / 0.01)
    warn = [
        codes(m.check(inputs(k, fb(k * 0.01, temp=c.driver_warning_c + 1)))) for k in range(n + 1)
    ]
    assert sum(w == ["THERMAL_WARNING"] for w in warn) == 1
    stop = [
        codes(m.check(inputs(k, fb(k * 0.01, temp=c.driver_stop_c + 1))))
        for k in range(n + 1, 2 * n + 3)
    ]
    assert ["THERMAL_LIMIT"] in stop
    fault = Fault.from_detection(
        Detection("THERMAL_LIMIT", "hot", 61, 60), at_s=1.0, tick=100, blackbox=()
    )
    assert m.cause_cleared(fault, inputs(300, fb(3.0, temp=c.driver_stop_c - 1))) is not None
    assert (
        m.cause_cleared(fault, inputs(301, fb(3.01, temp=c.driver_stop_c - c.hysteresis_c - 1)))
        is None
    )


def test_seat_load_presence_and_limit() -> None:
    m = SeatLoadMonitor(S)
    assert m.start_problem(fb(0.0, seat=0.5))[0] == "SEAT_NO_USER"  # type: ignore[index]
    assert m.start_problem(fb(0.0, seat=S.seat_load.max_kg + 1))[0] == "SEAT_OVERLOAD"  # type: ignore[index]
    assert m.start_problem(fb(0.0, seat=15.0)) is None
    n = round(S.seat_load.filter_s / 0.01)
    found = [codes(m.check(inputs(k, fb(k * 0.01, seat=120.0)))) for k in range(n + 1)]
    assert found.index(["SEAT_OVERLOAD"]) == n - 1
    assert m.check(inputs(0, fb(0.0, seat=120.0), phase=Phase.STILL)) == []


def test_watchdog_deadlines_comm_and_stale_feedback() -> None:
    w = S.watchdog
    m = WatchdogMonitor(S)
    found = [codes(m.check(inputs(k, fb(k * 0.01), missed=True))) for k in range(w.deadline_misses)]
    assert found[-1] == ["DEADLINE_MISS"] and all(f == [] for f in found[:-1])
    m = WatchdogMonitor(S)
    found = [codes(m.check(inputs(k, None, comm_ok=False))) for k in range(w.comm_timeout_ticks)]
    assert found[-1] == ["COMM_TIMEOUT"]
    m = WatchdogMonitor(S)
    found = [codes(m.check(inputs(k, fb(1.0)))) for k in range(w.stale_ticks + 1)]
    assert found[-1] == ["STALE_FEEDBACK"]
    m = WatchdogMonitor(S)
    assert all(
        m.check(inputs(k, None, comm_ok=False, phase=Phase.DESCENT)) == [] for k in range(10)
    )
