"""DriveBackend that streams per-tick pulse counts to the motion controller over a serial link.

The controller (docs/motion-controller.md; emulated by pulse_link_emulator.py) generates the
three pulse trains for the AZD drivers, as the paper's M5Stack/M5Stamp controllers do. Each
write() sends one TICK frame (this tick's counts) and waits for its STATUS acknowledgement,
retransmitting on a timeout or a NAK (a NAK names the sequence number the controller expects).
The
STATUS carries the counts emitted, the load cell, the e-stop, mains and ALM inputs and the
controller's state; its clock gives the time base (offset estimated from the fastest round
trip, as Klipper does). With an AzdMonitor the axes' positions, load factors, temperatures
and alarm codes come from the drivers over Modbus (round-robin); without one the position is
the emitted counts (open loop) and load factor and temperatures are NaN, and the backend
declares those sensors absent, so the supervisor refuses to configure on it.
"""

from __future__ import annotations

import contextlib
import math
import struct
import time

import serial

from device.drive.azd_monitor import AzdMonitor
from device.drive.backend import (
    ACTIVE,
    DRIVER_LOAD,
    DRIVER_TEMPERATURE,
    MEASURED_POSITION,
    Axis,
    AxisFeedback,
    CommunicationError,
    DriveConfig,
    DriverAlarm,
    Feedback,
    LifecycleBackend,
    LifecycleError,
    TickCommand,
)
from device.drive.pulse_link_protocol import (
    ALM_BITS,
    CU_TEMP_ABSENT,
    Config,
    Frame,
    FrameDecoder,
    FrameType,
    Inputs,
    NakReason,
    State,
    Status,
    StopReason,
    Tick,
)

_AXES = (Axis.LEFT, Axis.RIGHT, Axis.SUB)
_DRIVER_SENSORS = frozenset({DRIVER_LOAD, DRIVER_TEMPERATURE, MEASURED_POSITION})
"""What only the AZD monitor reads: absent without one."""


