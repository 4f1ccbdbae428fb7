"""DriveBackend for Oriental Motor AZD drivers commanded directly over Modbus RTU (pymodbus 3).

BENCH ONLY, one slow axis: a full 3-axis tick is 4 writes and 13 reads, about 56 ms of wire
time at 115200 Bd (`riseguard-supervisor bus-budget`), far over the 10 ms period, and the
three direct-data writes start the axes one after another. The robot's path is the pulse link
(device/drive/pulse_link.py) with Modbus for monitoring only (device/drive/azd_monitor.py).
With `tick_budget_s` a tick (write + read) that takes longer raises CommunicationError.

Each tick, write() turns the accumulated pulses of every moving axis into an ABSOLUTE target and
starts it with one direct data operation request (one function-10h write of 0058h–0067h):
absolute targets cannot accumulate a lost request as an offset, and the target of an axis is
always exactly the integrated pulses (commanded counts), the quantity SF-FOLLOWING checks.
Then it writes the tower heartbeat. read() reads the tower inputs and per driver two register
spans (status + alarm, monitors). Register addresses: device/drive/azd_registers.py only.
Link failures and timeouts raise CommunicationError; alarms are reported in the feedback
(AxisFeedback.alarm_code) and raised as DriverAlarm by energise().
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Mapping

from pymodbus import FramerType, ModbusException
from pymodbus.client import ModbusSerialClient, ModbusTcpClient
from pymodbus.client.base import ModbusBaseSyncClient

from device.drive import azd_registers as reg
from device.drive.azd_bus import read_holding, write_holding
from device.drive.backend import (
    ACTIVE,
    CONTROL_UNIT_TEMPERATURE,
    ESTOP_INPUT,
    MAINS_MONITOR,
    SEAT_LOAD,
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
from device.drive.bus_budget import Transaction

DEFAULT_DEVICE_IDS: Mapping[Axis, int] = {Axis.LEFT: 1, Axis.RIGHT: 2, Axis.SUB: 3}
_TOWER_SPAN_WORDS = reg.TOWER_SPAN[1] - reg.TOWER_SPAN[0]
_TOWER_SENSORS = frozenset({SEAT_LOAD, MAINS_MONITOR, ESTOP_INPUT, CONTROL_UNIT_TEMPERATURE})
"""What the tower I/O board reads: absent when the backend has no tower."""

_AXIS_READS: tuple[tuple[str, int, int], ...] = (
    ("status+alarm", reg.STATUS_SPAN[0], reg.STATUS_SPAN[1] - reg.STATUS_SPAN[0]),
    ("detected position", reg.DETECTED_POSITION, 2),
    ("torque", reg.TORQUE_MONITOR, 2),
    ("driver temperature", reg.DRIVER_TEMPERATURE, 2),
)
"""What read() asks every driver for, in order (label, address, registers)."""


def direct_tick(moving_axes: int = 3, *, tower: bool = True) -> tuple[Transaction, ...]:
    """The Modbus transactions of one AzdBackend tick (write + read), for the bus budget."""
    out = [Transaction.write(f"DDO {k + 1}", reg.DDO_WORDS) for k in range(moving_axes)]
    if tower:
        out.append(Transaction.write("tower heartbeat", 2))
        out.append(Transaction.read("tower inputs", _TOWER_SPAN_WORDS))
    for axis in Axis:
        out += [Transaction.read(f"{axis.value} {label}", n) for label, _, n in _AXIS_READS]
    return tuple(out)


class AzdBackend(LifecycleBackend):
    """Three AZD drivers (left, right, sub) and the tower I/O board on one Modbus RTU line."""

    def __init__(
        self,
        client: ModbusBaseSyncClient,
        *,
        device_ids: Mapping[Axis, int] | None = None,
        tower_id: int | None = reg.TOWER_DEVICE_ID,
        acceleration_khz_s: float = 1000.0,
        speed_margin: float = 1.2,
        tick_budget_s: float | None = None,
    ) -> None:
        super().__init__()
        self.tick_budget_s = tick_budget_s
        self._tick_start: float | None = None
        self._client = client
        self.device_ids = dict(device_ids or DEFAULT_DEVICE_IDS)
        self.tower_id = tower_id
        self.acceleration_khz_s = acceleration_khz_s
        self.speed_margin = speed_margin
        self._target: dict[Axis, int] = {}
        self._heartbeat = 0
        self._t0 = time.monotonic()

    @property
    def absent_sensors(self) -> frozenset[str]:
        """Without a tower I/O board: no seat load cell, mains, e-stop or control-unit sensor."""
        return _TOWER_SENSORS if self.tower_id is None else frozenset()

    @classmethod
    def serial(
        cls,
        port: str,
        baudrate: int = 115200,
        *,
        parity: str = "E",
        stopbits: int = 1,
        timeout_s: float = 0.05,
        device_ids: Mapping[Axis, int] | None = None,
        tower_id: int | None = reg.TOWER_DEVICE_ID,
    ) -> AzdBackend:
        """Backend on an RS-485 serial port (AZD factory setting: 115200 Bd, even parity)."""
        client = ModbusSerialClient(
            port,
            framer=FramerType.RTU,
            baudrate=baudrate,
            bytesize=8,
            parity=parity,
            stopbits=stopbits,
            timeout=timeout_s,
            retries=0,
        )
        return cls(client, device_ids=device_ids, tower_id=tower_id)

    @classmethod
    def rtu_over_tcp(
        cls,
        host: str,
        port: int,
        *,
        timeout_s: float = 0.2,
        device_ids: Mapping[Axis, int] | None = None,
        tower_id: int | None = reg.TOWER_DEVICE_ID,
    ) -> AzdBackend:
        """Backend on a serial-device server (RTU frames over TCP), or on the AzdEmulator."""
        client = ModbusTcpClient(
            host, port=port, framer=FramerType.RTU, timeout=timeout_s, retries=0
        )
        return cls(client, device_ids=device_ids, tower_id=tower_id)

    # --- DriveBackend hooks (LifecycleBackend checks the state first) ---------------------
    def _on_configure(self, config: DriveConfig) -> None:
        """Open the link, read the absolute command positions."""
        try:
            connected = self._client.connect()
        except (ModbusException, OSError) as exc:
            raise CommunicationError(f"cannot open the Modbus link: {exc}") from exc
        if not connected:
            raise CommunicationError("cannot open the Modbus link")
        self._sync_targets()

    def _on_energise(self) -> None:
        """FREE off on every driver; refuses without main power or on alarm."""
        if self.tower_id is not None:
            status = self._read(self.tower_id, reg.TOWER_STATUS, 2)
            if not reg.from_words(status[0], status[1]) & reg.TOWER_MAINS_OK:
                raise LifecycleError("energise(): the drivers have no main power")
        self._raise_alarms()
        for dev in self.device_ids.values():
            self._write(dev, reg.INPUT_COMMAND, reg.to_words(0))
        self._raise_alarms()
        for axis, dev in self.device_ids.items():
            out = self._read(dev, reg.OUTPUT_STATUS, 2)
            if not reg.from_words(out[0], out[1]) & reg.OUT_READY:
                self._free_all()
                raise LifecycleError(f"energise(): {axis.value} driver not ready")
        self._sync_targets()

    def _on_write(self, command: TickCommand) -> None:
        """Send this tick's pulses as absolute DDO targets, then the tower heartbeat."""
        self._tick_start = time.monotonic()
        pulses = {Axis.LEFT: command.left, Axis.RIGHT: command.right, Axis.SUB: command.sub}
        failure: CommunicationError | None = None
        for axis, n in pulses.items():
            if n == 0:
                continue
            target = self._target[axis] + n
            try:
                self._write(self.device_ids[axis], reg.DDO_BASE, self._ddo_words(target, n))
            except CommunicationError as exc:
                failure = failure or exc
                continue
            self._target[axis] = target
        if self.tower_id is not None:
            self._heartbeat = (self._heartbeat + 1) & 0x7FFFFFFF
            try:
                self._write(self.tower_id, reg.TOWER_HEARTBEAT, reg.to_words(self._heartbeat))
            except CommunicationError as exc:
                failure = failure or exc
        if failure is not None:
            raise failure

    def _on_read(self) -> Feedback:
        """Tower inputs, then status, alarm, positions, load factor and temperature per driver."""
        pulse = self.config.limits.pulse_m
        # no tower: these sensors are absent (absent_sensors), read as None, never guessed
        mains_ok: bool | None = None
        estop: bool | None = None
        seat_kg: float | None = None
        cu_temp: float | None = None
        now = time.monotonic() - self._t0
        if self.tower_id is not None:
            lo, hi = reg.TOWER_SPAN
            words = self._read(self.tower_id, lo, hi - lo)

            def tower(addr: int) -> int:
                return reg.from_words(words[addr - lo], words[addr - lo + 1])

            status = tower(reg.TOWER_STATUS)
            mains_ok = bool(status & reg.TOWER_MAINS_OK)
            estop = bool(status & reg.TOWER_ESTOP)
            seat_kg = tower(reg.TOWER_SEAT_LOAD) / 100.0
            cu_temp = tower(reg.TOWER_CU_TEMPERATURE) / 100.0
            now = tower(reg.TOWER_TIME_MS) / 1000.0
        axes: dict[Axis, AxisFeedback] = {}
        powered_or_alarmed = False
        for axis, dev in self.device_ids.items():
            s_lo, s_hi = reg.STATUS_SPAN
            st = self._read(dev, s_lo, s_hi - s_lo)
            out = reg.from_words(st[0], st[1])
            alarm = reg.from_words(st[reg.PRESENT_ALARM - s_lo], st[reg.PRESENT_ALARM - s_lo + 1])
            position, torque, temp = (
                self._read32(dev, address) for _, address, _ in _AXIS_READS[1:]
            )
            powered_or_alarmed |= bool(out & (reg.OUT_READY | reg.OUT_ALM_A))
            axes[axis] = AxisFeedback(
                position_m=position * pulse,
                load_factor_pct=abs(torque) / 10.0,
                driver_temp_c=temp / 10.0,
                alarm_code=alarm or None,
            )
        self._check_budget()
        if self.lifecycle is ACTIVE and (mains_ok is False or not powered_or_alarmed):
            # The drives lost excitation by themselves (supply loss): keep them de-energised
            # so that nothing re-excites or moves when power returns.
            self._drop_to_inactive()
            self._free_all()
        return Feedback(
            time_s=now,
            left=axes[Axis.LEFT],
            right=axes[Axis.RIGHT],
            sub=axes[Axis.SUB],
            control_unit_temp_c=cu_temp,
            mains_ok=mains_ok,
            estop_pressed=estop,
            seat_load_kg=seat_kg,
        )

    def _on_de_energise(self) -> None:
        """FREE on every driver (again when INACTIVE)."""
        for dev in self.device_ids.values():
            self._write(dev, reg.INPUT_COMMAND, reg.to_words(reg.IN_FREE))

    def _on_reset_alarms(self) -> None:
        """Alarm reset (0180h) on every driver: 1 then back to 0, as it runs on the 0→1 edge."""
        for dev in self.device_ids.values():
            self._write(dev, reg.ALARM_RESET, reg.to_words(1))
            self._write(dev, reg.ALARM_RESET, reg.to_words(0))

    def _on_close(self) -> None:
        """Close the link."""
        self._client.close()  # type: ignore[no-untyped-call]

    def commanded_counts(self) -> dict[Axis, int]:
        """Absolute targets sent so far per axis (integrated pulses)."""
        return dict(self._target)

    # --- helpers --------------------------------------------------------------------------
    def _ddo_words(self, target: int, pulses: int) -> list[int]:
        """One direct data operation: absolute positioning to `target` within this period."""
        period = self.config.limits.control_period_s
        speed_hz = max(1, round(abs(pulses) / period * self.speed_margin))
        accel = max(1, round(self.acceleration_khz_s * 1000.0))  # 0.001 kHz/s units
        words: list[int] = []
        for value in (
            0,
            reg.DDO_TYPE_ABSOLUTE,
            target,
            speed_hz,
            accel,
            accel,
            reg.DDO_CURRENT_FULL,
            reg.DDO_TRIGGER_ALL_DATA,
        ):
            words += reg.to_words(value)
        return words

    def _sync_targets(self) -> None:
        """Targets := the drivers' detected positions (00CCh, absolute battery-free sensor)."""
        for axis, dev in self.device_ids.items():
            self._target[axis] = self._read32(dev, reg.DETECTED_POSITION)

    def _check_budget(self) -> None:
        """CommunicationError when this tick's write + read took longer than the budget."""
        start, self._tick_start = self._tick_start, None
        if self.tick_budget_s is None or start is None:
            return
        took = time.monotonic() - start
        if took > self.tick_budget_s:
            raise CommunicationError(
                f"Modbus tick took {took * 1e3:.1f} ms, over its budget of "
                f"{self.tick_budget_s * 1e3:.1f} ms"
            )

    def _read32(self, device_id: int, address: int) -> int:
        w = self._read(device_id, address, 2)
        return reg.from_words(w[0], w[1])

    def _raise_alarms(self) -> None:
        for axis, dev in self.device_ids.items():
            w = self._read(dev, reg.PRESENT_ALARM, 2)
            code = reg.from_words(w[0], w[1])
            if code:
                raise DriverAlarm(axis, code, reg.ALARM_TEXT.get(code, "see the AZD manual"))

    def _free_all(self) -> None:
        for dev in self.device_ids.values():
            with contextlib.suppress(CommunicationError):
                self._write(dev, reg.INPUT_COMMAND, reg.to_words(reg.IN_FREE))

    def _read(self, device_id: int, address: int, count: int) -> list[int]:
        return read_holding(self._client, device_id, address, count)

    def _write(self, device_id: int, address: int, values: list[int]) -> None:
        write_holding(self._client, device_id, address, values)
