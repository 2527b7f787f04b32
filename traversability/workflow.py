"""Glue for the thin Snakemake scripts: logging to the rule's log file, clear failures, and an
optional audit of the files each job opens (to check that its rule declares them all)."""

from __future__ import annotations

import datetime
import json
import logging
import os
import re
import sys
import time
import traceback

from .errors import ConfigError, InputError


def process_start() -> float | None:
    """Epoch seconds at which this process started (None where psutil cannot tell)."""
    try:
        import psutil

        return psutil.Process().create_time()
    except Exception:  # psutil missing or the platform hides process times
        return None


# Set to a folder, every job writes there the files it opened for reading (see audit_reads).
AUDIT_ENV = "TRAVERSABILITY_AUDIT"
# the audit event of a file read by a C library (OpenCV, pybullet), which Python's "open" misses
READ_EVENT = "traversability.read"


def reading(path):
    """``path``, announced to audit hooks as read (READ_EVENT); hand it on to the C reader."""
    sys.audit(READ_EVENT, os.fspath(path))
    return path


def audit_reads(stream: str) -> None:
    """Record in the file ``stream``, one absolute path a line, every file this process and the
    processes it forks open for reading (Python's "open" audit event: builtins.open, os.open,
    np.load, torch.load; and READ_EVENT). The hook writes each path as it is opened, with
    ``os.write`` on a descriptor opened in append mode (which raises no audit event, and which
    forked workers inherit, so their reads are recorded too). An audit hook cannot be removed:
    for job processes only."""
    fd = os.open(stream, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    seen: set[str] = set()

    def hook(event, args):
        if event == "open":
            path, mode, flags = args
            if isinstance(mode, str):
                if "r" not in mode and "+" not in mode:
                    return
            elif flags is not None and (
                flags & os.O_ACCMODE == os.O_WRONLY or flags & (os.O_CREAT | os.O_EXCL) == os.O_CREAT | os.O_EXCL
            ):
                return  # written only, or created new (mkstemp): nothing there to read
        elif event == READ_EVENT:
            path = args[0]
        else:
            return
        if isinstance(path, (str, bytes, os.PathLike)):
            path = os.path.abspath(os.fsdecode(path))
            if path not in seen:
                seen.add(path)
                os.write(fd, (path + "\n").encode())

    sys.addaudithook(hook)


def write_audit(folder, snakemake, stream: str) -> None:
    """One JSON per job in ``folder``: rule, wildcards, working directory, the declared inputs,
    outputs and log, and the files the job (and its forked workers) opened for reading, in the
    order of first opening (read back from ``stream``, which is then removed)."""
    with open(stream) as lines:  # (this open is recorded too: left out)
        opened = [
            path for path in dict.fromkeys(line.rstrip("\n") for line in lines) if path != os.path.abspath(stream)
        ]
    os.unlink(stream)
    record = {
        "rule": snakemake.rule,
        "wildcards": dict(snakemake.wildcards.items()),
        "cwd": os.getcwd(),
        "input": [str(f) for f in snakemake.input],
        "output": [str(f) for f in snakemake.output],
        "log": [str(f) for f in snakemake.log],
        "opened": opened,
    }
    with open(os.path.join(folder, os.path.basename(stream).replace(".reads", ".json")), "w") as out:
        json.dump(record, out, indent=1)


def audit_stream(folder, rule: str) -> str:
    """A new file in ``folder`` for the reads of one job of ``rule``."""
    os.makedirs(folder, exist_ok=True)
    return os.path.join(folder, f"{rule}-{os.getpid()}-{time.time_ns()}.reads")


def peak_memory_mb() -> float:
    """The largest resident memory (MB) that this process, or any child it waited for, held so
    far: the kernel's own peak (getrusage's ru_maxrss, KiB on Linux). Snakemake's ``benchmark:``
    max_rss samples the job every second for 30 s and every 30 s after, and misses a peak
    between two samples."""
    import resource

    return max(resource.getrusage(who).ru_maxrss for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)) / 1024


