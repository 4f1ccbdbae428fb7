"""Concurrent writers keep every committed change and the audit chain stays intact.

Each worker opens its own service (its own engine and connections), as separate processes
would; one test uses real processes.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ThreadPoolExecutor

import pytest

from hazards.roles import Role
from hazards.service import RegisterService, init_register, open_register
from tests.hazards.workers import PER_WORKER, work

WORKERS = 4
PROCESSES = 2


def _prepare(url: str) -> RegisterService:
    admin = init_register(url, "admin")
    for worker in range(WORKERS):
        admin.add_user(f"eng{worker}", Role.ENGINEER)
    return admin


def _check(admin: RegisterService, workers: int) -> None:
    ids = {h.id for h in admin.list_hazards()}
    expected = {f"HZ-0{w}{n:03d}" for w in range(workers) for n in range(PER_WORKER)}
    assert expected <= ids
    shared = admin.get("HZ-006")
    marks = shared.harm.split("|")[1:]
    assert sorted(marks) == sorted(f"{w}.{n}" for w in range(workers) for n in range(PER_WORKER))
    assert shared.revision == 1 + workers * PER_WORKER
    report = admin.verify_audit()
    assert report.intact, report.message
    writes = [e for e in admin.events() if e.action in ("add", "edit")]
    assert len(writes) == 15 + 2 * workers * PER_WORKER


def test_threads_writing_at_once_keep_every_change(db_url: str) -> None:
    admin = _prepare(db_url)
    with ThreadPoolExecutor(WORKERS) as pool:
        list(pool.map(lambda w: work(db_url, w), range(WORKERS)))
    _check(admin, WORKERS)
    admin.close()


def test_processes_writing_at_once_keep_every_change(db_url: str) -> None:
    admin = _prepare(db_url)
    context = multiprocessing.get_context("spawn")
    with context.Pool(PROCESSES) as pool:
        pool.starmap(work, [(db_url, w) for w in range(PROCESSES)])
    _check(admin, PROCESSES)
    admin.close()


def test_first_runs_racing_create_one_seeded_register(db_url: str) -> None:
    def first_run(worker: int) -> int:
        service = open_register(db_url, f"user{worker}")
        try:
            return len(service.list_hazards()) if service.created else -1
        except Exception:  # the losers are not users of the winner's register
            return -1
        finally:
            service.close()

    with ThreadPoolExecutor(WORKERS) as pool:
        results = list(pool.map(first_run, range(WORKERS)))
    assert results.count(15) == 1
    winner = f"user{results.index(15)}"
    service = open_register(db_url, winner)
    assert len(service.list_hazards()) == 15
    assert service.verify_audit().count == 22  # 15 hazards, 2 users, a key, 2 signatures, limits
    service.close()


@pytest.mark.slow
def test_a_long_concurrent_campaign(db_url: str) -> None:
    admin = _prepare(db_url)
    with ThreadPoolExecutor(WORKERS) as pool:
        for round_ in range(1, 10):
            list(pool.map(lambda w: work(db_url, w, round_), range(WORKERS)))  # noqa: B023
    assert admin.verify_audit().intact
    assert admin.get("HZ-006").revision == 1 + 9 * WORKERS * PER_WORKER
    assert len(admin.list_hazards()) == 15 + 9 * WORKERS * PER_WORKER
    admin.close()
