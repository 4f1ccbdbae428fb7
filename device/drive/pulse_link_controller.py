"""The motion controller's logic (docs/motion-controller.md), on top of a SimulatedPlant.

This is what the firmware does, written once so the emulator can run it in two clocks:
`receive()` handles one host frame and returns the replies; `play()` is one control period of
the pulse generators (the next buffered tick, or nothing); `check()` runs the watchdog and the
input supervision. Playing a tick means `plant.write()`: the plant is the drivers and the
mechanism. Every call must hold `lock` (the emulator's threads and the AZD monitor share it).
"""

from __future__ import annotations

import contextlib
import struct
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

from device.drive.backend import (
    ACTIVE,
    INACTIVE,
    Axis,
    DriveError,
    Feedback,
    TickCommand,
)
from device.drive.pulse_link_protocol import (
    ALM_BITS,
    CU_TEMP_ABSENT,
    Config,
    Frame,
    FrameType,
    Inputs,
    NakReason,
    State,
    Status,
    StopReason,
    Tick,
    nak_payload,
)
from device.drive.simulated import SimulatedPlant

BUFFER_TICKS = 16
"""Capacity of the tick buffer (frames beyond it are refused with NAK BUFFER_FULL)."""


class SampleObserver(Protocol):
    """Something that shows each tick's sensor sample (the AZD monitor emulator)."""

    def observe(self, fb: Feedback) -> None:
        """Called with the controller's lock held, once per played period."""


@dataclass(frozen=True)
class StopEvent:
    """One stop the controller made by itself: why, when, and what it had emitted by then."""

    reason: StopReason
    at_s: float
    """Controller (wall) clock of the stop."""
    since_last_frame_s: float
    emitted: tuple[int, int, int]
    ticks_played: int


