"""The black box: a ring buffer of the last seconds of telemetry, dumped into every fault."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, field
from typing import Any

from device.drive.backend import Feedback
from supervisor.json_values import OMIT_IF_NONE, JsonFloat


@dataclass(frozen=True, slots=True)
class TelemetrySample:
    """One control tick as the supervisor saw it (SI units; positions in metres)."""

    time_s: JsonFloat
    state: str
    cmd_left_m: JsonFloat
    cmd_right_m: JsonFloat
    cmd_sub_m: JsonFloat
    left_m: JsonFloat
    right_m: JsonFloat
    sub_m: JsonFloat
    load_left_pct: JsonFloat
    load_right_pct: JsonFloat
    load_sub_pct: JsonFloat
    temp_left_c: JsonFloat
    temp_right_c: JsonFloat
    temp_sub_c: JsonFloat
    temp_control_unit_c: JsonFloat
    seat_load_kg: JsonFloat
    mains_ok: bool | None
    estop_pressed: bool | None
    comm_ok: bool

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able mapping of the sample."""
        return asdict(self)


class BlackBox:
    """Keeps the newest `capacity` samples; `dump()` copies them out oldest first."""

    def __init__(self, seconds: float, period_s: float, pulse_m: float) -> None:
        self.capacity = max(1, round(seconds / period_s))
        self.pulse_m = pulse_m
        self._ring: deque[tuple[float, str, int, int, int, Feedback, bool]] = deque(
            maxlen=self.capacity
        )

    def record(
        self, time_s: float, state: str, counts: list[int], fb: Feedback, comm_ok: bool
    ) -> None:
        """Append one tick, dropping the oldest: the commanded counts and the reading as they
        are (a Feedback is immutable), so the loop pays one append per tick; dumps are rare."""
        self._ring.append((time_s, state, counts[0], counts[1], counts[2], fb, comm_ok))

    def dump(self) -> tuple[TelemetrySample, ...]:
        """A frozen copy of what the buffer holds now, oldest first."""
        return tuple(self._sample(*v) for v in self._ring)

    def _sample(
        self, t: float, state: str, cl: int, cr: int, cs: int, fb: Feedback, comm_ok: bool
    ) -> TelemetrySample:
        p = self.pulse_m
        left, right, sub = fb.left, fb.right, fb.sub
        cu, kg = fb.control_unit_temp_c, fb.seat_load_kg
        return TelemetrySample(
            t,
            state,
            cl * p,
            cr * p,
            cs * p,
            left.position_m,
            right.position_m,
            sub.position_m,
            left.load_factor_pct,
            right.load_factor_pct,
            sub.load_factor_pct,
            left.driver_temp_c,
            right.driver_temp_c,
            sub.driver_temp_c,
            math.nan if cu is None else cu,
            math.nan if kg is None else kg,
            fb.mains_ok,
            fb.estop_pressed,
            comm_ok,
        )

    def __len__(self) -> int:
        return len(self._ring)


@dataclass(frozen=True, slots=True)
class BlackBoxSummary:
    """A dump in short, for snapshots: span, sample count, extremes and the last sample.

    An empty dump has only `samples` (0); the other keys are left out of its JSON.
    """

    samples: int
    from_s: JsonFloat | None = field(default=None, metadata=OMIT_IF_NONE)
    to_s: JsonFloat | None = field(default=None, metadata=OMIT_IF_NONE)
    max_sync_error_mm: JsonFloat | None = field(default=None, metadata=OMIT_IF_NONE)
    max_load_pct: JsonFloat | None = field(default=None, metadata=OMIT_IF_NONE)
    max_temperature_c: JsonFloat | None = field(default=None, metadata=OMIT_IF_NONE)
    last: TelemetrySample | None = field(default=None, metadata=OMIT_IF_NONE)


def summarise(samples: tuple[TelemetrySample, ...]) -> BlackBoxSummary:
    """A short summary of a dump for snapshots: span, sample count, extremes."""
    if not samples:
        return BlackBoxSummary(samples=0)
    sync = [abs(s.left_m - s.right_m) * 1000.0 for s in samples]
    return BlackBoxSummary(
        samples=len(samples),
        from_s=samples[0].time_s,
        to_s=samples[-1].time_s,
        max_sync_error_mm=max(sync),
        max_load_pct=max(max(s.load_left_pct, s.load_right_pct, s.load_sub_pct) for s in samples),
        max_temperature_c=max(
            max(s.temp_left_c, s.temp_right_c, s.temp_sub_c, s.temp_control_unit_c) for s in samples
        ),
        last=samples[-1],
    )
