"""Turn a supervisor snapshot (docs/daemon.md) into the texts the device screen shows."""

from __future__ import annotations

import math

from rich.table import Table
from rich.text import Text

from device.model.limits import ActuatorLimits
from safetycase.tui.theme import ALARM, BAD, MOTION, MUTED, OK
from supervisor.chart_names import MOTION_STATES, STOP_STATES, StateId
from supervisor.faults import FaultSummary
from supervisor.protocol import AxisReading, Snapshot


def _num(value: float | None, fmt: str = "{:.1f}", unit: str = "") -> str:
    """A reading as text; `—` for none, and never a negative zero (`-0.00` reads as 0.00)."""
    if value is None or not math.isfinite(value):  # no reading, or one the wire sent as null
        return "—"
    text = fmt.format(value)
    if text.startswith("-") and not text.strip("-0.,"):
        text = text[1:]
    return text + unit


PERIOD_MS = ActuatorLimits().control_period_s * 1000.0
"""The control period: a deadline miss is a tick whose work ran past it."""


def link_text(describe: str, snap: Snapshot) -> str:
    """Where the readout comes from and how fresh it is: labelled tick and drive time."""
    return f"{describe} · tick {snap.tick} · drive time {_num(snap.time_s, '{:.1f}', ' s')}"


def state_text(snap: Snapshot) -> Text:
    """The state line: state (red when stopped, yellow when moving), cycles, speed, deadline
    misses with what they count (ticks whose work ran past the control period), health."""
    state = snap.state
    style = ALARM if state in STOP_STATES else MOTION if state in MOTION_STATES else f"bold {OK}"
    text = Text(f" {state} ", style=style)
    text.append(f"  cycles {snap.cycles_completed}")
    text.append(f"  speed {snap.speed}")
    text.append(f"  deadline misses {snap.deadline_misses}")
    text.append(f" (ticks over {PERIOD_MS:.0f} ms)", style=MUTED)
    if not snap.healthy:
        text.append("  loop unhealthy", style=f"bold {BAD}")
    return text


def axes_table(snap: Snapshot) -> Table:
    """Left, right and sub: position, command, load factor, driver temperature, alarm."""
    table = Table(box=None, padding=(0, 1), show_edge=False, expand=False, header_style="bold")
    for name in ("axis", "position mm", "commanded mm", "load %", "driver °C", "alarm"):
        table.add_column(name, justify="left" if name == "axis" else "right")
    axes = snap.axes
    rows: tuple[tuple[str, AxisReading], ...] = (
        ("left", axes.left),
        ("right", axes.right),
        ("sub", axes.sub),
    )
    for name, a in rows:
        load = a.load_factor_pct
        load_style = f"bold {BAD}" if load is not None and load >= 90 else ""
        table.add_row(
            name,
            _num(a.position_mm),
            _num(a.commanded_mm),
            Text(_num(load, "{:.0f}"), style=load_style),
            _num(a.driver_temp_c),
            str(a.alarm_code or "—"),
        )
    return table


def conditions_text(snap: Snapshot) -> Text:
    """Sync error, control-unit temperature, seat load, mains, e-stop button, communication."""
    text = Text()
    text.append(f"sync error {_num(snap.sync_error_mm, '{:.2f}', ' mm')}  ")
    text.append(f"control unit {_num(snap.temperatures_c.control_unit, '{:.1f}', ' °C')}  ")
    text.append(f"seat load {_num(snap.seat_load_kg, '{:.1f}', ' kg')}\n")
    flags = (
        ("mains", snap.mains_ok, True),
        ("e-stop button", snap.estop_pressed, False),
        ("comm", snap.comm_ok, True),
    )
    for label, value, good in flags:
        if value is None:
            text.append(f"{label} —  ", style=MUTED)
        else:
            ok = value == good
            word = ("ok" if ok else "LOST") if good else ("pressed" if value else "released")
            text.append(f"{label} {word}  ", style=OK if ok else f"bold {BAD}")
    return text


