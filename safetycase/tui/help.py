"""The help screen: every key of every screen with its binding id, and how to remap them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from safetycase.tui.theme import FOCUS, MUTED


def bindings_of(classes: Sequence[tuple[str, type]]) -> list[tuple[str, Binding]]:
    """The `Binding` objects (with an id) declared by each class, labelled by section."""
    found: list[tuple[str, Binding]] = []
    for section, cls in classes:
        declared: list[BindingType] = list(getattr(cls, "BINDINGS", []))
        found.extend((section, b) for b in declared if isinstance(b, Binding) and b.id)
    return found


def key_table(classes: Sequence[tuple[str, type]], keymap: Mapping[str, str]) -> Text:
    """The keys as text: section, key (after the keymap), what it does, its binding id."""
    text = Text()
    current = ""
    for section, binding in bindings_of(classes):
        if section != current:
            text.append(f"\n{section}\n", style="bold underline")
            current = section
        key = keymap.get(binding.id or "", binding.key)
        text.append(f"  {key:<18}", style=f"bold {FOCUS}")
        text.append(f"{binding.description or binding.action:<20}")
        text.append(f"{binding.id}\n", style=MUTED)
    return text


class HelpScreen(ModalScreen[None]):
    """Keys, screens, remapping and what a refusal means; any of esc, q or F1 closes it."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("escape,q,f1", "dismiss_help", "Close", id="help.close"),
    ]

    def __init__(self, classes: Sequence[tuple[str, type]], keymap: Mapping[str, str], path: str):
        super().__init__()
        self.binding_classes = classes
        self.keymap = keymap
        self.path = path

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help", classes="dialog"):
            yield Static("riseguard — help (↑ ↓ PgUp PgDn scroll; esc closes)", classes="title")
            yield Static(
                "Screens are tabs: 1 Register · 2 Review · 3 Device · 4 Evidence · "
                "5 Safety case · 6 Export · 7 Analyses (or ctrl+p, the command palette); Tab "
                "moves between the fields of a screen. The emergency stop "
                "works on every screen. Refusals (a role that may not act, a rule of the risk "
                "method, a revision changed by someone else, a command the robot's state does "
                "not allow) are shown in the words of the register or the supervisor."
            )
            yield Static(
                f"Remap keys in {self.path}: one line per binding, e.g.  "
                f'emergency_stop = "f9"  (ids below).',
                classes="dim",
            )
            yield Static(key_table(self.binding_classes, self.keymap))

    def action_dismiss_help(self) -> None:
        """Close the help screen."""
        self.dismiss(None)
