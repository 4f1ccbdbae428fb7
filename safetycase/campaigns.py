"""Campaigns on the simulated robot, recorded as evidence: the runners the CLI and the TUI call.

- `run_verification`: the supervisor's fault-injection campaign in one run (one random
  generator for every safety function: the records of `riseguard-supervisor verify`), imported
  in one transaction (`riseguard evidence run-verification`).
- `run_verification_by_function`: the same, one safety function at a time, so that progress is
  reported and a cancel is honoured between them (the TUI's Verify).
- `run_durability`: the supervisor's sequence against the simulated plant cycle by cycle
  (virtual time), logging each cycle and a temperature reading as it goes (the TUI's durability
  run).

The stepwise runners report through `progress(done, total, what)` and stop early when
`cancelled()` says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from safetycase.evidence import DurabilityCriteria
from safetycase.evidence_import import Links, verification_drafts
from safetycase.evidence_service import EvidenceService, ImportSummary

if TYPE_CHECKING:
    from supervisor.simulate import Scenario

NO_LINKS = Links()
Progress = Callable[[int, int, str], None]
"""(done, total, what is happening) → None."""


def never() -> bool:
    """The default `cancelled`: a run that nobody can cancel."""
    return False


@dataclass(frozen=True)
class CampaignOutcome:
    """What a stepwise run produced: the evidence ids written and one line for the operator."""

    evidence: tuple[str, ...]
    message: str


def _import_verification(
    service: EvidenceService, result: dict[str, Any], source: str, links: Links = NO_LINKS
) -> ImportSummary:
    """Import a campaign's evidence document (`verify --json` form) under `source`."""
    return service.import_records(source, verification_drafts(result, source, links))


def run_verification(
    service: EvidenceService,
    *,
    runs: int = 20,
    seed: int = 0,
    config: Path | None = None,
    links: Links = NO_LINKS,
    progress: Progress | None = None,
) -> tuple[ImportSummary, dict[str, Any]]:
    """Run the supervisor's verification campaign in-process and import its records."""
    from supervisor.config import SupervisorSettings
    from supervisor.verify import run_campaign

    settings = SupervisorSettings.from_toml(config) if config else SupervisorSettings()
    result: dict[str, Any] = run_campaign(
        runs=runs, seed=seed, settings=settings, progress=progress
    )
    source = f"verify --runs {runs} --seed {seed}"
    return _import_verification(service, result, source, links), result


def run_verification_by_function(
    service: EvidenceService,
    *,
    runs: int,
    progress: Progress,
    cancelled: Callable[[], bool] = never,
    seed: int = 0,
) -> CampaignOutcome:
    """Every safety function's fault-injection campaign, then one import of all the records."""
    from supervisor.faults import SafetyFunction
    from supervisor.verify import run_campaign

    functions = list(SafetyFunction)
    merged: dict[str, Any] | None = None
    records: list[dict[str, Any]] = []
    for i, sf in enumerate(functions):
        if cancelled():
            return CampaignOutcome((), "verification cancelled: nothing imported")
        progress(i, len(functions), f"verifying {sf.value} ({runs} runs)")
        result = run_campaign(runs=runs, seed=seed, only=(sf,))
        merged = merged or dict(result)
        records.extend(result["records"])
    assert merged is not None
    merged["records"] = records
    merged["all_passed"] = all(bool(r["passed"]) for r in records)
    summary = _import_verification(service, merged, f"verify --runs {runs} --seed {seed} (TUI)")
    progress(len(functions), len(functions), "imported")
    verdict = "all passed" if merged["all_passed"] else "SOME FAILED"
    return CampaignOutcome(summary.created, f"verification {verdict}: {summary.describe()}")


def run_durability(
    service: EvidenceService,
    *,
    cycles: int,
    load_kg: float,
    speed: int,
    progress: Progress,
    cancelled: Callable[[], bool] = never,
    seed: int = 0,
) -> CampaignOutcome:
    """Run `cycles` cycles on the simulated plant, logging each one as evidence."""
    from supervisor.simulate import Scenario, SimulationRequest

    title = f"Simulated durability: {cycles} cycles at {load_kg:g} kg, speed {speed} (TUI)"
    campaign = service.start_campaign(
        title,
        load_kg=load_kg,
        speed=speed,
        criteria=DurabilityCriteria(cycles_required=cycles),
    )
    log = service.start_temperature_log(f"Temperatures of {campaign.id}", campaign=campaign.id)
    written = (campaign.id, log.id)
    scenario = Scenario(SimulationRequest(cycles=cycles, load_kg=load_kg, speed=speed, seed=seed))
    progress(0, cycles, "starting the simulated supervisor")
    if not scenario.start():
        reason = scenario.refused or f"the robot did not reach the seat ({scenario.state})"
        return CampaignOutcome(written, f"{campaign.id}: not started: {reason}")
    done = 0
    for number in range(1, cycles + 1):
        if cancelled():
            return CampaignOutcome(written, f"{campaign.id}: cancelled after {done} cycles")
        ok = scenario.cycle()
        _log_cycle(service, scenario, campaign.id, log.id, number, ok)
        done = number
        progress(done, cycles, f"cycle {number}/{cycles} ({scenario.state})")
        if not ok:
            reason = scenario.refused or f"stopped in {scenario.state}"
            return CampaignOutcome(
                written, f"{campaign.id}: cycle {number} did not complete: {reason}"
            )
    final = service.get(campaign.id)
    return CampaignOutcome(written, f"{campaign.id}: {final.summary()} — {final.result.value}")


def _log_cycle(
    service: EvidenceService, scenario: Scenario, campaign: str, log: str, number: int, ok: bool
) -> None:
    """Record the cycle just run (when the supervisor recorded one) and a temperature reading."""
    records = scenario.sup.cycles
    if records:
        rec = records[-1]
        service.add_cycle(
            campaign,
            max(rec.duration_s, 0.01),
            completed=rec.completed and ok,
            number=number,
            peak_load_pct=max(
                rec.peak_load_left_pct, rec.peak_load_right_pct, rec.peak_load_sub_pct
            ),
            max_temperature_c=rec.max_temperature_c,
        )
    temps = scenario.sup.snapshot().temperatures_c
    drivers = [t for t in (temps.left, temps.right, temps.sub) if t is not None]
    service.add_temperature(log, control_unit_c=temps.control_unit, drivers_c=drivers, cycle=number)
