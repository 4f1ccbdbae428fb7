"""Eligibility: first limit crossed, ANSUR II reading, height sweeps, CSV output."""

from pathlib import Path

import pytest

from device.person.body import BodyProfile
from device.person.collocation import Outcome
from device.person.eligibility import (
    EligibilityOptions,
    Limit,
    Person,
    PopulationError,
    TrajectoryKind,
    assess,
    assess_population,
    fitted_reference,
    height_sweep,
    parse_heights,
    read_ansur,
    results_csv_text,
    summarise,
)

ANSUR = Path("/work/shared/data/ansur2-lower-limb.csv")
needs_ansur = pytest.mark.skipif(not ANSUR.exists(), reason="ANSUR II extract not present")


def _person(height: float, mass: float | None = None, **kw: float) -> Person:
    body = (
        BodyProfile.from_height(height, mass)
        if not kw
        else BodyProfile(height_m=height, mass_kg=mass or 60.0, **kw)
    )
    return Person(person_id=f"p{height}", body=body)


def test_a_mid_sized_user_is_served() -> None:
    r = assess(_person(1.60))
    assert r.served and r.first_limit is None and r.detail == "served"
    assert r.peak_main_load_factor < 1.0 and r.peak_sub_load_factor < 1.0


def test_short_users_hit_the_bottom_of_the_main_stroke_then_the_d_range() -> None:
    assert assess(_person(1.40)).first_limit is Limit.MAIN_STROKE
    assert assess(_person(1.30)).first_limit is Limit.D_RANGE


def test_tall_users_cross_the_d_range() -> None:
    r = assess(_person(1.90))
    assert r.first_limit is Limit.D_RANGE and "link D range" in r.detail


def test_a_heavy_seat_load_crosses_thrust() -> None:
    light = assess(_person(1.60, 50.0), EligibilityOptions(seat_share=0.1))
    heavy = assess(_person(1.60, 120.0), EligibilityOptions(seat_share=0.5))
    assert light.served
    assert heavy.first_limit is Limit.THRUST and heavy.peak_sub_load_factor > 1.0


def test_design_rules_are_notes_not_limits() -> None:
    r = assess(_person(1.60, 85.0), EligibilityOptions(seat_share=0.1))
    assert r.served
    assert any("thrust-limited" in n for n in r.design_notes)


def test_fitted_reference_scales_its_timing_with_leg_length() -> None:
    short = fitted_reference(BodyProfile.from_height(1.45))
    tall = fitted_reference(BodyProfile.from_height(1.85))
    assert short.duration_s < tall.duration_s
    assert short.thigh[-1] == pytest.approx(tall.thigh[-1])


def test_the_optimal_route_plans_each_persons_own_movement() -> None:
    person = _person(1.65, 60.0)
    opt = assess(person, EligibilityOptions(trajectory=TrajectoryKind.OPTIMAL))
    assert opt.optimum is Outcome.RUN and opt.served
    assert opt.duration_s == pytest.approx(fitted_reference(person.body).duration_s, abs=0.02)


def test_parallel_and_serial_runs_agree() -> None:
    people = height_sweep(parse_heights("150:170:10"))
    assert assess_population(people, workers=2) == assess_population(people)


@pytest.mark.parametrize(
    ("spec", "expected"), [("140:142", [1.40, 1.41, 1.42]), ("140:141:0.5", [1.40, 1.405, 1.41])]
)
def test_parse_heights(spec: str, expected: list[float]) -> None:
    assert parse_heights(spec) == pytest.approx(expected)


@pytest.mark.parametrize("spec", ["140", "a:b", "190:140", "140:190:0", "50:60"])
def test_bad_height_ranges_are_one_line_errors(spec: str) -> None:
    with pytest.raises(PopulationError, match="--heights"):
        parse_heights(spec)


@needs_ansur
def test_first_200_ansur_people() -> None:
    people = read_ansur(ANSUR, limit=200)
    assert len(people) == 200
    first = people[0].body
    # README: lengths in mm, weight in tenths of a kg (815 = 81.5 kg).
    assert first.height_m == pytest.approx(1.776) and first.mass_kg == pytest.approx(81.5)
    assert first.shank == pytest.approx((491 - 77) / 1000)
    results = assess_population(people)
    counts = summarise(results)
    assert sum(counts.values()) == 200 and counts.get("served", 0) > 20
    text = results_csv_text(results)
    assert text.count("\n") == 201 and text.startswith("person_id,sex,height_m")


@needs_ansur
@pytest.mark.slow
def test_the_whole_ansur_population() -> None:
    results = assess_population(read_ansur(ANSUR), workers=2)
    assert len(results) == 6068
    assert summarise(results).get("served", 0) > 1000


def test_bad_population_files(tmp_path: Path) -> None:
    head = "sex,stature,tibialheight,lateralmalleolusheight,trochanterionheight,weightkg\n"
    f = tmp_path / "pop.csv"
    f.write_text(head + "M,1776,491,77,919,815\nM,17x6,491,77,919,815\n", encoding="utf-8")
    with pytest.raises(PopulationError, match=r"pop\.csv: line 3: column 'stature'"):
        read_ansur(f)
    f.write_text(head.replace("weightkg", "mass") + "M,1776,491,77,919,815\n", encoding="utf-8")
    with pytest.raises(PopulationError, match="line 1: missing column"):
        read_ansur(f)
    f.write_text(head + "M,3100,491,77,919,815\n", encoding="utf-8")
    with pytest.raises(PopulationError, match="line 2: height_m"):
        read_ansur(f)
    with pytest.raises(PopulationError, match="file not found"):
        read_ansur(tmp_path / "none.csv")
