"""Verification campaigns: for every safety function, faults injected at random times and states.

Each campaign runs the supervisor against the simulated plant in virtual time, checks the
reaction against pass criteria derived from the settings (detection within the function's
filter time, the stop commanded in the detection tick, no pulses after it, no travel beyond
what the stop category allows, a safe end state) and writes one evidence record per safety
function, stamped with the software version and the configuration hash (schema in
docs/daemon.md).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from device.model.geometry import Geometry, StrokeWindow
from device.motion.reference import reference_trajectory
from device.motion.trajectory import JointTrajectory
from supervisor.blackbox import TelemetrySample
from supervisor.chart_names import MOTION_STATES, StateId
from supervisor.config import SupervisorSettings
from supervisor.faults import Fault, SafetyFunction
from supervisor.injection import Injection
from supervisor.loop import ClockMode, Supervisor
from supervisor.simulate import Scenario, SimulationRequest, left_state
from supervisor.traces import CONTROLLED_RETURN, StopTrace
from supervisor.verify_recovery import recovery_campaign
from supervisor.version import software_version

SCHEMA = "riseguard.verify/1"
PLANT_OVERLOAD_ALARM_S = 5.0
"""The simulated AZD driver's overload alarm time (PlantParameters.overload_alarm_s)."""
HOLD_BOUND_MM = 0.5
FROZEN_DETECT_S = 0.5
"""SF-FEEDBACK's bound for frozen readings: the command must first move 1 mm (slow at the ends)."""
"""Travel allowed after a category 2 stop, which holds position: noise level only."""
_PROTECTIVE_STOP = frozenset({StateId.PROTECTIVE_STOP})
_STAND, _HOLD, _RETURNING, _SEAT = StateId.STAND, StateId.HOLD, StateId.RETURNING, StateId.SEAT
_IN_MOTION = (_STAND, _HOLD, _RETURNING)
_STAND_OR_RETURN = (_STAND, _RETURNING)
"""The phases a fault is injected in at random (`Campaign._motion_time`)."""
_CYCLE_STATES = frozenset({*MOTION_STATES, _HOLD, _SEAT})


@dataclass
class RunOutcome:
    """One run of a campaign."""

    passed: bool
    state: StateId
    injection: str
    detection_latency_s: float | None = None
    reaction_latency_s: float | None = None
    travel_after_stop_mm: float | None = None
    pulses_after_stop: int | None = None
    detected_by: str | None = None
    problems: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """JSON-able view."""
        return {
            "passed": self.passed,
            "state": self.state,
            "injection": self.injection,
            "detection_latency_s": self.detection_latency_s,
            "reaction_latency_s": self.reaction_latency_s,
            "travel_after_stop_mm": self.travel_after_stop_mm,
            "pulses_after_stop": self.pulses_after_stop,
            "detected_by": self.detected_by,
            "problems": self.problems,
        }


def _first(sup: Supervisor, sf: SafetyFunction, after_s: float = -1.0) -> Fault | None:
    for f in sup.fault_log:
        if f.safety_function is sf and f.latches and f.detected_at_s >= after_s - 1e-9:
            return f
    return None


def _first_stop(sc: Scenario, after_s: float) -> StopTrace | None:
    for t in sc.sup.traces:
        if (
            t.detected_at_s >= after_s - 1e-9
            and t.stop_commanded_tick is not None
            and t.reaction != CONTROLLED_RETURN
        ):
            return t
    return None


def _cycle_window(sc: Scenario) -> float:
    s = sc.sup.schedule(sc.request.speed)
    return 2 * s.duration_s + sc.settings.sequence.hold_s


