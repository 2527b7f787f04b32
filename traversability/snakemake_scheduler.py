"""One pending re-planning timer in Snakemake's job scheduler, not one more with every job done.

Snakemake 9 (read in 9.27.1 and 9.27.2, ``scheduling/job_scheduler.py``) ends every scheduling
pass, when a job rate limit is set (the CLI's default ``--max-jobs-per-timespan 100/1s``), with
``_schedule_reevalutation(timespan)``: a new ``threading.Timer`` that runs another pass a
timespan later. That pass starts its own timer, and so on: every pass begins a chain that never
ends, and every finished job adds a pass, so the chains multiply with the jobs done. Each pass
re-evaluates every ready job's params and resources and runs the job selector. Measured here: a
two-rule Snakefile of 40 one-and-a-half-second jobs on ``-j2`` held 43 threads at its end; the
default run's Snakemake process held 183 threads and took 13.8 CPU minutes of a 58.7-minute run,
while its simulations, beside it on two cores, ran at 68 % of a core. A longer timespan thins the
chains but does not end them, and the process then waits the timespan at exit (the timers are not
daemons).

One pending timer is enough: a pass looks at every ready job, so a second timer due no earlier
than the first adds nothing. :func:`install` replaces the method with one that keeps at most one
pending timer (a new one only when it is due sooner than the pending one) and makes it a daemon,
so that the process never waits for it. The rate limit itself is untouched (the scheduler still
counts its submissions and re-plans a timespan later). The Snakefile calls it; it is a no-op on a
Snakemake whose scheduler no longer has the method.
"""

from __future__ import annotations

import threading
import time

_LOCK = threading.Lock()


def _schedule_once(self, delay) -> None:
    """The scheduler's ``_schedule_reevalutation``: release the scheduler's semaphore ``delay``
    seconds from now, unless a pending timer does it as soon."""
    due = time.monotonic() + delay
    with _LOCK:
        pending = getattr(self, "_traversability_due", None)
        if pending is not None and pending <= due:
            return
        self._traversability_due = due

    def fire():
        with _LOCK:  # no longer pending: the pass this release starts may schedule the next
            if getattr(self, "_traversability_due", None) == due:
                self._traversability_due = None
        self._open_jobs.release()

    timer = threading.Timer(delay, fire)
    timer.daemon = True
    timer.start()


def install() -> bool:
    """Patch Snakemake's JobScheduler (once per process); True where it was patched."""
    try:
        from snakemake.scheduling.job_scheduler import JobScheduler
    except ImportError:  # another Snakemake layout: leave it as it is
        return False
    if not hasattr(JobScheduler, "_schedule_reevalutation"):
        return False
    JobScheduler._schedule_reevalutation = _schedule_once  # the same on a second call
    return True