class PulseLinkBackend(LifecycleBackend):
    """The control tower's side of the pulse link (pyserial), with optional AZD monitoring."""

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = 230400,
        monitor: AzdMonitor | None = None,
        watchdog_ms: int = 50,
        lead_ticks: int = 3,
        ack_timeout_s: float = 0.02,
        retries: int = 2,
    ) -> None:
        super().__init__()
        self.port = port
        self.baudrate = baudrate
        self.monitor = monitor
        self.link_config = Config(watchdog_ms=watchdog_ms, lead_ticks=lead_ticks)
        self.ack_timeout_s = ack_timeout_s
        self.retries = retries
        self._serial: serial.Serial | None = None
        self._decoder = FrameDecoder()
        self._seq = 0
        self._resync = True
        self._tick = 0
        self._status: Status | None = None
        self._stale = False
        """The last write() got no acknowledgement: read() asks for a fresh STATUS."""
        self._origin = {axis: 0 for axis in _AXES}
        self.retransmissions = 0
        self.rtt_s = math.inf
        self.clock_offset_s = 0.0
        """Controller clock minus host monotonic clock, from the fastest round trip so far."""

    @property
    def absent_sensors(self) -> frozenset[str]:
        """Without the Modbus monitor: no load factor, temperature or measured position."""
        return _DRIVER_SENSORS if self.monitor is None else frozenset()

    # --- DriveBackend hooks ---------------------------------------------------------------
    def _on_configure(self, config: DriveConfig) -> None:
        """Open the port, start a session, seed positions (from the drivers when monitored)."""
        try:
            self._serial = serial.Serial(self.port, self.baudrate, timeout=0)
        except (serial.SerialException, OSError) as exc:
            raise CommunicationError(f"cannot open the pulse link {self.port}: {exc}") from exc
        self._resync = True
        status = self._send(FrameType.RESET)
        if self.monitor is not None:
            self.monitor.open()
            self.monitor.sample_all(self._emitted(status))
        else:
            main, sub = config.start_lengths_m()
            start = {Axis.LEFT: main, Axis.RIGHT: main, Axis.SUB: sub}
            for axis, emitted in zip(_AXES, status.emitted(), strict=True):
                self._origin[axis] = round(start[axis] / config.limits.pulse_m) - emitted

    def _on_energise(self) -> None:
        """RESET a latched stop, ENABLE; refuses without mains, on an alarm, or if refused."""
        status = self._send(FrameType.GET_STATUS)
        if not status.inputs & Inputs.MAINS_OK:
            raise LifecycleError("energise(): the drivers have no main power")
        self._raise_alarms(status)
        if status.state == State.STOPPED:
            self._send(FrameType.RESET)
        status = self._send(FrameType.ENABLE)
        if status.state != State.ENABLED:
            reason = StopReason(status.stop_reason).name.lower()
            raise LifecycleError(
                f"energise(): the motion controller stayed {State(status.state).name.lower()}"
                f" (stop reason {reason})"
            )
        if self.monitor is not None:
            self.monitor.sample_all(self._emitted(status))

    def _on_write(self, command: TickCommand) -> None:
        """One TICK frame with this tick's counts; waits for its acknowledgement."""
        self._tick += 1
        payload = Tick(self._tick, command.left, command.right, command.sub).pack()
        self._stale = True
        status = self._send(FrameType.TICK, payload)
        self._stale = False
        if self.monitor is not None:  # this tick's round-robin visit, whether read() follows
            self.monitor.poll(self._emitted(status))

    def _on_read(self) -> Feedback:
        """The last STATUS (fresh: after a failed write, a GET_STATUS) and the monitor's samples;
        drops to INACTIVE on power loss."""
        if self._stale or self._status is None:  # the last TICK got no ack: ask afresh
            self._send(FrameType.GET_STATUS)
            self._stale = False
        status = self._status
        assert status is not None
        emitted = self._emitted(status)
        axes = {axis: self._axis_feedback(axis, emitted[axis], status) for axis in _AXES}
        mains_ok = bool(status.inputs & Inputs.MAINS_OK)
        lost = status.state == State.STOPPED and status.stop_reason == StopReason.MAINS_LOST
        if self.lifecycle is ACTIVE and (not mains_ok or lost or status.state == State.DISABLED):
            # The drivers lost excitation by themselves: keep them FREE so nothing re-excites.
            self._drop_to_inactive()
            self._send(FrameType.DISABLE)
        return Feedback(
            time_s=status.clock_us / 1e6,
            left=axes[Axis.LEFT],
            right=axes[Axis.RIGHT],
            sub=axes[Axis.SUB],
            control_unit_temp_c=None
            if status.cu_temp_centic == CU_TEMP_ABSENT
            else status.cu_temp_centic / 100.0,
            mains_ok=mains_ok,
            estop_pressed=bool(status.inputs & Inputs.ESTOP),
            seat_load_kg=status.load_cell_centikg / 100.0,
        )

    def _on_de_energise(self) -> None:
        """DISABLE: FREE on every driver (again when INACTIVE)."""
        self._send(FrameType.DISABLE)

    def _on_reset_alarms(self) -> None:
        """Alarm reset on the drivers (Modbus 0180h edge), then RESET the controller's stop."""
        if self.monitor is not None:
            self.monitor.reset_alarms()
        self._send(FrameType.RESET)

    def _on_close(self) -> None:
        """STOP the trains (best effort), close the port and the monitor."""
        if self._serial is not None:
            with contextlib.suppress(CommunicationError, serial.SerialException, OSError):
                self._send(FrameType.STOP)
            with contextlib.suppress(serial.SerialException, OSError):
                self._serial.close()
            self._serial = None
        if self.monitor is not None:
            self.monitor.close()
        self._status = None

    # --- the link ---------------------------------------------------------------------------
    def stop_trains(self) -> Status:
        """STOP frame: the controller stops every train at once and latches STOP_FRAME."""
        return self._send(FrameType.STOP)

    @property
    def status(self) -> Status | None:
        """The controller's last STATUS."""
        return self._status

    def _send(self, kind: FrameType, payload: bytes = b"") -> Status:
        """Send one frame and wait for its acknowledgement (a STATUS whose seq is ours + 1)."""
        if self._resync and kind != FrameType.CONFIG:
            self._send(FrameType.CONFIG, self.link_config.pack())
            self._resync = False
        for _ in range(self.retries + 1):
            status = self._exchange(Frame(self._seq, kind, payload).encode())
            if status is not None:
                self._seq = (self._seq + 1) & 0xFF
                self._status = status
                return status
            self.retransmissions += 1
        raise CommunicationError(
            f"pulse link {self.port}: no acknowledgement of {kind.name} (seq {self._seq}) "
            f"after {self.retries + 1} tries of {self.ack_timeout_s * 1e3:.0f} ms"
        )

    def _exchange(self, frame: bytes) -> Status | None:
        """Write the frame, read until its ack (Status), a NAK for it, or the timeout (None).

        A NAK SEQUENCE names the sequence number the controller expects: the host adopts it
        and retransmits (the controller compares a repeated number's content, so a new frame
        is never taken for a retransmission).
        """
        port = self._serial
        if port is None:
            raise CommunicationError("pulse link not open")
        sent = time.monotonic()
        try:
            port.write(frame)
            deadline = sent + self.ack_timeout_s
            while (left := deadline - time.monotonic()) > 0:
                port.timeout = left
                data = port.read(max(1, port.in_waiting))
                for reply in self._decoder.feed(data):
                    if reply.type == FrameType.NAK:
                        self._nak(reply)
                        return None
                    if reply.type == FrameType.STATUS and reply.seq == (self._seq + 1) & 0xFF:
                        return self._accept(reply, sent)
        except (serial.SerialException, OSError) as exc:
            raise CommunicationError(f"pulse link {self.port}: {exc}") from exc
        return None

    def _nak(self, reply: Frame) -> None:
        """Act on a NAK: adopt the expected sequence number; back off when the buffer is full."""
        reason = reply.payload[:1]
        if reason == bytes([NakReason.SEQUENCE]):
            self._seq = reply.seq
        elif reason == bytes([NakReason.BUFFER_FULL]):
            time.sleep(0.002)

    def _accept(self, reply: Frame, sent: float) -> Status | None:
        try:
            status = Status.unpack(reply.payload)
        except struct.error:
            return None
        now = time.monotonic()
        if now - sent < self.rtt_s:  # clock sync: trust the fastest round trip
            self.rtt_s = now - sent
            self.clock_offset_s = status.clock_us / 1e6 - (sent + now) / 2.0
        return status

    # --- helpers ----------------------------------------------------------------------------
    @staticmethod
    def _emitted(status: Status) -> dict[Axis, int]:
        return dict(zip(_AXES, status.emitted(), strict=True))

    def _axis_feedback(self, axis: Axis, emitted: int, status: Status) -> AxisFeedback:
        pulse = self.config.limits.pulse_m
        if self.monitor is None:
            alm = status.inputs & ALM_BITS[_AXES.index(axis)]
            return AxisFeedback(
                position_m=(self._origin[axis] + emitted) * pulse,
                load_factor_pct=math.nan,
                driver_temp_c=math.nan,
                alarm_code=0xFF if alm else None,
            )
        s = self.monitor.sample(axis)
        return AxisFeedback(
            position_m=self.monitor.position_counts(axis, emitted) * pulse,
            load_factor_pct=s.torque_pct,
            driver_temp_c=s.driver_temp_c,
            alarm_code=s.alarm_code or None,
        )

    def _raise_alarms(self, status: Status) -> None:
        if self.monitor is not None:
            self.monitor.raise_alarms()
        for axis, bit in zip(_AXES, ALM_BITS, strict=True):
            if status.inputs & bit:
                raise DriverAlarm(axis, 0, "ALM input active (no Modbus monitor for the code)")
