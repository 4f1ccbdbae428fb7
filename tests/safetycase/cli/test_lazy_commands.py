"""The CLI imports a command's module only when it is used: `riseguard plan` starts quickly."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from safetycase.cli import COMMAND_MODULES, app

HEAVY = ("sqlalchemy", "scipy", "textual", "openpyxl", "matplotlib", "alembic")


def test_plan_runs_without_the_database_or_optimiser_stacks(tmp_path: Path) -> None:
    code = (
        "import json, sys\n"
        "from safetycase.cli import app\n"
        f"sys.argv = ['riseguard', 'plan', '--out', {str(tmp_path / 's.csv')!r}]\n"
        "try:\n"
        "    app()\n"
        "except SystemExit as e:\n"
        "    assert e.code in (0, None), e.code\n"
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
    assert (tmp_path / "s.csv").stat().st_size > 0


def test_help_lists_every_command_in_order() -> None:
    result = CliRunner().invoke(app, ["--help"], terminal_width=200)
    assert result.exit_code == 0
    positions = [result.output.index(f"│ {name} ") for name in COMMAND_MODULES]  # row starts
    assert positions == sorted(positions)


def test_an_unknown_command_is_a_usage_error() -> None:
    result = CliRunner().invoke(app, ["no-such-command"])
    assert result.exit_code == 2
    assert "No such command" in result.output


def test_a_misspelt_command_gets_a_suggestion() -> None:
    result = CliRunner().invoke(app, ["hazrds"], terminal_width=200)
    assert result.exit_code == 2
    assert "Did you mean 'hazards'?" in result.output


def test_the_socket_help_says_where_the_simulated_supervisor_runs() -> None:
    result = CliRunner().invoke(app, ["tui", "--help"], terminal_width=200)
    text = " ".join(result.output.replace("│", " ").split())  # rich wraps the help in a box
    assert "started as a child process" in text and "in-process" not in text


def test_hazards_edit_help_names_every_category_whole() -> None:
    """Issue 19: the choices were folded mid-word in the type column (`the` / `rmal`)."""
    from hazards.hazard import HazardCategory, LifecyclePhase

    result = CliRunner().invoke(app, ["hazards", "edit", "--help"], terminal_width=80)
    words = set(result.output.replace("│", " ").replace(",", " ").split())
    for value in [*(c.value for c in HazardCategory), *(p.value for p in LifecyclePhase)]:
        assert value in words, value
