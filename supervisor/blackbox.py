"""The black box: a ring buffer of the last seconds of telemetry, dumped into every fault."""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class TelemetrySample:
    """One control tick as the supervisor saw it (SI units; positions in metres)."""

    time_s: float
    state: str
    cmd_left_m: float
    cmd_right_m: float
    cmd_sub_m: float
    left_m: float
    right_m: float
    sub_m: float
    load_left_pct: float
    load_right_pct: float
    load_sub_pct: float
    temp_left_c: float
    temp_right_c: float
    temp_sub_c: float
    temp_control_unit_c: float
    seat_load_kg: float
    mains_ok: bool
    estop_pressed: bool
    comm_ok: bool

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able mapping of the sample."""
        return asdict(self)


class BlackBox:
    """Keeps the newest `capacity` samples; `dump()` copies them out oldest first."""

    def __init__(self, seconds: float, period_s: float) -> None:
        self.capacity = max(1, round(seconds / period_s))
        self._ring: deque[tuple[Any, ...]] = deque(maxlen=self.capacity)

    def record_values(self, *values: Any) -> None:
        """Append one tick given as the TelemetrySample fields in order, dropping the oldest.

        Plain values, not a TelemetrySample: the loop records every tick, dumps are rare.
        """
        self._ring.append(values)

    def dump(self) -> tuple[TelemetrySample, ...]:
        """A frozen copy of what the buffer holds now."""
        return tuple(TelemetrySample(*v) for v in self._ring)

    def __len__(self) -> int:
        return len(self._ring)


def summarise(samples: tuple[TelemetrySample, ...]) -> dict[str, Any]:
    """A short summary of a dump for snapshots: span, sample count, extremes."""
    if not samples:
        return {"samples": 0}
    sync = [abs(s.left_m - s.right_m) * 1000.0 for s in samples]
    return {
        "samples": len(samples),
        "from_s": samples[0].time_s,
        "to_s": samples[-1].time_s,
        "max_sync_error_mm": max(sync),
        "max_load_pct": max(
            max(s.load_left_pct, s.load_right_pct, s.load_sub_pct) for s in samples
        ),
        "max_temperature_c": max(
            max(s.temp_left_c, s.temp_right_c, s.temp_sub_c, s.temp_control_unit_c) for s in samples
        ),
        "last": samples[-1].as_dict(),
    }
