"""Who the robot can serve: fit, plan and check each person, and name the first limit crossed.

For each body: fit the robot (D, spacer), plan a movement (the built-in reference fitted to the
body, or the person's own optimum inside the robot's limits, device.person.collocation, whose
phase-1 relaxation names the binding limit of a person no run exists for), build the speed-10
pulse schedule and check strokes, speeds,
singularity margin (device.motion.feasibility) and thrust (device.motion.statics) at the
person's seat load.
Populations come from the ANSUR II extract (data/README.md) or a sweep of heights.
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from enum import StrEnum
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from device.errors import DeviceError
from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits
from device.motion.feasibility import Violation, check_schedule
from device.motion.load_model import load_rate_violations, load_rates
from device.motion.reference import REFERENCE_DURATION_S, reference_trajectory
from device.motion.schedule import PulseSchedule, build_schedule
from device.motion.statics import SeatLoad, thrust_profile, thrust_violations
from device.motion.trajectory import JointTrajectory
from device.person.body import BodyError, BodyProfile
from device.person.collocation import CollocationSettings, Outcome, robot_optimum
from device.person.fitting import Reason, ShankLinkMode, fit
from device.person.regressions import SweepMass, body_from_stature
from device.person.segments import Sex

REFERENCE_LEG_M = 0.390 + 0.396  # Table 1: D + L_STL, the paper's design subject
DEFAULT_SEAT_SHARE = 15.0 / 65.3  # §5.1: 10–20 kg on the seat for adults of 65.3 kg


class PopulationError(DeviceError, ValueError):
    """A population file or height range that cannot be read (one line: file, row, column)."""


class Limit(StrEnum):
    """The first limit a person crosses (or none: served)."""

    D_RANGE = "D range"
    SPACER_RANGE = "spacer range"
    THIGH = "thigh length"
    MAIN_STROKE = "main stroke"
    SUB_STROKE = "sub stroke"
    SPEED = "speed"
    SINGULARITY = "singularity"
    THRUST = "thrust"
    BALANCE = "seat-off balance"


_FIT_LIMITS = {
    Reason.SHANK_RANGE: Limit.D_RANGE,
    Reason.SPACER_RANGE: Limit.SPACER_RANGE,
    Reason.THIGH_SHORT: Limit.THIGH,
}


class TrajectoryKind(StrEnum):
    """Which movement is planned for each person."""

    REFERENCE = "reference"
    OPTIMAL = "optimal"


class LoadModelKind(StrEnum):
    """Which load model decides thrust: calibrated to the paper's load rates, or static."""

    CALIBRATED = "calibrated"  # device.motion.load_model: fitted to Fig. 13 / Fig. S2
    STATIC = "static"  # device.motion.statics: force against catalogue thrust (conservative)


