"""Run statistics: peaks over the whole run, per-cycle peaks and the record of every cycle.

An observer of the tick: `observe` is fed every tick that has feedback (plain float compares,
no allocation); the controller opens a cycle on `stand` and closes it on the seat or a stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from device.drive.backend import Feedback
from supervisor.chart_names import OFF_STATES, StateId


@dataclass(frozen=True)
class CycleRecord:
    """One seat → stand → hold → return → seat cycle."""

    number: int
    started_at_s: float
    ended_at_s: float
    speed: int
    load_kg: float
    completed: bool
    peak_load_left_pct: float
    peak_load_right_pct: float
    peak_load_sub_pct: float
    max_temperature_c: float

    @property
    def duration_s(self) -> float:
        """End minus start."""
        return self.ended_at_s - self.started_at_s


@dataclass
class LoopStats:
    """Counters and peaks over the whole run (`simulate --json` reports them)."""

    ticks: int = 0
    deadline_misses: int = 0
    max_sync_error_m: float = 0.0
    max_load_pct: dict[str, float] = field(
        default_factory=lambda: {"left": 0.0, "right": 0.0, "sub": 0.0}
    )
    max_temperature_c: float = -math.inf
    max_tick_ns: int = 0


class Statistics:
    """The run's `stats`, its `cycles`, and the peaks of the cycle under way."""

    def __init__(self) -> None:
        self.stats = LoopStats()
        self.cycles: list[CycleRecord] = []
        self.cycle_start_s: float | None = None
        self._peaks = [0.0, 0.0, 0.0, -math.inf]  # load left, right, sub (%), temperature (°C)

    def observe(self, fb: Feedback, leaf: StateId) -> None:
        """One tick's feedback: sync error, load factors (when powered), temperatures."""
        st = self.stats
        left, right, sub = fb.left, fb.right, fb.sub
        lp, rp = left.position_m, right.position_m
        sync = lp - rp if lp > rp else rp - lp
        if sync > st.max_sync_error_m:
            st.max_sync_error_m = sync
        ll, rl, sl = left.load_factor_pct, right.load_factor_pct, sub.load_factor_pct
        if leaf not in OFF_STATES:
            _raise_loads(st.max_load_pct, ll, rl, sl)
        cu = fb.control_unit_temp_c
        a, b, s = left.driver_temp_c, right.driver_temp_c, sub.driver_temp_c
        temp = a if a >= b and a >= s else b if b >= s else s  # max() of three, without a call
        if cu is not None and cu > temp:
            temp = cu
        if temp > st.max_temperature_c:
            st.max_temperature_c = temp
        if self.cycle_start_s is not None:
            self._raise_cycle_peaks(ll, rl, sl, temp)

    def _raise_cycle_peaks(self, ll: float, rl: float, sl: float, temp: float) -> None:
        pk = self._peaks
        if ll > pk[0]:
            pk[0] = ll
        if rl > pk[1]:
            pk[1] = rl
        if sl > pk[2]:
            pk[2] = sl
        if temp > pk[3]:
            pk[3] = temp

    def start_cycle(self, now_s: float) -> None:
        """A cycle begins (entry into `stand`): its peaks start afresh."""
        self.cycle_start_s = now_s
        self._peaks = [0.0, 0.0, 0.0, -math.inf]

    def finish_cycle(
        self, now_s: float, *, speed: int, load_kg: float, completed: bool
    ) -> CycleRecord | None:
        """Close the cycle under way (None when there is none); the record is kept and returned."""
        if self.cycle_start_s is None:
            return None
        pk = self._peaks
        rec = CycleRecord(
            number=len(self.cycles) + 1,
            started_at_s=self.cycle_start_s,
            ended_at_s=now_s,
            speed=speed,
            load_kg=load_kg,
            completed=completed,
            peak_load_left_pct=pk[0],
            peak_load_right_pct=pk[1],
            peak_load_sub_pct=pk[2],
            max_temperature_c=pk[3],
        )
        self.cycle_start_s = None
        self.cycles.append(rec)
        return rec

    @property
    def cycles_completed(self) -> int:
        """Cycles that ended back on the seat."""
        return sum(1 for c in self.cycles if c.completed)


def _raise_loads(peaks: dict[str, float], left: float, right: float, sub: float) -> None:
    if left > peaks["left"]:
        peaks["left"] = left
    if right > peaks["right"]:
        peaks["right"] = right
    if sub > peaks["sub"]:
        peaks["sub"] = sub
