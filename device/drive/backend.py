"""The one seam between the supervisor and the motors (modelled on httpx's BaseTransport).

Lifecycle as in ros2_control's hardware interface: UNCONFIGURED → (configure) → INACTIVE →
(energise) → ACTIVE → (de_energise) → INACTIVE; close() returns to UNCONFIGURED from any state.
Each control tick the supervisor calls `write()` with that tick's pulses, then `read()` for the
feedback. A simulated plant advances its own virtual clock by one control period per `write()`;
the real driver lets time pass. A hold tick (`TickCommand.hold()`) may be written while
INACTIVE, so the loop keeps its cadence (and a simulated clock keeps running) while the drives
are de-energised; pulses need ACTIVE. `read()` works in INACTIVE and ACTIVE, `de_energise()` is
idempotent in INACTIVE, `reset_alarms()` needs INACTIVE. A backend drops from ACTIVE to
INACTIVE by itself when its drivers lose excitation, and never goes back up by itself.

`DriveBackend` is the interface; `LifecycleBackend` enforces these rules once for every backend
(final public calls that check the state, then call the `_on_*` hooks a backend implements).

Exception tree::

    DriveError                      anything a backend raises
    ├── LifecycleError              a call in the wrong lifecycle state
    ├── CommunicationError          the link to a driver failed or timed out
    └── DriverAlarm                 a driver reports an alarm (code in .code, axis in .axis)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import Enum, StrEnum
from types import TracebackType
from typing import Final, NamedTuple, Self, final

import numpy as np

from device.errors import DeviceError
from device.model.geometry import Geometry
from device.model.kinematics import forward
from device.model.limits import ActuatorLimits


class Axis(StrEnum):
    """The three actuators: two main (left, right) sharing one schedule, and the sub."""

    LEFT = "left"
    RIGHT = "right"
    SUB = "sub"


class Lifecycle(Enum):
    """Hardware-interface lifecycle states."""

    UNCONFIGURED = "unconfigured"
    INACTIVE = "inactive"
    ACTIVE = "active"


# The states as module constants: `Lifecycle.ACTIVE` goes through the enum metaclass's
# __getattr__ hook on every lookup (about 0.5 µs on Python 3.11), too slow for per-tick
# checks (in the base, the backends and the supervisor's loop).
UNCONFIGURED: Final = Lifecycle.UNCONFIGURED
INACTIVE: Final = Lifecycle.INACTIVE
ACTIVE: Final = Lifecycle.ACTIVE


class DriveError(DeviceError):
    """Base of every backend error."""


class LifecycleError(DriveError):
    """A call that the current lifecycle state does not allow."""


class CommunicationError(DriveError):
    """The link to a driver failed or timed out."""


class DriverAlarm(DriveError):
    """A driver reports an alarm."""

    def __init__(self, axis: Axis, code: int, text: str) -> None:
        super().__init__(f"{axis.value} driver alarm 0x{code:02X}: {text}")
        self.axis = axis
        self.code = code
        self.text = text


@dataclass(frozen=True)
class DriveConfig:
    """What a backend needs to know about the machine it drives."""

    geometry: Geometry
    limits: ActuatorLimits
    seat_mass_kg: float = 5.0
    start_main_m: float | None = None
    start_sub_m: float | None = None

    def start_lengths_m(self) -> tuple[float, float]:
        """Main and sub length at start-up: the configured ones, else the seated posture."""
        # One-element arrays: the forward map is vectorised (and scalar inputs broke once).
        seated = forward(np.array([math.pi / 2]), np.array([math.pi]), self.geometry)
        seated_main, seated_sub = float(seated.main_length[0]), float(seated.sub_length[0])
        main = self.start_main_m if self.start_main_m is not None else seated_main
        sub = self.start_sub_m if self.start_sub_m is not None else seated_sub
        return main, sub


@dataclass(frozen=True)
class TickCommand:
    """Signed pulses for one control period, per axis."""

    left: int
    right: int
    sub: int

    @classmethod
    def hold(cls) -> TickCommand:
        """No motion this tick."""
        return cls(0, 0, 0)


class AxisFeedback(NamedTuple):
    """One axis as its driver reports it.

    A NamedTuple, not a frozen dataclass: immutable all the same, and built three times every
    tick by every backend at a third of the cost (a frozen dataclass sets each field through
    `object.__setattr__`). Change a field with `_replace`.
    """

    position_m: float
    load_factor_pct: float
    driver_temp_c: float
    alarm_code: int | None = None


class Feedback(NamedTuple):
    """Everything read back in one tick (a NamedTuple for the reason AxisFeedback is one)."""

    time_s: float
    left: AxisFeedback
    right: AxisFeedback
    sub: AxisFeedback
    control_unit_temp_c: float | None
    """None: no control-unit sensor fitted (`DriveBackend.absent_sensors`); never NaN for that."""
    mains_ok: bool | None
    """None: no mains monitor fitted (`MAINS_MONITOR` absent); never a guessed True."""
    estop_pressed: bool | None
    """None: no e-stop input read (`ESTOP_INPUT` absent); never a guessed False."""
    seat_load_kg: float | None
    """None: no seat load cell read (`SEAT_LOAD` absent); never a guessed 0 kg."""

    def axis(self, axis: Axis) -> AxisFeedback:
        """Feedback of one axis by name."""
        fb: AxisFeedback = getattr(self, axis.value)
        return fb


# The sensors a backend may lack, by their names in `DriveBackend.absent_sensors`.
CONTROL_UNIT_TEMPERATURE = "control_unit_temperature"
"""The control tower's temperature sensor (read as None when absent)."""
SEAT_LOAD = "seat_load"
"""The seat's load cell (read as None when absent)."""
MAINS_MONITOR = "mains_monitor"
"""The mains-present input (read as None when absent)."""
ESTOP_INPUT = "estop_input"
"""The emergency-stop input (read as None when absent)."""
DRIVER_LOAD = "driver_load_factor"
"""The drivers' load factor (read as NaN when absent: no driver is asked)."""
DRIVER_TEMPERATURE = "driver_temperature"
"""The drivers' temperature (read as NaN when absent)."""
MEASURED_POSITION = "measured_position"
"""Positions measured by the drivers; absent, the positions are the commanded counts."""