class EligibilityOptions(BaseModel):
    """How people are assessed: the movement, the seat load and the robot setting."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    trajectory: TrajectoryKind = TrajectoryKind.REFERENCE
    seat_share: float = Field(default=DEFAULT_SEAT_SHARE, ge=0.0, le=1.0)
    seat_mass_kg: float = Field(default=5.0, ge=0.0)
    speed: int = Field(default=10, ge=1, le=10)
    shank_link_mode: ShankLinkMode = ShankLinkMode.STEPLESS
    collocation: CollocationSettings = CollocationSettings()
    load_model: LoadModelKind = LoadModelKind.CALIBRATED


class Person(BaseModel):
    """One person of a population: an identifier and a body."""

    model_config = ConfigDict(frozen=True)

    person_id: str
    body: BodyProfile


class EligibilityResult(BaseModel):
    """The verdict for one person, with the numbers behind it."""

    model_config = ConfigDict(frozen=True)

    person_id: str
    height_m: float
    mass_kg: float
    sex: Sex
    shank_link_m: float
    ankle_spacer_mm: int
    served: bool
    first_limit: Limit | None
    detail: str
    design_notes: tuple[str, ...]
    main_length_range_m: tuple[float, float]
    sub_length_range_m: tuple[float, float]
    min_singularity_margin_deg: float
    peak_main_load_factor: float
    peak_sub_load_factor: float
    duration_s: float
    optimum: Outcome | None = None  # own optimum: run / infeasible (binding proved) / not converged


def fitted_reference(body: BodyProfile) -> JointTrajectory:
    """The reference movement for this body: the same angles, Froude-scaled timing.

    Segment angles are scale-free; a pendulum-like movement keeps its Froude number when its
    duration scales with √(leg length), so the reference's 4.4 s is scaled by √(leg / 0.786 m).
    """
    leg = body.shank + body.thigh
    return reference_trajectory(REFERENCE_DURATION_S * math.sqrt(leg / REFERENCE_LEG_M))


def _violation_limit(v: Violation) -> Limit:
    if v.check == "stroke":
        return Limit.MAIN_STROKE if v.axis == "main" else Limit.SUB_STROKE
    if v.check in ("speed", "pulse frequency"):
        return Limit.SPEED
    if v.check == "thrust":
        return Limit.THRUST
    return Limit.SINGULARITY


def _thrust_check(
    schedule: PulseSchedule,
    geometry: Geometry,
    load: SeatLoad,
    limits: ActuatorLimits,
    kind: LoadModelKind,
) -> tuple[tuple[float, float], tuple[Violation, ...]]:
    """Peak main and sub load factors, and the thrust violations, by the chosen load model."""
    if kind is LoadModelKind.STATIC:
        thrust = thrust_profile(schedule, geometry, load, limits)
        peaks = (thrust.peak_main_load_factor, thrust.peak_sub_load_factor)
        return peaks, thrust_violations(thrust)
    rates = load_rates(schedule, geometry, load, limits)
    return (rates.peak_main, rates.peak_sub), load_rate_violations(rates)


def assess(
    person: Person,
    options: EligibilityOptions | None = None,
    base: Geometry | None = None,
    limits: ActuatorLimits | None = None,
) -> EligibilityResult:
    """Fit, plan and check one person; `first_limit` is None when the person is served."""
    options = options or EligibilityOptions()
    limits = limits or ActuatorLimits()
    body = person.body
    setup = fit(body, base, options.shank_link_mode)
    load = SeatLoad.user_share(body.mass_kg, options.seat_share, options.seat_mass_kg)
    physical = [i for i in setup.issues if i.physical]
    optimum: Outcome | None = None
    proved: tuple[Limit, str] | None = None
    trajectory = fitted_reference(body)
    if options.trajectory is TrajectoryKind.OPTIMAL and not physical:
        result = robot_optimum(
            body, setup.geometry, load, trajectory.duration_s, limits, options.collocation
        )
        trajectory, optimum = result.trajectory, result.report.outcome
        if result.report.binding is not None:
            proved = Limit(result.report.binding.value), result.report.detail
    schedule = build_schedule(trajectory, setup.geometry, limits, options.speed)
    report = check_schedule(schedule, setup.geometry, limits)
    peaks, over = _thrust_check(schedule, setup.geometry, load, limits, options.load_model)
    found = sorted(
        (*report.violations, *over),
        key=lambda v: (v.step, list(Limit).index(_violation_limit(v))),
    )
    first: Limit | None
    if physical:
        first, detail = _FIT_LIMITS[physical[0].reason], physical[0].message
    elif proved is not None:
        first, detail = proved
    elif found:
        first, detail = _violation_limit(found[0]), found[0].message
        if optimum is Outcome.NOT_CONVERGED:
            detail = f"optimiser did not converge; {detail}"
    else:
        first, detail = None, "served"
    return EligibilityResult(
        person_id=person.person_id,
        height_m=body.height_m,
        mass_kg=body.mass_kg,
        sex=body.sex,
        shank_link_m=setup.shank_link_m,
        ankle_spacer_mm=setup.ankle_spacer_mm,
        served=first is None,
        first_limit=first,
        detail=detail,
        design_notes=tuple(i.message for i in setup.issues if not i.physical),
        main_length_range_m=report.main_length_range_m,
        sub_length_range_m=report.sub_length_range_m,
        min_singularity_margin_deg=report.min_singularity_margin_deg,
        peak_main_load_factor=peaks[0],
        peak_sub_load_factor=peaks[1],
        duration_s=schedule.duration_s,
        optimum=optimum,
    )


def _assess_chunk(args: tuple[list[Person], EligibilityOptions]) -> list[EligibilityResult]:
    people, options = args
    return [assess(p, options) for p in people]


def assess_population(
    people: Sequence[Person],
    options: EligibilityOptions | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> list[EligibilityResult]:
    """Assess everyone, in input order; `workers` > 1 uses that many processes.

    `progress(n)` is called after each batch of n people.
    """
    options = options or EligibilityOptions()
    if workers <= 1:
        out = []
        for p in people:
            out.append(assess(p, options))
            if progress:
                progress(1)
        return out
    size = 25
    chunks = [(list(people[i : i + size]), options) for i in range(0, len(people), size)]
    results: list[EligibilityResult] = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for batch in pool.map(_assess_chunk, chunks):
            results.extend(batch)
            if progress:
                progress(len(batch))
    return results


def summarise(results: Iterable[EligibilityResult]) -> dict[str, int]:
    """Counts: 'served' and each first limit crossed, in the order of `Limit`."""
    counts = Counter("served" if r.served else str(r.first_limit) for r in results)
    order = ["served", *[str(limit) for limit in Limit]]
    return {k: counts[k] for k in order if counts[k]}


def parse_heights(spec: str) -> list[float]:
    """'140:190:1' (cm, inclusive) → heights in metres; one-line PopulationError if malformed."""
    parts = spec.split(":")
    try:
        nums = [float(p) for p in parts]
    except ValueError as exc:
        raise PopulationError(f"--heights '{spec}': expected START:STOP[:STEP] in cm") from exc
    if len(nums) not in (2, 3):
        raise PopulationError(f"--heights '{spec}': expected START:STOP[:STEP] in cm")
    start, stop = nums[0], nums[1]
    step = nums[2] if len(nums) == 3 else 1.0
    if step <= 0 or stop < start:
        raise PopulationError(f"--heights '{spec}': need STOP ≥ START and STEP > 0")
    if not (start >= 100.0 and stop <= 230.0):
        raise PopulationError(f"--heights '{spec}': heights must lie within 100–230 cm")
    n = math.floor((stop - start) / step + 1e-9) + 1
    return [round(start + i * step, 6) / 100.0 for i in range(n)]


def height_sweep(
    heights_m: Sequence[float], sex: Sex = Sex.MALE, mass: SweepMass = SweepMass.BMI
) -> list[Person]:
    """Bodies from height: D, thigh and malleolus height from the per-sex ANSUR II regressions
    on stature (device.person.regressions), not from height ratios; mass by `mass`."""
    return [
        Person(person_id=f"H{h * 100:.1f}", body=body_from_stature(h, sex, mass)) for h in heights_m
    ]


ANSUR_COLUMNS = (
    "sex",
    "stature",
    "tibialheight",
    "lateralmalleolusheight",
    "trochanterionheight",
    "weightkg",
)


def _ansur_numbers(path: Path, line: int, row: list[str], col: dict[str, int]) -> dict[str, float]:
    """The row's numeric columns (every ANSUR column but `sex`), as read from the file."""
    values: dict[str, float] = {}
    for c in ANSUR_COLUMNS[1:]:
        try:
            values[c] = float(row[col[c]])
        except (IndexError, ValueError):
            got = row[col[c]] if col[c] < len(row) else "nothing"
            raise PopulationError(
                f"{path}: line {line}: column '{c}': expected a number, got {got!r}"
            ) from None
    return values


