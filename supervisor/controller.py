"""The chart's controller: why a command is refused, the at-seat guard, each state's outputs.

`SequenceChart` asks its controller (`statechart.ChartController`) for a validator's reason
(`refuse_*`), the `at_seat` guard and, on entering a state, for that state's outputs: only
`stand` and `return` ever load a motion; the stop states interrupt the cycle, the e-stop and
`fault` schedule the de-energise; a reset clears the faults, re-arms the monitors and re-bases
the commanded counts. The controller works on its supervisor's state (the drive, the faults,
the statistics); the loop itself only streams what the entry actions loaded.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from device.drive.backend import DriveConfig, DriveError, Feedback, Lifecycle
from device.motion.feasibility import check_schedule
from device.motion.schedule import PulseSchedule
from supervisor.chart_names import EventId, StateId
from supervisor.faults import Detection, ResetPolicy, SafetyFunction
from supervisor.journal_sink import CycleGate
from supervisor.monitors.feedback import invalid_reading
from supervisor.motion import Motion, margins
from supervisor.recovery import (
    RecoveryError,
    RecoveryPlan,
    ResyncedPlan,
    plan_recovery,
    plan_resynced_recovery,
)

if TYPE_CHECKING:
    from supervisor.loop import Supervisor

RECOVER_HOLD_S = 0.2
"""Hold-to-run: each `recover` keeps the recovery motion going for at most this long."""

_SCHEDULE_REFUSALS = {"stroke": "STROKE_SCHEDULE", "singularity margin": "SINGULAR_SCHEDULE"}
"""The refusal code of each feasibility check (any other check: SCHEDULE_LIMIT)."""


class SequenceController:
    """Implements `ChartController` for one supervisor; keeps the refusals and transitions."""

    def __init__(self, sup: Supervisor) -> None:
        self.sup = sup
        self.refusals: list[tuple[float, str, str]] = []
        """(time, code, reason) of every refused start: the evidence of refusal campaigns."""
        self.transitions: list[tuple[float, StateId, EventId]] = []
        """(time, state entered, by which event) since the supervisor started."""
        self.recovery_plan: ResyncedPlan | None = None
        """The hold-to-run recovery `refuse_recover` planned (loaded on entering `recovering`)."""
        self.recovery_inspected = False
        """Whether the `recover` that started the recovery said the causes were inspected."""
        self._entry: dict[StateId, Callable[[EventId, str], None]] = {
            StateId.CONFIGURED: self._enter_configured,
            StateId.ENERGISED: self._enter_energised,
            StateId.STAND: self._enter_stand,
            StateId.HOLD: self._enter_hold,
            StateId.RETURNING: self._enter_returning,
            StateId.SEAT: self._enter_seat,
            StateId.READY: self._enter_ready,
            StateId.RECOVERING: self._enter_recovering,
            StateId.EMERGENCY_STOP: self._enter_emergency_stop,
            StateId.PROTECTIVE_STOP: self._enter_stop,
            StateId.POWER_LOSS_DESCENT: self._enter_stop,
            StateId.FAULT: self._enter_fault,
        }

    # ----------------------------------------------------------------- validators
    def refuse_configure(self) -> str | None:
        """A backend lacking a sensor that a safety function cannot work without (no e-stop
        input, no measured positions, …): the reasons, so it is never driven blind."""
        blind = self.sup.monitors.blind_reasons(self.sup.backend.absent_sensors)
        if blind:
            return "the backend lacks sensors the safety functions need: " + "; ".join(blind)
        return None

    def refuse_energise(self) -> str | None:
        """No latched fault, the e-stop released, mains present."""
        latched = self._latched_codes()
        if latched:
            return f"active faults: {latched} (reset first)"
        fb = self.sup.feedback
        if fb is not None and fb.estop_pressed:
            return "emergency-stop button pressed"
        if fb is not None and not fb.mains_ok:
            return "main power off"
        return None

    def refuse_stand(self) -> str | None:
        """SF-SEATLOAD (user present, not overloaded), no active fault, schedule re-checked."""
        sup = self.sup
        latched = self._latched_codes()
        if latched:
            return f"active faults: {latched}"
        fb = sup.feedback
        if fb is None:
            return "no feedback from the drives"
        problem = sup.monitors.seat.start_problem(fb)
        if problem is not None:
            self.refusal(*problem)
            return problem[1]
        if not self.at_seat():
            return "not at the seated start position"
        if isinstance(sup.journal, CycleGate) and (why := sup.journal.new_cycle_refusal()):
            self.refusal("JOURNAL_UNWRITABLE", why)  # records would be lost: no new cycle
            return why
        return self._check(sup.schedule(sup.speed))

    def refuse_return(self) -> str | None:
        """From hold: the reversed schedule re-checked; from ready: a slow return planned."""
        sup = self.sup
        if sup.machine.state_id is StateId.HOLD:
            return self._check(sup.schedule(sup.speed).reversed())
        try:
            self.plan_recovery()
        except RecoveryError as exc:
            self.refusal("SCHEDULE_LIMIT", str(exc))
            return str(exc)
        return None

    def refuse_reset(self, inspected: bool) -> str | None:
        """Every latched cause gone, locked faults inspected, the e-stop released."""
        sup = self.sup
        x = sup.inputs
        if x is None or sup.feedback is None:
            return "no feedback from the drives yet"
        bad = invalid_reading(sup.feedback)
        if bad is not None:
            return f"the {bad}: the positions cannot be trusted"
        alarm = self.clear_driver_alarms(allow_cycle=False)
        if alarm:
            return alarm
        for f in sup.active_faults:
            if f.reset_policy is ResetPolicy.INSPECTION and not inspected:
                return f"{f.code} ({f.safety_function}) is locked: reset with inspected=true"
            if inspected and f.safety_function is SafetyFunction.SYNC:
                continue  # only a motion takes the difference out: `recover` re-syncs first
            why = sup.monitors.cause_cleared(f, x)
            if why:
                return f"{f.code}: {why}"
        if sup.feedback.estop_pressed:
            return "emergency-stop button still pressed"
        return None

    def refuse_acknowledge(self, inspected: bool) -> str | None:
        """Power back, absolute positions re-read and agreeing (or inspected)."""
        sup = self.sup
        fb = sup.feedback
        if fb is None or not sup.comm_ok:
            return "no feedback from the drives yet"
        if not fb.mains_ok:
            return "main power still off"
        disagree = sup.monitors.power.agreement_problem(fb)
        if disagree and not inspected:
            self.refusal("POWER_RETURN_DISAGREE", disagree)
            return disagree + ": inspect, then acknowledge with inspected=true"
        why = self._other_faults_problem(inspected)
        if why:
            return why
        if fb.estop_pressed:
            return "emergency-stop button pressed"
        return None

    def refuse_recover(self, inspected: bool) -> str | None:
        """The hold-to-run recovery: drives able to move, locked faults inspected, a safe path.

        Driver alarms are cleared first (de-energise, alarm reset, energise: their cause must be
        gone, or the alarm stays and the recovery is refused); then the path is planned from the
        positions read after that, re-synchronising left and right before the slow return.
        """
        sup = self.sup
        why = self._inputs_problem()
        if why:
            return why
        for f in sup.active_faults:
            if f.reset_policy is ResetPolicy.INSPECTION and not inspected:
                return f"{f.code} ({f.safety_function}) is locked: recover with inspected=true"
        alarm = self.clear_driver_alarms(allow_cycle=True)
        if alarm:
            return alarm
        if sup.backend.lifecycle is not Lifecycle.ACTIVE:
            return "the drives are not energised: de_energise, reset and energise first"
        try:
            self.recovery_plan = self.plan_resynced()
        except RecoveryError as exc:
            self.refusal("SCHEDULE_LIMIT", str(exc))
            return str(exc)
        self.recovery_inspected = inspected
        return None

    def _inputs_problem(self) -> str | None:
        """Before a recovery motion: valid feedback, the e-stop released, mains on."""
        sup = self.sup
        fb = sup.feedback
        if fb is None or not sup.comm_ok:
            return "no feedback from the drives"
        bad = invalid_reading(fb)
        if bad is not None:
            return f"the {bad}: the positions cannot be trusted"
        if not sup.monitors.feedback.valid:
            return f"feedback not valid: {sup.monitors.feedback.problem}"
        if fb.estop_pressed:
            return "emergency-stop button pressed"
        if not fb.mains_ok:
            return "main power off"
        return None

    def recovery_clear(self) -> bool:
        """At the seat, and every active fault's cause gone (locked ones inspected at `recover`)."""
        sup = self.sup
        x = sup.inputs
        if x is None or not self.at_seat():
            return False
        for f in sup.active_faults:
            if f.reset_policy is ResetPolicy.INSPECTION and not self.recovery_inspected:
                return False
            if sup.monitors.cause_cleared(f, x):
                return False
        return True

    def clear_driver_alarms(self, *, allow_cycle: bool) -> str | None:
        """Reset latched driver alarms whose cause is gone; the reason when one stays.

        With the drives de-energised the alarm reset is sent at once. Energised (a protective
        stop), `allow_cycle` lets the recovery de-energise, reset and energise again within the
        call; a reset is told to de-energise first (or to hold `recover`).
        """
        sup = self.sup
        fb = sup.feedback
        if fb is None:
            return None
        alarmed = [
            (n, a.alarm_code)
            for n, a in (("left", fb.left), ("right", fb.right), ("sub", fb.sub))
            if a.alarm_code is not None
        ]
        if not alarmed:
            return None
        b = sup.backend
        active = b.lifecycle is Lifecycle.ACTIVE
        if active and not allow_cycle:
            name, code = alarmed[0]
            return (
                f"{name} driver in alarm 0x{code:02X}: hold `recover` (it clears the alarm), "
                "or de_energise, then reset"
            )
        try:
            if active:
                b.de_energise()
            b.reset_alarms()
            if active:
                b.energise()
            fb = sup.feedback = b.read()
        except DriveError as exc:
            return f"driver alarm reset failed: {exc}"
        if sup.inputs is not None:
            sup.inputs.feedback = fb
        for name, a in (("left", fb.left), ("right", fb.right), ("sub", fb.sub)):
            if a.alarm_code is not None:
                return f"{name} driver alarm 0x{a.alarm_code:02X} does not clear: its cause remains"
        return None

    def _other_faults_problem(self, inspected: bool) -> str | None:
        """Acknowledge: any active fault besides the power loss must be cleared (or inspected)."""
        sup = self.sup
        x = sup.inputs
        for f in sup.active_faults:
            if f.safety_function is SafetyFunction.POWERLOSS:
                continue
            if f.reset_policy is ResetPolicy.INSPECTION and not inspected:
                return f"{f.code} is locked: acknowledge with inspected=true"
            why = sup.monitors.cause_cleared(f, x) if x is not None else "no feedback"
            if why:
                return f"{f.code}: {why}"
        return None

    def _latched_codes(self) -> str:
        """The codes of the latched active faults, comma-separated ("" when none)."""
        return ", ".join(f.code for f in self.sup.active_faults if f.latches)

    def _check(self, schedule: PulseSchedule) -> str | None:
        """Re-check a schedule against the planner's limits; refusal reason or None."""
        sup = self.sup
        v = check_schedule(schedule, sup.geometry, sup.limits).first
        if v is None:
            return None
        reason = f"schedule refused before motion: {v.message}"
        self.refusal(_SCHEDULE_REFUSALS.get(v.check, "SCHEDULE_LIMIT"), reason)
        return reason

    def refusal(self, code: str, reason: str) -> None:
        """Record a refused start (code and reason) at the current time."""
        self.refusals.append((self.sup.now_s, code, reason))

    # ----------------------------------------------------------------- guard
    def at_seat(self) -> bool:
        """Both main axes and the sub axis within `at_seat_mm` of the seated start."""
        sup = self.sup
        fb = sup.feedback
        tol = sup.settings.sequence.at_seat_mm / 1000.0
        main, sub = sup.seat_counts[0] * sup.pulse_m, sup.seat_counts[1] * sup.pulse_m
        if fb is None:
            return False
        return (
            abs(fb.left.position_m - main) <= tol
            and abs(fb.right.position_m - main) <= tol
            and abs(fb.sub.position_m - sub) <= tol
        )

    # ----------------------------------------------------------------- entry actions
    def on_state(self, state: StateId, event: EventId, source: str) -> None:
        """Entry actions: the outputs of each state (only stand/return ever load a motion)."""
        sup = self.sup
        sup.motion = None
        self.transitions.append((sup.now_s, state, event))
        action = self._entry.get(state)
        if action is not None:
            action(event, source)
        if event == EventId.RESET or (event == EventId.RECOVERED and state is StateId.SEAT):
            sup.latch.active.clear()
            sup.monitors.rearm()
            self.rebase()

    def _enter_configured(self, event: EventId, source: str) -> None:
        b = self.sup.backend
        if b.lifecycle is Lifecycle.UNCONFIGURED:
            self.configure_backend()
        elif b.lifecycle is Lifecycle.ACTIVE:
            b.de_energise()
        self.sup.deenergise_at_s = None

    def _enter_energised(self, event: EventId, source: str) -> None:
        self.energise_backend()
        self.sup.pending_rebase = True

    def _enter_stand(self, event: EventId, source: str) -> None:
        sup = self.sup
        sup.motion = Motion.of_schedule(sup.schedule(sup.speed), "stand")
        sup.statistics.start_cycle(sup.now_s)

    def _enter_hold(self, event: EventId, source: str) -> None:
        sup = self.sup
        sup.hold_until_s = sup.now_s + sup.settings.sequence.hold_s

    def _enter_returning(self, event: EventId, source: str) -> None:
        sup = self.sup
        if source == StateId.HOLD:
            sup.motion = Motion.of_schedule(sup.schedule(sup.speed).reversed(), "return")
        else:
            plan = self.plan_recovery()
            sup.motion = Motion(plan.left, plan.right, plan.sub, "recovery", margins(plan.schedule))

    def _enter_seat(self, event: EventId, source: str) -> None:
        if event == EventId.BOTTOM_REACHED:
            self.finish_cycle(completed=True)

    def _enter_ready(self, event: EventId, source: str) -> None:
        if event != EventId.ACKNOWLEDGE:
            return
        sup = self.sup
        if sup.backend.lifecycle is Lifecycle.UNCONFIGURED:
            self.configure_backend()
        self.energise_backend()
        self.rebase()
        sup.latch.active.clear()

    def _enter_recovering(self, event: EventId, source: str) -> None:
        """The recovery motion planned by the validator, from the positions it was planned on."""
        sup = self.sup
        plan = self.recovery_plan
        if plan is None:  # the validator always plans one; never move without it
            raise RecoveryError("recovering without a plan")
        self.recovery_plan = None
        self.rebase()
        outside = set(sup.monitors.stroke.outside)
        sup.monitors.rearm()
        # an axis the stop left outside its window is on its way back in: SF-STROKE trips again
        # only on a new excursion (the plan's phase 0 moves it inward)
        sup.monitors.stroke.outside |= outside
        sup.monitors.sync.start_recovery()
        sup.motion = Motion(plan.left, plan.right, plan.sub, "recovery", plan.margins_deg)
        sup.recover_until_s = sup.now_s + RECOVER_HOLD_S

    def _enter_emergency_stop(self, event: EventId, source: str) -> None:
        sup = self.sup
        sup.deenergise_at_s = sup.now_s + sup.settings.estop.deenergise_after_s
        self.finish_cycle(completed=False)

    def _enter_stop(self, event: EventId, source: str) -> None:
        self.finish_cycle(completed=False)

    def _enter_fault(self, event: EventId, source: str) -> None:
        sup = self.sup
        self.finish_cycle(completed=False)
        machine = getattr(sup, "machine", None)
        err = machine.last_error if machine is not None else None
        sup.latch.latch(
            Detection("SOFTWARE_ERROR", f"supervisor error: {err!r}", 0.0, 0.0),
            send_edge=False,
        )
        sup.deenergise_at_s = sup.now_s

    # ----------------------------------------------------------------- the drive and the plan
    def configure_backend(self) -> None:
        """UNCONFIGURED → INACTIVE with this supervisor's machine."""
        sup = self.sup
        sup.backend.configure(DriveConfig(sup.geometry, sup.limits, seat_mass_kg=sup.seat_mass_kg))
        for note in sup.monitors.absent_notes(sup.backend.absent_sensors):
            sup.latch.latch(Detection("SENSOR_ABSENT", note, 0.0, 0.0), send_edge=False)

    def energise_backend(self) -> None:
        """INACTIVE → ACTIVE, driver alarms reset first (their causes were checked already)."""
        b = self.sup.backend
        if b.lifecycle is Lifecycle.INACTIVE:
            b.reset_alarms()
            b.energise()

    def counts(self, fb: Feedback) -> tuple[int, int, int]:
        """The fed-back (left, right, sub) positions in pulses."""
        p = self.sup.pulse_m
        return (
            round(fb.left.position_m / p),
            round(fb.right.position_m / p),
            round(fb.sub.position_m / p),
        )

    def plan_recovery(self) -> RecoveryPlan:
        """The slow return to the seat from the positions read last (RecoveryError if none)."""
        sup = self.sup
        fb = sup.feedback
        if fb is None:
            raise RecoveryError("no feedback to plan the slow return from")
        bad = invalid_reading(fb)
        if bad is not None:
            raise RecoveryError(f"the {bad}: no path can be planned")
        return plan_recovery(
            self.counts(fb),
            sup.seat_counts,
            sup.geometry,
            sup.limits,
            sup.settings.power_loss.slow_return_mm_s / 1000.0,
        )

    def plan_resynced(self) -> ResyncedPlan:
        """The hold-to-run recovery from the positions read last: re-sync, then to the seat."""
        sup = self.sup
        fb = sup.feedback
        if fb is None:
            raise RecoveryError("no feedback to plan the recovery from")
        return plan_resynced_recovery(
            self.counts(fb),
            sup.seat_counts,
            sup.geometry,
            sup.limits,
            sup.settings.power_loss.slow_return_mm_s / 1000.0,
        )

    def rebase(self) -> None:
        """Commanded counts := the absolute positions just read (AZD: battery-free encoder)."""
        fb = self.sup.feedback
        if fb is None or invalid_reading(fb) is not None:
            return  # never re-base on a reading SF-FEEDBACK rejects
        self.sup.cmd = list(self.counts(fb))

    # ----------------------------------------------------------------- the cycle's record
    def finish_cycle(self, *, completed: bool) -> None:
        """Close the cycle under way (if any), completed or interrupted, and journal it."""
        sup = self.sup
        fb = sup.feedback
        rec = sup.statistics.finish_cycle(
            sup.now_s,
            speed=sup.speed,
            # a cycle runs only with a seat load cell (SF-SEATLOAD refuses configure without)
            load_kg=fb.seat_load_kg or 0.0 if fb else 0.0,
            completed=completed,
        )
        if rec is not None and sup.journal is not None:
            sup.journal.cycle(rec)

    def state_at(self, t: float) -> StateId:
        """The leaf state the machine was in at time t (from the transition log)."""
        state = StateId.UNCONFIGURED
        for at, name, _ in self.transitions:
            if at > t + 1e-9:
                break
            state = name
        return state