class Campaign:
    """Runs the eleven campaigns with one seeded random generator."""

    def __init__(self, runs: int, seed: int, settings: SupervisorSettings) -> None:
        self.runs = runs
        self.rng = random.Random(seed)
        self.settings = settings
        self.period = 0.01

    # ------------------------------------------------------------------ helpers
    def _request(self, injections: tuple[Injection, ...], **kw: Any) -> SimulationRequest:
        return SimulationRequest(
            cycles=kw.pop("cycles", 1),
            load_kg=kw.pop("load_kg", 10.0),
            speed=kw.pop("speed", self.rng.choice((5, 10))),
            injections=injections,
            seed=self.rng.randrange(1 << 30),
            settle_s=kw.pop("settle_s", 2.0),
            **kw,
        )

    def _motion_time(self, speed: int, phases: tuple[StateId, ...]) -> float:
        probe = Scenario(SimulationRequest(speed=speed), settings=self.settings)
        d = probe.sup.schedule(speed).duration_s
        h = self.settings.sequence.hold_s
        spans = {
            _STAND: (0.2, d - 0.2),
            _HOLD: (d + 0.1, d + h - 0.1),
            _RETURNING: (d + h + 0.3, 2 * d + h - 0.2),
            _SEAT: (0.0, 0.0),
        }
        phase = self.rng.choice(phases)
        lo, hi = spans[phase]
        return round(self.rng.uniform(lo, hi), 2)

    def _stop_checks(
        self,
        out: RunOutcome,
        sc: Scenario,
        fault: Fault | None,
        inject_s: float,
        *,
        max_detect_s: float,
        travel_mm: float = HOLD_BOUND_MM,
        end_states: frozenset[StateId] = _PROTECTIVE_STOP,
    ) -> RunOutcome:
        """Detection in time, the stop in the detection tick, no pulses or travel after it."""
        sup = sc.sup
        if fault is None:
            out.problems.append("not detected")
            out.passed = False
            return out
        out.detection_latency_s = round(fault.detected_at_s - inject_s, 4)
        if out.detection_latency_s > max_detect_s + 1e-9:
            out.problems.append(
                f"detected after {out.detection_latency_s} s (bound {max_detect_s:.3f} s)"
            )
        tr = _first_stop(sc, inject_s)
        if tr is None or tr.stop_commanded_tick is None:  # (_first_stop returns only stops)
            out.problems.append("no stop commanded")
        else:
            out.reaction_latency_s = round(
                (tr.stop_commanded_tick - tr.detected_tick) * self.period, 4
            )
            if tr.stop_commanded_tick != tr.detected_tick:
                out.problems.append("stop not commanded in the detection tick")
            out.pulses_after_stop = tr.pulses_after_stop
            out.travel_after_stop_mm = round(tr.max_travel_m * 1000.0, 4)
            if tr.pulses_after_stop:
                out.problems.append(f"{tr.pulses_after_stop} pulses after the stop")
            if out.travel_after_stop_mm > travel_mm + 1e-9:
                out.problems.append(
                    f"travel after stop {out.travel_after_stop_mm} mm (bound {travel_mm:.2f} mm)"
                )
        if sup.machine.state_id not in end_states:
            out.problems.append(f"ended in {sup.machine.state_id}")
        out.passed = not out.problems
        return out

    def _descent_bound_mm(self, sc: Scenario, since_s: float) -> float:
        """Category 0/1 stops: the seat may sink, at most at the allowed descent speed."""
        dur = max(0.0, sc.sup.now_s - since_s)
        return self.settings.power_loss.max_descent_mm_s * dur

    # ------------------------------------------------------------------ campaigns
    def sync(self) -> RunOutcome:
        """A main axis stalls during motion."""
        kind = self.rng.choice(("sync_loss", "sync_loss_right"))
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, (_STAND, _RETURNING))
        sc = Scenario(
            self._request((Injection(kind, t),), speed=speed), settings=self.settings
        ).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"{kind}@{t}")
        c = self.settings.sync
        bound = c.filter_s + 2 * self.period  # counted from the error crossing the limit
        # a stalled side is watched twice: as a left/right difference (SF-SYNC) and as the
        # stalled axis falling behind its command (SF-FOLLOWING); whichever trips first stops
        first = next(
            (
                f
                for f in sc.sup.fault_log
                if f.latches
                and f.detected_at_s >= t - 1e-9
                and f.safety_function in (SafetyFunction.SYNC, SafetyFunction.FOLLOWING)
            ),
            None,
        )
        ref_s = t
        if first is not None:
            out.detected_by = first.safety_function.value
            ref_s = max(t, _sync_crossing(first, c.limit_mm / 1000.0))
        out = self._stop_checks(
            out,
            sc,
            first,
            ref_s,
            max_detect_s=bound,
        )
        worst = sc.sup.stats.max_sync_error_m * 1000.0
        if first is None and worst <= c.limit_mm:
            # the stall came too late in the motion to open a difference: nothing to stop
            out.problems = [p for p in out.problems if p != "not detected"]
            out.detection_latency_s = None
            out.passed = not out.problems
        if worst > c.locked_mm:
            out.problems.append(
                f"left/right difference reached {worst:.2f} mm (locked tier {c.locked_mm})"
            )
            out.passed = False
        return out

    def following(self) -> RunOutcome:
        """The sub axis's reported position drifts from its command."""
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        rate = round(self.rng.uniform(0.003, 0.02), 4)
        inj = Injection("following_error", t, (("rate_m_s", rate),))
        sc = Scenario(self._request((inj,), speed=speed), settings=self.settings).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"following_error@{t} ({rate * 1000:.1f} mm/s)")
        c = self.settings.following
        # the window is floor + |speed|·lag; the drift needs window/rate to cross it
        sub_speed = float(np.abs(sc.sup.schedule(speed).sub_pulses).max()) * 6e-6 / self.period
        window_m = (c.floor_mm / 1000.0) + sub_speed * c.lag_s
        bound = window_m / rate + c.filter_s + 3 * self.period
        return self._stop_checks(
            out,
            sc,
            _first(sc.sup, SafetyFunction.FOLLOWING, t),
            t,
            max_detect_s=bound,
        )

    def singular(self) -> RunOutcome:
        """Before motion: a schedule crossing the margin is refused. In motion: an accepted
        schedule near the margin, with the sub axis's reading drifting towards the singular
        posture, is stopped before the observed margin crosses the limit."""
        if self.rng.random() < 0.5:
            end = round(self.rng.uniform(80.0, 85.5), 2)
            return self._refusal_run(
                f"thigh end {end}°", "SINGULAR_SCHEDULE", trajectory=_thigh_end(end)
            )
        end = round(self.rng.uniform(86.2, 90.0), 2)
        speed = self.rng.choice((5, 10))
        probe = Scenario(SimulationRequest(speed=speed), settings=self.settings)
        d = probe.sup.schedule(speed).duration_s
        t = round(self.rng.uniform(d - 1.5, d - 0.2), 2)
        rate = round(self.rng.uniform(0.002, 0.006), 4)
        inj = Injection("encoder_drift", t, (("axis", "sub"), ("rate_m_s", rate)))
        sc = Scenario(
            self._request((inj,), speed=speed),
            settings=self.settings,
            trajectory=_thigh_end(end),
        ).run()
        out = RunOutcome(
            False, sc.sup.state_at(t), f"thigh end {end}°, sub reading +{rate * 1000:.1f} mm/s@{t}"
        )
        first = next((f for f in sc.sup.fault_log if f.latches), None)
        if first is not None:
            out.detected_by = first.safety_function.value
            if (
                first.code == "SINGULAR_MARGIN"
                and first.value < sc.sup.limits.min_singularity_margin_deg - 0.2
            ):
                out.problems.append(f"stopped only at a {first.value:.2f}° margin")
        ok = first is not None and first.safety_function in (
            SafetyFunction.SINGULAR,
            SafetyFunction.FOLLOWING,
        )
        return self._stop_checks(
            out,
            sc,
            first if ok else None,
            t,
            max_detect_s=1.0,
        )

    def stroke(self) -> RunOutcome:
        """A schedule that leaves the soft stroke window is refused."""
        top = round(self.rng.uniform(0.40, 0.52), 4)
        g = Geometry(main_stroke=StrokeWindow(min_m=0.120, max_m=top))
        return self._refusal_run(
            f"main stroke max {top * 1000:.1f} mm", "STROKE_SCHEDULE", geometry=g
        )

    def _refusal_run(
        self,
        label: str,
        code: str,
        seat_load_kg: float = 10.0,
        end_states: frozenset[StateId] = frozenset({_SEAT}),
        **sup_kw: Any,
    ) -> RunOutcome:
        """`stand` must be refused with `code`: no pulse written, a safe end state."""
        from device.drive.simulated import SimulatedPlant

        plant = SimulatedPlant(seed=self.rng.randrange(1 << 30), seat_load_kg=seat_load_kg)
        sup = Supervisor(
            plant,
            settings=self.settings,
            clock=ClockMode.VIRTUAL,
            plant=plant,
            publish_every=None,
            **sup_kw,
        )
        sup.execute("configure")
        sup.execute("energise")
        sup.run_virtual(left_state(StateId.ENERGISED), 100)
        before = sup.pulses_written
        reply = sup.execute("stand")
        sup.run_virtual(lambda s: False, 50)
        out = RunOutcome(False, _SEAT, label)
        out.detection_latency_s = 0.0
        out.reaction_latency_s = 0.0
        out.pulses_after_stop = sup.pulses_written - before
        out.travel_after_stop_mm = 0.0
        if reply.ok:
            out.problems.append("schedule accepted")
        if not any(c == code for _, c, _ in sup.refusals):
            out.problems.append(f"no {code} refusal recorded")
        if out.pulses_after_stop:
            out.problems.append(f"{out.pulses_after_stop} pulses written")
        if sup.machine.state_id not in end_states:
            out.problems.append(f"ended in {sup.machine.state_id}")
        out.passed = not out.problems
        return out

    def overload(self) -> RunOutcome:
        """Full load in hold (the paper's 20 kg case, natural or injected) or during motion."""
        variant = self.rng.choice(("natural", "hold", "motion"))
        if variant == "natural":
            return self._overload_natural()
        return self._overload_injected((_HOLD,) if variant == "hold" else (_STAND,))

    def _overload_natural(self) -> RunOutcome:
        """The paper's 20 kg held at the top: a controlled return before the driver trips."""
        o = self.settings.overload
        load = round(self.rng.uniform(19.5, 20.5), 1)  # the paper's 20 kg case
        speed = self.rng.choice((5, 10))
        hold = round(self.rng.uniform(o.full_timer_s + 1.0, PLANT_OVERLOAD_ALARM_S + 5.0), 2)
        sc = Scenario(
            self._request((), speed=speed, load_kg=load, hold_s=hold), settings=self.settings
        ).run()
        out = RunOutcome(False, _HOLD, f"{load} kg, hold {hold} s")
        f = next((x for x in sc.sup.fault_log if x.code == "OVERLOAD_HOLD"), None)
        if f is None:
            out.problems.append("no controlled return from the held full load")
        else:
            start = _full_since(f)
            out.detection_latency_s = round(f.detected_at_s - start, 4)
            out.reaction_latency_s = 0.0
            if out.detection_latency_s >= PLANT_OVERLOAD_ALARM_S:
                out.problems.append("reacted after the driver's overload alarm time")
        if any(v is not None for v in sc.plant.alarms().values()):
            out.problems.append("a driver tripped its overload alarm")
        if sc.sup.cycles_completed != 1 or sc.sup.machine.state_id is not _SEAT:
            out.problems.append(f"cycle not completed (state {sc.sup.machine.state_id})")
        out.passed = not out.problems
        return out

    def _overload_injected(self, phases: tuple[StateId, ...]) -> RunOutcome:
        """The plant's `overload` fault in the stand or the hold: the timer acts first."""
        o = self.settings.overload
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, phases)
        sc = Scenario(
            self._request(
                (Injection("overload", t),), speed=speed, hold_s=PLANT_OVERLOAD_ALARM_S + 2.0
            ),
            settings=self.settings,
        ).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"overload@{t}")
        f = next(
            (x for x in sc.sup.fault_log if x.code in ("OVERLOAD_HOLD", "OVERLOAD_MOTION")), None
        )
        if f is None:
            out.problems.append("full load not detected")
            out.passed = False
            return out
        out.detection_latency_s = round(f.detected_at_s - t, 4)
        if out.detection_latency_s >= PLANT_OVERLOAD_ALARM_S - 1e-9:
            out.problems.append("acted only after the driver's overload alarm time")
        if out.detection_latency_s > o.full_timer_s + 3 * self.period:
            out.problems.append(
                f"timer took {out.detection_latency_s} s (timer {o.full_timer_s} s)"
            )
        alarm = next((x for x in sc.sup.fault_log if x.code == "DRIVER_ALARM"), None)
        if alarm is not None and alarm.detected_at_s < f.detected_at_s:
            out.problems.append("the driver tripped before the supervisor acted")
        self._overload_reaction_checks(out, sc, f)
        out.passed = not out.problems
        return out

    def _overload_reaction_checks(self, out: RunOutcome, sc: Scenario, f: Fault) -> None:
        """The reaction fits where the timer expired, and was commanded in its tick."""
        # the reaction depends on where the timer expires (the load may start in the stand)
        at = sc.sup.state_at(f.detected_at_s - 1e-6)
        expect = "OVERLOAD_HOLD" if at is _HOLD else "OVERLOAD_MOTION"
        if f.code != expect:
            out.problems.append(f"{f.code} when the timer expired in {at} (expected {expect})")
        tr = next((x for x in sc.sup.traces if x.fault is f), None)
        out.reaction_latency_s = 0.0 if tr is not None else None
        if tr is None:
            out.problems.append("no reaction commanded")
        elif f.code == "OVERLOAD_MOTION":
            out.pulses_after_stop = tr.pulses_after_stop
            if tr.stop_commanded_tick != tr.detected_tick:
                out.problems.append("stop not commanded in the detection tick")

    def estop(self) -> RunOutcome:
        """The emergency-stop button at a random time in any state."""
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        sc = Scenario(
            self._request((Injection("estop", t),), speed=speed), settings=self.settings
        ).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"estop@{t}")
        return self._stop_checks(
            out,
            sc,
            _first(sc.sup, SafetyFunction.ESTOP, t),
            t,
            max_detect_s=2 * self.period,
            travel_mm=HOLD_BOUND_MM + self._descent_bound_mm(sc, t),
            end_states=frozenset({StateId.EMERGENCY_STOP}),
        )

    def powerloss(self) -> RunOutcome:
        """Mains lost at a random time, back later: no restart until acknowledged, slow return."""
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        back = round(t + self.rng.uniform(0.5, 4.0), 2)
        sc = Scenario(
            self._request(
                (Injection("power_loss", t), Injection("power_return", back)), speed=speed
            ),
            settings=self.settings,
        ).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"power_loss@{t}, back@{back}")
        out = self._stop_checks(
            out,
            sc,
            _first(sc.sup, SafetyFunction.POWERLOSS, t),
            t,
            max_detect_s=2 * self.period,
            travel_mm=HOLD_BOUND_MM + self._descent_bound_mm(sc, t),
            end_states=frozenset({StateId.POWER_RESTORED}),
        )
        sup = sc.sup
        peak = sup.monitors.power.peak_descent_m_s * 1000.0
        if peak > self.settings.power_loss.max_descent_mm_s:
            out.problems.append(f"descent at {peak:.1f} mm/s")
        # nothing restarts by itself; acknowledging allows only the slow return
        r = sup.execute("acknowledge")
        if not r.ok:
            out.problems.append(f"acknowledge refused: {r.reason}")
        else:
            r2 = sup.execute("stand")
            if r2.ok:
                out.problems.append("stand allowed after power return")
            r3 = sup.execute("return")
            if not r3.ok:
                out.problems.append(f"slow return refused: {r3.reason}")
            else:
                m = sup.motion
                if m is None or m.kind != "recovery":
                    out.problems.append("return after power loss is not the slow recovery")
                else:
                    v = max((abs(p) for p in m.left_list), default=0) * 6e-6 / self.period
                    if v * 1000.0 > self.settings.power_loss.slow_return_mm_s + 1e-6:
                        out.problems.append(f"recovery at {v * 1000:.1f} mm/s")
                sup.run_virtual(left_state(_RETURNING), 10_000)
                if sup.machine.state_id is not _SEAT:
                    out.problems.append(f"slow return ended in {sup.machine.state_id}")
        out.passed = not out.problems
        return out

    def thermal(self) -> RunOutcome:
        """Drivers and control unit heat up at a random rate from a random time."""
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        rate = round(self.rng.uniform(5.0, 30.0), 2)
        inj = Injection("overtemp", t, (("rate_c_per_s", rate),))
        # keep ticking until the ramp has had time to pass the stop limit (from about 25 °C)
        c = self.settings.thermal
        settle = (max(c.driver_stop_c, c.control_unit_stop_c) - 20.0) / rate + 2.0
        sc = Scenario(self._request((inj,), speed=speed, settle_s=settle), settings=self.settings)
        sc.run()
        out = RunOutcome(False, sc.sup.state_at(t), f"overtemp@{t} ({rate} °C/s)")
        f = next((x for x in sc.sup.fault_log if x.code == "THERMAL_LIMIT"), None)
        if f is None:
            out.problems.append("not detected")
            out.passed = False
            return out
        cross = _temperature_crossing(f, self.settings)
        # latency counted from the first sample above a stop limit (the filter is intended)
        out = self._stop_checks(
            out,
            sc,
            f,
            cross,
            max_detect_s=self.settings.thermal.filter_s + 2 * self.period,
        )
        return out

    def seatload(self) -> RunOutcome:
        """Seat overloaded during motion or hold, or no user / overloaded before `stand`."""
        variant = self.rng.choice(("during", "during", "no_user", "over_at_start"))
        c = self.settings.seat_load
        if variant == "no_user":
            return self._seat_refusal(
                round(self.rng.uniform(0.0, max(0.0, c.present_kg - 0.5)), 2), "SEAT_NO_USER"
            )
        if variant == "over_at_start":
            return self._seat_refusal(
                round(self.rng.uniform(c.max_kg + 1.0, c.max_kg + 60.0), 1), "SEAT_OVERLOAD"
            )
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        kg = round(self.rng.uniform(c.max_kg + 5.0, c.max_kg + 70.0), 1)
        inj = Injection("seat_overload", t, (("kg", kg),))
        sc = Scenario(self._request((inj,), speed=speed), settings=self.settings).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"seat_overload@{t} ({kg} kg)")
        out = self._stop_checks(
            out,
            sc,
            _first(sc.sup, SafetyFunction.SEATLOAD, t),
            t,
            max_detect_s=c.filter_s + 3 * self.period,
            travel_mm=math.inf,
        )
        return out

    def _seat_refusal(self, kg: float, code: str) -> RunOutcome:
        # An overweight seat also latches a protective stop while seated: both are safe.
        return self._refusal_run(
            f"{kg} kg on the seat before stand",
            code,
            seat_load_kg=kg,
            end_states=frozenset({_SEAT, StateId.PROTECTIVE_STOP}),
        )

    def watchdog(self) -> RunOutcome:
        """Driver link lost (and back later), or control deadlines missed."""
        variant = self.rng.choice(("comm", "comm", "deadline"))
        speed = self.rng.choice((5, 10))
        t = self._motion_time(speed, _IN_MOTION)
        w = self.settings.watchdog
        if variant == "comm":
            back = round(t + self.rng.uniform(0.3, 2.0), 2)
            sc = Scenario(
                self._request(
                    (Injection("comm_loss", t), Injection("comm_return", back)), speed=speed
                ),
                settings=self.settings,
            ).run()
            out = RunOutcome(False, sc.sup.state_at(t), f"comm_loss@{t}, back@{back}")
            return self._stop_checks(
                out,
                sc,
                _first(sc.sup, SafetyFunction.WATCHDOG, t),
                t,
                max_detect_s=(w.comm_timeout_ticks + 1) * self.period,
            )
        sc = Scenario(self._request((), speed=speed), settings=self.settings)
        sup = sc.sup
        sc.start()
        sup.execute("stand")
        _advance_to(sc, t)
        state = sup.machine.state_id
        t = sup.now_s
        for _ in range(w.deadline_misses + 2):
            sup.tick(deadline_missed=True)
        sup.run_virtual(lambda s: False, 100)
        out = RunOutcome(False, state, f"{w.deadline_misses + 2} deadline misses from {t:.2f} s")
        return self._stop_checks(
            out,
            sc,
            _first(sup, SafetyFunction.WATCHDOG, t),
            t,
            max_detect_s=(w.deadline_misses + 1) * self.period,
        )

    def feedback(self) -> RunOutcome:
        """A reading turns NaN, freezes or goes stale at a random time of the cycle."""
        kind = self.rng.choice(("nan_feedback", "frozen_feedback", "stale_feedback"))
        speed = self.rng.choice((5, 10))
        # frozen readings are told from a still axis only while the axes are commanded to move
        phases = _STAND_OR_RETURN if kind == "frozen_feedback" else _IN_MOTION
        t = self._motion_time(speed, phases)
        sc = Scenario(
            self._request((Injection(kind, t),), speed=speed), settings=self.settings
        ).run()
        out = RunOutcome(False, sc.sup.state_at(t), f"{kind}@{t}")
        f = _first(sc.sup, SafetyFunction.FEEDBACK, t)
        out.detected_by = None if f is None else f.code
        return self._stop_checks(
            out,
            sc,
            f,
            t,
            max_detect_s=FROZEN_DETECT_S if kind == "frozen_feedback" else 2 * self.period,
        )

    def table(self) -> dict[SafetyFunction, tuple[Callable[[], RunOutcome], tuple[str, ...]]]:
        """Safety function → (one run, injection kinds used)."""
        sf = SafetyFunction
        return {
            sf.SYNC: (self.sync, ("sync_loss", "sync_loss_right")),
            sf.FOLLOWING: (self.following, ("following_error",)),
            sf.SINGULAR: (
                self.singular,
                ("schedule beyond the singularity margin", "sub reading drifting near the margin"),
            ),
            sf.STROKE: (self.stroke, ("schedule beyond the stroke window",)),
            sf.OVERLOAD: (self.overload, ("overload", "20 kg hold")),
            sf.ESTOP: (self.estop, ("estop",)),
            sf.POWERLOSS: (self.powerloss, ("power_loss", "power_return")),
            sf.THERMAL: (self.thermal, ("overtemp",)),
            sf.SEATLOAD: (self.seatload, ("seat_overload", "no user", "overloaded at start")),
            sf.WATCHDOG: (self.watchdog, ("comm_loss", "comm_return", "deadline misses")),
            sf.FEEDBACK: (self.feedback, ("nan_feedback", "frozen_feedback", "stale_feedback")),
        }