# the lines run_script logs: the job's start-up, and at its end its work time and peak memory
# (read back by the report and by benchmarks/overhead.py through job_log_record)
START_UP_LINE = "start-up %.2f s"
WORK_LINE = "work %.2f s, peak memory %.0f MB"
# each line begins with logging's asctime (LOG_FORMAT), local time to the millisecond
LOG_FORMAT = "%(asctime)s %(name)s %(levelname)s: %(message)s"
_STAMP = r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) rule \S+ INFO: "
_START_UP = re.compile(_STAMP + r"start-up ([0-9.]+) s", re.MULTILINE)
_WORK = re.compile(_STAMP + r"work ([0-9.]+) s(?:, peak memory ([0-9]+) MB)?", re.MULTILINE)


def _stamp_seconds(stamp: str) -> float:
    """A log line's asctime as POSIX seconds (read as this machine's local time)."""
    return datetime.datetime.strptime(stamp, "%Y-%m-%d %H:%M:%S,%f").timestamp()


def job_log_record(text: str) -> dict[str, float | None]:
    """What a job's log text says of its cost (:func:`run_script`'s lines): ``start_up`` and
    ``work`` (seconds) and ``peak_memory_mb``, and when the job ran: ``started`` (its process
    began: the start-up line's stamp less the start-up) and ``ended`` (the work line's stamp),
    POSIX seconds; each None where the log has no such line (a job that failed, one of an
    older run, a rule whose script does not log through run_script)."""
    start, work = _START_UP.search(text), _WORK.search(text)
    start_up = float(start.group(2)) if start else None
    return {
        "start_up": start_up,
        "work": float(work.group(2)) if work else None,
        "peak_memory_mb": float(work.group(3)) if work and work.group(3) else None,
        "started": _stamp_seconds(start.group(1)) - start_up if start else None,
        "ended": _stamp_seconds(work.group(1)) if work else None,
    }


def read_job_log(path) -> dict[str, float | None]:
    """:func:`job_log_record` of the job log ``path``, every value None where it is missing."""
    try:
        with open(path, errors="replace") as stream:
            return job_log_record(stream.read())
    except OSError:
        return job_log_record("")


def logged_peak_memory_mb(path) -> float | None:
    """The peak memory (MB) that a job's log ``path`` records (:func:`job_log_record`), None
    where the log is missing or has none."""
    return read_job_log(path)["peak_memory_mb"]


def run_script(main, snakemake) -> None:
    """Run ``main(snakemake)`` with logging to ``snakemake.log[0]``, which records the job's
    start-up time (process start to here) and its work time, the two parts of its cost
    (``benchmarks/overhead.py`` sums them over a run), and its peak memory
    (:func:`peak_memory_mb`).

    An InputError or ConfigError ends the job with its one-line message (naming the file or
    key at fault) on stderr and in the log; any other exception keeps its traceback.

    A job whose script imported torch runs it on ``snakemake.threads`` threads.

    With the environment variable AUDIT_ENV set to a folder, the job records there the files it
    opened for reading (:func:`audit_reads`), to check them against its rule's inputs.
    """
    audit = os.environ.get(AUDIT_ENV)
    stream = audit_stream(audit, snakemake.rule) if audit else None
    if stream:
        audit_reads(stream)
    log_file = snakemake.log[0] if len(snakemake.log) else None
    handlers = [logging.StreamHandler(sys.stderr)]
    if log_file:
        handlers.append(logging.FileHandler(log_file, mode="w"))
    logging.basicConfig(level=logging.INFO, format=LOG_FORMAT, handlers=handlers, force=True)
    log = logging.getLogger(f"rule {snakemake.rule}")
    torch = sys.modules.get("torch")
    if torch is not None:  # the script imported a network's code: it gets the rule's threads
        torch.set_num_threads(snakemake.threads)
    started = process_start()
    begin = time.time()
    if started is not None:
        # the job's fixed cost: interpreter, Snakemake's script preamble, the imports
        log.info(START_UP_LINE, begin - started)
    try:
        main(snakemake)
        log.info(WORK_LINE, time.time() - begin, peak_memory_mb())
    except (InputError, ConfigError) as error:
        log.error("%s", error)
        sys.exit(f"error in rule {snakemake.rule}: {error}")
    except Exception:
        log.error("unexpected failure:\n%s", traceback.format_exc())
        raise
    finally:
        if audit:
            write_audit(audit, snakemake, stream)