def _ansur_body(path: Path, line: int, sex: str, values: dict[str, float]) -> BodyProfile:
    """The body of one ANSUR row (mm and tenths of a kilogram); invalid bodies name the line."""
    try:
        return BodyProfile(
            height_m=values["stature"] / 1000.0,
            mass_kg=values["weightkg"] / 10.0,
            sex=sex,
            shank_length_m=(values["tibialheight"] - values["lateralmalleolusheight"]) / 1000,
            thigh_length_m=(values["trochanterionheight"] - values["tibialheight"]) / 1000,
            malleolus_height_m=values["lateralmalleolusheight"] / 1000.0,
        )
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"]) or "row"
        msg = str(first["msg"]).removeprefix("Value error, ")
        raise PopulationError(f"{path}: line {line}: {field}: {msg}") from exc
    except BodyError as exc:
        raise PopulationError(f"{path}: line {line}: {exc}") from exc


def read_ansur(path: Path, limit: int | None = None) -> list[Person]:
    """People of the ANSUR II extract: lengths in mm, `weightkg` in tenths of a kilogram.

    D = tibialheight − lateralmalleolusheight, ankle = lateralmalleolusheight, thigh =
    trochanterionheight − tibialheight (data/README.md).
    """
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError as exc:
        raise PopulationError(f"{path}: file not found") from exc
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        raise PopulationError(f"{path}: empty file (expected a header row)")
    names = [h.strip() for h in header]
    missing = [c for c in ANSUR_COLUMNS if c not in names]
    if missing:
        raise PopulationError(f"{path}: line 1: missing column(s) {', '.join(missing)}")
    col = {c: names.index(c) for c in ANSUR_COLUMNS}
    people: list[Person] = []
    for line, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        values = _ansur_numbers(path, line, row, col)
        body = _ansur_body(path, line, row[col["sex"]].strip(), values)
        people.append(Person(person_id=f"{Path(path).stem}:{line}", body=body))
        if limit is not None and len(people) >= limit:
            break
    return people


RESULT_COLUMNS = (
    "person_id",
    "sex",
    "height_m",
    "mass_kg",
    "shank_link_m",
    "ankle_spacer_mm",
    "served",
    "first_limit",
    "detail",
    "design_notes",
    "main_min_m",
    "main_max_m",
    "sub_min_m",
    "sub_max_m",
    "min_singularity_margin_deg",
    "peak_main_load_factor",
    "peak_sub_load_factor",
    "duration_s",
    "optimum",
)


def results_csv_text(results: Iterable[EligibilityResult]) -> str:
    """The results as CSV text, one row per person (RESULT_COLUMNS)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(RESULT_COLUMNS)
    for r in results:
        w.writerow(
            [
                r.person_id,
                r.sex.value,
                f"{r.height_m:.4f}",
                f"{r.mass_kg:.1f}",
                f"{r.shank_link_m:.4f}",
                r.ankle_spacer_mm,
                "yes" if r.served else "no",
                "" if r.first_limit is None else r.first_limit.value,
                r.detail,
                "; ".join(r.design_notes),
                f"{r.main_length_range_m[0]:.4f}",
                f"{r.main_length_range_m[1]:.4f}",
                f"{r.sub_length_range_m[0]:.4f}",
                f"{r.sub_length_range_m[1]:.4f}",
                f"{r.min_singularity_margin_deg:.2f}",
                f"{r.peak_main_load_factor:.3f}",
                f"{r.peak_sub_load_factor:.3f}",
                f"{r.duration_s:.2f}",
                "" if r.optimum is None else r.optimum.value,
            ]
        )
    return out.getvalue()
