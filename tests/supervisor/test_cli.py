"""`riseguard-supervisor simulate` and `verify`: JSON shape, values a user checks, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from supervisor.cli import app

runner = CliRunner()


def simulate(*args: str) -> dict[str, object]:
    r = runner.invoke(app, ["simulate", "--json", *args])
    assert r.exit_code == 0, r.output
    out: dict[str, object] = json.loads(r.stdout)
    return out


def test_simulate_prints_one_object_with_the_documented_fields() -> None:
    out = simulate("--cycles", "2", "--speed", "10", "--load-kg", "10")
    for key in (
        "software_version",
        "cycles_completed",
        "final_state",
        "cycle_durations_s",
        "max_sync_error_mm",
        "max_load_factor_pct",
        "max_temperature_c",
        "deadline_misses",
        "faults",
    ):
        assert key in out
    assert out["cycles_completed"] == 2 and out["final_state"] == "seat"
    durations = out["cycle_durations_s"]
    assert isinstance(durations, list) and len(durations) == 2
    # stand 4.4 s + hold 2 s + return 4.4 s at speed 10 (plus one tick per edge)
    assert all(abs(d - 10.82) < 0.05 for d in durations)
    loads = out["max_load_factor_pct"]
    assert isinstance(loads, dict) and set(loads) == {"left", "right", "sub"}
    assert out["faults"] == []


def test_simulate_injected_sync_loss_reports_detection_and_stop() -> None:
    out = simulate("--speed", "10", "--inject", "sync_loss@2.0", "--seed", "3")
    assert out["final_state"] == "protective_stop"
    faults = out["faults"]
    assert isinstance(faults, list)
    f = faults[0]
    assert f["safety_function"] == "SF-SYNC"
    assert f["injected_at_s"] == 2.0
    assert 2.0 <= f["detected_at_s"] <= 2.2
    assert f["stop_commanded_at_s"] == f["detected_at_s"]
    assert f["pulses_after_stop"] == 0
    assert f["travel_after_stop_mm"] < 0.5


def test_simulate_recover_adds_recovered_at_s_to_the_faults() -> None:
    """`--recover` runs the documented recovery; the faults gain `recovered_at_s`, no key lost."""
    plain = simulate("--speed", "10", "--inject", "sync_loss@2.0", "--seed", "3")
    out = simulate("--speed", "10", "--inject", "sync_loss@2.0", "--seed", "3", "--recover")
    assert set(out) == set(plain)
    assert out["final_state"] == "seat"
    faults, before = out["faults"], plain["faults"]
    assert isinstance(faults, list) and faults and isinstance(before, list)
    for f, g in zip(faults, before, strict=False):
        assert set(f) == set(g) | {"recovered_at_s"}
        assert f["recovered_at_s"] > f["detected_at_s"]
    assert all("recovered_at_s" not in g for g in before)


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--inject", "meteor@3"], "inject kind 'meteor'"),
        (["--inject", "estop"], "expected KIND@SECONDS"),
        (["--inject", "estop@soon"], "is not a number"),
        (["--speed", "11"], "--speed 11"),
        (["--cycles", "-1"], "--cycles -1"),
        (["--load-kg", "-5"], "--load-kg -5"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], names: str) -> None:
    r = runner.invoke(app, ["simulate", "--json", *args])
    assert r.exit_code == 2
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and names in lines[0]


def test_verify_writes_evidence_keyed_by_safety_function(tmp_path: Path) -> None:
    out_file = tmp_path / "evidence.json"
    r = runner.invoke(
        app, ["verify", "--runs", "1", "--seed", "4", "--json", "--out", str(out_file)]
    )
    doc = json.loads(r.stdout)  # the progress bar is on stderr, stdout is the JSON alone
    assert json.loads(out_file.read_text()) == doc
    assert "verification: done" in r.stderr and "12/12" in r.stderr  # issue 19
    assert doc["schema"] == "riseguard.verify/1"
    ids = [rec["safety_function"] for rec in doc["records"]]
    assert sorted(ids) == sorted(
        [
            "SF-SYNC",
            "SF-FOLLOWING",
            "SF-SINGULAR",
            "SF-STROKE",
            "SF-OVERLOAD",
            "SF-ESTOP",
            "SF-POWERLOSS",
            "SF-THERMAL",
            "SF-SEATLOAD",
            "SF-WATCHDOG",
            "SF-FEEDBACK",
        ]
    )
    from supervisor.verify_recovery import RECOVERY_KINDS

    assert [rec["kind"] for rec in doc["recovery"]] == list(RECOVERY_KINDS)
    for rec in doc["recovery"]:
        assert rec["runs"] == 1 and rec["passed"], rec["failures"]
        assert rec["worst_time_to_recover_s"] is not None
        assert rec["worst_sync_error_during_recovery_mm"] is not None
    for rec in doc["records"]:
        assert rec["software_version"] == doc["software_version"]
        assert rec["config_hash"] == doc["config_hash"]
        assert rec["runs"] == 1 and rec["passes"] in (0, 1)
    assert r.exit_code == (0 if doc["all_passed"] else 1)
    assert doc["all_passed"], [rec["failures"] for rec in doc["records"] if rec["failures"]]


def test_verify_rejects_zero_runs() -> None:
    r = runner.invoke(app, ["verify", "--runs", "0"])
    assert r.exit_code == 2 and "--runs 0" in r.stderr


@pytest.mark.slow
def test_verify_campaign_passes_with_many_runs() -> None:
    r = runner.invoke(app, ["verify", "--runs", "30", "--seed", "11", "--json"])
    doc = json.loads(r.stdout)
    assert doc["all_passed"], [rec["failures"] for rec in doc["records"] if rec["failures"]]
