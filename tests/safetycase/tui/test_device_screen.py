"""The device screen against a simulated supervisor it starts: stand, a fault, reset, e-stop."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
from textual.pilot import Pilot
from textual.widgets import Button, Select, Static

from hazards.service import RegisterService
from safetycase.tui.app import RiseguardApp
from supervisor.chart_names import EventId, StateId
from tests.safetycase.tui.contrast import TEXT_MIN, cells, check_focus, text_below
from tests.safetycase.tui.pilot import notifications, settle, until

pytestmark = pytest.mark.timeout(90)


def state(app: RiseguardApp) -> str:
    snap = app.device.latest
    return "None" if snap is None else snap.state


def shown(app: RiseguardApp, widget_id: str) -> str:
    return str(app.query_one(widget_id, Static).render())


@pytest.fixture
async def device(admin: RegisterService) -> AsyncIterator[tuple[RiseguardApp, Pilot[None]]]:
    """The app on the Device screen, connected to a fresh simulated supervisor."""
    app = RiseguardApp(admin)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(pilot)
        await pilot.press("3")
        await until(pilot, lambda: app.device.connected, 60)  # a child process: slow when loaded
        await until(pilot, lambda: "unconfigured" in shown(app, "#device-state"))
        yield app, pilot


async def test_stand_fault_and_reset(device: tuple[RiseguardApp, Pilot[None]]) -> None:
    app, pilot = device
    assert app.query_one("#cmd-stand", Button).disabled  # not allowed before energising
    await pilot.press("s")
    await until(
        pilot, lambda: any("not allowed in state unconfigured" in n for n in notifications(app))
    )
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("g")
    await until(pilot, lambda: state(app) == StateId.SEAT)
    await until(pilot, lambda: not app.query_one("#cmd-stand", Button).disabled)
    await pilot.press("s")
    await until(pilot, lambda: state(app) == StateId.STAND)
    await until(pilot, lambda: "stand" in shown(app, "#device-state"))
    app.query_one("#device-inject-kind", Select).value = "estop"  # the plant's e-stop button
    await pilot.press("i")
    await until(pilot, lambda: state(app) == StateId.EMERGENCY_STOP, 15)
    await until(pilot, lambda: "ESTOP" in shown(app, "#device-faults"))
    assert "samples" in shown(app, "#device-blackbox")
    assert app.query_one("#cmd-stand", Button).disabled
    await pilot.press("r")  # the button is still pressed: refused with the supervisor's reason
    await until(
        pilot,
        lambda: any(
            "reset refused: ESTOP: emergency-stop button still" in n for n in notifications(app)
        ),
    )
    app.query_one("#device-release", Button).press()
    await until(pilot, lambda: "e-stop button released" in shown(app, "#device-conditions"))
    await pilot.press("r")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED, 15)
    await until(pilot, lambda: "no active faults" in shown(app, "#device-faults"))
    assert "ESTOP" in shown(app, "#device-blackbox")  # the black box keeps the last fault


async def test_emergency_stop_from_another_screen(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("1")  # the register screen, search box focused
    await settle(pilot)
    await pilot.press("slash")
    await pilot.press("ctrl+e")
    await until(pilot, lambda: state(app) == StateId.EMERGENCY_STOP)
    assert app.query_one("#tabs").active == "register"  # type: ignore[attr-defined]


async def test_an_unreachable_supervisor_is_reported_and_the_e_stop_says_it_was_not_sent(
    admin: RegisterService, tmp_path: Path
) -> None:
    app = RiseguardApp(admin, socket=str(tmp_path / "nobody.sock"))
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(pilot)
        await pilot.press("3")
        await until(pilot, lambda: "not connected: cannot connect to" in shown(app, "#device-link"))
        await pilot.press("ctrl+e")
        await until(
            pilot,
            lambda: any(
                "E-STOP not sent: no supervisor connected" in n for n in notifications(app)
            ),
        )
        await pilot.press("s")
        await until(
            pilot, lambda: any("Not connected to a supervisor" in n for n in notifications(app))
        )


async def test_connects_to_a_running_supervisor_socket(
    admin: RegisterService, tmp_path: Path
) -> None:
    from supervisor.daemon import start_in_thread

    socket = str(tmp_path / "supervisor.sock")
    with start_in_thread(socket, "sim"):
        app = RiseguardApp(admin, socket=socket)
        async with app.run_test(size=(80, 24)) as pilot:
            await settle(pilot)
            await pilot.press("3")
            await until(
                pilot, lambda: app.device.connected, 60
            )  # a child process: slow when loaded
            await until(pilot, lambda: f"supervisor at {socket}" in shown(app, "#device-link"))
            await pilot.press("c")
            await until(pilot, lambda: state(app) == StateId.CONFIGURED)
            app.query_one("#device-inject-kind", Select).value = "estop"
            await pilot.press("i")
            await until(pilot, lambda: state(app) == StateId.EMERGENCY_STOP)
        assert not app.device.connected


async def test_a_supervisor_that_stops_publishing_is_flagged(
    admin: RegisterService, tmp_path: Path
) -> None:
    import socket as sockets
    import threading
    from dataclasses import replace

    from device.drive.simulated import SimulatedPlant
    from supervisor.loop import Supervisor
    from supervisor.protocol import encode

    path = str(tmp_path / "quiet.sock")
    server = sockets.socket(sockets.AF_UNIX, sockets.SOCK_STREAM)
    server.bind(path)
    server.listen(1)
    held: list[sockets.socket] = []

    # a well-formed snapshot (the client refuses anything else), in `hold` at 1 s, seq 7
    plant = SimulatedPlant()
    snap = replace(
        Supervisor(plant, plant=plant, publish_every=None).snapshot(),
        seq=7,
        time_s=1.0,
        state=StateId.HOLD,
        allowed=(EventId.ESTOP,),
    )

    def serve_one_snapshot() -> None:
        conn, _ = server.accept()
        held.append(conn)
        conn.sendall(encode(snap))  # then silence

    threading.Thread(target=serve_one_snapshot, daemon=True).start()
    app = RiseguardApp(admin, socket=path)
    try:
        async with app.run_test(size=(80, 24)) as pilot:
            await settle(pilot)
            await pilot.press("3")
            await until(pilot, lambda: "hold" in shown(app, "#device-state"), 20)
            await until(pilot, lambda: "no new snapshot for" in shown(app, "#device-link"), 10)
            assert "may be out of date" in shown(app, "#device-link")
    finally:
        for conn in held:
            conn.close()
        server.close()


async def test_the_stop_button_stops_a_standing_machine(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    """Issue 12: the Stop button was always greyed ('stop' never listed); now it stops."""
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("g")
    await until(pilot, lambda: state(app) == StateId.SEAT, 20)
    await until(pilot, lambda: not app.query_one("#cmd-stand", Button).disabled)
    await pilot.press("s")
    await until(pilot, lambda: state(app) == StateId.STAND, 20)
    await until(pilot, lambda: not app.query_one("#cmd-stop", Button).disabled)
    app.query_one("#cmd-stop", Button).press()
    await until(pilot, lambda: state(app) == StateId.PROTECTIVE_STOP, 20)
    await until(pilot, lambda: any("stop: done" in n for n in notifications(app)))
    await until(pilot, lambda: app.query_one("#cmd-stop", Button).disabled)


async def test_recover_is_hold_to_run_from_a_stop(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    """After a stop while standing, holding `v` (Recover) brings the seat back down to `seat`."""
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("g")
    await until(pilot, lambda: state(app) == StateId.SEAT, 20)
    await until(pilot, lambda: not app.query_one("#cmd-stand", Button).disabled)
    await pilot.press("s")
    await until(pilot, lambda: state(app) == StateId.STAND, 20)
    await pilot.pause(1.0)
    await until(pilot, lambda: not app.query_one("#cmd-stop", Button).disabled)
    await pilot.press("x")
    await until(pilot, lambda: state(app) == StateId.PROTECTIVE_STOP, 20)
    await until(pilot, lambda: not app.query_one("#cmd-recover", Button).disabled)
    loop_end = asyncio.get_running_loop().time() + 60.0
    while state(app) != StateId.SEAT and asyncio.get_running_loop().time() < loop_end:
        await pilot.press("v")  # a held key: repeated presses, each within 200 ms
        await pilot.pause(0.05)
    assert state(app) == StateId.SEAT
    assert "no active faults" in shown(app, "#device-faults")


async def test_enter_never_starts_a_motion_from_whatever_has_focus(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    """Issue 19: an Enter meant for the fault selector hit a focused motion button and the robot
    stood up. Motion buttons are outside the focus chain: their key, or a deliberate click."""
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("g")
    await until(pilot, lambda: state(app) == StateId.SEAT)
    await until(pilot, lambda: not app.query_one("#cmd-stand", Button).disabled)
    for name in ("configure", "energise", "stand", "return", "recover", "reset", "acknowledge"):
        assert not app.query_one(f"#cmd-{name}", Button).focusable, name
    for _ in range(12):  # tab through everything the pane offers, pressing Enter on each
        await pilot.press("tab")
        focused = app.focused
        if focused is not None and focused.id and focused.id.startswith("cmd-"):
            assert focused.id in ("cmd-estop", "cmd-stop"), focused.id
    app.query_one("#device-inject-kind").focus()
    await pilot.press("enter", "escape")
    await settle(pilot)
    assert state(app) == StateId.SEAT  # nothing started
    await pilot.click("#cmd-stand")  # a deliberate click still works
    await until(pilot, lambda: state(app) == StateId.STAND)


async def test_the_footer_shows_every_command_key_and_the_readouts_say_what_they_are(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    """Issue 19: the footer showed only `s b x r`; the readout `#430 · 21.4 s` had no labels,
    `sync error -0.00 mm` a minus, deadline misses no explanation."""
    app, pilot = device
    await settle(pilot)
    footer = "\n".join("".join(c.char for c in row) for row in cells(app)[-2:])
    for key, word in (
        ("c", "Config"),
        ("g", "Energise"),
        ("s", "Stand"),
        ("b", "Return"),
        ("x", "Stop"),
        ("v", "Recover"),
        ("r", "Reset"),
        ("k", "Ack"),
        ("d", "De-energ"),
        ("i", "Inject"),
        ("l", "Release"),
        ("^e", "E-STOP"),
    ):
        assert f"{key} {word}" in footer, (key, footer)
    link = shown(app, "#device-link")
    assert "tick " in link and "drive time " in link, link
    assert "(ticks over 10 ms)" in shown(app, "#device-state")
    assert "-0.00" not in shown(app, "#device-conditions")


async def test_release_e_stop_has_its_key(device: tuple[RiseguardApp, Pilot[None]]) -> None:
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    app.query_one("#device-inject-kind", Select).value = "estop"
    await pilot.press("i")
    await until(pilot, lambda: "e-stop button pressed" in shown(app, "#device-conditions"))
    await pilot.press("l")
    await until(pilot, lambda: "e-stop button released" in shown(app, "#device-conditions"))


async def test_a_sinking_seat_is_warned_about(device: tuple[RiseguardApp, Pilot[None]]) -> None:
    """Issue 19: nothing said the seat was going down after the power went (gravity descent)."""
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await pilot.press("g")
    await until(pilot, lambda: state(app) == StateId.SEAT, 20)
    await until(pilot, lambda: not app.query_one("#cmd-stand", Button).disabled)
    await pilot.press("s")
    await until(pilot, lambda: state(app) == StateId.STAND, 20)
    await pilot.pause(1.0)  # up off the seat
    assert "SINKING" not in shown(app, "#device-warning")
    app.query_one("#device-inject-kind", Select).value = "power_loss"
    await pilot.press("i")
    await until(pilot, lambda: "SEAT SINKING" in shown(app, "#device-warning"), 20)
    assert "mm/s down" in shown(app, "#device-warning")


async def test_the_device_screen_reads_at_4_5_to_1_and_shows_its_focus(
    device: tuple[RiseguardApp, Pilot[None]],
) -> None:
    app, pilot = device
    await pilot.press("c")
    await until(pilot, lambda: state(app) == StateId.CONFIGURED)
    await settle(pilot)
    assert not text_below(app, TEXT_MIN)
    problems = [
        problem
        for widget in list(app.screen.focus_chain)
        if widget.region.area and (problem := await check_focus(app, pilot, widget))
    ]
    assert not problems, problems