SINKING_MM_S = 0.5
"""A main-axis fall faster than this while stopped is a seat sinking under gravity."""
SINK_WINDOW_S = 0.3
"""The drive time over which the fall is measured (snapshots come at 20 Hz)."""


class DescentWatch:
    """Watches the main axes across snapshots: is the seat sinking while the machine is stopped?

    After an e-stop or a power loss the actuators are not excited and nothing holds them: the
    seat goes down under the user's weight (docs/daemon.md, SF-POWERLOSS). The operator is told
    while it happens, with the rate, so that they support the user rather than wait.
    """

    def __init__(self) -> None:
        self._samples: list[tuple[float, float]] = []

    def update(self, snap: Snapshot) -> Text:
        """The warning for this snapshot (empty text when the seat is not sinking)."""
        left, right = snap.axes.left.position_mm, snap.axes.right.position_mm
        if left is None or right is None or not (math.isfinite(left) and math.isfinite(right)):
            return Text("")
        height = (left + right) / 2.0
        if self._samples and snap.time_s < self._samples[-1][0]:
            self._samples.clear()  # a new supervisor (its clock started again)
        self._samples.append((snap.time_s, height))
        while len(self._samples) > 2 and snap.time_s - self._samples[1][0] >= SINK_WINDOW_S:
            self._samples.pop(0)
        start_s, start_mm = self._samples[0]
        span = snap.time_s - start_s
        rate = (height - start_mm) / span if span >= SINK_WINDOW_S / 2 else 0.0
        stopped = snap.state in STOP_STATES
        descending = snap.state == StateId.POWER_LOSS_DESCENT
        if not (descending or (stopped and rate < -SINKING_MM_S)):
            return Text("")
        cause = "power-loss descent" if descending else f"after {snap.state}"
        return Text(
            f"⚠ SEAT SINKING ({cause}): {_num(-rate, '{:.1f}', ' mm/s')} down, "
            f"seat at {_num(height, '{:.0f}', ' mm')} — support the user; nothing holds the "
            "actuators until power is back",
            style=ALARM,
        )


def faults_text(snap: Snapshot) -> Text:
    """The active faults: code, safety function, stop category, reset policy, message."""
    if not snap.active_faults:
        return Text("no active faults", style=OK)
    text = Text()
    for f in snap.active_faults:
        text.append(f"{f.code} ", style=f"bold {BAD}")
        text.append(f"{f.safety_function} cat {f.stop_category} ")
        text.append(f"reset: {f.reset_policy}\n", style=MUTED)
        text.append(f"  {f.message}\n")
    return text


def blackbox_text(snap: Snapshot) -> Text:
    """The black box of the last fault: its span and extremes, and the last sample's state."""
    last: FaultSummary | None = snap.last_fault
    if last is None:
        return Text("no fault recorded since the supervisor started", style=MUTED)
    box = last.blackbox
    text = Text()
    text.append(f"{last.code} ({last.safety_function}) ", style="bold")
    text.append(f"at {_num(last.detected_at_s, '{:.2f}', ' s')}: {last.message}\n")
    if not box.samples:
        text.append("no telemetry recorded before the fault", style=MUTED)
        return text
    text.append(
        f"{box.samples} samples {_num(box.from_s, '{:.2f}')}–"
        f"{_num(box.to_s, '{:.2f}', ' s')}: max sync "
        f"{_num(box.max_sync_error_mm, '{:.2f}', ' mm')}, max load "
        f"{_num(box.max_load_pct, '{:.0f}', ' %')}, max "
        f"{_num(box.max_temperature_c, '{:.1f}', ' °C')}\n"
    )
    sample = box.last
    if sample is not None:
        text.append(
            f"last sample: {sample.state}, left/right/sub "
            f"{_num(sample.left_m * 1000.0)}/{_num(sample.right_m * 1000.0)}/"
            f"{_num(sample.sub_m * 1000.0)} mm, load "
            f"{_num(sample.load_left_pct, '{:.0f}')}/"
            f"{_num(sample.load_right_pct, '{:.0f}')}/"
            f"{_num(sample.load_sub_pct, '{:.0f}')} %",
            style=MUTED,
        )
    return text
