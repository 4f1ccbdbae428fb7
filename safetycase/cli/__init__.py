"""The `riseguard` command: the management tool's CLI (typer). Each command group is a module.

Modules register their commands on an app through `register(app)`; a command's module is
imported only when that command runs (or help lists it), so `riseguard plan` does not pay for
SQLAlchemy, SciPy or Textual. With no arguments the program runs the main job.
"""

from __future__ import annotations

import difflib
import importlib
from typing import TYPE_CHECKING

import typer
from typer._click import exceptions as click_exceptions
from typer.core import TyperGroup

from safetycase.cli import tui
from supervisor.cli_format import fix_flag_help

if TYPE_CHECKING:  # typer ships its own click; only the annotations name it
    from typer._click.core import Command, Context

# Command name → the module that registers it, in the order `riseguard --help` lists them.
COMMAND_MODULES: dict[str, str] = {
    "plan": "safetycase.cli.plan",
    "init": "safetycase.cli.register",
    "tui": "safetycase.cli.tui",
    "eligibility": "safetycase.cli.analysis",
    "evaluate": "safetycase.cli.analysis",
    "hazards": "safetycase.cli.register",
    "users": "safetycase.cli.register",
    "audit": "safetycase.cli.register",
    "keys": "safetycase.cli.register",
    "baseline": "safetycase.cli.register",
    "register": "safetycase.cli.register",
    "evidence": "safetycase.cli.evidence",
    "case": "safetycase.cli.case",
    "export": "safetycase.cli.export",
    "pl": "safetycase.cli.pl",
    "sf": "safetycase.cli.sf",
    "fta": "safetycase.cli.fta",
    "fmea": "safetycase.cli.fmea",
}


_GROUPS: dict[str, TyperGroup] = {}  # module → its commands, built once


class LazyCommands(TyperGroup):
    """The top-level group: each command is built from its module the first time it is asked."""

    def list_commands(self, ctx: Context) -> list[str]:
        return list(COMMAND_MODULES)

    def get_command(self, ctx: Context, cmd_name: str) -> Command | None:
        module = COMMAND_MODULES.get(cmd_name)
        if module is None:
            return None
        group = _GROUPS.get(module)
        if group is None:
            sub = typer.Typer()
            importlib.import_module(module).register(sub)
            sub.callback()(lambda: None)  # always a group, even for a one-command module
            group = typer.main.get_group(sub)
            _GROUPS[module] = group
        return group.commands.get(cmd_name)

    def resolve_command(
        self, ctx: Context, args: list[str]
    ) -> tuple[str | None, Command | None, list[str]]:
        """As typer's, but a misspelt command is matched against the lazy names (typer looks only
        at commands already built, none here), so `riseguard hazrds` suggests `hazards`."""
        try:
            return super().resolve_command(ctx, args)
        except click_exceptions.UsageError as e:
            matches = difflib.get_close_matches(args[0], list(COMMAND_MODULES)) if args else []
            if matches and "Did you mean" not in e.message:
                suggestions = ", ".join(repr(m) for m in matches)
                e.message = f"{e.message.rstrip('.')}. Did you mean {suggestions}?"
            raise


fix_flag_help()  # a flag takes no value: no `<bool>` after it in the help
app = typer.Typer(
    name="riseguard",
    help="Safety and risk-assessment management for the sit-to-stand assistance robot.",
    cls=LazyCommands,
    no_args_is_help=False,
    pretty_exceptions_enable=False,
)


@app.callback(invoke_without_command=True)
def _main_job(
    ctx: typer.Context,
    db: tui.TuiDb = None,
    socket: tui.TuiSocket = None,
    user: tui.TuiUser = None,
) -> None:
    """With no command: the main job, the terminal UI (options as for `riseguard tui`)."""
    if ctx.invoked_subcommand is None:
        tui.run_tui(db, socket, user)


def main() -> None:
    """Console-script entry point."""
    app()
