"""An emulator of three AZD drivers and the tower I/O board on a real pymodbus server (loopback).

The registers of device/drive/azd_registers.py sit on top of a SimulatedPlant, so the Modbus path
and the sim backend share one physics. Clock rule: the plant advances by exactly one control
period each time the tower heartbeat register is written (AzdBackend.write() does that once per
tick), applying the absolute targets triggered by direct data operation since the last heartbeat
as that tick's pulses; faults due in a tick apply at its first direct-data write or at its
heartbeat, as in SimulatedPlant.write(). The plant's sensors are sampled once per heartbeat (and
lazily before the first), so write()+read() pairs draw the same noise as the sim backend.
Tests therefore run faster than real time and stay deterministic.

With a `line` (bus_budget.Line) the emulator also keeps the line's timing: every reply waits
for the wire time of its request and response (bytes, 3.5-character gaps, the configured
response delay), one transaction at a time, so a tick schedule that does not fit the period
overruns here as it would on RS-485. With `external_clock=True` nothing on the bus advances the
plant: another emulator (the pulse-link controller) does, and hands over each tick's sensor
sample through `observe()`; that is the Modbus *monitor* path.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Callable, Coroutine
from functools import partial
from types import TracebackType
from typing import Self

from pymodbus import FramerType
from pymodbus.constants import ExcCodes
from pymodbus.server import ModbusTcpServer
from pymodbus.simulator import DataType, SimData, SimDevice

from device.drive import azd_registers as reg
from device.drive.azd import DEFAULT_DEVICE_IDS, AzdBackend
from device.drive.backend import (
    Axis,
    DriveConfig,
    DriveError,
    Feedback,
    Lifecycle,
    TickCommand,
)
from device.drive.bus_budget import Line, Transaction
from device.drive.simulated import SimulatedPlant
from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits

_BLOCK_WORDS = 0x0200

_Action = Callable[
    [int, int, int, int, list[int], list[int] | list[bool] | None],
    Coroutine[None, None, ExcCodes | None],
]


def _mapped(table: frozenset[int], address: int, count: int) -> bool:
    """Every register of the request is in the table (else: exception 02, illegal address)."""
    return all(a in table for a in range(address, address + count))


def _default_config() -> DriveConfig:
    return DriveConfig(geometry=Geometry(), limits=ActuatorLimits())


class AzdEmulator:
    """Three AZD drivers and the tower I/O board behind a pymodbus RTU-over-TCP server."""

    def __init__(
        self,
        *,
        plant: SimulatedPlant | None = None,
        config: DriveConfig | None = None,
        host: str = "127.0.0.1",
        port: int = 0,
        device_ids: dict[Axis, int] | None = None,
        tower_id: int = reg.TOWER_DEVICE_ID,
        line: Line | None = None,
        external_clock: bool = False,
        lock: threading.Lock | None = None,
    ) -> None:
        self.plant = plant if plant is not None else SimulatedPlant()
        self.line = line
        self.external_clock = external_clock
        if self.plant.lifecycle is Lifecycle.UNCONFIGURED:
            self.plant.configure(config or _default_config())
        self.host = host
        self._requested_port = port
        self.device_ids = dict(device_ids or DEFAULT_DEVICE_IDS)
        self.tower_id = tower_id
        self._lock = lock or threading.Lock()
        self._bus: asyncio.Lock | None = None
        self._pending: dict[Axis, int] = {}
        self._free = {axis: True for axis in Axis}
        self._moved = {axis: False for axis in Axis}
        self._reset_level = {axis: 0 for axis in Axis}
        self._heartbeats = 0
        self._fb_cache: Feedback | None = None
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._ready = threading.Event()
        self._port: int | None = None
        self._error: BaseException | None = None

    # --- lifecycle of the server ----------------------------------------------------------
    @property
    def port(self) -> int:
        """The TCP port the server listens on (picked by the OS when constructed with 0)."""
        if self._port is None:
            raise RuntimeError("emulator not started")
        return self._port

    @property
    def heartbeats(self) -> int:
        """Ticks the plant has been advanced by."""
        return self._heartbeats

    def start(self) -> Self:
        """Start the server thread and wait until it listens."""
        if self._thread is not None:
            return self
        self._thread = threading.Thread(target=self._run, name="azd-emulator", daemon=True)
        self._thread.start()
        self._ready.wait(timeout=10.0)
        if self._error is not None:
            raise RuntimeError(f"AZD emulator failed to start: {self._error}")
        if self._port is None:
            raise RuntimeError("AZD emulator did not start within 10 s")
        return self

    def stop(self) -> None:
        """Stop the server and join its thread (idempotent)."""
        if self._thread is None:
            return
        if self._loop is not None and self._stop is not None:
            with contextlib.suppress(RuntimeError):
                self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10.0)
        self._thread = None

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def _run(self) -> None:
        try:
            asyncio.run(self._serve())
        except BaseException as exc:  # reported to start()
            self._error = exc
            self._ready.set()

    async def _serve(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        self._bus = asyncio.Lock()
        devices = [
            self._device(dev_id, partial(self._driver_action, axis))
            for axis, dev_id in self.device_ids.items()
        ]
        devices.append(self._device(self.tower_id, self._tower_action))
        server = ModbusTcpServer(
            devices, framer=FramerType.RTU, address=(self.host, self._requested_port)
        )
        await server.serve_forever(background=True)
        sockets = getattr(server.transport, "sockets", None)
        self._port = int(sockets[0].getsockname()[1]) if sockets else self._requested_port
        self._ready.set()
        await self._stop.wait()
        await server.shutdown()  # type: ignore[no-untyped-call]

    @staticmethod
    def _device(dev_id: int, action: _Action) -> SimDevice:
        block = SimData(address=0, count=_BLOCK_WORDS, values=0, datatype=DataType.REGISTERS)
        return SimDevice(id=dev_id, simdata=[block], action=action)

    # --- register semantics ---------------------------------------------------------------
    async def _driver_action(
        self,
        axis: Axis,
        function_code: int,
        start_address: int,
        address: int,
        count: int,
        registers: list[int],
        values: list[int] | list[bool] | None,
    ) -> ExcCodes | None:
        if not _mapped(reg.DRIVER_REGISTERS, address, count):
            return ExcCodes.ILLEGAL_ADDRESS
        await self._wire(count, values is not None)
        with self._lock:
            if values is not None and address <= reg.DDO_TRIGGER < address + count:
                self.plant.begin_tick()  # a tick's commands begin: faults due now apply first
            if not self.plant.comm_ok:
                return ExcCodes.GATEWAY_NO_RESPONSE
            if values is not None:
                return self._driver_write(axis, address, [int(v) for v in values])
            self._fill_driver(axis, registers, start_address)
            return None

    async def _wire(self, count: int, write: bool) -> None:
        """Hold the reply for the transaction's wire time (one transaction on the bus at a time)."""
        if self.line is None or self._bus is None:
            return
        t = Transaction.write("", count) if write else Transaction.read("", count)
        async with self._bus:
            await asyncio.sleep(t.wire_s(self.line))

    def observe(self, fb: Feedback) -> None:
        """External clock: the sample of the tick that just ended; call with `lock` held."""
        self._fb_cache = fb

    def _driver_write(self, axis: Axis, address: int, values: list[int]) -> ExcCodes | None:
        words = {address + i: v for i, v in enumerate(values)}

        def word32(addr: int) -> int | None:
            if addr in words and addr + 1 in words:
                return reg.from_words(words[addr], words[addr + 1])
            return None

        trigger = word32(reg.DDO_TRIGGER)
        if trigger:
            if word32(reg.DDO_OPERATION_TYPE) != reg.DDO_TYPE_ABSOLUTE:
                return ExcCodes.ILLEGAL_VALUE
            target = word32(reg.DDO_POSITION)
            if target is None:
                return ExcCodes.ILLEGAL_VALUE
            self._pending[axis] = target
        command = word32(reg.INPUT_COMMAND)
        if command is not None:
            self._free[axis] = bool(command & reg.IN_FREE)
            if command & reg.IN_ALM_RST:
                self._reset_alarms()
            self._apply_excitation()
        if reg.ALARM_RESET + 1 in words:
            level = words[reg.ALARM_RESET + 1] & 1
            if level and not self._reset_level[axis]:  # 0→1 edge only, as on the drivers
                self._reset_alarms()
            self._reset_level[axis] = level
        return None

    def _reset_alarms(self) -> None:
        if self.plant.lifecycle is Lifecycle.INACTIVE:
            with contextlib.suppress(DriveError):
                self.plant.reset_alarms()

    def _apply_excitation(self) -> None:
        plant = self.plant
        if any(self._free.values()):
            if plant.lifecycle is Lifecycle.ACTIVE:
                plant.de_energise()
        elif plant.lifecycle is Lifecycle.INACTIVE:
            # Refused (no main power, latched alarm): the status registers tell the backend.
            with contextlib.suppress(DriveError):
                plant.energise()
                self._pending.clear()

    @property
    def _fb(self) -> Feedback:
        if self._fb_cache is None:  # before the first tick: noise-free, keeps the seed in step
            self._fb_cache = self.plant.sense(noisy=False)
        return self._fb_cache

    def _fill_driver(self, axis: Axis, registers: list[int], start: int) -> None:
        fb = self._fb.axis(axis)
        pulse = self.plant.config.limits.pulse_m
        alarm = self.plant.alarms()[axis]
        status = 0
        if self.plant.lifecycle is Lifecycle.ACTIVE and alarm is None:
            status |= reg.OUT_READY | (0 if self._moved[axis] else reg.OUT_IN_POS)
        if alarm is not None:
            status |= reg.OUT_ALM_A
        if self._moved[axis]:
            status |= reg.OUT_MOVE
        put = partial(self._put, registers, start)
        put(reg.OUTPUT_STATUS, status)
        put(reg.PRESENT_ALARM, alarm or 0)
        put(reg.DETECTED_POSITION, round(fb.position_m / pulse))
        put(reg.DRIVER_TEMPERATURE, round(fb.driver_temp_c * 10.0))
        put(reg.MOTOR_TEMPERATURE, round(fb.driver_temp_c * 10.0))
        put(reg.TORQUE_MONITOR, round(fb.load_factor_pct * 10.0))
        put(reg.ALARM_RESET, self._reset_level[axis])

    @staticmethod
    def _put(registers: list[int], start: int, address: int, value: int) -> None:
        """Write a 32-bit value into the part of the read that covers it."""
        for k, word in enumerate(reg.to_words(value)):
            i = address + k - start
            if 0 <= i < len(registers):
                registers[i] = word

    async def _tower_action(
        self,
        function_code: int,
        start_address: int,
        address: int,
        count: int,
        registers: list[int],
        values: list[int] | list[bool] | None,
    ) -> ExcCodes | None:
        if not _mapped(reg.TOWER_REGISTERS, address, count):
            return ExcCodes.ILLEGAL_ADDRESS
        await self._wire(count, values is not None)
        with self._lock:
            if values is not None:
                if address <= reg.TOWER_HEARTBEAT + 1 < address + count and not self.external_clock:
                    self._advance()
                return None
            fb = self._fb
            put = partial(self._put, registers, start_address)
            # Digital inputs are live; analogue values are those sampled at the last tick.
            status = (reg.TOWER_MAINS_OK if self.plant.mains_ok else 0) | (
                reg.TOWER_ESTOP if self.plant.estop_pressed else 0
            )
            put(reg.TOWER_STATUS, status)
            kg = fb.seat_load_kg  # the simulated plant always has the load cell
            put(reg.TOWER_SEAT_LOAD, 0 if kg is None else round(kg * 100.0))
            cu = fb.control_unit_temp_c  # the simulated plant always has the sensor
            put(reg.TOWER_CU_TEMPERATURE, 0 if cu is None else round(cu * 100.0))
            put(reg.TOWER_TIME_MS, round(fb.time_s * 1000.0))
            return None

    def _advance(self) -> None:
        """One heartbeat: the triggered targets become this tick's pulses; one control period."""
        plant = self.plant
        counts = plant.commanded_counts()
        pulses = {axis: 0 for axis in Axis}
        if plant.lifecycle is Lifecycle.ACTIVE:
            for axis, target in self._pending.items():
                pulses[axis] = target - counts[axis]
        self._pending.clear()
        command = TickCommand(pulses[Axis.LEFT], pulses[Axis.RIGHT], pulses[Axis.SUB])
        with contextlib.suppress(DriveError):  # link loss: the plant still advanced
            plant.write(command)
        self._moved = {axis: pulses[axis] != 0 for axis in Axis}
        self._heartbeats += 1
        self._fb_cache = plant.sense()


def start_emulated_backend(
    config: DriveConfig | None = None,
    *,
    plant: SimulatedPlant | None = None,
    timeout_s: float = 0.5,
) -> tuple[AzdEmulator, AzdBackend]:
    """Start an emulator on a free loopback port and an (unconfigured) AzdBackend talking to it.

    The emulator's plant is configured with `config`; call backend.configure(config) with the
    same config. Stop with backend.close() then emulator.stop().
    """
    config = config or _default_config()
    emulator = AzdEmulator(plant=plant, config=config).start()
    backend = AzdBackend.rtu_over_tcp("127.0.0.1", emulator.port, timeout_s=timeout_s)
    return emulator, backend
