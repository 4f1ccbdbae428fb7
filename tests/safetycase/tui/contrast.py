"""The colours the app actually renders, cell by cell, and their WCAG 2.1 contrast (coloraide).

A glyph drawn in exactly its background colour is not shown at all (Textual's unticked box):
it is not counted as text.

The screen is read from Textual's compositor (what the terminal is sent), through the app's own
line filters (ANSI colours turned into the theme's truecolour) and a dim filter (a terminal
shows SGR-dim text at about half way to its background, which is what Textual's `DimFilter`
does), so that what is measured is what an operator sees.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from coloraide import Color as Colour
from rich.cells import cell_len
from rich.segment import Segment
from textual.app import App
from textual.color import Color
from textual.filter import DimFilter
from textual.geometry import Region
from textual.pilot import Pilot
from textual.widget import Widget

from tests.safetycase.tui.pilot import settle


@dataclass(frozen=True)
class Cell:
    """One character cell: its position, character, and the colours it is drawn in."""

    x: int
    y: int
    char: str
    fg: Color
    bg: Color


def contrast(a: Color, b: Color) -> float:
    """The WCAG 2.1 contrast ratio of two opaque colours (1 to 21)."""
    return _ratio(a.hex6, b.hex6)


@lru_cache(maxsize=4096)
def _ratio(a: str, b: str) -> float:
    return float(Colour(a).contrast(Colour(b), method="wcag21"))


def cells(app: App[Any]) -> list[list[Cell]]:
    """Every cell of the current screen (rows of cells), with the colours it is drawn in."""
    screen = app.screen
    strips = screen._compositor.render_strips()
    background = screen.styles.background
    filters = [*app._filters, DimFilter()]
    default_fg = Color.parse("white")
    rows: list[list[Cell]] = []
    for y, strip in enumerate(strips):
        segments: list[Segment] = list(strip)
        for line_filter in filters:
            segments = line_filter.apply(segments, background)
        row: list[Cell] = []
        x = 0
        for segment in segments:
            style = segment.style
            fg = Color.from_rich_color(style.color) if style and style.color else default_fg
            bg = Color.from_rich_color(style.bgcolor) if style and style.bgcolor else background
            if style and style.reverse:
                fg, bg = bg, fg
            for char in segment.text:
                for _ in range(cell_len(char)):  # a wide character takes two cells
                    row.append(Cell(x, y, char, fg, bg))
                    x += 1
        rows.append(row)
    return rows


def text_below(app: App[Any], minimum: float, region: Region | None = None) -> list[str]:
    """Each run of text drawn with a contrast under `minimum`, as `row N: 'text' ratio` lines
    (only inside `region` when given: a dialog, whose screen behind is dimmed on purpose)."""
    found: list[str] = []
    for row in cells(app):
        if region is not None:
            row = [c for c in row if region.contains(c.x, c.y)]
        run: list[Cell] = []
        for cell in [*row, None]:
            drawn = cell is not None and cell.fg != cell.bg  # a glyph in its own background
            if drawn and cell is not None and contrast(cell.fg, cell.bg) < minimum:
                if run and (run[-1].fg, run[-1].bg) != (cell.fg, cell.bg):
                    found.extend(_described(run))
                    run = []
                run.append(cell)
                continue
            found.extend(_described(run))
            run = []
    return found


def _described(run: list[Cell]) -> list[str]:
    """A run of cells of one colour pair as a report line, when it holds any text."""
    text = "".join(c.char for c in run).strip()
    if not any(ch not in BOX_CHARS and not ch.isspace() for ch in text):
        return []
    first = run[0]
    ratio = contrast(first.fg, first.bg)
    return [f"row {first.y}: {text!r} {ratio:.2f}:1 ({first.fg.hex6} on {first.bg.hex6})"]


BOX_CHARS = frozenset("─│┌┐└┘├┤┬┴┼╭╮╯╰━┃▁▂▃▄▅▆▇█▉▊▋▌▍▎▏▐▔▕▀ ╸╺╹╻╾╼╴╶╷╵▝▘▗▖▞▚")
"""Drawing characters (borders, scrollbars, bars): their contrast is a graphic's, not a text's."""


TEXT_MIN = 4.5
"""WCAG 1.4.3 (AA): text at 4.5:1 against its background."""
FOCUS_MIN = 3.0
"""WCAG 2.4.13: the focus indicator's cells at 3:1 against the same cells without focus."""


async def check_focus(app: App[Any], pilot: Pilot[None], widget: Widget) -> str | None:
    """Why the focus on `widget` is not plainly visible (None when it is).

    The widget is focused, then the focus taken away: at least min(8, its width) of its cells
    must change their background by 3:1 or more, and the text on it focused must read at 4.5:1.
    """
    widget.focus()
    await settle(pilot, rounds=2)
    region = widget.region
    with_focus = region_colours(app, region)
    low_text = text_below(app, TEXT_MIN)
    app.set_focus(None)
    await settle(pilot, rounds=2)
    without = region_colours(app, region)
    changed = [
        contrast(a_bg, b_bg)
        for (_, a_bg), (_, b_bg) in zip(with_focus, without, strict=True)
        if a_bg != b_bg
    ]
    strong = [r for r in changed if r >= FOCUS_MIN]
    needed = min(8, region.width)
    name = f"{type(widget).__name__}#{widget.id}"
    if low_text:
        return f"{name} focused: text under {TEXT_MIN}:1: {low_text}"
    if len(strong) < needed:
        best = max(changed, default=1.0)
        return (
            f"{name}: {len(strong)} cells change by {FOCUS_MIN}:1 or more on focus "
            f"(need {needed}; the strongest change is {best:.2f}:1)"
        )
    return None


def region_colours(app: App[Any], region: Region) -> list[tuple[Color, Color]]:
    """The (foreground, background) colours of each cell of a region of the screen."""
    grid = cells(app)
    out: list[tuple[Color, Color]] = []
    for y in range(region.y, region.bottom):
        for x in range(region.x, region.right):
            if y < len(grid) and x < len(grid[y]):
                c = grid[y][x]
                out.append((c.fg, c.bg))
    return out
