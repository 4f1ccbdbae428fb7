"""SF-FEEDBACK: non-finite, out-of-range, frozen or stale readings stop the machine in that tick."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from device.drive.azd import AzdBackend
from device.drive.azd_emulator import AzdEmulator
from device.drive.backend import (
    CONTROL_UNIT_TEMPERATURE,
    DRIVER_LOAD,
    DRIVER_TEMPERATURE,
    ESTOP_INPUT,
    MAINS_MONITOR,
    MEASURED_POSITION,
    SEAT_LOAD,
    AxisFeedback,
    DriveConfig,
    Feedback,
)
from device.drive.pulse_link import PulseLinkBackend
from device.drive.pulse_link_emulator import PulseLinkEmulator
from device.drive.simulated import SimulatedPlant
from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits
from supervisor.chart_names import StateId
from supervisor.faults import SafetyFunction
from supervisor.loop import ClockMode, Supervisor
from supervisor.monitors import FeedbackMonitor, Phase, ThermalMonitor, TickInputs
from supervisor.monitors.feedback import invalid_reading
from tests.supervisor.conftest import fast_settings, run_until, state

SimFactory = Callable[..., tuple[Supervisor, SimulatedPlant]]


@pytest.fixture
def sim() -> SimFactory:
    """A seated supervisor on the simulated plant itself.

    Its sensor faults are the plant's readings (`read()`); the AZD emulator serves the plant's
    true values through integer registers, which cannot carry a NaN at all.
    """

    def make(seat_load_kg: float = 10.0) -> tuple[Supervisor, SimulatedPlant]:
        p = SimulatedPlant(seat_load_kg=seat_load_kg)
        sup = Supervisor(
            p, settings=fast_settings(), clock=ClockMode.VIRTUAL, plant=p, publish_every=None
        )
        assert sup.execute("configure").ok and sup.execute("energise").ok
        run_until(sup, StateId.SEAT, 0.5)
        return sup, p

    return make


def stand_then(sup: Supervisor, kind: str, after_s: float = 0.3, **params: object) -> int:
    """Stand, inject `kind` after `after_s` of rising, run until stopped; the detection tick."""
    assert sup.execute("stand").ok
    run_until(sup, StateId.STAND, 1.0)
    assert sup.execute("inject", kind=kind, at=sup.now_s + after_s, **params).ok
    sup.run_virtual(lambda s: s.machine.state_id != StateId.STAND, round(2.0 / sup.period_s))
    feedback = [f for f in sup.fault_log if f.safety_function is SafetyFunction.FEEDBACK]
    assert feedback, [f.code for f in sup.fault_log]
    return feedback[0].tick


def stopped_in_tick(sup: Supervisor, tick: int) -> None:
    """The machine was in protective stop from the detection tick on, with no pulse after."""
    assert state(sup) == StateId.PROTECTIVE_STOP
    stop = next(t for t in sup.traces if t.fault is not None and t.fault.tick == tick)
    assert stop.stop_commanded_tick == tick
    assert stop.pulses_after_stop == 0


@pytest.mark.parametrize(
    ("kind", "code"),
    [
        ("nan_feedback", "FEEDBACK_INVALID"),
        ("frozen_feedback", "FEEDBACK_FROZEN"),
        ("stale_feedback", "FEEDBACK_STALE"),
    ],
)
def test_bad_feedback_stops_in_the_tick_it_is_read(sim: SimFactory, kind: str, code: str) -> None:
    sup, _ = sim()
    tick = stand_then(sup, kind)
    stopped_in_tick(sup, tick)
    assert [f.code for f in sup.active_faults if f.tick == tick] == [code]
    assert sup.healthy is False  # the systemd watchdog is not fed on feedback it rejects


def test_nan_feedback_is_never_healthy_and_reset_waits_for_a_valid_reading(
    sim: SimFactory,
) -> None:
    """Issue 12, problem 1: NaN positions left the state `seat`, no fault, `healthy: true`."""
    sup, _ = sim()
    assert sup.execute("inject", kind="nan_feedback", channel="right").ok
    sup.run_virtual(lambda s: False, 5)
    assert [f.code for f in sup.active_faults] == ["FEEDBACK_INVALID"]
    assert state(sup) == StateId.PROTECTIVE_STOP
    assert not sup.healthy and not sup.snapshot().healthy
    refused = sup.execute("reset")
    assert not refused.ok and "right position reads a non-finite value" in str(refused.reason)
    assert state(sup) == StateId.PROTECTIVE_STOP  # not `fault` ("cannot convert float NaN")
    assert sup.execute("inject", kind="feedback_return").ok
    sup.run_virtual(lambda s: False, 5)
    assert sup.healthy
    assert sup.execute("reset").ok
    assert state(sup) == StateId.SEAT and not sup.active_faults


def test_nan_seat_load_is_refused(sim: SimFactory) -> None:
    """`set_seat_load` with NaN (or infinity) is refused; the plant refuses it too."""
    sup, plant = sim()
    for kg in (math.nan, math.inf):
        reply = sup.execute("set_seat_load", kg=kg)
        assert not reply.ok and "field 'kg'" in str(reply.reason)
        with pytest.raises(ValueError, match="finite"):
            plant.set_seat_load_kg(kg)
    sup.run_virtual(lambda s: False, 5)
    assert state(sup) == StateId.SEAT and sup.healthy


def test_nan_seat_load_reading_is_a_fault(sim: SimFactory) -> None:
    sup, _ = sim()
    assert sup.execute("inject", kind="nan_feedback", channel="seat").ok
    sup.run_virtual(lambda s: False, 5)
    assert [f.code for f in sup.active_faults] == ["FEEDBACK_INVALID"]
    assert "seat load" in sup.active_faults[0].message


def test_an_azd_without_tower_invents_no_reading_and_is_refused_at_configure() -> None:
    """No tower I/O board: seat load, mains and e-stop read None (not 0 kg, "on", "released"),
    and the supervisor will not configure on it, naming each safety function left blind."""
    config = DriveConfig(Geometry(), ActuatorLimits())
    plant = SimulatedPlant(seat_load_kg=10.0)
    emulator = AzdEmulator(plant=plant, config=config).start()
    backend = AzdBackend.rtu_over_tcp("127.0.0.1", emulator.port, timeout_s=0.5, tower_id=None)
    try:
        assert backend.absent_sensors == {
            CONTROL_UNIT_TEMPERATURE,
            SEAT_LOAD,
            MAINS_MONITOR,
            ESTOP_INPUT,
        }
        sup = Supervisor(backend, settings=fast_settings(), clock=ClockMode.VIRTUAL)
        refused = sup.execute("configure")
        assert not refused.ok
        reason = str(refused.reason)
        for sf in ("SF-ESTOP", "SF-POWERLOSS", "SF-SEATLOAD"):
            assert sf in reason
        assert state(sup) == StateId.UNCONFIGURED
        backend.configure(config)
        fb = backend.read()
        assert (fb.seat_load_kg, fb.mains_ok, fb.estop_pressed) == (None, None, None)
        assert fb.control_unit_temp_c is None
        assert invalid_reading(fb) == "seat load is missing from the reading"
    finally:
        backend.close()
        emulator.stop()


def test_an_azd_with_its_tower_reports_every_sensor() -> None:
    """With the tower the same backend configures, and its readings pass SF-FEEDBACK."""
    config = DriveConfig(Geometry(), ActuatorLimits())
    plant = SimulatedPlant(seat_load_kg=10.0)
    emulator = AzdEmulator(plant=plant, config=config).start()
    backend = AzdBackend.rtu_over_tcp("127.0.0.1", emulator.port, timeout_s=0.5)
    try:
        assert backend.absent_sensors == frozenset()
        sup = Supervisor(backend, settings=fast_settings(), clock=ClockMode.VIRTUAL)
        assert sup.execute("configure").ok
        sup.tick()
        fb = sup.feedback
        assert fb is not None and fb.seat_load_kg == pytest.approx(10.0, abs=0.5)
        assert fb.mains_ok is True and fb.estop_pressed is False
        assert not sup.active_faults and not sup.warnings
    finally:
        backend.close()
        emulator.stop()


def test_a_pulse_link_without_its_modbus_monitor_is_refused_at_configure() -> None:
    """Without the AZD monitor the positions are the emitted counts and no load factor or
    temperature is read: SF-SYNC, SF-FOLLOWING, SF-OVERLOAD and SF-THERMAL would be blind."""
    plant = SimulatedPlant(seat_load_kg=10.0)
    with PulseLinkEmulator(plant=plant, config=DriveConfig(Geometry(), ActuatorLimits())) as emu:
        backend = PulseLinkBackend(emu.port, ack_timeout_s=0.5)
        try:
            assert backend.absent_sensors == {DRIVER_LOAD, DRIVER_TEMPERATURE, MEASURED_POSITION}
            sup = Supervisor(backend, settings=fast_settings(), clock=ClockMode.VIRTUAL)
            refused = sup.execute("configure")
            assert not refused.ok
            for sf in ("SF-SYNC", "SF-FOLLOWING", "SF-OVERLOAD", "SF-THERMAL"):
                assert sf in str(refused.reason)
            assert state(sup) == StateId.UNCONFIGURED
        finally:
            backend.close()


def test_a_thermal_note_for_a_missing_control_unit_sensor_alone() -> None:
    """Only the control-unit sensor absent: SF-THERMAL still watches the drivers (a warning)."""
    m = ThermalMonitor(fast_settings())
    assert m.blind_reasons(frozenset({CONTROL_UNIT_TEMPERATURE})) == []
    assert "watches the drivers only" in m.absent_notes(frozenset({CONTROL_UNIT_TEMPERATURE}))[0]


def test_a_missing_reading_from_a_fitted_sensor_is_a_fault() -> None:
    """A backend that configured with a seat load cell but then reads None: FEEDBACK_INVALID."""
    m = FeedbackMonitor(Geometry())
    assert m.check(_inputs(_reading(1.0))) == []
    for t, field in ((1.01, "seat_load_kg"), (1.02, "mains_ok"), (1.03, "estop_pressed")):
        m.rearm()
        [d] = m.check(_inputs(_reading(t, **{field: None})))
        assert d.code == "FEEDBACK_INVALID" and "missing from the reading" in d.message


def _reading(t: float, **changes: float | None) -> Feedback:
    axis = AxisFeedback(0.47, 20.0, 30.0)
    fb = Feedback(t, axis, axis, axis._replace(position_m=0.05), 28.0, True, False, 10.0)
    return fb._replace(**changes)  # type: ignore[arg-type]


def _inputs(fb: Feedback, phase: Phase = Phase.STILL, cmd_m: float = 0.47) -> TickInputs:
    return TickInputs(0, fb.time_s, 0.01, phase, fb, cmd_m, cmd_m, 0.05, 0.0, 0.0)


def test_the_monitor_tells_invalid_out_of_range_stale_and_absent_apart() -> None:
    m = FeedbackMonitor(Geometry())
    assert m.check(_inputs(_reading(1.0))) == []
    assert m.check(_inputs(_reading(1.01, control_unit_temp_c=None))) == []  # absent: not checked
    [d] = m.check(_inputs(_reading(1.02, seat_load_kg=-300.0)))
    assert d.code == "FEEDBACK_RANGE" and "seat load -300.0 kg" in d.message
    assert m.check(_inputs(_reading(1.03))) == [] and m.valid
    [d] = m.check(_inputs(_reading(1.03)))  # the same timestamp again
    assert d.code == "FEEDBACK_STALE"
    [d] = m.check(_inputs(_reading(1.04, seat_load_kg=math.inf)))
    assert d.code == "FEEDBACK_INVALID" and not m.valid


def test_frozen_only_while_commanded_to_move() -> None:
    m = FeedbackMonitor(Geometry())
    for i in range(5):  # still: an unchanged reading is what a still machine gives
        assert m.check(_inputs(_reading(1.0 + i * 0.01))) == []
    found = []
    for i in range(5):  # moving: the command goes on 0.5 mm a tick, the reading stays
        x = _inputs(_reading(2.0 + i * 0.01), Phase.MOVING, 0.47 + i * 0.0005)
        found += m.check(x)
    assert [d.code for d in found] == ["FEEDBACK_FROZEN"]
