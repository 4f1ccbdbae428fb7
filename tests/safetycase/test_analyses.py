"""The safety analyses the case cites: the seeded FMEA and trees, single points, their gaps."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from safetycase.analyses import (
    AnalysesError,
    SafetyAnalyses,
    example_analyses,
    load_analyses,
)
from safetycase.cli import app
from safetycase.fmea.worksheet import Worksheet
from safetycase.gaps import GapKind, single_point_gaps
from supervisor.faults import SafetyFunction

KNOWN = {f"HZ-{n:03d}" for n in range(1, 16)}
runner = CliRunner()


def test_the_seeded_trees_are_worked_by_hand() -> None:
    trees = {t.tree.name: t for t in example_analyses().trees}
    drops = trees["SeatDrops"].analysis
    assert drops.minimal_cut_sets == (
        ("RodEndFails",),
        ("SeatWeldCracks",),
        ("MainsLost", "ScrewsBackDrive"),
        ("OverloadStopFails", "SubNutJams"),
    )
    # Four independent routes into an OR: 1 − Π(1 − p_route).
    survive = (1 - 1e-4) * (1 - 1e-5) * (1 - 0.1 * 1e-4) * (1 - 1e-3 * 1e-3)
    assert math.isclose(drops.probability_exact, 1 - survive, rel_tol=1e-12)
    assert drops.single_points_of_failure == ["RodEndFails", "SeatWeldCracks"]
    assert trees["SeatTilts"].analysis.single_points_of_failure == []
    motion = trees["UnexpectedMotion"].analysis
    assert ("ControllerKeepsPulsing", "ControllerWatchdogFails", "DriverPowerNotCut") in (
        motion.minimal_cut_sets
    )


def test_an_uncovered_single_point_is_a_gap_of_each_hazard_of_its_tree() -> None:
    rows = single_point_gaps(example_analyses(), KNOWN)
    assert {(g.kind, g.hazard) for g in rows} == {
        (GapKind.SINGLE_POINT_UNCOVERED, h) for h in ("HZ-002", "HZ-004", "HZ-011")
    }
    assert len(rows) == 6
    assert (
        "HZ-011: RodEndFails alone causes 'SeatDrops' (tree SeatDrops) and FM-006 "
        "(Rod end / clevis) is detected by no safety function"
    ) in [g.message for g in rows]


def _with_detection(analyses: SafetyAnalyses, mode_id: str) -> SafetyAnalyses:
    assert analyses.fmea is not None
    modes = tuple(
        m.model_copy(
            update={"safety_function": SafetyFunction.OVERLOAD, "diagnostic_coverage": 0.6}
        )
        if m.id == mode_id
        else m
        for m in analyses.fmea.modes
    )
    return dataclasses.replace(analyses, fmea=Worksheet(modes, analyses.fmea.method))


def test_a_single_point_a_safety_function_detects_is_covered() -> None:
    covered = _with_detection(example_analyses(), "FM-006")
    events = {g.message.split(": ")[1].split(" ")[0] for g in single_point_gaps(covered, KNOWN)}
    assert events == {"SeatWeldCracks"}


def test_without_the_fmea_the_reason_is_named_and_a_missing_hazard_is_a_broken_link() -> None:
    bare = dataclasses.replace(example_analyses(), fmea=None)
    rows = single_point_gaps(bare, KNOWN - {"HZ-004"})
    assert any("cites FM-006, which is not in the FMEA" in g.message for g in rows)
    broken = [g for g in rows if g.kind is GapKind.BROKEN_LINK]
    assert [g.message for g in broken] == [
        "fault tree SeatDrops stands for HZ-004, which is not in the register"
    ]


def test_fta_example_writes_a_manifest_that_loads(tmp_path: Path) -> None:
    out = tmp_path / "analyses"
    result = runner.invoke(app, ["fta", "example", "--out", str(out)])
    assert result.exit_code == 0, result.output
    loaded = load_analyses(out / "analyses.toml")
    seeded = example_analyses()
    assert loaded.fmea is not None and seeded.fmea is not None
    assert loaded.fmea.modes == seeded.fmea.modes
    assert [t.analysis.minimal_cut_sets for t in loaded.trees] == [
        t.analysis.minimal_cut_sets for t in seeded.trees
    ]
    again = runner.invoke(app, ["fta", "example", "--out", str(out)])
    assert again.exit_code == 2 and "expected a new or empty folder" in again.output


@pytest.mark.parametrize(
    ("manifest", "message"),
    [
        ('[[tree]]\nfile = "t.xml"\nhazards = ["tilt"]\n', "tree[0]: hazards: expected a list"),
        ('colour = "red"\n', "unknown key 'colour' (expected fmea, tree)"),
        ('[[tree]]\nfile = "t.xml"\nhazards = []\nwho = 1\n', "tree[0]: unknown key 'who'"),
        ("fmea = \n", "expected a TOML file"),
    ],
)
def test_a_bad_manifest_is_one_line(tmp_path: Path, manifest: str, message: str) -> None:
    path = tmp_path / "analyses.toml"
    path.write_text(manifest)
    with pytest.raises(AnalysesError) as err:
        load_analyses(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value)


def test_case_gaps_lists_the_single_points_of_the_analyses(tmp_path: Path, sqlite_url: str) -> None:
    assert runner.invoke(app, ["init", "--db", sqlite_url, "--user", "alice"]).exit_code == 0
    runner.invoke(app, ["fta", "example", "--out", str(tmp_path / "a")])
    args = ["case", "gaps", "--db", sqlite_url, "--user", "alice", "--json"]
    plain = json.loads(runner.invoke(app, args).stdout)  # the register's own trees
    linked = json.loads(
        runner.invoke(app, [*args, "--analyses", str(tmp_path / "a" / "analyses.toml")]).stdout
    )
    points = [g for g in plain if g["kind"] == "single-point-uncovered"]
    assert (
        len(points) == 6 and [g for g in linked if g["kind"] == "single-point-uncovered"] == points
    )
    assert [g for g in linked if g not in plain] == []
    missing = runner.invoke(app, [*args, "--analyses", str(tmp_path / "nothing.toml")])
    assert missing.exit_code == 2 and "nothing.toml: cannot be read" in missing.output
