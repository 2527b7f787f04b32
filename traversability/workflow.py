"""Glue for the thin Snakemake scripts: logging to the rule's log file and clear failures."""

from __future__ import annotations

import logging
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


def run_script(main, snakemake) -> None:
    """Run ``main(snakemake)`` with logging to ``snakemake.log[0]``, which records the job's
    start-up time (process start to here) and its work time, the two parts of its cost
    (``benchmarks/overhead.py`` sums them over a run).

    An InputError or ConfigError ends the job with its one-line message (naming the file or
    key at fault) on stderr and in the log; any other exception keeps its traceback.
    """
    log_file = snakemake.log[0] if len(snakemake.log) else None
    handlers = [logging.StreamHandler(sys.stderr)]
    if log_file:
        handlers.append(logging.FileHandler(log_file, mode="w"))
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s: %(message)s",
                        handlers=handlers, force=True)
    log = logging.getLogger(f"rule {snakemake.rule}")
    started = process_start()
    begin = time.time()
    if started is not None:
        # the job's fixed cost: interpreter, Snakemake's script preamble, the imports
        log.info("start-up %.2f s", begin - started)
    try:
        main(snakemake)
        log.info("work %.2f s", time.time() - begin)
    except (InputError, ConfigError) as error:
        log.error("%s", error)
        sys.exit(f"error in rule {snakemake.rule}: {error}")
    except Exception:
        log.error("unexpected failure:\n%s", traceback.format_exc())
        raise
