"""`riseguard eligibility` and `riseguard evaluate` end to end: tables, files, exit code 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from device.model.geometry import Geometry
from device.motion.reference import reference_trajectory
from device.motion.schedule import build_schedule
from device.motion.schedule_io import write_schedule_csv
from safetycase.cli import app
from tests.device.analysis.synthetic_trials import synthetic_positions, write_plain_trial

runner = CliRunner()
PNG = b"\x89PNG\r\n\x1a\n"
ANSUR = Path("/work/shared/data/ansur2-lower-limb.csv")


def _invoke(*args: str | Path) -> tuple[int, str, str]:
    result = runner.invoke(app, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def test_height_sweep_table_csv_and_plot(tmp_path: Path) -> None:
    out, plot = tmp_path / "sweep.csv", tmp_path / "sweep.png"
    code, stdout, _ = _invoke("eligibility", "--heights", "130:190:5", "--out", out, "--plot", plot)
    assert code == 0, stdout
    assert "served" in stdout and "D range" in stdout and "13 people" in stdout
    rows = list(csv.DictReader(out.open(encoding="utf-8")))
    assert len(rows) == 13
    by_height = {round(float(r["height_m"]) * 100): r for r in rows}
    assert by_height[160]["served"] == "yes" and by_height[130]["first_limit"] == "D range"
    assert plot.read_bytes().startswith(PNG)


@pytest.mark.skipif(not ANSUR.exists(), reason="ANSUR II extract not present")
def test_population_run_shows_progress_on_stderr(tmp_path: Path) -> None:
    code, stdout, stderr = _invoke("eligibility", "--population", ANSUR, "--limit", "60")
    assert code == 0, stdout
    assert "60 people" in stdout and "60/60" in stderr
    final = [line for line in stderr.splitlines() if "60/60" in line][-1]
    assert "elapsed" in final and "left" in final  # time spent and time remaining (issue 19)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "exactly one of"),
        (["--heights", "140:190", "--population", "x.csv"], "exactly one of"),
        (["--heights", "190:140"], "--heights '190:140'"),
        (["--population", "missing.csv"], "missing.csv: file not found"),
    ],
)
def test_bad_eligibility_input_exits_2_and_writes_nothing(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "never.csv"
    code, _, stderr = _invoke("eligibility", *args, "--out", out)
    assert code == 2 and message in stderr and stderr.count("\n") == 1
    assert not out.exists()


@pytest.fixture(scope="module")
def evaluation_inputs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    d = tmp_path_factory.mktemp("evaluate")
    g = Geometry()
    schedule = build_schedule(reference_trajectory(), g)
    target = d / "schedule.csv"
    write_schedule_csv(schedule, target)
    trials = []
    for k, drop in enumerate((0.0, 0.010, 0.020)):
        t, m = synthetic_positions(schedule, g, seed=k, hip_drop_m=drop)
        trials.append(write_plain_trial(d / f"trial{k}.csv", t, m))
    return target, trials


def test_evaluate_reports_metrics_as_json_and_plots(
    tmp_path: Path, evaluation_inputs: tuple[Path, list[Path]]
) -> None:
    target, trials = evaluation_inputs
    plot = tmp_path / "repro.png"
    args: list[str | Path] = ["evaluate", "--target", target, "--json", "--plot", plot]
    for t in trials:
        args += ["--measured", t]
    code, stdout, _ = _invoke(*args)
    assert code == 0, stdout
    body = json.loads(stdout)
    assert len(body["trials"]) == 3
    hips = [t["hip"]["median_nearest_mm"] for t in body["trials"]]
    assert hips[0] < hips[1] < hips[2]  # the growing hip drop shows
    assert body["knee_median_nearest_mm"] < 1.0  # the knee follows its arc
    assert 380 <= body["total_movement_mm"] <= 420
    assert plot.read_bytes().startswith(PNG)


def test_evaluate_table(evaluation_inputs: tuple[Path, list[Path]]) -> None:
    target, trials = evaluation_inputs
    code, stdout, _ = _invoke("evaluate", "--target", target, "--measured", trials[0])
    assert code == 0
    assert "median nearest distance: knee" in stdout and "trial0.csv" in stdout


def test_evaluate_bad_input_exits_2(
    tmp_path: Path, evaluation_inputs: tuple[Path, list[Path]]
) -> None:
    target, trials = evaluation_inputs
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,knee_x\n", encoding="utf-8")
    code, _, stderr = _invoke("evaluate", "--target", target, "--measured", bad)
    assert code == 2 and "bad.csv: line 1" in stderr
    code, _, stderr = _invoke("evaluate", "--target", trials[0], "--measured", trials[0])
    assert code == 2 and "missing column(s)" in stderr


def _bad_trial(kind: str, good: Path, path: Path) -> Path:
    """A copy of a good plain trial with one defect the reader used to let through."""
    lines = good.read_text(encoding="utf-8").splitlines()
    if kind == "huge":
        cells = lines[50].split(",")
        cells[4] = "1e308"
        lines[50] = ",".join(cells)
    elif kind == "millimetres":
        scaled = [
            ",".join([r.split(",")[0]] + [f"{float(c) * 1000:.3f}" for c in r.split(",")[1:]])
            for r in lines[1:]
        ]
        lines = lines[:1] + scaled
    elif kind == "moving-start":
        lines = lines[:1] + lines[1 + 180 :]  # cut 1 s into the rise: it is under way
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("huge", "line 51: column 'knee_x'"),
        ("millimetres", "millimetres read as metres"),
        ("moving-start", "no still start"),
    ],
)
def test_evaluate_refuses_bad_trials_with_exit_2_and_writes_nothing(
    tmp_path: Path, evaluation_inputs: tuple[Path, list[Path]], kind: str, message: str
) -> None:
    target, trials = evaluation_inputs
    bad = _bad_trial(kind, trials[0], tmp_path / f"{kind}.csv")
    plot = tmp_path / "never.png"
    code, stdout, stderr = _invoke(
        "evaluate", "--target", target, "--measured", trials[1], "--measured", bad, "--plot", plot
    )
    assert code == 2, (stdout, stderr)
    assert stderr.count("\n") == 1 and str(bad) in stderr and message in stderr, stderr
    assert not plot.exists()


def test_plan_with_a_body_plans_the_users_optimum(tmp_path: Path) -> None:
    body = tmp_path / "BODY.toml"
    body.write_text('[body]\nheight_m = 1.62\nmass_kg = 55\nsex = "F"\n', encoding="utf-8")
    out = tmp_path / "schedule.csv"
    code, stdout, _ = _invoke("plan", "--body", body, "--out", out)
    assert code == 0, stdout
    assert "personalised optimum" in stdout
    rows = list(csv.DictReader(out.open(encoding="utf-8")))
    # D fitted to the body (0.246 × 1.62 m), so the seated knee is 0.399 m above the ankle.
    assert float(rows[0]["knee_y_m"]) - float(rows[0]["hip_y_m"]) == pytest.approx(0.0, abs=1e-9)
    assert float(rows[0]["knee_y_m"]) == pytest.approx(0.090 + 0.013 + 0.246 * 1.62, abs=1e-3)


def test_plan_with_a_bad_body_exits_2_and_writes_nothing(tmp_path: Path) -> None:
    body = tmp_path / "tall.toml"
    body.write_text("height_m = 3.0\nmass_kg = 70\n", encoding="utf-8")
    out = tmp_path / "schedule.csv"
    code, _, stderr = _invoke("plan", "--body", body, "--out", out)
    assert code == 2 and "tall.toml: field 'height_m'" in stderr and not out.exists()
    code, _, stderr = _invoke("plan", "--body", body, "--angles", body, "--out", out)
    assert code == 2 and "give one trajectory source" in stderr


def test_every_first_limit_has_a_colour_in_the_eligibility_figures() -> None:
    """A limit without a colour would leave its people off the scatter plots."""
    from device.person.eligibility import Limit
    from safetycase.figures.eligibility import OUTCOME_COLOURS

    assert {limit.value for limit in Limit} | {"served"} == set(OUTCOME_COLOURS)