class DriveBackend(ABC):
    """The seam the supervisor drives: configure, energise, write, read, de-energise, close.

    Implement a backend by subclassing LifecycleBackend, which owns the lifecycle rules. Subclass
    DriveBackend directly only for a wrapper that delegates every call to another backend: the
    wrapped backend then owns the lifecycle, and the wrapper sees each call before its check.
    """

    @property
    @abstractmethod
    def lifecycle(self) -> Lifecycle:
        """Where the backend is in its lifecycle."""

    @property
    def absent_sensors(self) -> frozenset[str]:
        """Sensors this backend has not got (`CONTROL_UNIT_TEMPERATURE`, `SEAT_LOAD`, …).

        An absent sensor reads as None (NaN for the per-axis values), never as a made-up value.
        At configure time the supervisor's monitors that need one say so, and a safety function
        left blind by one refuses the configure.
        """
        return frozenset()

    @abstractmethod
    def configure(self, config: DriveConfig) -> None:
        """UNCONFIGURED → INACTIVE: load parameters, open links, read absolute positions."""

    @abstractmethod
    def energise(self) -> None:
        """INACTIVE → ACTIVE: excite the motors so they hold position."""

    @abstractmethod
    def write(self, command: TickCommand) -> None:
        """Send this tick's pulses (ACTIVE only; a hold tick is also accepted when INACTIVE)."""

    @abstractmethod
    def read(self) -> Feedback:
        """Read positions, load factors, temperatures and inputs (INACTIVE or ACTIVE)."""

    @abstractmethod
    def de_energise(self) -> None:
        """ACTIVE → INACTIVE (idempotent when INACTIVE): remove excitation; the seat may sink."""

    @abstractmethod
    def reset_alarms(self) -> None:
        """Clear latched driver alarms (ALM-RST) whose cause is gone (INACTIVE only)."""

    @abstractmethod
    def close(self) -> None:
        """Release links and threads, back to UNCONFIGURED; safe to call in any state."""

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


_CONFIGURED = (INACTIVE, ACTIVE)
_ONLY_UNCONFIGURED = (UNCONFIGURED,)
_ONLY_INACTIVE = (INACTIVE,)
_ONLY_ACTIVE = (ACTIVE,)


def _refused(call: str, state: Lifecycle, allowed: tuple[Lifecycle, ...]) -> LifecycleError:
    """The one message of a refused call: which call, in which state, and what it needs."""
    expected = " or ".join(s.value for s in allowed)
    return LifecycleError(f"{call} in {state.value}: expected {expected}")


