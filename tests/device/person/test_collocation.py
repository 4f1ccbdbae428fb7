"""The robot-feasible personal optimum: checked limits, reproducible, binding limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from device.model.geometry import Geometry, StrokeWindow
from device.model.kinematics import forward
from device.model.limits import ActuatorLimits
from device.motion.feasibility import check_schedule
from device.motion.load_model import load_rate_violations, load_rates
from device.motion.schedule import build_schedule
from device.motion.statics import SeatLoad
from device.person.body import BodyProfile
from device.person.collocation import Family, Outcome, robot_optimum
from device.person.eligibility import (
    DEFAULT_SEAT_SHARE,
    EligibilityOptions,
    Limit,
    Person,
    TrajectoryKind,
    assess,
    assess_population,
    fitted_reference,
    read_ansur,
)
from device.person.fitting import fit
from device.person.regressions import body_from_stature
from device.person.segments import Sex

LIMITS = ActuatorLimits()


def _solve(body: BodyProfile, base: Geometry | None = None, share: float = DEFAULT_SEAT_SHARE):  # type: ignore[no-untyped-def]
    setup = fit(body, base)
    load = SeatLoad.user_share(body.mass_kg, share)
    duration = fitted_reference(body).duration_s
    return setup, load, robot_optimum(body, setup.geometry, load, duration, LIMITS)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    height=st.floats(1.58, 1.88),
    mass=st.floats(50.0, 100.0),
    sex=st.sampled_from([Sex.MALE, Sex.FEMALE]),
)
def test_a_returned_optimum_passes_the_numpy_feasibility_checks(
    height: float, mass: float, sex: Sex
) -> None:
    body = body_from_stature(height, sex).model_copy(update={"mass_kg": mass})
    setup, load, result = _solve(body)
    assert result.report.outcome is not Outcome.NOT_CONVERGED, result.report.detail
    if result.report.outcome is Outcome.RUN:
        schedule = build_schedule(result.trajectory, setup.geometry, LIMITS, speed=10)
        report = check_schedule(schedule, setup.geometry, LIMITS)
        assert report.feasible, report.first.message if report.first else ""
        rates = load_rates(schedule, setup.geometry, load, LIMITS)
        assert not load_rate_violations(rates)
        # the movement is the user's: seated to standing with the trunk upright at the end
        assert math.degrees(result.trajectory.thigh[-1]) == pytest.approx(90.0, abs=1e-6)


def test_the_same_person_gets_the_same_optimum_and_a_warm_start_keeps_it() -> None:
    body = BodyProfile(height_m=1.70, mass_kg=65.0)
    _, _, first = _solve(body)
    _, _, again = _solve(body)
    assert first.report.outcome is Outcome.RUN
    np.testing.assert_array_equal(first.solution, again.solution)
    setup = fit(body)
    restarted = robot_optimum(
        body,
        setup.geometry,
        SeatLoad.user_share(body.mass_kg, DEFAULT_SEAT_SHARE),
        fitted_reference(body).duration_s,
        LIMITS,
        start=first.solution,
    )
    assert restarted.report.outcome is Outcome.RUN
    assert restarted.report.cost == pytest.approx(first.report.cost, rel=1e-5)


def _short_main_stroke(body: BodyProfile) -> Geometry:
    """An installation whose main stroke ends 20 mm short of this user's standing length."""
    g = fit(body).geometry
    standing = float(forward(math.pi / 2, math.pi / 2, g).main_length)
    return Geometry(main_stroke=StrokeWindow(min_m=0.12, max_m=standing - 0.020))


def test_a_user_too_tall_for_the_main_stroke_gets_it_as_the_proved_binding_limit() -> None:
    body = body_from_stature(1.86, Sex.MALE)
    _, _, result = _solve(body, _short_main_stroke(body))
    assert result.report.outcome is Outcome.INFEASIBLE
    assert result.report.binding is Family.MAIN_STROKE
    # the relaxation drops the planning reserves: the bare stroke end is 20 mm short
    assert result.report.slacks[Family.MAIN_STROKE.value] == pytest.approx(20.0, abs=0.5)
    others = [v for k, v in result.report.slacks.items() if k != Family.MAIN_STROKE.value]
    assert max(others) < 0.01


def test_eligibility_reports_the_binding_limit_of_a_person_no_run_exists_for() -> None:
    body = body_from_stature(1.86, Sex.MALE)
    person = Person(person_id="tall", body=body)
    options = EligibilityOptions(trajectory=TrajectoryKind.OPTIMAL)
    r = assess(person, options, base=_short_main_stroke(body))
    assert not r.served
    assert r.first_limit is Limit.MAIN_STROKE and r.optimum is Outcome.INFEASIBLE
    assert r.detail.startswith("no run exists: main stroke short by")


def test_a_seat_load_beyond_the_sub_actuator_is_a_proved_thrust_limit() -> None:
    body = BodyProfile(height_m=1.75, mass_kg=140.0)
    _, _, result = _solve(body, share=0.6)
    assert result.report.outcome is Outcome.INFEASIBLE
    assert result.report.binding is Family.THRUST


ANSUR = Path("/work/shared/data/ansur2-lower-limb.csv")


@pytest.mark.slow
@pytest.mark.skipif(not ANSUR.exists(), reason="ANSUR II extract not present")
def test_every_ansur_person_in_a_sample_gets_a_verdict_and_runs_pass_the_checks() -> None:
    """Every 60th ANSUR II person: a verdict for ≥ 99 %, and ≥ 98 % of the runs are served."""
    people = read_ansur(ANSUR)[::60]
    results = assess_population(people, EligibilityOptions(trajectory=TrajectoryKind.OPTIMAL))
    verdicts = [r for r in results if r.optimum is not Outcome.NOT_CONVERGED]
    assert len(verdicts) >= 0.99 * len(results)
    runs = [r for r in results if r.optimum is Outcome.RUN]
    assert sum(r.served for r in runs) >= 0.98 * len(runs)
