"""Benchmarks of issues 3 and 18: the robot-feasible personal optimum and ANSUR II eligibility.

Run: `.venv/bin/python bench/bench_personalised.py [--optimal-people N] [--every K]
[--population-only] [--out CSV] [--plot PNG]` (default: all 6,068 people with their own
optimum on two processes; 0 skips that part; --every K takes every K-th person). Prints
the machine's load average before and after, since the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np

from device.analysis.reproduction import median_nearest_distance
from device.model.limits import ActuatorLimits
from device.motion.load_model import CALIBRATED
from device.motion.statics import SeatLoad
from device.person.collocation import CollocationSettings, Outcome, _nlp, robot_optimum
from device.person.eligibility import (
    DEFAULT_SEAT_SHARE,
    EligibilityOptions,
    EligibilityResult,
    Person,
    TrajectoryKind,
    assess_population,
    fitted_reference,
    read_ansur,
    results_csv_text,
    summarise,
)
from device.person.fitting import fit

ANSUR = Path("/work/shared/data/ansur2-lower-limb.csv")
Row = tuple[str, str, str, str]


def timed(fn: Callable[[], object], repeat: int = 1) -> tuple[float, object]:
    """Median wall time of `repeat` calls, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} on {os.cpu_count()} cores"


def _single_optima(people: list[Person]) -> list[Row]:
    """NLP build time, then one optimum per person (wall and CPU) over a spread sample."""
    t0 = time.perf_counter()
    _nlp(ActuatorLimits(), CollocationSettings(), CALIBRATED)
    rows: list[Row] = [
        (
            "collocation NLP built once (CasADi + IPOPT)",
            f"{time.perf_counter() - t0:.2f} s",
            "once",
            "",
        )
    ]
    walls, cpus, outcomes = [], [], Counter[str]()
    for p in people[::120]:
        setup = fit(p.body)
        if not setup.fits:
            continue
        load = SeatLoad.user_share(p.body.mass_kg, DEFAULT_SEAT_SHARE)
        c0, w0 = time.process_time(), time.perf_counter()
        res = robot_optimum(p.body, setup.geometry, load, fitted_reference(p.body).duration_s)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        outcomes[res.report.outcome.value] += 1
    rows.append(
        (
            f"own optimum per person, {len(walls)} ANSUR II people",
            f"{statistics.median(walls):.3f} s",
            "< 0.3 s",
            f"median wall; CPU median {statistics.median(cpus):.3f} s, wall max "
            f"{max(walls):.3f} s; {dict(outcomes)}",
        )
    )
    return rows


def _optimal_population(sample: list[Person]) -> tuple[list[Row], list[EligibilityResult]]:
    """Eligibility with each person's own optimum, on two processes."""
    options = EligibilityOptions(trajectory=TrajectoryKind.OPTIMAL)
    before = _load()
    t0 = time.perf_counter()
    done = [0]

    def progress(n: int) -> None:
        done[0] += n
        if done[0] % 500 < n:
            print(f"  {done[0]} people in {time.perf_counter() - t0:.0f} s; {_load()}", flush=True)

    results = assess_population(sample, options, workers=2, progress=progress)
    t = time.perf_counter() - t0
    counts = summarise(results)
    outcomes = Counter("fit limit" if r.optimum is None else r.optimum.value for r in results)
    verdict = len(results) - outcomes.get(Outcome.NOT_CONVERGED.value, 0)
    return [
        (
            f"eligibility, own optimum, {len(sample)} people (2 processes)",
            f"{t:.1f} s",
            "< 600 s",
            f"{counts}; before: {before}; after: {_load()}",
        ),
        (
            "convergence (a run, or a proved binding limit)",
            f"{100 * verdict / len(results):.2f} %",
            ">= 99 %",
            f"{dict(outcomes)}",
        ),
    ], results


def main() -> None:
    """Run every benchmark and print a table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--optimal-people", type=int, default=None, help="default: everyone")
    parser.add_argument("--every", type=int, default=1, help="own optima for every n-th person")
    parser.add_argument(
        "--population-only", action="store_true", help="skip the single and reference parts"
    )
    parser.add_argument("--out", type=Path, default=None, help="CSV of the own-optimum run")
    parser.add_argument("--plot", type=Path, default=None, help="figure of the own-optimum run")
    args = parser.parse_args()
    print(_load(), flush=True)
    people = read_ansur(ANSUR)
    rows: list[Row] = []
    if not args.population_only:
        rows += _single_optima(people)
        print(*rows, sep="\n", flush=True)
        t, results = timed(lambda: assess_population(people, EligibilityOptions(), workers=1))
        served = summarise(results).get("served", 0)  # type: ignore[arg-type]
        rows.append(
            (
                f"eligibility, fitted reference, {len(people)} people (1 process)",
                f"{t:.1f} s",
                "< 60 s",
                f"{served} served",
            )
        )

    sample = people if args.optimal_people is None else people[: args.optimal_people]
    sample = sample[:: args.every]
    if sample:
        more, own = _optimal_population(sample)
        rows += more
        if args.out:
            args.out.write_text(results_csv_text(own), encoding="utf-8")
        if args.plot:
            from safetycase.figures.eligibility import write_eligibility_figure

            title = f"ANSUR II, own optima: {summarise(own).get('served', 0)} of {len(own)} served"
            write_eligibility_figure(own, args.plot, None, title)

    n = 100_000
    s = np.linspace(0.0, 1.0, n)
    a = np.column_stack((-0.4 + 0.4 * s, 0.48 + 0.4 / (1 + np.exp(-12 * (s - 0.5)))))
    rng = np.random.default_rng(0)
    b = a + np.array([0.0, -0.012]) + rng.normal(0.0, 0.0005, a.shape)
    t, med = timed(lambda: median_nearest_distance(a, b), repeat=3)
    rows.append(
        (
            "median nearest distance, 2 × 100,000 points",
            f"{t:.3f} s",
            "< 1 s",
            f"{float(str(med)) * 1000:.2f} mm",
        )
    )

    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{width}}  {'time':>9}  {'target':>8}  result")
    for name, value, target, note in rows:
        print(f"{name:<{width}}  {value:>9}  {target:>8}  {note}")
    print(_load())


if __name__ == "__main__":
    main()
