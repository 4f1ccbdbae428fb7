"""Nothing lost silently: a locked journal spools to disk, warns, and blocks new cycles only.

The lock is held by a real process (`BEGIN EXCLUSIVE` on the SQLite file), as a tester's
`sqlite3` shell or a backup tool would hold it.
"""

from __future__ import annotations

import logging
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from device.drive.simulated import SimulatedPlant
from supervisor.chart_names import StateId
from supervisor.config import JournalSettings
from supervisor.journal import Journal
from supervisor.journal_writer import JournalWriter
from supervisor.loop import ClockMode, Supervisor
from supervisor.simulate import Scenario, SimulationRequest
from tests.supervisor.conftest import fast_settings, run_until

LOCKER = """
import sqlite3, sys
c = sqlite3.connect(sys.argv[1], isolation_level=None)
c.execute("BEGIN EXCLUSIVE")
print("locked", flush=True)
sys.stdin.read()  # until the test closes our stdin
c.execute("ROLLBACK")
"""


@contextmanager
def locked(db: Path) -> Iterator[subprocess.Popen[str]]:
    """Another process holds an exclusive lock on `db` until the block ends."""
    proc = subprocess.Popen(
        [sys.executable, "-c", LOCKER, str(db)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "locked"
        yield proc
    finally:
        if proc.stdin is not None:
            proc.stdin.close()
        proc.wait(30)
        if proc.stdout is not None:
            proc.stdout.close()


def wait_until(cond: Callable[[], bool], timeout_s: float = 30.0) -> None:
    end = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < end, "condition not met in time"
        time.sleep(0.02)


def _settings(**kw: float | int | None) -> JournalSettings:
    base: dict[str, float | int | None] = {"busy_timeout_s": 0.05, "retry_s": 0.1}
    return JournalSettings.model_validate({**base, **kw})


class FakeClock:
    """A monotonic clock the test moves by hand."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


@pytest.mark.slow  # a race seen twice at load 10 (cycle 2 missing after the flush): open, see notes
def test_a_locked_journal_spools_warns_and_writes_everything_once_unlocked(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    db = tmp_path / "j.db"
    journal = Journal(f"sqlite:///{db}", busy_timeout_s=0.05)
    writer = JournalWriter(journal, _settings(fault_after_s=0.5))
    sc = Scenario(SimulationRequest(cycles=2, speed=10, hold_s=0.2))
    sc.sup.journal = writer
    with caplog.at_level(logging.WARNING, logger="riseguard.supervisor.journal"), locked(db):
        sc.run()
        wait_until(lambda: writer.spooled >= 3)  # 2 cycles and the temperature samples
        warning = sc.sup.snapshot().journal_warning
        assert warning is not None and "record(s) spooled" in warning
        assert "database is locked" in warning
        spool = db.with_name("j.db.spool")
        counted = writer.spooled  # first: records may still be arriving while the lock holds
        assert len(spool.read_text(encoding="utf-8").splitlines()) >= counted > 0
        wait_until(lambda: writer.new_cycle_refusal() is not None)
        assert sc.sup.machine.state_id is StateId.SEAT
        r = sc.sup.execute("stand")
        assert not r.ok and r.reason is not None
        assert r.reason.startswith("JOURNAL_UNWRITABLE: journal unwritable for")
        assert any("journal write failed, spooling" in m for m in caplog.messages)
    assert writer.flush(30.0)
    assert sc.sup.snapshot().journal_warning is None and writer.new_cycle_refusal() is None
    assert not spool.exists()
    cycles = journal.cycles()
    assert [c["number"] for c in cycles] == [1, 2]
    counts = journal.counts()
    assert counts.cycles + counts.temperatures + counts.faults == writer.written
    assert any("journal writable again" in m for m in caplog.messages)
    writer.close()


def test_an_unwritable_journal_never_interrupts_a_cycle_under_way(tmp_path: Path) -> None:
    db = tmp_path / "j.db"
    clock = FakeClock()
    journal = Journal(f"sqlite:///{db}", busy_timeout_s=0.05)
    writer = JournalWriter(journal, _settings(fault_after_s=5.0), clock=clock)
    plant = SimulatedPlant(seat_load_kg=10.0)
    sup = Supervisor(
        plant, settings=fast_settings(), clock=ClockMode.VIRTUAL, plant=plant, journal=writer
    )
    assert sup.execute("configure").ok and sup.execute("energise").ok
    run_until(sup, StateId.SEAT, 2.0)
    with locked(db):
        assert sup.execute("stand").ok
        writer.refused("stand", 1, 2, "a record that cannot be written now")
        wait_until(lambda: writer.spooled == 1)
        clock.t += 60.0  # unwritable for a minute, while standing
        assert writer.new_cycle_refusal() is not None
        run_until(sup, StateId.HOLD, 10.0)
        sup.run_virtual(lambda s: s.hold_until_s is not None and s.now_s >= s.hold_until_s, 500)
        assert sup.execute("return").ok  # the cycle under way finishes
        run_until(sup, StateId.SEAT, 10.0)
        assert sup.cycles_completed == 1
        refused = sup.execute("stand")
        assert not refused.ok and "JOURNAL_UNWRITABLE" in (refused.reason or "")
    clock.t += 1.0  # the next retry is due
    assert writer.flush(30.0)
    assert [c["number"] for c in journal.cycles()] == [1]
    assert sup.execute("stand").ok  # writable again: cycles may start
    writer.close()


def test_records_left_in_the_spool_are_written_by_the_next_start(tmp_path: Path) -> None:
    db = tmp_path / "j.db"
    url = f"sqlite:///{db}"
    first = JournalWriter(Journal(url, "run-1", busy_timeout_s=0.05), _settings())
    with locked(db):
        for n in range(3):
            first.refused("stand", 1000 + n, 1, "queued while locked")
        wait_until(lambda: first.spooled == 3)
        first.close()  # one last try fails: the records stay on disk
    assert len(db.with_name("j.db.spool").read_text(encoding="utf-8").splitlines()) == 3
    second = JournalWriter(Journal(url, "run-2"), _settings())
    assert second.flush(30.0)
    rows = second.journal.refusals()
    assert [(r["run_id"], r["peer_uid"]) for r in rows] == [
        ("run-1", 1000),
        ("run-1", 1001),
        ("run-1", 1002),
    ]
    second.close()


def test_a_full_spool_counts_what_it_loses_and_says_so(tmp_path: Path) -> None:
    db = tmp_path / "j.db"
    writer = JournalWriter(
        Journal(f"sqlite:///{db}", busy_timeout_s=0.05), _settings(spool_max_records=3)
    )
    with locked(db):
        for n in range(5):
            writer.refused("stand", n, 1, "x")
        wait_until(lambda: writer.spool.lost == 2)
        assert writer.spooled == 3
        assert writer.warning_text is not None
        assert "journal: 2 record(s) lost (spool full)" in writer.warning_text
    assert writer.flush(30.0)
    assert [r["peer_uid"] for r in writer.journal.refusals()] == [0, 1, 2]
    assert writer.warning_text == "journal: 2 record(s) lost (spool full)"  # never forgotten
    writer.close()
