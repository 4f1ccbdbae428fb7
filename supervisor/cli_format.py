"""What both command-line programs share about their output: help without `<bool>`, progress.

- typer 0.29's rich help prints a value type for every option, flags included (`--help
  <bool>`, `--json <bool>`), though a flag takes no value; its plain-text help does not.
  `fix_flag_help()` makes the rich help do as the plain one: no type for a flag.
- `progress_on_stderr` draws a rich progress bar on stderr (elapsed and remaining time), so
  stdout keeps only the result; a run whose stderr is not a terminal gets the final line only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from typer.core import TyperOption

Report = Callable[[int, int, str], None]
"""(done, total, what is being done now) → None."""

_display_type_rich = TyperOption.display_type_rich


def _no_type_for_a_flag(self: TyperOption, ctx: Any) -> str | None:
    """A flag's type column is empty (it takes no value); other options as typer shows them."""
    if self.is_flag and not self.count:
        return None
    return _display_type_rich(self, ctx)


def fix_flag_help() -> None:
    """Drop the `<bool>` typer's rich help shows after every flag (idempotent)."""
    TyperOption.display_type_rich = _no_type_for_a_flag  # type: ignore[method-assign]


@contextmanager
def progress_on_stderr(what: str, total: int | None = None) -> Iterator[Report]:
    """A progress bar on stderr for the block; the block reports through the yielded callable.

    `total` None is work of unknown length: a spinner and the time elapsed. When the block
    fails the bar is taken off the screen, so the error stays the one line on stderr.
    """
    columns = (
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("elapsed,"),
        TimeRemainingColumn(),
        TextColumn("left"),
    )
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(what, total=total)

        def report(done: int, of: int, doing: str) -> None:
            bar.update(task, completed=done, total=of, description=f"{what}: {doing}")

        try:
            yield report
        except BaseException:
            bar.live.transient = True  # Progress.stop() then clears the bar's line
            raise