class LifecycleBackend(DriveBackend):
    """The one owner of the lifecycle (ros2_control style): final public calls, protected hooks.

    Each public call checks the state, runs its hook (`configure` → `_on_configure`, ...), then
    makes the transition; a hook that raises leaves the state as it was. Hooks therefore run
    only in a state that allows their call. The one transition a backend makes by itself,
    ACTIVE → INACTIVE when its drivers lose excitation, goes through `_drop_to_inactive()`.
    """

    def __init__(self) -> None:
        self._lifecycle = UNCONFIGURED
        self._config: DriveConfig | None = None

    @final
    @property
    def lifecycle(self) -> Lifecycle:
        """Where the backend is in its lifecycle (a loss of excitation drops ACTIVE → INACTIVE)."""
        return self._lifecycle

    @final
    @property
    def config(self) -> DriveConfig:
        """The configuration of the last successful configure() (kept after close())."""
        if self._config is None:
            raise LifecycleError("config before configure()")
        return self._config

    # --- the public calls: check, hook, transition ------------------------------------------
    @final
    def configure(self, config: DriveConfig) -> None:
        """UNCONFIGURED → INACTIVE through `_on_configure(config)`; stores the config."""
        self._require("configure()", _ONLY_UNCONFIGURED)
        self._on_configure(config)
        self._config = config
        self._lifecycle = INACTIVE

    @final
    def energise(self) -> None:
        """INACTIVE → ACTIVE through `_on_energise()`."""
        self._require("energise()", _ONLY_INACTIVE)
        self._on_energise()
        self._lifecycle = ACTIVE

    @final
    def write(self, command: TickCommand) -> None:
        """`_on_write(command)`: pulses when ACTIVE, a hold tick also when INACTIVE."""
        state = self._lifecycle
        if state is not ACTIVE and (
            state is UNCONFIGURED or command.left or command.right or command.sub
        ):
            if state is UNCONFIGURED:
                raise _refused("write()", state, _CONFIGURED)
            raise _refused("write() with pulses", state, _ONLY_ACTIVE)
        self._on_write(command)

    @final
    def read(self) -> Feedback:
        """`_on_read()` when INACTIVE or ACTIVE."""
        if self._lifecycle is UNCONFIGURED:
            raise _refused("read()", self._lifecycle, _CONFIGURED)
        return self._on_read()

    @final
    def de_energise(self) -> None:
        """ACTIVE or INACTIVE → INACTIVE through `_on_de_energise()` (run in both)."""
        self._require("de_energise()", _CONFIGURED)
        self._on_de_energise()
        self._lifecycle = INACTIVE

    @final
    def reset_alarms(self) -> None:
        """`_on_reset_alarms()` when INACTIVE."""
        self._require("reset_alarms()", _ONLY_INACTIVE)
        self._on_reset_alarms()

    @final
    def close(self) -> None:
        """Any state → UNCONFIGURED through `_on_close()`."""
        self._on_close()
        self._lifecycle = UNCONFIGURED

    # --- what a backend implements ----------------------------------------------------------
    @abstractmethod
    def _on_configure(self, config: DriveConfig) -> None:
        """Open links, read absolute positions (`self._config` is still the previous config)."""

    @abstractmethod
    def _on_energise(self) -> None:
        """Excite the motors; raise LifecycleError without main power, DriverAlarm on an alarm."""

    @abstractmethod
    def _on_write(self, command: TickCommand) -> None:
        """Send this tick's pulses (all zero unless ACTIVE)."""

    @abstractmethod
    def _on_read(self) -> Feedback:
        """Read this tick's feedback (INACTIVE or ACTIVE)."""

    @abstractmethod
    def _on_de_energise(self) -> None:
        """Remove excitation (ACTIVE, or INACTIVE again: it must be harmless there)."""

    @abstractmethod
    def _on_reset_alarms(self) -> None:
        """Clear latched alarms whose cause is gone (INACTIVE)."""

    def _on_close(self) -> None:
        """Release links and threads (any state; nothing to release by default)."""

    # --- for the backends ---------------------------------------------------------------------
    @final
    def _drop_to_inactive(self) -> None:
        """ACTIVE → INACTIVE by itself: the drivers lost excitation. Never the other way round."""
        if self._lifecycle is ACTIVE:
            self._lifecycle = INACTIVE

    @final
    def _require(self, call: str, allowed: tuple[Lifecycle, ...]) -> None:
        if self._lifecycle not in allowed:
            raise _refused(call, self._lifecycle, allowed)