def _thigh_end(end_deg: float) -> JointTrajectory:
    """The reference movement with its standing thigh angle moved to `end_deg`."""
    ref = reference_trajectory()
    th = np.degrees(ref.thigh)
    k = (180.0 - end_deg) / 90.0
    return JointTrajectory.from_degrees(ref.time_s, np.degrees(ref.shank), 180.0 - (180.0 - th) * k)


def _advance_to(sc: Scenario, t: float) -> None:
    """Tick through the cycle (returning after the hold time) until virtual time t."""
    sup = sc.sup
    while sup.now_s < t - 1e-9 and sup.machine.state_id in _CYCLE_STATES:
        if (
            sup.machine.state_id is _HOLD
            and sup.hold_until_s is not None
            and sup.now_s >= sup.hold_until_s - 1e-9
        ):
            sup.execute("return")
        sup.tick()


def _held_since(f: Fault, holds: Callable[[TelemetrySample], bool]) -> float:
    """Start of the run of black-box samples, up to the fault, in which `holds` is true."""
    start = f.detected_at_s
    for s in reversed(f.blackbox):
        if not holds(s):
            break
        start = s.time_s
    return start


def _sync_crossing(f: Fault, limit_m: float) -> float:
    """When the sync error last rose above the limit before the fault (its black box)."""
    return _held_since(
        f, lambda s: not abs((s.left_m - s.right_m) - (s.cmd_left_m - s.cmd_right_m)) <= limit_m
    )


