"""A simulated plant behind the DriveBackend interface: the machine the supervisor must survive.

Three stepper axes on the four-bar seat (kinematics.md), each following its pulses while the
load it carries stays within the thrust available at its speed, with lost steps, driver overload
alarm, first-order thermal model, gravity descent without excitation, communication loss, seeded
sensor noise and faults injected at given times. Virtual time: one control period per write().
The force and thermal models and their parameters are documented in docs/drive-backends.md.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from device.drive.azd_registers import ALARM_OVERLOAD
from device.drive.backend import (
    ACTIVE,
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
from device.drive.faults import FAULT_PARAMETERS, PlantFault
from device.drive.plant_control import PlantControl
from device.model.kinematics import ScalarKinematics
from device.model.limits import AxisLimits

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class PlantParameters:
    """Every constant of the plant's force, slip, alarm, descent and thermal models."""

    # Static force model (docs/drive-backends.md): W = (seat load + seat mass)·g.
    main_friction_n: float = 60.0
    """Constant force each main axis needs (screw, guide, link friction)."""
    main_viscous_n_s_m: float = 600.0
    """Speed-proportional force of each main axis (N per m/s)."""
    sub_friction_n: float = 70.0
    """Constant force the sub axis needs."""
    sub_moment_share: float = 0.52
    """Share of the load's moment about the pivot P that reaches the sub-actuator (rest: links)."""
    sub_viscous_n_s_m: float = 600.0
    """Speed-proportional force of the sub axis (N per m/s)."""
    # Slip and lost steps.
    hold_margin: float = 0.05
    """Closed-loop reserve: up to (1 + margin) × available thrust the axis still follows."""
    slip_m_s_per_excess: float = 0.02
    """Back-drive speed per unit of load ratio above (1 + margin), in the direction of gravity."""
    max_slip_m_s: float = 0.05
    """Cap of the back-drive speed of an overloaded axis."""
    # Driver overload alarm (AZD: overload alarm after the detection time at peak torque).
    overload_alarm_s: float = 5.0
    """Time the load may stay ≥ 100 % before the driver trips its overload alarm (0x30)."""
    # Motion without excitation.
    descent_m_s: float = 0.003
    """Gravity descent of the main axes without excitation (no brakes): a few mm/s."""
    sub_descent_m_s: float = 0.0
    """Drift of the sub axis without excitation (power loss, de-energised)."""
    alarm_drop_m_s: float = 0.05
    """Speed at which a tripped sub axis lets the seat drop forward (sub length shrinking)."""
    stopper_margin_m: float = 0.005
    """Mechanical stoppers this far outside each stroke window."""
    # Thermal model: first-order lags towards a steady state set by power, excitation and load.
    driver_idle_rise_c: float = 3.0
    driver_energised_rise_c: float = 3.0
    driver_load_rise_c: float = 10.0
    """Driver steady-state rise per 100 % load."""
    driver_tau_s: float = 600.0
    cu_idle_rise_c: float = 3.0
    """Control unit rise above ambient when powered and idle (28 °C at 25 °C ambient)."""
    cu_energised_rise_c: float = 1.0
    cu_load_rise_c: float = 9.0
    """Control unit steady-state rise per 100 % mean axis load."""
    cu_tau_s: float = 1200.0
    # Feedback noise besides positions (SimulatedPlant noise_m).
    load_noise_pct: float = 0.5
    temp_noise_c: float = 0.05
    seat_load_noise_kg: float = 0.1


@dataclass
class _AxisState:
    """Mutable physics state of one axis (internal)."""

    counts: float
    commanded: int
    alarm: int | None = None
    overload_timer_s: float = 0.0
    ratio: float = 0.0
    temp_c: float = 25.0
    drift_m: float = 0.0
    drift_rate_m_s: float = 0.0
    stalled: bool = False

    @property
    def load_pct(self) -> float:
        return min(self.ratio, 3.0) * 100.0


