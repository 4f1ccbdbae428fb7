"""The 100 Hz control loop: read feedback, run the monitors, send edges, stream pulses.

Each tick, in this order: read the drives, run the eleven monitors (SF-FEEDBACK first), latch
faults and send their edges to the state machine, apply queued operator commands, then write
this tick's pulses — zero unless the machine is in `stand` or `return`. A stop detected in a
tick therefore zeroes the pulses written in that same tick. Real-time mode schedules ticks on
absolute `time.monotonic_ns` deadlines and counts misses; virtual mode (the simulated plant)
runs as fast as the CPU allows. The loop is the machine's only owner: other threads submit
commands.

`Supervisor` keeps the tick, the clocks and the state they share; its other jobs are
components, each in its module: the chart's controller (`controller`), the command queue and
its handler (`commands`), the simulator console (`console`), fault latching (`reactions`), run
statistics (`statistics`), stop traces (`traces`) and the snapshot builder (`snapshot`).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import math
import threading
import time
from collections.abc import Callable
from enum import Enum
from typing import Any

from statemachine.exceptions import TransitionNotAllowed

from device.drive.backend import (
    Axis,
    CommunicationError,
    DriveBackend,
    DriveError,
    DriverAlarm,
    Feedback,
    Lifecycle,
    LifecycleError,
    TickCommand,
)
from device.drive.plant_control import PlantControl
from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits
from device.motion.reference import reference_trajectory
from device.motion.schedule import PulseSchedule, build_schedule
from device.motion.trajectory import JointTrajectory
from supervisor.blackbox import BlackBox
from supervisor.chart_names import MOTION_STATES, EventId, StateId
from supervisor.commands import CommandHandler, CommandQueue, Reply
from supervisor.config import SupervisorSettings
from supervisor.console import PlantConsole
from supervisor.controller import SequenceController
from supervisor.faults import Detection, Fault
from supervisor.journal_sink import JournalSink
from supervisor.monitors import Phase, SafetyMonitors, TickInputs
from supervisor.motion import Motion
from supervisor.protocol import Snapshot
from supervisor.reactions import FaultLatch
from supervisor.snapshot import SnapshotBuilder
from supervisor.statechart import SequenceChart
from supervisor.statistics import CycleRecord, LoopStats, Statistics
from supervisor.traces import StopTraces

# module-level aliases: the tick compares against these (a member looked up on its Enum class
# goes through EnumType.__getattr__ on CPython 3.11: 0.3–1 µs, a module constant a dict read)
_DRIVE_UNCONFIGURED = Lifecycle.UNCONFIGURED
_DRIVE_ACTIVE = Lifecycle.ACTIVE
_STILL = Phase.STILL
_OFF = Phase.OFF
_UNCONFIGURED = StateId.UNCONFIGURED
_ENERGISED = StateId.ENERGISED
_STAND = StateId.STAND
_HOLD_STATE = StateId.HOLD
_DESCENT = StateId.POWER_LOSS_DESCENT
_RECOVERING = StateId.RECOVERING
_FAULT = StateId.FAULT
_PHASES: dict[StateId, Phase] = {
    StateId.STAND: Phase.MOVING,
    StateId.RETURNING: Phase.MOVING,
    StateId.RECOVERING: Phase.MOVING,
    StateId.HOLD: Phase.HOLD,
    StateId.POWER_LOSS_DESCENT: Phase.DESCENT,
}
"""The monitors' phase of the states that fix it (the others: STILL when energised, else OFF)."""
_HOLD = TickCommand.hold()
_END_EDGE: dict[StateId, EventId] = {
    StateId.STAND: EventId.TOP_REACHED,
    StateId.RETURNING: EventId.BOTTOM_REACHED,
    StateId.RECOVERING: EventId.RECOVERED,
}
"""The edge the loop sends when a motion state has written its last pulse."""


class ClockMode(Enum):
    """Real-time (absolute deadlines) or virtual (as fast as possible, simulated plant)."""

    REALTIME = "realtime"
    VIRTUAL = "virtual"