def _full_since(f: Fault) -> float:
    """When the axis of an overload fault entered full load (from its black box)."""
    load = f"load_{f.axis or 'sub'}_pct"
    return _held_since(f, lambda s: not getattr(s, load) < 97.0)


def _temperature_crossing(f: Fault, settings: SupervisorSettings) -> float:
    """First black-box sample above a stop limit before the fault."""
    c = settings.thermal
    return _held_since(
        f,
        lambda s: (
            max(s.temp_left_c, s.temp_right_c, s.temp_sub_c) > c.driver_stop_c
            or s.temp_control_unit_c > c.control_unit_stop_c
        ),
    )


def _worst(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return round(max(vals), 4) if vals else None


def run_campaign(
    *,
    runs: int = 20,
    seed: int = 0,
    settings: SupervisorSettings | None = None,
    only: tuple[SafetyFunction, ...] | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> dict[str, Any]:
    """Every safety function's campaign; the evidence document (schema in docs/daemon.md).

    `progress(done, total, what)` is told after each run (the CLIs draw a bar from it)."""
    settings = settings or SupervisorSettings()
    camp = Campaign(runs, seed, settings)
    version = software_version()
    chash = settings.config_hash()
    records: list[dict[str, Any]] = []
    table = {sf: v for sf, v in camp.table().items() if only is None or sf in only}
    total = runs * (len(table) + (1 if only is None else 0))
    done = 0

    def tell(what: str) -> None:
        if progress is not None:
            progress(done, total, what)

    for sf, (run_one, kinds) in table.items():
        outcomes: list[Any] = []
        for _ in range(runs):
            tell(f"{sf.value} run {len(outcomes) + 1}/{runs}")
            outcomes.append(run_one())
            done += 1
        states: dict[StateId, int] = {}
        detected_by: dict[str, int] = {}
        for o in outcomes:
            states[o.state] = states.get(o.state, 0) + 1
            if o.detected_by:
                detected_by[o.detected_by] = detected_by.get(o.detected_by, 0) + 1
        passes = sum(o.passed for o in outcomes)
        records.append(
            {
                "id": f"{sf.value}@{version}#{chash}",
                "safety_function": sf.value,
                "software_version": version,
                "config_hash": chash,
                "runs": runs,
                "passes": passes,
                "passed": passes == runs,
                "injections": list(kinds),
                "states_covered": states,
                **({"detected_by": detected_by} if detected_by else {}),
                "worst_detection_latency_s": _worst([o.detection_latency_s for o in outcomes]),
                "worst_reaction_latency_s": _worst([o.reaction_latency_s for o in outcomes]),
                "worst_travel_after_stop_mm": _worst([o.travel_after_stop_mm for o in outcomes]),
                "max_pulses_after_stop": max(
                    (o.pulses_after_stop or 0 for o in outcomes), default=0
                ),
                "failures": [o.as_dict() for o in outcomes if not o.passed][:10],
            }
        )
    sf_of = {kind: sf.value for sf, (_, kinds) in camp.table().items() for kind in kinds}
    if only is None:
        tell("recovery after each stop")
    recovery = (
        recovery_campaign(
            runs=runs, rng=camp.rng, settings=settings, motion_time=camp._motion_time, sf_of=sf_of
        )
        if only is None
        else []
    )
    done = total
    tell("done")
    return {
        "schema": SCHEMA,
        "software_version": version,
        "config_hash": chash,
        "seed": seed,
        "runs_per_function": runs,
        "generated_at": datetime.now(UTC).isoformat(timespec="seconds"),
        "all_passed": all(r["passed"] for r in records) and all(r["passed"] for r in recovery),
        "records": records,
        "recovery": recovery,
    }
