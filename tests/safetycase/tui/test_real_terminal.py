"""The real program in a real terminal: `riseguard --db …` under tmux at 80 × 24, read back."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.timeout(90),
    pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed"),
]


class Tmux:
    """One detached tmux session running a command."""

    def __init__(self, name: str) -> None:
        self.name = name

    def run(self, *args: str) -> str:
        done = subprocess.run(
            ["tmux", *args], capture_output=True, text=True, timeout=10, check=False
        )
        return done.stdout

    def screen(self) -> str:
        return self.run("capture-pane", "-p", "-t", self.name)

    def keys(self, *keys: str) -> None:
        self.run("send-keys", "-t", self.name, *keys)

    def wait_for(self, text: str, timeout_s: float = 30.0) -> str:
        end = time.monotonic() + timeout_s
        screen = ""
        while time.monotonic() < end:
            screen = self.screen()
            if text in screen:
                return screen
            time.sleep(0.2)
        raise AssertionError(f"{text!r} not on the screen after {timeout_s} s:\n{screen}")

    def wait_gone(self, text: str, timeout_s: float) -> float:
        """Wait until `text` is no longer on the screen; the seconds it took."""
        start = time.monotonic()
        while time.monotonic() - start < timeout_s:
            if text not in self.screen():
                return time.monotonic() - start
            time.sleep(0.2)
        raise AssertionError(f"{text!r} still on the screen after {timeout_s} s:\n{self.screen()}")

    def alive(self) -> bool:
        done = subprocess.run(["tmux", "has-session", "-t", self.name], capture_output=True)
        return done.returncode == 0


@contextmanager
def riseguard_in_tmux(tmp_path: Path, size: tuple[int, int] = (80, 24)) -> Iterator[Tmux]:
    """`riseguard --db sqlite:///TMP/x.db` in a fresh tmux session (killed afterwards), with
    the keymap file TMP/keymap.toml."""
    exe = Path(sys.executable).parent / "riseguard"
    name = f"riseguard-test-{uuid.uuid4().hex[:8]}"
    url = f"sqlite:///{tmp_path / 'x.db'}"
    command = (
        f"RISEGUARD_KEYMAP={tmp_path / 'keymap.toml'} RISEGUARD_USER=alice "
        f"TERM=xterm-256color {exe} --db {url}"
    )
    width, height = size
    subprocess.run(
        ["tmux", "new-session", "-d", "-s", name, "-x", str(width), "-y", str(height), command],
        check=True,
        timeout=10,
        cwd=tmp_path,
    )
    session = Tmux(name)
    try:
        yield session
    finally:
        session.run("kill-session", "-t", name)


@pytest.fixture
def tmux(tmp_path: Path) -> Iterator[Tmux]:
    """The program at 80 × 24 in tmux."""
    with riseguard_in_tmux(tmp_path) as session:
        yield session


def test_the_main_job_opens_the_register_and_the_simulated_robot(tmux: Tmux) -> None:
    screen = tmux.wait_for("HZ-001")
    assert "Register" in screen and "Review" in screen and "Device" in screen
    assert "intolerable" in screen and "ALARP" in screen
    tmux.keys("3")
    screen = tmux.wait_for("simulated supervisor")
    tmux.wait_for("unconfigured")
    tmux.keys("c")
    screen = tmux.wait_for("allowed: energise")
    assert "configured" in screen
    tmux.keys("C-e")  # the emergency stop
    screen = tmux.wait_for("emergency_stop")
    tmux.keys("C-q")
    end = time.monotonic() + 15
    while tmux.alive() and time.monotonic() < end:
        time.sleep(0.2)
    assert not tmux.alive(), "the program did not quit on ctrl+q"


def test_stop_and_hold_to_run_recover_in_a_real_terminal(tmux: Tmux) -> None:
    """Issue 12: `x` stops a standing robot; holding `v` brings it back to the seat."""
    tmux.wait_for("HZ-001")
    tmux.keys("3")
    tmux.wait_for("unconfigured")
    tmux.keys("c")
    tmux.wait_for("allowed: energise")
    tmux.keys("g")
    tmux.wait_for(" seat   cycles", 30.0)
    tmux.keys("s")
    tmux.wait_for(" stand   cycles", 30.0)
    time.sleep(1.0)  # up off the seat
    tmux.keys("x")
    tmux.wait_for(" protective_stop   cycles", 30.0)
    end = time.monotonic() + 60.0
    screen = tmux.screen()
    while " seat   cycles" not in screen and time.monotonic() < end:
        tmux.keys("v")  # a held key: one press every 50 ms
        time.sleep(0.05)
        screen = tmux.screen()
    assert " seat   cycles" in screen, screen
    tmux.keys("C-q")


@pytest.mark.slow  # timing: on a loaded machine the first paint can come after the 10 s toast
def test_a_10_s_notification_goes_after_about_10_s_on_a_screen_that_does_not_change(
    tmp_path: Path,
) -> None:
    """Issue 19: a 10 s notification stayed on a static screen for over a minute (Textual took
    the toast away but redrew nothing under it)."""
    (tmp_path / "keymap.toml").write_text('nonsense = "f9"\n', encoding="utf-8")
    with riseguard_in_tmux(tmp_path, (120, 36)) as tmux:
        tmux.wait_for("is not a binding id")  # the keymap's warning, shown for 10 s
        tmux.wait_for("Connected to the")  # the robot's, 5 s: both go while nothing changes
        tmux.wait_gone("Connected to the", 25.0)
        tmux.wait_gone("is not a binding id", 25.0)
        tmux.keys("C-q")