@dataclass
class ControllerCore:
    """State machine of the controller: DISABLED, ENABLED, STOPPED (latched, with a reason)."""

    plant: SimulatedPlant
    lockstep: bool = True
    """Play each TICK as it arrives (virtual time, tests) instead of once per wall period."""
    config: Config = field(default_factory=Config)
    state: State = State.DISABLED
    stop_reason: StopReason = StopReason.NONE
    next_seq: int | None = None
    emitted: list[int] = field(default_factory=lambda: [0, 0, 0])
    ticks_played: int = 0
    underruns: int = 0
    rx_errors: int = 0
    buffer: deque[Tick] = field(default_factory=deque)
    priming: bool = True
    last_frame_s: float = 0.0
    stops: list[StopEvent] = field(default_factory=list)
    observers: list[SampleObserver] = field(default_factory=list)
    _fb: Feedback | None = None
    _lost: set[int] = field(default_factory=set)
    _last: Frame | None = None

    # --- host frames ------------------------------------------------------------------------
    def receive(self, frame: Frame, now_s: float) -> list[Frame]:
        """Handle one valid frame; the replies to send (STATUS as ack, or NAK)."""
        if self.lockstep:
            if self._tick_index(frame) in self._lost:
                return []  # its period passed while the link was down: still lost
            self.plant.begin_tick()  # faults due in the coming tick apply before its frames
        if not self.plant.comm_ok:
            return self._lose(frame)
        self._lost.clear()
        if frame.type == FrameType.CONFIG:
            return self._configure(frame, now_s)
        expected = self.next_seq
        if expected is None:
            return [self._nak(NakReason.SEQUENCE)]
        if frame.seq == (expected - 1) & 0xFF and frame == self._last:
            self.last_frame_s = now_s  # a retransmission whose ack was lost: ack again
            return [self._status()]
        if frame.seq != expected:
            return [self._nak(NakReason.SEQUENCE)]
        try:
            refused = self._dispatch(frame)
        except (struct.error, ValueError):
            return [self._nak(NakReason.MALFORMED)]
        if refused is not None:
            return [self._nak(refused)]
        self.next_seq = (expected + 1) & 0xFF
        self.last_frame_s = now_s
        self._last = frame
        return [self._status()]

    def _configure(self, frame: Frame, now_s: float) -> list[Frame]:
        """CONFIG starts a session at any sequence number."""
        try:
            config = Config.unpack(frame.payload)
        except struct.error:
            return [self._nak(NakReason.MALFORMED)]
        if config.watchdog_ms < 1 or not 1 <= config.lead_ticks <= BUFFER_TICKS:
            return [self._nak(NakReason.MALFORMED)]
        self.config = config
        self.next_seq = (frame.seq + 1) & 0xFF
        self.last_frame_s = now_s
        self._last = frame
        return [self._status()]

    def _dispatch(self, frame: Frame) -> NakReason | None:
        kind = frame.type
        if kind == FrameType.TICK:
            return self._tick(Tick.unpack(frame.payload))
        if kind == FrameType.ENABLE:
            self._enable()
        elif kind == FrameType.DISABLE:
            self._disable()
        elif kind == FrameType.STOP:
            self._stop(StopReason.STOP_FRAME, self.last_frame_s)
        elif kind == FrameType.RESET:
            self._reset()
        elif kind != FrameType.GET_STATUS:
            raise ValueError(f"unknown frame type {kind:#x}")
        return None

    def _tick(self, tick: Tick) -> NakReason | None:
        if self.state is not State.ENABLED:
            tick = Tick(tick.index, 0, 0, 0)  # acknowledged, nothing emitted
        if self.lockstep:
            self._play(tick)
            return None
        if self.state is not State.ENABLED:
            return None
        if len(self.buffer) >= BUFFER_TICKS:
            return NakReason.BUFFER_FULL
        self.buffer.append(tick)
        return None

    def _enable(self) -> None:
        """Release FREE on the drivers; refused (state stays) when stopped, no mains, ALM."""
        if self.state is not State.DISABLED or self._alarm_bits():
            return
        with contextlib.suppress(DriveError):
            if self.plant.lifecycle is INACTIVE:
                self.plant.energise()
            self.state = State.ENABLED
            self.buffer.clear()
            self.priming = True

    def _disable(self) -> None:
        """FREE on the drivers; a latched stop stays latched."""
        self.buffer.clear()
        with contextlib.suppress(DriveError):
            self.plant.de_energise()
        if self.state is State.ENABLED:
            self.state = State.DISABLED

    def _reset(self) -> None:
        """Clear a latched stop whose cause is gone (back to DISABLED)."""
        if self.state is not State.STOPPED:
            return
        if self.stop_reason is StopReason.ESTOP and self.plant.estop_pressed:
            return
        if self.stop_reason is StopReason.DRIVER_ALARM and self._alarm_bits():
            return
        with contextlib.suppress(DriveError):
            self.plant.de_energise()
        self.state = State.DISABLED
        self.stop_reason = StopReason.NONE

    def _stop(self, reason: StopReason, now_s: float) -> None:
        """Stop every train at once and latch the reason (the drivers keep holding)."""
        self.buffer.clear()
        if self.state is State.STOPPED:
            return
        self.state = State.STOPPED
        self.stop_reason = reason
        self.stops.append(
            StopEvent(
                reason=reason,
                at_s=now_s,
                since_last_frame_s=now_s - self.last_frame_s,
                emitted=(self.emitted[0], self.emitted[1], self.emitted[2]),
                ticks_played=self.ticks_played,
            )
        )

    # --- the pulse generators -----------------------------------------------------------------
    def play(self, now_s: float) -> None:
        """One wall-clock control period (real-time mode): the next buffered tick or nothing."""
        self.check(now_s)
        if (
            self.state is State.ENABLED
            and self.priming
            and len(self.buffer) < self.config.lead_ticks
        ):
            self._play(None)
            return
        self.priming = False
        if self.state is State.ENABLED and not self.buffer:
            self.underruns += 1
        self._play(self.buffer.popleft() if self.buffer else None)

    def check(self, now_s: float) -> None:
        """Watchdog and inputs: stop the trains by itself when frames stop or an input trips."""
        if self.state is not State.ENABLED:
            return
        if now_s - self.last_frame_s > self.config.watchdog_ms / 1000.0:
            self._stop(StopReason.WATCHDOG, now_s)
        elif self.plant.estop_pressed:
            self._stop(StopReason.ESTOP, now_s)
        elif not self.plant.mains_ok:
            self._stop(StopReason.MAINS_LOST, now_s)
        elif self._alarm_bits():
            self._stop(StopReason.DRIVER_ALARM, now_s)

    def _play(self, tick: Tick | None) -> None:
        if self.lockstep and self.state is State.ENABLED:
            self.check(self.last_frame_s)  # inputs only: no wall clock in lockstep
        emit = tick if tick is not None and self.state is State.ENABLED else None
        command = TickCommand(emit.left, emit.right, emit.sub) if emit else TickCommand.hold()
        if self.plant.lifecycle is not ACTIVE:
            command = TickCommand.hold()
        with contextlib.suppress(DriveError):  # a link loss in the plant: time still passes
            self.plant.write(command)
        if emit is not None and command != TickCommand.hold():
            for k, n in enumerate((emit.left, emit.right, emit.sub)):
                self.emitted[k] += n
        self.ticks_played += 1
        self._fb = self.plant.sense()
        for observer in self.observers:
            observer.observe(self._fb)

    # --- status -----------------------------------------------------------------------------
    def _inputs(self) -> int:
        bits = Inputs.MAINS_OK if self.plant.mains_ok else 0
        bits |= Inputs.ESTOP if self.plant.estop_pressed else 0
        return bits | self._alarm_bits()

    def _alarm_bits(self) -> int:
        alarms = self.plant.alarms()
        return sum(bit for bit, axis in zip(ALM_BITS, Axis, strict=True) if alarms[axis])

    def status(self) -> Status:
        """What the controller reports now."""
        fb = self._fb if self._fb is not None else self.plant.sense(noisy=False)
        return Status(
            clock_us=round(self.plant.time_s * 1e6),
            ticks_played=self.ticks_played,
            emitted_left=self.emitted[0],
            emitted_right=self.emitted[1],
            emitted_sub=self.emitted[2],
            load_cell_centikg=0 if fb.seat_load_kg is None else round(fb.seat_load_kg * 100.0),
            cu_temp_centic=CU_TEMP_ABSENT
            if fb.control_unit_temp_c is None
            else max(-32767, min(32767, round(fb.control_unit_temp_c * 100.0))),
            inputs=self._inputs(),
            state=self.state,
            stop_reason=self.stop_reason,
            buffered=len(self.buffer),
            underruns=self.underruns,
            rx_errors=self.rx_errors,
        )

    def _status(self) -> Frame:
        return Frame(seq=self.next_seq or 0, type=FrameType.STATUS, payload=self.status().pack())

    def _nak(self, reason: NakReason) -> Frame:
        return Frame(seq=self.next_seq or 0, type=FrameType.NAK, payload=nak_payload(reason))

    def _lose(self, frame: Frame) -> list[Frame]:
        """Simulated link loss: the frame never arrives; in lockstep its tick still passes once."""
        index = self._tick_index(frame)
        if self.lockstep and index is not None:
            self._lost.add(index)
            self._play(None)
        return []

    @staticmethod
    def _tick_index(frame: Frame) -> int | None:
        """The tick index of a well-formed TICK frame, else None."""
        if frame.type != FrameType.TICK:
            return None
        try:
            return Tick.unpack(frame.payload).index
        except struct.error:
            return None