class Supervisor:
    """Runs the sequence on one drive backend; the single owner of the state machine."""

    def __init__(
        self,
        backend: DriveBackend,
        *,
        geometry: Geometry | None = None,
        limits: ActuatorLimits | None = None,
        settings: SupervisorSettings | None = None,
        trajectory: JointTrajectory | None = None,
        clock: ClockMode = ClockMode.VIRTUAL,
        journal: JournalSink | None = None,
        seat_mass_kg: float = 5.0,
        plant: PlantControl | None = None,
        publish_every: int | None = 5,
    ) -> None:
        self.backend = backend
        self.geometry = geometry or Geometry()
        self.limits = limits or ActuatorLimits()
        self.settings = settings or SupervisorSettings()
        self.trajectory = trajectory or reference_trajectory()
        self.clock = clock
        self.journal = journal
        self.seat_mass_kg = seat_mass_kg
        self.plant = plant
        self.publish_every = publish_every
        self.period_s = self.limits.control_period_s
        self.pulse_m = self.limits.pulse_m
        self.monitors = SafetyMonitors(self.settings, self.geometry, self.limits)
        self.feedback_monitor = self.monitors.feedback
        self.blackbox = BlackBox(self.settings.blackbox_s, self.period_s, self.pulse_m)
        self.speed = self.settings.sequence.speed
        self._schedules: dict[int, PulseSchedule] = {}
        seated = self.schedule(self.speed)
        self.seat_counts = (seated.main_start_count, seated.sub_start_count)
        # the drive as the loop knows it: commanded (integrated) pulse counts, the last read
        self.cmd = [seated.main_start_count, seated.main_start_count, seated.sub_start_count]
        self.motion: Motion | None = None
        self.feedback: Feedback | None = None
        self.comm_ok = True
        self.inputs: TickInputs | None = None
        self.pulses_written = 0  # every pulse ever written, all axes (for tests and evidence)
        # the clocks
        self.tick_index = 0
        self.now_s = 0.0
        self.healthy = True
        self.last_tick_monotonic = time.monotonic()
        self._next_temp_s = 0.0
        # timers and flags the entry actions set, the tick acts on
        self.pending_rebase = False
        self.deenergise_at_s: float | None = None
        self.hold_until_s: float | None = None
        self.recover_until_s = 0.0
        """Hold-to-run: the recovery motion streams only until then (each `recover` extends it)."""
        # the jobs
        self.statistics = Statistics()
        self.traces = StopTraces()
        self.latch = FaultLatch(self)
        self.console = PlantConsole(plant)
        self.handler = CommandHandler(self)
        self.commands = CommandQueue(self.handler.execute)
        self.snapshots = SnapshotBuilder()
        self.seq = 0
        self.controller = SequenceController(self)
        self.machine = SequenceChart(self.controller)
        self.latest_snapshot: Snapshot  # swapped in by publish(), every `publish_every` ticks
        self.publish()

    @property
    def simulated(self) -> bool:
        """Whether a simulated plant is behind the backend (its console commands work)."""
        return self.plant is not None

    # ----------------------------------------------------------------- what the jobs hold
    @property
    def fault_log(self) -> list[Fault]:
        """Every fault and warning latched since the start, oldest first."""
        return self.latch.log

    @property
    def active_faults(self) -> list[Fault]:
        """The latched faults a reset (or an acknowledge) has not cleared yet."""
        return self.latch.active

    @property
    def warnings(self) -> list[Fault]:
        """The latest warnings (they never latch)."""
        return self.latch.warnings

    @property
    def refusals(self) -> list[tuple[float, str, str]]:
        """(time, code, reason) of every refused start."""
        return self.controller.refusals

    @property
    def transitions(self) -> list[tuple[float, StateId, EventId]]:
        """(time, state entered, event) of every transition."""
        return self.controller.transitions

    @property
    def stats(self) -> LoopStats:
        """Counters and peaks over the run."""
        return self.statistics.stats

    @property
    def cycles(self) -> list[CycleRecord]:
        """Every cycle, completed or interrupted."""
        return self.statistics.cycles

    @property
    def cycles_completed(self) -> int:
        """Cycles that ended back on the seat."""
        return self.statistics.cycles_completed

    def at_seat(self) -> bool:
        """Both main axes and the sub axis within `at_seat_mm` of the seated start."""
        return self.controller.at_seat()

    def state_at(self, t: float) -> StateId:
        """The leaf state the machine was in at time t (from the transition log)."""
        return self.controller.state_at(t)

    # ----------------------------------------------------------------- schedules
    def schedule(self, speed: int) -> PulseSchedule:
        """The stand schedule at a speed setting (built once, from the same device code)."""
        sched = self._schedules.get(speed)
        if sched is None:
            sched = build_schedule(self.trajectory, self.geometry, self.limits, speed)
            self._schedules[speed] = sched
        return sched

    # ----------------------------------------------------------------- commands and edges
    def submit(self, command: str, **args: Any) -> concurrent.futures.Future[Reply]:
        """Thread-safe: queue a command for the next tick; the future gets the Reply."""
        return self.commands.submit(command, **args)

    def execute(self, command: str, **args: Any) -> Reply:
        """Apply a command now (only from the loop's own thread, e.g. a simulation driver)."""
        return self.handler.execute(command, **args)

    def send_edge(self, event: EventId, **kwargs: Any) -> bool:
        """Send one of the loop's own edges; False when the state has no such transition."""
        try:
            self.machine.send(event, **kwargs)
        except TransitionNotAllowed:
            return False
        return True

    # ----------------------------------------------------------------- the tick
    def tick(self, deadline_missed: bool = False) -> None:
        """One control period: read, monitor, react, apply commands, write."""
        t0 = time.perf_counter_ns()
        try:
            self._tick(deadline_missed)
        except Exception as exc:  # never leave the drives streaming after an error
            self._after_error(exc)
        pe = self.publish_every
        if pe is not None and self.tick_index % pe == 0:
            self.publish()
        st = self.statistics.stats
        dt = time.perf_counter_ns() - t0
        if dt > st.max_tick_ns:
            st.max_tick_ns = dt
        self.tick_index += 1
        st.ticks += 1
        self.last_tick_monotonic = time.monotonic()

    def _after_error(self, exc: Exception) -> None:
        """An exception in the tick: to `fault` (or latch it there), and hold every axis."""
        self.machine.last_error = exc
        if not self.send_edge(EventId.ERROR_EXECUTION):
            self.latch.latch(
                Detection("SOFTWARE_ERROR", f"supervisor error: {exc!r}", 0.0, 0.0),
                send_edge=False,
            )
        self.motion = None
        self._safe_write(_HOLD)

    def _tick(self, deadline_missed: bool) -> None:
        fb = self._read()
        if fb is not None:
            self.feedback = fb
            self.now_s = fb.time_s
        else:  # one period on (0 on the very first tick)
            self.now_s = self.now_s + self.period_s if self.tick_index else 0.0
        machine = self.machine
        leaf = machine.state_id
        if self.pending_rebase and fb is not None:
            leaf = self._positions_read(leaf)
        x = self.inputs = self._tick_inputs(fb, leaf, deadline_missed)
        for d in self.monitors.check(x):
            self.latch.latch(d)
        # state-driven edges
        if machine.state_id is _DESCENT and fb is not None and fb.mains_ok:
            self.send_edge(EventId.POWER_BACK)
        self.commands.drain()
        cmd, leaf = self._next_command(machine.state_id)
        if self.deenergise_at_s is not None:
            self._deenergise_when_due()
        self._write(cmd, leaf)
        if fb is not None:
            self._record(fb, leaf)
        self.healthy = self.feedback_monitor.problem is None and machine.state_id is not _FAULT

    def _read(self) -> Feedback | None:
        b = self.backend
        if b.lifecycle is _DRIVE_UNCONFIGURED:
            self.comm_ok = True
            return None
        try:
            fb = b.read()
        except CommunicationError:
            self.comm_ok = False
            return None
        except DriverAlarm as exc:
            self.comm_ok = True
            self.latch.latch(
                Detection("DRIVER_ALARM", str(exc), float(exc.code), 0.0, exc.axis.value)
            )
            return None
        except LifecycleError:
            self.comm_ok = True
            return None
        self.comm_ok = True
        return fb

    def _positions_read(self, leaf: StateId) -> StateId:
        """The first read after energising: re-base the counts, then `verified` (at seat?)."""
        self.pending_rebase = False
        self.controller.rebase()
        if leaf is _ENERGISED:
            self.send_edge(EventId.VERIFIED)
            leaf = self.machine.state_id
        return leaf

    def _phase(self, leaf: StateId) -> Phase:
        phase = _PHASES.get(leaf)
        if phase is not None:
            return phase
        if self.backend.lifecycle is _DRIVE_ACTIVE and leaf is not _UNCONFIGURED:
            return _STILL
        return _OFF

    def _tick_inputs(self, fb: Feedback | None, leaf: StateId, deadline_missed: bool) -> TickInputs:
        """What the monitors see this tick: feedback, commanded positions and speeds, the plan."""
        c = self.cmd
        p = self.pulse_m
        m = self.motion
        planned = math.nan
        main_speed = sub_speed = 0.0
        if m is not None:
            if m.margins_deg:
                # N + 1 boundaries: the posture now is the boundary before the next step
                planned = m.margins_deg[min(m.index, len(m.margins_deg) - 1)]
            if m.index < m.steps:
                main_speed = abs(m.left_list[m.index]) * p / self.period_s
                sub_speed = abs(m.sub_list[m.index]) * p / self.period_s
        return TickInputs(
            self.tick_index,
            self.now_s,
            self.period_s,
            self._phase(leaf),
            fb,
            c[0] * p,
            c[1] * p,
            c[2] * p,
            main_speed,
            sub_speed,
            self.comm_ok,
            deadline_missed,
            planned,
            leaf is _RECOVERING,
        )

    def _next_command(self, leaf: StateId) -> tuple[TickCommand, StateId]:
        """This tick's pulses: only stand and return stream; every other state writes zero."""
        m = self.motion
        if leaf not in MOTION_STATES or m is None:
            return _HOLD, leaf
        if m.index >= m.steps:
            self.send_edge(_END_EDGE[leaf])
            return _HOLD, self.machine.state_id
        if leaf is _RECOVERING and self.now_s >= self.recover_until_s - 1e-9:
            return _HOLD, leaf  # hold-to-run: no `recover` for 200 ms, so nothing moves
        cmd = m.commands[m.index]
        m.index += 1
        return cmd, leaf

    def _deenergise_when_due(self) -> None:
        """The e-stop's (or the fault's) delayed removal of the excitation."""
        at = self.deenergise_at_s
        if at is None or self.now_s < at - 1e-9:
            return
        self.deenergise_at_s = None
        if self.backend.lifecycle is Lifecycle.ACTIVE:
            with contextlib.suppress(DriveError):
                self.backend.de_energise()

    def _safe_write(self, cmd: TickCommand) -> None:
        try:
            if self.backend.lifecycle is not Lifecycle.UNCONFIGURED:
                self.backend.write(cmd)
        except DriveError:
            pass

    def _write(self, cmd: TickCommand, leaf: StateId) -> None:
        moving = cmd.left or cmd.right or cmd.sub
        b = self.backend
        if b.lifecycle is _DRIVE_UNCONFIGURED:
            return
        try:
            b.write(cmd)
        except CommunicationError:
            self.comm_ok = False
        except LifecycleError:
            if moving:
                raise
        else:
            if moving:
                c = self.cmd
                c[0] += cmd.left
                c[1] += cmd.right
                c[2] += cmd.sub
        n = abs(cmd.left) + abs(cmd.right) + abs(cmd.sub)
        self.pulses_written += n
        if self.traces:
            self.traces.note_pulses(n, self.now_s, self.tick_index)
        if self.hold_until_s is not None and leaf is not _HOLD_STATE:
            self.hold_until_s = None

    def _record(self, fb: Feedback, leaf: StateId) -> None:
        """What this tick's feedback feeds: the black box, the statistics, traces, journal."""
        self.blackbox.record(self.now_s, leaf, self.cmd, fb, self.comm_ok)
        self.statistics.observe(fb, leaf)
        if self.traces:
            self.traces.note_positions(
                self._true_positions, fb.left.position_m, fb.right.position_m, fb.sub.position_m
            )
        if self.journal is not None and self.now_s >= self._next_temp_s:
            self._next_temp_s = self.now_s + 10.0
            self.journal.temperature(self.now_s, fb)

    def _true_positions(self, left: float, right: float, sub: float) -> tuple[float, float, float]:
        """Physical positions for travel-after-stop: the plant's truth when simulated."""
        plant = self.plant
        if plant is None:
            return (left, right, sub)
        tp = plant.true_positions()
        return (tp[Axis.LEFT], tp[Axis.RIGHT], tp[Axis.SUB])

    # ----------------------------------------------------------------- snapshots
    def publish(self) -> None:
        """Build a snapshot and swap it in (readers take the reference; never mutated)."""
        self.seq += 1
        self.latest_snapshot = self.snapshots.build(self, self.seq)

    def snapshot(self) -> Snapshot:
        """The state of the supervisor now, as the daemon streams it (docs/daemon.md)."""
        return self.snapshots.build(self, self.seq)

    # ----------------------------------------------------------------- running
    def run_virtual(self, until: Callable[[Supervisor], bool], max_ticks: int) -> int:
        """Tick as fast as possible until `until(self)` or `max_ticks`; returns ticks run."""
        budget_ns = int(self.period_s * 1e9)
        n = 0
        while n < max_ticks and not until(self):
            t0 = time.perf_counter_ns()
            self.tick()
            if time.perf_counter_ns() - t0 > budget_ns:
                self.statistics.stats.deadline_misses += 1
            n += 1
        return n

    def run_realtime(self, stop: threading.Event, time_scale: float = 1.0) -> None:
        """Tick on absolute deadlines (monotonic_ns) until `stop` is set; counts misses.

        `time_scale` > 1 (simulated plants only) runs the plant's time faster than the wall
        clock: the deadlines are period / time_scale apart.
        """
        period_ns = int(self.period_s * 1e9 / time_scale)
        next_ns = time.monotonic_ns()
        missed = False
        while not stop.is_set():
            self.tick(deadline_missed=missed)
            next_ns += period_ns
            now = time.monotonic_ns()
            missed = now > next_ns
            if missed:
                self.statistics.stats.deadline_misses += 1
                behind = (now - next_ns) // period_ns
                next_ns += behind * period_ns  # skip, never burst to catch up
            else:
                time.sleep((next_ns - now) / 1e9)
            if missed:
                self.healthy = False
        self._safe_write(_HOLD)
