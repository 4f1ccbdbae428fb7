"""The recovery campaign of `verify`: every fault kind, then the documented recovery to the seat.

For each fault kind, `runs` runs at random times and phases of the cycle (speed 5 or 10, a
random wait after the stop): the fault is injected, the machine stops, then
`recovery_procedure.run_recovery` removes the cause and follows docs/recovery.md. A run passes
when the machine is in `seat` with no fault active; per kind the record gives the worst time to
recover and the worst left/right difference during the recovery motion.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping
from typing import Any

from supervisor.chart_names import StateId
from supervisor.config import SupervisorSettings
from supervisor.injection import FAULT_KINDS, Injection
from supervisor.recovery_procedure import run_recovery
from supervisor.simulate import Scenario, SimulationRequest

RECOVERY_KINDS: tuple[str, ...] = (
    *FAULT_KINDS,
    "sync_loss_right",
    "nan_feedback",
    "frozen_feedback",
    "stale_feedback",
)
"""The fault kinds the campaign recovers from (each has its cause removal)."""

_PHASES = (StateId.STAND, StateId.HOLD, StateId.RETURNING)


def _one(
    kind: str,
    rng: random.Random,
    settings: SupervisorSettings,
    motion_time: Callable[[int, tuple[StateId, ...]], float],
) -> dict[str, Any]:
    speed = rng.choice((5, 10))
    phases = (StateId.STAND, StateId.RETURNING) if kind == "frozen_feedback" else _PHASES
    t = motion_time(speed, phases)
    request = SimulationRequest(
        speed=speed,
        injections=(Injection(kind, t),),
        seed=rng.randrange(1 << 30),
        settle_s=round(rng.uniform(1.0, 8.0), 2),
    )
    sc = Scenario(request, settings=settings).run()
    stopped_in = sc.state
    r = run_recovery(sc.sup, kind)
    return {
        "injection": f"{kind}@{t}",
        "state": sc.sup.state_at(t),
        "stopped_in": stopped_in,
        "recovered": r.recovered,
        "time_to_recover_s": None if r.duration_s is None else round(r.duration_s, 3),
        "worst_sync_error_mm": r.worst_sync_error_mm,
        "steps": r.steps,
        "reason": r.reason,
    }


def recovery_campaign(
    *,
    runs: int,
    rng: random.Random,
    settings: SupervisorSettings,
    motion_time: Callable[[int, tuple[StateId, ...]], float],
    sf_of: Mapping[str, str],
) -> list[dict[str, Any]]:
    """One record per fault kind: passes, worst time to recover, worst sync error.

    `sf_of` names the safety function whose stop each fault kind triggers (verify's table):
    the record is evidence for it (`riseguard evidence import-verification`).
    """
    records: list[dict[str, Any]] = []
    for kind in RECOVERY_KINDS:
        outcomes = [_one(kind, rng, settings, motion_time) for _ in range(runs)]
        passes = sum(o["recovered"] for o in outcomes)
        times = [o["time_to_recover_s"] for o in outcomes if o["time_to_recover_s"] is not None]
        records.append(
            {
                "kind": kind,
                "safety_function": sf_of[kind],
                "runs": runs,
                "passes": passes,
                "passed": passes == runs,
                "states_covered": sorted({str(o["state"]) for o in outcomes}),
                "worst_time_to_recover_s": max(times, default=None),
                "worst_sync_error_during_recovery_mm": max(
                    (o["worst_sync_error_mm"] for o in outcomes), default=None
                ),
                "failures": [o for o in outcomes if not o["recovered"]][:5],
            }
        )
    return records
