"""Issue 19: every command's help at 80 columns (no `<bool>` after a flag, no choice folded
mid-word), and shell completion through typer's `--show-completion`."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import typer
from typer.core import TyperOption
from typer.testing import CliRunner

from safetycase.cli import app as riseguard
from supervisor.cli import app as supervisor

runner = CliRunner()


def command_paths(app: typer.Typer) -> Iterator[tuple[list[str], object]]:
    """Every command of an app as (the words that name it, its click command)."""
    root = typer.main.get_command(app)
    ctx = root.make_context("x", [], resilient_parsing=True)

    def walk(words: list[str], command: object) -> Iterator[tuple[list[str], object]]:
        yield words, command
        lister = getattr(command, "list_commands", None)
        if lister is not None:
            for name in lister(ctx):
                sub = command.get_command(ctx, name)  # type: ignore[attr-defined]
                if sub is not None:
                    yield from walk([*words, name], sub)

    yield from walk([], root)


@pytest.mark.parametrize("app", [riseguard, supervisor], ids=["riseguard", "supervisor"])
def test_no_flag_shows_a_value_type_and_every_choice_is_whole(app: typer.Typer) -> None:
    problems: list[str] = []
    for words, command in command_paths(app):
        result = runner.invoke(app, [*words, "--help"], terminal_width=80)
        assert result.exit_code == 0, (words, result.output)
        if "<bool>" in result.output:
            problems.append(f"{' '.join(words)}: <bool>")
        lines = result.output.splitlines()
        for param in getattr(command, "params", []):
            choices = getattr(param, "type_descriptor", None)
            values = getattr(choices, "choices", None) if choices is not None else None
            if isinstance(param, TyperOption) and values and not param.hidden:
                for value in values:
                    word = str(getattr(value, "value", value))
                    if not any(word in line for line in lines):
                        problems.append(f"{' '.join(words)} --{param.name}: {word} folded")
    assert not problems, "\n".join(problems)


def _shown_from_bash(program: str) -> str:
    """`PROGRAM --show-completion` run from bash: typer detects the shell it runs in (the
    argument after the flag is not read), so the test runs it where a user would."""
    exe = Path(sys.executable).parent / program
    done = subprocess.run(
        # a second command keeps bash from exec'ing the program, so bash is its parent
        ["bash", "-c", f"'{exe}' --show-completion; true"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_show_completion_prints_a_script_and_completion_answers() -> None:
    assert "_riseguard_completion" in _shown_from_bash("riseguard")
    exe = Path(sys.executable).parent / "riseguard"
    env = {**os.environ, "_RISEGUARD_COMPLETE": "complete_bash"}
    for words, cword, expected in (
        ("riseguard haz", "1", "hazards"),
        ("riseguard hazards ed", "2", "edit"),
        ("riseguard evidence run-v", "2", "run-verification"),
    ):
        done = subprocess.run(
            [str(exe)],
            env={**env, "COMP_WORDS": words, "COMP_CWORD": cword},
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
        assert expected in done.stdout.split(), (words, done.stdout, done.stderr)


def test_the_supervisor_has_completion_too() -> None:
    assert "_riseguard_supervisor_completion" in _shown_from_bash("riseguard-supervisor")
