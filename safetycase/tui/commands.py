"""The command palette provider: every screen and the main actions, found by fuzzy search."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, cast

from textual.command import DiscoveryHit, Hit, Hits, Provider

if TYPE_CHECKING:
    from safetycase.tui.app import RiseguardApp


PANE_COMMANDS: tuple[tuple[str, str, str, str], ...] = (
    (
        "Run a durability campaign",
        "cycles on the simulated robot, logged as evidence",
        "evidence",
        "run_durability",
    ),
    (
        "Run the verification",
        "every safety function against the simulated plant",
        "evidence",
        "run_verification",
    ),
    ("Log a durability cycle", "enter a cycle by hand", "evidence", "log_cycle"),
    ("Log a temperature reading", "enter a reading by hand", "evidence", "log_reading"),
    ("Export the audit pack", "write the audit pack", "export", "export"),
)
"""(name, help, tab, action) of the commands that run one screen's action."""


class RiseguardCommands(Provider):
    """Go to a screen, open the help, start an action (e.g. the emergency stop)."""

    def commands(self) -> list[tuple[str, str, Callable[[], object]]]:
        """(name, help, callback) of every command."""
        app = cast("RiseguardApp", self.app)
        items: list[tuple[str, str, Callable[[], object]]] = [
            (f"Go to {title}", f"show the {title} screen", partial(app.action_show_tab, tab))
            for tab, title in app.TABS
        ]
        items += [
            ("Emergency stop", "send the emergency stop to the robot", app.action_emergency_stop),
            ("New hazard", "write a new hazard in the register", app.action_new_hazard),
            ("Help", "keys, screens and what refusals mean", app.action_help),
            ("Verify the audit trail", "recompute the hash chain", app.action_verify_audit),
        ]
        items += [
            (name, help_text, partial(app.run_pane_action, tab, action))
            for name, help_text, tab, action in PANE_COMMANDS
        ]
        return items

    async def discover(self) -> Hits:
        """All commands, before anything is typed."""
        for name, help_text, callback in self.commands():
            yield DiscoveryHit(name, callback, help=help_text)

    async def search(self, query: str) -> Hits:
        """The commands matching what is typed."""
        matcher = self.matcher(query)
        for name, help_text, callback in self.commands():
            score = matcher.match(name)
            if score > 0:
                yield Hit(score, matcher.highlight(name), callback, text=name, help=help_text)
