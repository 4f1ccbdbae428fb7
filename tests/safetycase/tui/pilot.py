"""Helpers for Pilot-driven tests: wait until the workers and the screen have settled."""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from textual.pilot import Pilot
from textual.worker import WorkerState

from safetycase.tui.app import RiseguardApp

BUSY = (WorkerState.PENDING, WorkerState.RUNNING)


async def settle(pilot: Pilot[None], rounds: int = 3, timeout_s: float = 20.0) -> None:
    """Let workers finish (or be cancelled) and their results reach the screen."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    for _ in range(rounds):
        await pilot.pause()
        while any(w.state in BUSY for w in pilot.app.workers):
            if loop.time() > end:
                raise AssertionError("workers still running")
            await pilot.pause(0.02)


async def press_settled(pilot: Pilot[None], *keys: str) -> None:
    """Settle, press the keys, settle again: switch screens or open a dialog once all is shown."""
    await settle(pilot)
    await pilot.press(*keys)
    await settle(pilot)


async def until(pilot: Pilot[None], condition: Callable[[], bool], timeout_s: float = 30.0) -> None:
    """Pause until `condition()` holds (AssertionError after `timeout_s`: generous, for a loaded
    machine; it returns as soon as the condition holds)."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while not condition():
        if loop.time() > end:
            raise AssertionError("condition not met in time")
        await pilot.pause(0.05)


def notifications(app: RiseguardApp) -> list[str]:
    """The messages of every notification the app has shown in this test, including those that
    have since timed out (on a loaded machine a check can come after the notification's
    timeout). Recorded by the `_record_notifications` fixture in conftest.py."""
    return list(getattr(app, NOTIFIED_ATTR, []))


NOTIFIED_ATTR = "_test_notified"


async def press_each(pilot: Pilot[None], *keys: str) -> None:
    """Press the keys one at a time, settling after each: a key that switches screens or opens
    a dialog is followed by one meant for what it shows (not for what had the focus before)."""
    for key in keys:
        await press_settled(pilot, key)