@dataclass(frozen=True)
class _Scheduled:
    at_s: float
    seq: int
    kind: PlantFault
    params: dict[str, Any]


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear thrust curve in plain floats (zero beyond the last point)."""
    if x >= xs[-1]:
        return ys[-1] if x == xs[-1] else 0.0
    for i in range(1, len(xs)):
        if x <= xs[i]:
            f = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return ys[i - 1] + f * (ys[i] - ys[i - 1])
    return 0.0  # pragma: no cover


class SimulatedPlant(LifecycleBackend, PlantControl):
    """The simulated machine: a drive backend with its own virtual clock, and its console."""

    def __init__(
        self,
        *,
        seed: int = 0,
        seat_load_kg: float = 0.0,
        ambient_c: float = 25.0,
        noise_m: float = 2e-6,
        estop_cuts_power: bool = False,
        params: PlantParameters | None = None,
    ) -> None:
        super().__init__()
        self._rng = np.random.default_rng(seed)
        self._seat_load_kg = float(seat_load_kg)
        self.ambient_c = float(ambient_c)
        self.noise_m = float(noise_m)
        self.estop_cuts_power = estop_cuts_power
        self.params = params or PlantParameters()
        self._time_s = 0.0
        self._ticks = 0
        self._mains_ok = True
        self._estop = False
        self._comm_ok = True
        self._sub_stuck = False
        self._overheat_rate = 0.0
        self._overheat_c = 0.0
        self._cu_temp_c = self.ambient_c + self.params.cu_idle_rise_c
        self._axes: dict[Axis, _AxisState] = {}
        self._schedule: list[_Scheduled] = []
        self._schedule_lock = threading.Lock()  # inject() may come from another thread
        self._seq = 0
        self._nan_channel: str | None = None
        self._held: Feedback | None = None  # what a frozen or stale sensor keeps answering
        self._held_mode: str | None = None  # "frozen" (time moves on) or "stale" (all held)

    # --- DriveBackend hooks (LifecycleBackend checks the state first) ---------------------
    @property
    def time_s(self) -> float:
        """Virtual time: ticks written × control period."""
        return self._time_s

    def _on_configure(self, config: DriveConfig) -> None:
        """Place the axes at the start posture (seated by default)."""
        pulse = config.limits.pulse_m
        main_m, sub_m = config.start_lengths_m()
        p = self.params
        previous = self._config  # stored by the base once this hook returns
        if not self._axes or previous is None or previous.limits.pulse_m != pulse:
            # First configure: the machine is in its start posture. A later configure (after
            # close()) finds it where it was: the sensors are absolute.
            self._axes = {}
            for axis, length in ((Axis.LEFT, main_m), (Axis.RIGHT, main_m), (Axis.SUB, sub_m)):
                c = round(length / pulse)
                self._axes[axis] = _AxisState(
                    counts=float(c), commanded=c, temp_c=self.ambient_c + p.driver_idle_rise_c
                )
        self._pulse_m = pulse
        self._dt = config.limits.control_period_s
        self._main_lim: AxisLimits = config.limits.main
        self._sub_lim: AxisLimits = config.limits.sub
        g = config.geometry
        self._main_lo = (g.main_stroke.min_m - p.stopper_margin_m) / pulse
        self._main_hi = (g.main_stroke.max_m + p.stopper_margin_m) / pulse
        # The chord L_S degenerates at 0 (α_i = 60°): the sub stopper stays above it.
        sub_stop = max(g.sub_stroke.min_m - p.stopper_margin_m, 0.5 * g.sub_stroke.min_m)
        self._sub_lo = sub_stop / pulse
        self._sub_hi = (g.sub_stroke.max_m + p.stopper_margin_m) / pulse
        # The seat rests on the frame at the start posture: descent stops there.
        self._main_rest = max(self._main_lo, min(main_m / pulse, self._main_hi))
        self._a_driver = 1.0 - math.exp(-self._dt / p.driver_tau_s)
        self._a_cu = 1.0 - math.exp(-self._dt / p.cu_tau_s)
        # Geometry's derived values are properties computed on access: read them once here.
        self._arm_m = g.arm_length_m
        self._arm_ref = g.arm_reference_rad
        self._main_angle = ScalarKinematics(g).main_angle

    def _on_energise(self) -> None:
        """Excite the motors; they hold where they are (absolute sensor)."""
        self._require_link()
        if not self._drivers_powered():
            raise LifecycleError("energise(): the drivers have no main power")
        for axis, st in self._axes.items():
            if st.alarm is not None:
                raise DriverAlarm(axis, st.alarm, "alarm latched; reset_alarms() first")
        for st in self._axes.values():
            st.counts = float(round(st.counts))
            st.commanded = round(st.counts)
            st.overload_timer_s = 0.0

    def _on_de_energise(self) -> None:
        """Remove excitation (the base makes the transition); the seat may sink."""
        self._require_link()

    def _on_reset_alarms(self) -> None:
        """Clear latched alarms; the overload cause is gone once de-energised."""
        self._require_link()
        for st in self._axes.values():
            st.alarm = None
            st.overload_timer_s = 0.0

    def _on_write(self, command: TickCommand) -> None:
        """Advance one control period with these pulses; raises if the link is down."""
        self.begin_tick()
        comm_ok = self._comm_ok
        if not comm_ok:
            command = TickCommand.hold()
        self._step(command)
        if not comm_ok:
            raise CommunicationError("drivers not answering (simulated link loss)")

    def _on_read(self) -> Feedback:
        """Feedback at the present virtual time, with seeded sensor noise (and sensor faults)."""
        self._require_link()
        fb = self.sense()
        if self._held_mode is not None:
            if self._held is None:
                self._held = fb
            held = self._held
            return held if self._held_mode == "stale" else held._replace(time_s=fb.time_s)
        if self._nan_channel is not None:
            return _with_nan(fb, self._nan_channel)
        return fb

    def sense(self, *, noisy: bool = True) -> Feedback:
        """What the sensors show now, whatever the link (the emulator's view); draws noise."""
        if self._config is None:
            raise LifecycleError("sense() before configure()")
        p = self.params
        # Plain floats (tolist): numpy scalars would slow every consumer's per-tick arithmetic.
        noise: list[float] = self._rng.normal(size=11).tolist() if noisy else [0.0] * 11
        axes: list[AxisFeedback] = []
        for i, axis in enumerate((Axis.LEFT, Axis.RIGHT, Axis.SUB)):
            st = self._axes[axis]
            pos = st.counts * self._pulse_m + st.drift_m + self.noise_m * noise[i]
            load = max(0.0, st.load_pct + p.load_noise_pct * noise[3 + i]) if st.ratio else 0.0
            temp = st.temp_c + self._overheat_c + p.temp_noise_c * noise[6 + i]
            axes.append(AxisFeedback(pos, load, temp, st.alarm))
        return Feedback(
            time_s=self._time_s,
            left=axes[0],
            right=axes[1],
            sub=axes[2],
            control_unit_temp_c=self._cu_temp_c + self._overheat_c + p.temp_noise_c * noise[9],
            mains_ok=self._mains_ok,
            estop_pressed=self._estop,
            seat_load_kg=max(0.0, self._seat_load_kg + p.seat_load_noise_kg * noise[10]),
        )

    # --- interactive use and faults -------------------------------------------------------
    @property
    def seat_load_kg(self) -> float:
        """The load on the seat now (without sensor noise)."""
        return self._seat_load_kg

    def set_seat_load_kg(self, kg: float) -> None:
        """Put a load on the seat (a user or the paper's fixed weights); finite and ≥ 0 only."""
        if not 0.0 <= kg < math.inf:
            raise ValueError(f"seat load {kg} kg: expected a finite number ≥ 0")
        self._seat_load_kg = float(kg)

    def press_estop(self) -> None:
        """Press the emergency-stop button (cuts driver power if estop_cuts_power)."""
        self._estop = True
        if self.estop_cuts_power:
            self._drop_to_inactive()

    def release_estop(self) -> None:
        """Release the emergency-stop button; nothing restarts by itself."""
        self._estop = False

    def cut_power(self) -> None:
        """Lose mains: the drivers lose excitation at once (ACTIVE → INACTIVE), the seat sinks."""
        self._mains_ok = False
        self._drop_to_inactive()

    def restore_power(self) -> None:
        """Mains back: the drivers stay de-energised until energise() (no self-restart)."""
        self._mains_ok = True

    def inject(self, kind: PlantFault, at_s: float, **params: Any) -> None:
        """Schedule a fault at a virtual time (applied in the first tick ending after at_s)."""
        kind = PlantFault(kind)
        allowed = FAULT_PARAMETERS[kind]
        unknown = set(params) - set(allowed)
        if unknown:
            raise ValueError(
                f"{kind.value}: unknown parameter(s) {sorted(unknown)}; expected {sorted(allowed)}"
            )
        merged = {**allowed, **params}
        if kind is PlantFault.ENCODER_DRIFT:
            merged["axis"] = Axis(merged["axis"])
        if kind is PlantFault.NAN_FEEDBACK:
            merged["channel"] = _nan_channel(merged)
        with self._schedule_lock:
            self._seq += 1
            self._schedule.append(_Scheduled(float(at_s), self._seq, kind, merged))
            self._schedule.sort(key=lambda f: (f.at_s, f.seq))

    def begin_tick(self) -> None:
        """Apply the faults due in the tick about to run (write() does it; idempotent)."""
        if self._config is not None:
            self._apply_due_faults(self._time_s + self._dt)

    def pending_faults(self) -> list[tuple[PlantFault, float]]:
        """Faults scheduled but not yet applied, in order."""
        with self._schedule_lock:
            return [(f.kind, f.at_s) for f in self._schedule]

    # --- accessors for tests --------------------------------------------------------------
    def commanded_counts(self) -> dict[Axis, int]:
        """Integrated pulses per axis (absolute, in pulses), reset to the position on energise."""
        return {axis: st.commanded for axis, st in self._axes.items()}

    def true_positions(self) -> dict[Axis, float]:
        """True actuator lengths (m), without noise or encoder drift."""
        return {axis: st.counts * self._pulse_m for axis, st in self._axes.items()}

    def load_ratios(self) -> dict[Axis, float]:
        """Required force over available thrust per axis (1.0 = 100 % load), noise-free."""
        return {axis: st.ratio for axis, st in self._axes.items()}

    def alarms(self) -> dict[Axis, int | None]:
        """Latched driver alarm code per axis."""
        return {axis: st.alarm for axis, st in self._axes.items()}

    @property
    def mains_ok(self) -> bool:
        """Whether mains (driver main power) is on."""
        return self._mains_ok

    @property
    def estop_pressed(self) -> bool:
        """Whether the emergency-stop button is pressed."""
        return self._estop

    @property
    def comm_ok(self) -> bool:
        """Whether the driver link is up."""
        return self._comm_ok

    @property
    def drivers_powered(self) -> bool:
        """Whether the drivers have main power (mains on, not cut by the e-stop)."""
        return self._drivers_powered()

    def main_angle_rad(self) -> float:
        """Main-actuator angle α_i set by the sub-actuator chord (the branch above 60°)."""
        return self._main_angle(self._axes[Axis.SUB].counts * self._pulse_m)

    # --- physics --------------------------------------------------------------------------
    def _require_link(self) -> None:
        if not self._comm_ok:
            raise CommunicationError("drivers not answering (simulated link loss)")

    def _drivers_powered(self) -> bool:
        return self._mains_ok and not (self.estop_cuts_power and self._estop)

    def _apply_due_faults(self, until_s: float) -> None:
        if not self._schedule or self._schedule[0].at_s >= until_s - 1e-9:
            return
        with self._schedule_lock:
            due = [f for f in self._schedule if f.at_s < until_s - 1e-9]
            del self._schedule[: len(due)]
        for f in due:
            _FAULT_EFFECTS[f.kind](self, f.params)

    # What each fault does to the machine (the table _FAULT_EFFECTS below maps kinds to them).
    def _stall(self, axis: Axis) -> None:
        self._axes[axis].stalled = True

    def _stick_sub(self) -> None:
        self._sub_stuck = True

    def _set_link(self, ok: bool) -> None:
        self._comm_ok = ok

    def _start_overheat(self, rate_c_per_s: float) -> None:
        self._overheat_rate = rate_c_per_s

    def _start_drift(self, axis: Axis, rate_m_s: float) -> None:
        self._axes[axis].drift_rate_m_s = rate_m_s

    def _sensor_fault(self, mode: str | None, channel: str | None = None) -> None:
        """Freeze or stale the readings, or make one NaN; `mode=None` ends every sensor fault."""
        self._held = None
        self._held_mode = mode if mode in ("frozen", "stale") else None
        self._nan_channel = channel
        if mode is None and channel is None:  # feedback_return: the encoders read true again
            for st in self._axes.values():
                st.drift_m = st.drift_rate_m_s = 0.0

    def _free_stall(self) -> None:
        for axis in (Axis.LEFT, Axis.RIGHT):
            self._axes[axis].stalled = False
        self._sub_stuck = False

    def _step(self, command: TickCommand) -> None:
        """Advance the physics by one control period with these pulses."""
        p = self.params
        dt = self._dt
        pulse = self._pulse_m
        cfg = self.config
        weight = (self._seat_load_kg + cfg.seat_mass_kg) * GRAVITY_M_S2
        powered = self._drivers_powered()
        active = self.lifecycle is ACTIVE
        sub = self._axes[Axis.SUB]
        main_m = 0.5 * (self._axes[Axis.LEFT].counts + self._axes[Axis.RIGHT].counts) * pulse
        ai = self._main_angle(sub.counts * pulse)
        sin_ai = max(math.sin(ai), 0.2)
        half = 0.5 * (ai - self._arm_ref)
        sub_static = p.sub_friction_n + p.sub_moment_share * weight * main_m * math.cos(ai) / (
            self._arm_m * max(math.cos(half), 0.2)
        )
        main_static = p.main_friction_n + 0.5 * weight / sin_ai
        load_sum = 0.0
        excited_n = 0
        for axis, pulses in ((Axis.LEFT, command.left), (Axis.RIGHT, command.right)):
            st = self._axes[axis]
            self._move_axis(
                st,
                pulses,
                active,
                main_static,
                p.main_viscous_n_s_m,
                self._main_lim,
                self._main_lo,
                self._main_hi,
                p.descent_m_s,
                p.descent_m_s,
                self._main_rest,
                forced_full=st.stalled,
            )
        self._move_axis(
            sub,
            command.sub,
            active,
            sub_static,
            p.sub_viscous_n_s_m,
            self._sub_lim,
            self._sub_lo,
            self._sub_hi,
            p.sub_descent_m_s,
            p.alarm_drop_m_s,
            self._sub_lo,
            forced_full=self._sub_stuck,
        )
        # Thermal model and encoder drift.
        self._overheat_c += self._overheat_rate * dt
        for st in self._axes.values():
            excited = active and st.alarm is None
            ss = self.ambient_c + (p.driver_idle_rise_c if powered else 0.0)
            if excited:
                ss += p.driver_energised_rise_c + p.driver_load_rise_c * min(st.ratio, 2.0)
                load_sum += min(st.ratio, 2.0)
                excited_n += 1
            st.temp_c += (ss - st.temp_c) * self._a_driver
            st.drift_m += st.drift_rate_m_s * dt
        cu_ss = self.ambient_c + (p.cu_idle_rise_c if powered else 0.0)
        if excited_n:
            cu_ss += p.cu_energised_rise_c + p.cu_load_rise_c * load_sum / 3.0
        self._cu_temp_c += (cu_ss - self._cu_temp_c) * self._a_cu
        self._ticks += 1
        self._time_s = self._ticks * dt

    def _move_axis(
        self,
        st: _AxisState,
        pulses: int,
        active: bool,
        static_n: float,
        viscous: float,
        limits: AxisLimits,
        lo: float,
        hi: float,
        free_drift_m_s: float,
        alarm_drift_m_s: float,
        rest: float,
        *,
        forced_full: bool,
    ) -> None:
        p = self.params
        dt = self._dt
        pulse = self._pulse_m
        if not active or st.alarm is not None:
            # No excitation: pulses go nowhere; gravity moves the axis towards its rest.
            st.ratio = 0.0
            st.overload_timer_s = 0.0
            drift = (alarm_drift_m_s if st.alarm is not None else free_drift_m_s) * dt / pulse
            if drift and st.counts > rest:
                st.counts = max(rest, st.counts - drift)
            return
        st.commanded += pulses
        speed = abs(pulses) * pulse / dt
        thrust = (
            limits.holding_force_n
            if pulses == 0
            else _interp(speed, limits.thrust.speeds_m_s, limits.thrust.thrusts_n)
        )
        required = static_n + viscous * speed
        ratio = required / thrust if thrust > 0.0 else math.inf
        if forced_full:
            ratio = max(ratio, 1.0)
        if st.stalled:
            moved = 0.0
        elif ratio <= 1.0 + p.hold_margin:
            moved = float(pulses)
        else:
            moved = pulses / ratio if math.isfinite(ratio) else 0.0
            excess = min(ratio - 1.0 - p.hold_margin, 10.0)
            moved -= min(p.slip_m_s_per_excess * excess, p.max_slip_m_s) * dt / pulse
        new = st.counts + moved
        if new < lo or new > hi:
            new = min(max(new, lo), hi)
            ratio = max(ratio, 1.0)  # pressing on a mechanical stopper
        st.counts = new
        st.ratio = min(ratio, 10.0)
        if st.ratio >= 1.0:
            st.overload_timer_s += dt
            if st.overload_timer_s >= p.overload_alarm_s - 1e-9:
                st.alarm = ALARM_OVERLOAD
        else:
            st.overload_timer_s = 0.0


_NAN_CHANNELS = ("left", "right", "sub", "seat")


def _with_nan(fb: Feedback, channel: str) -> Feedback:
    """The reading with one channel NaN (an axis position, or the seat load)."""
    if channel == "seat":
        return fb._replace(seat_load_kg=math.nan)
    nan = fb.axis(Axis(channel))._replace(position_m=math.nan)
    if channel == "left":
        return fb._replace(left=nan)
    return fb._replace(right=nan) if channel == "right" else fb._replace(sub=nan)


def _nan_channel(kw: dict[str, Any]) -> str:
    channel = str(kw["channel"])
    if channel not in _NAN_CHANNELS:
        raise ValueError(f"nan_feedback: channel {channel!r}: expected one of {_NAN_CHANNELS}")
    return channel


_FaultEffect = Callable[[SimulatedPlant, dict[str, Any]], None]

_FAULT_EFFECTS: dict[PlantFault, _FaultEffect] = {
    PlantFault.STALL_LEFT: lambda p, _: p._stall(Axis.LEFT),
    PlantFault.STALL_RIGHT: lambda p, _: p._stall(Axis.RIGHT),
    PlantFault.SUB_STUCK_FULL_LOAD: lambda p, _: p._stick_sub(),
    PlantFault.POWER_LOSS: lambda p, _: p.cut_power(),
    PlantFault.POWER_RETURN: lambda p, _: p.restore_power(),
    PlantFault.COMM_LOSS: lambda p, _: p._set_link(False),
    PlantFault.COMM_RETURN: lambda p, _: p._set_link(True),
    PlantFault.OVERHEAT: lambda p, kw: p._start_overheat(float(kw["rate_c_per_s"])),
    PlantFault.SEAT_OVERLOAD: lambda p, kw: p.set_seat_load_kg(float(kw["kg"])),
    PlantFault.ESTOP_PRESS: lambda p, _: p.press_estop(),
    PlantFault.ESTOP_RELEASE: lambda p, _: p.release_estop(),
    PlantFault.ENCODER_DRIFT: lambda p, kw: p._start_drift(kw["axis"], float(kw["rate_m_s"])),
    PlantFault.NAN_FEEDBACK: lambda p, kw: p._sensor_fault(None, kw["channel"]),
    PlantFault.FROZEN_FEEDBACK: lambda p, _: p._sensor_fault("frozen"),
    PlantFault.STALE_FEEDBACK: lambda p, _: p._sensor_fault("stale"),
    PlantFault.FEEDBACK_RETURN: lambda p, _: p._sensor_fault(None),
    PlantFault.STALL_CLEAR: lambda p, _: p._free_stall(),
}
"""What each injectable fault does to the plant, given its merged parameters (FAULT_PARAMETERS)."""
