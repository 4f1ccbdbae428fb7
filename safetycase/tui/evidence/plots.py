"""Terminal plots of evidence with plotext: cycle durations of a campaign, temperatures of a log.

plotext 6 draws on one shared figure object; plots are built on the UI thread only (they are
small), and the ANSI text plotext builds is shown in a Static.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import plotext as plt
from rich.text import Text

from safetycase.evidence import DurabilityDetails, Evidence, TemperatureDetails
from safetycase.tui.theme import MUTED

BACKGROUND = re.compile(r"\x1b\[48;[0-9;]*m")
"""plotext's background colour codes: dropped so the plot takes the screen's background."""

Series = tuple[str, Sequence[float], Sequence[float], str]
"""(label, x, y, y side)."""


def line_plot(
    title: str,
    xlabel: str,
    series: Sequence[Series],
    width: int,
    height: int,
    hline: float | None = None,
) -> Text:
    """A line plot of a few series as terminal text."""
    figure = plt.figure
    figure.clear()
    figure.plot_size(width, height)
    figure.theme("clear")
    for label, xs, ys, side in series:
        signal = figure.signal(list(xs), list(ys), yside=side)
        signal.lines()
        signal.label(label)
        figure.draw(signal)
    if hline is not None:
        figure.line(hline)
    figure.title(title)
    figure.label(xlabel, axis="x")
    return Text.from_ansi(BACKGROUND.sub("", str(figure.build())))


def evidence_plot(record: Evidence, width: int, height: int) -> Text:
    """A plot of the record: durations per cycle, temperatures per reading, else its summary."""
    d = record.details
    if isinstance(d, DurabilityDetails) and d.cycles:
        numbers = [float(c.number) for c in d.cycles]
        series: list[Series] = [("duration s", numbers, list(d.durations_s), "left")]
        temps = [c.max_temperature_c for c in d.cycles]
        if all(t is not None for t in temps):
            series.append(("max °C", numbers, [float(t or 0.0) for t in temps], "right"))
        return line_plot(f"{record.id} cycle durations", "cycle", series, width, height)
    if isinstance(d, TemperatureDetails) and d.readings:
        xs = [float(r.cycle if r.cycle is not None else i + 1) for i, r in enumerate(d.readings)]
        series = []
        unit = [r.control_unit_c for r in d.readings]
        if all(v is not None for v in unit):
            series.append(("control unit", xs, [float(v or 0.0) for v in unit], "left"))
        if all(r.drivers_c for r in d.readings):
            series.append(("hottest driver", xs, [max(r.drivers_c) for r in d.readings], "left"))
        if not series:
            return Text(f"{record.id}: {record.summary()}", style=MUTED)
        title = f"{record.id} temperatures °C (limit {d.limit_c:g})"
        return line_plot(title, "cycle", series, width, height)
    return Text(f"{record.id} {record.kind.value}: {record.summary()}", style=MUTED)
