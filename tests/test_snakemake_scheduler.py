"""The Snakefile's patch of Snakemake's scheduler keeps one pending re-planning timer."""

import threading
import time

from traversability import snakemake_scheduler


class Scheduler:
    """What the patched method touches of Snakemake's JobScheduler: its semaphore."""

    def __init__(self):
        self._open_jobs = threading.Semaphore(0)


def releases(scheduler, within: float) -> int:
    """How many times the scheduler's semaphore is released in the next ``within`` seconds."""
    count, end = 0, time.monotonic() + within
    while scheduler._open_jobs.acquire(timeout=max(end - time.monotonic(), 0.001)):
        count += 1
    return count


def test_many_requests_make_one_pass_and_the_next_request_a_new_one():
    scheduler = Scheduler()
    threads = threading.active_count()
    for _ in range(50):  # fifty passes, each asking for a re-plan 0.2 s later
        snakemake_scheduler._schedule_once(scheduler, 0.2)
    assert threading.active_count() <= threads + 1
    assert releases(scheduler, 0.6) == 1
    # the timer has fired: a pass started by it asks again, and gets its own
    snakemake_scheduler._schedule_once(scheduler, 0.05)
    assert releases(scheduler, 0.4) == 1


def test_a_sooner_request_is_not_held_back_by_a_later_pending_one():
    scheduler = Scheduler()
    snakemake_scheduler._schedule_once(scheduler, 5.0)  # e.g. waiting for queue input
    snakemake_scheduler._schedule_once(scheduler, 0.05)  # the rate limit's timespan
    start = time.monotonic()
    assert scheduler._open_jobs.acquire(timeout=2.0)
    assert time.monotonic() - start < 2.0


def test_the_timers_do_not_keep_the_process_alive():
    scheduler = Scheduler()
    snakemake_scheduler._schedule_once(scheduler, 60.0)
    timers = [t for t in threading.enumerate() if isinstance(t, threading.Timer)]
    assert timers and all(t.daemon for t in timers)


def test_the_pinned_snakemake_is_patched():
    """Fails when Snakemake renames or moves the method: then read its scheduler again (the
    module's docstring says what to look for) and drop or adapt the patch."""
    from snakemake.scheduling.job_scheduler import JobScheduler

    assert snakemake_scheduler.install()
    assert JobScheduler._schedule_reevalutation is snakemake_scheduler._schedule_once
